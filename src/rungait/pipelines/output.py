"""The rule for a job's ``--out`` directory: checked before any work, replaced as a whole when the job is done."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path

from ..errors import ConfigError
from ..io import JOB_MARKER, atomic_directory, check_output_dir, job_of

__all__ = ["check_job_output", "holds_other_job", "job_directory"]

#: files that identify a results directory written before the job marker existed (any one set of them)
_LEGACY_SIGNATURE = {
    "run": (("report.html", "optimization/result.json"),),
    "optimize": (("result.json", "front.npz"),),
    "simulate": (("sim.json", "sim.npz"), ("compare.json", "compare.md")),
    "plot-gait": (("fig5_gait_3d.png", "fig6_sagittal.png", "fig7_joint_angles.png"),),
    "plot-stability": (("fig8_zmp_x.png", "fig9_zmp_y.png", "fig10_yaw_moment.png"),),
    "reproduce": (("report.html", "campaign/manifest.json"),),
}
_COMMAND = {"run": "rungait run", "optimize": "rungait optimize", "simulate": "rungait simulate",
            "plot-gait": "rungait plot gait", "plot-stability": "rungait plot stability",
            "reproduce": "rungait reproduce"}


def holds_other_job(entry: Path) -> bool:
    """A subdirectory with another rungait job's results (kept when a job directory is replaced)."""
    return entry.is_dir() and any((entry / f).exists() for f in (
        ".rungait-job.json", "manifest.json", "report.html", "result.json", "campaign/manifest.json"))


def _is_job_dir(out: Path, job: str) -> bool:
    return job_of(out) == job or any(all((out / f).exists() for f in files) for files in _LEGACY_SIGNATURE[job])


def check_job_output(out: str | Path, job: str, force: bool = False) -> list[str]:
    """Problems with ``out`` as the results directory of ``job`` (a key of :data:`_COMMAND`, e.g. ``run``), found
    before any work.

    ``out`` must be a directory that can be created and written. A non-empty ``out`` is refused unless it holds
    this job's earlier results or ``force`` is given (subdirectories holding another rungait job's results are
    kept either way), the same rule as ``compare``, which refuses a campaign directory without ``--resume``.
    """
    p = Path(out)
    problems = check_output_dir(p)
    if problems or not p.is_dir():
        return problems
    entries = sorted(e.name for e in p.iterdir() if e.name != JOB_MARKER and not holds_other_job(e))
    if entries and not _is_job_dir(p, job):
        here, target = Path.cwd().resolve(), p.resolve()
        if target == Path(target.anchor) or target == Path.home().resolve() or here.is_relative_to(target):
            return [f"--out = {str(p)!r}: is the root, the home or the current directory (or holds it) and is not "
                    f"empty: '{_COMMAND[job]}' replaces its --out as a whole, so give a dedicated directory"]
    if entries and not force and not _is_job_dir(p, job):
        shown = ", ".join(entries[:5]) + (f" and {len(entries) - 5} more" if len(entries) > 5 else "")
        problems.append(f"--out = {str(p)!r}: is not empty and was not written by '{_COMMAND[job]}' (holds {shown}): "
                        "pass --force to replace its contents, or choose another --out")
    return problems


@contextlib.contextmanager
def job_directory(out: str | Path, job: str, force: bool = False,
                  keep: Callable[[Path], bool] = holds_other_job) -> Iterator[Path]:
    """:func:`check_job_output` (a :class:`ConfigError` listing its problems), then
    :func:`rungait.io.atomic_directory`: yield a staging directory that replaces ``out`` as a whole when the block
    ends without an error, so that ``out`` never mixes two runs' files; ``keep`` selects the old entries moved
    into the new ``out`` (default: subdirectories with another rungait job's results)."""
    problems = check_job_output(out, job, force)
    if problems:
        raise ConfigError(problems, source=f"{_COMMAND[job].removeprefix('rungait ')} output")
    with atomic_directory(out, job, keep=keep) as stage:
        yield stage
