"""rungait.pipelines: the jobs that write files, one module per job.

- :mod:`.optimize`: one optimisation → ``result.json``, ``front.npz`` and two figures (``rungait optimize``);
- :mod:`.run`: the main job → the optimisation, Fig. 5-10, the GIF, the exports and ``report.html`` (``rungait run``);
- :mod:`.reproduce`: the paper's whole experiment → the campaign, every figure and the report (``rungait reproduce``);
- :mod:`.simulate`: MuJoCo replays → ``sim.json``, ``sim.npz``, their figures, and the nominal-vs-optimised
  comparison (``rungait simulate``);
- :mod:`.results`: what a ``result.json`` holds and how it is read back (the robot record, the optimised gait);
- :mod:`.output`: the rule for a job's ``--out`` directory.

A pipeline takes validated settings and decides everything about the science (which gaits, which floors, which
rate); the commands in :mod:`rungait.commands` only parse options, call a pipeline and print what it returns.
The library layers below (``sim``, ``plots``, ``experiments``, ``workflow``) never import this package.
"""
