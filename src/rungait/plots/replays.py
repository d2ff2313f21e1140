"""Write MuJoCo replays to disk: the data files of :mod:`rungait.sim.run`, then the figures, the stick-figure GIF
and (optionally) MuJoCo's own rendering. ``rungait simulate`` and ``rungait reproduce`` call these; :mod:`rungait.sim`
stays a library that never imports the plotting code."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..robot import Robot
from ..sim.options import SimOptions
from ..sim.run import Comparison, Simulation, write_simulation_data
from ..sim.run import compare_gaits as compare_replays

__all__ = ["compare_gaits", "write_simulation"]


def write_simulation(sim: Simulation, out_dir: str | Path, figures: bool = True, render: bool = False) -> list[Path]:
    """Write ``sim.json``, ``sim.npz`` and (``figures``) the replay's figures and stick-figure GIF into ``out_dir``.

    With ``render``, also ``sim_render.gif``, MuJoCo's own offscreen rendering (about 70 ms a frame with software
    EGL here); where MuJoCo cannot render, a warning says why and the other files are still written.
    """
    out = Path(out_dir)
    paths = write_simulation_data(sim, out)
    if figures:
        from .simulation import plot_simulation

        paths += plot_simulation(sim, out)
    if render:
        from .render import RenderUnavailable, write_rendered_gif

        try:
            paths.append(write_rendered_gif(sim, out / "sim_render.gif"))
        except RenderUnavailable as exc:
            warnings.warn(f"sim_render.gif not written: {exc}", RuntimeWarning, stacklevel=2)
    return paths


def compare_gaits(gaits: dict[str, np.ndarray], floors: list[float], robot: Robot | None = None,
                  options: SimOptions | None = None, out_dir: str | Path | None = None,
                  figures: bool = True, render: bool = False,
                  controllers: tuple[str, ...] | None = None) -> Comparison:
    """:func:`rungait.sim.run.compare_gaits` (every gait on every floor with every controller); with ``out_dir``,
    write each replay with :func:`write_simulation` to ``out_dir/<replay_dir(...)>/`` as soon as it has run."""
    if out_dir is None:
        return compare_replays(gaits, floors, robot, options, controllers=controllers)
    root = Path(out_dir)

    def write(sim: Simulation, name: str) -> None:
        write_simulation(sim, root / name, figures=figures, render=render)

    return compare_replays(gaits, floors, robot, options, controllers=controllers, write=write)
