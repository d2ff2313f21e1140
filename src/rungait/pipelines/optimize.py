"""``rungait optimize``: one seeded optimisation of the gait problem → ``result.json``, ``front.npz`` and the
Pareto-front and convergence figures."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..gait import PARAM_NAMES
from ..io import atomic_directory, package_versions, write_json, write_npz
from ..objectives import OBJECTIVE_NAMES, OBJECTIVES, evaluation_summary
from ..optim import Progress
from ..workflow import OptimizationRun, OptimizeConfig, load_optimize_config, optimize_gait
from .output import check_job_output, holds_other_job
from .results import robot_record

__all__ = ["load_job_config", "optimize_job", "write_optimization", "write_optimization_dir"]


def load_job_config(config: str | Path | None, overrides: dict[str, Any]) -> OptimizeConfig:
    """The optimisation config of ``optimize`` and ``run``, with its robot file loaded once to check it.

    Raises:
        ConfigError: a bad config or robot file.
    """
    from ..robot import load_robot

    cfg = load_optimize_config(config, overrides)
    if cfg.robot is not None:
        load_robot(cfg.robot)
    return cfg


def optimize_job(cfg: OptimizeConfig, out_dir: str | Path, progress: Callable[[Progress], None] | None = None,
                 force: bool = False, log: Callable[[str], None] | None = None) -> tuple[OptimizationRun, list[Path]]:
    """Run the optimisation of ``cfg`` and write its files into ``out_dir`` (checked first, written atomically);
    ``log`` as for :func:`rungait.workflow.optimize_gait`."""
    problems = check_job_output(out_dir, "optimize", force)
    if problems:
        raise ConfigError(problems, source="optimize output")
    run = optimize_gait(cfg, progress, log)
    return run, write_optimization_dir(run, out_dir, force=force)


def write_optimization_dir(run: OptimizationRun, out_dir: str | Path, figures: bool = True,
                           force: bool = False) -> list[Path]:
    """:func:`write_optimization` into ``out_dir`` atomically: the files are written into a temporary sibling that
    replaces ``out_dir`` only when complete (see :func:`rungait.io.atomic_directory`)."""
    problems = check_job_output(out_dir, "optimize", force)
    if problems:
        raise ConfigError(problems, source="optimize output")
    final = Path(out_dir)
    with atomic_directory(final, "optimize", keep=holds_other_job) as stage:
        paths = write_optimization(run, stage, figures=figures)
    return [final / p.relative_to(stage) for p in paths]


def write_optimization(run: OptimizationRun, out_dir: str | Path, figures: bool = True) -> list[Path]:
    """Write ``result.json``, ``front.npz`` and (``figures``) the Pareto-front and convergence PNGs."""
    out = Path(out_dir)
    res = run.result
    hist = res.history_array
    best_scalar = [h if math.isfinite(h) else None for h in hist[:, 2].tolist()]
    doc = {
        "algorithm": run.config.algorithm,
        "seed": res.seed,
        "nfc": res.nfc,
        "status": str(res.status),
        "n_nonfinite": res.n_nonfinite,
        "best_compromise": evaluation_summary(run.best) | {"fitness": float(run.fitness(run.best.objectives,
                                                                                          run.best.constraints)[0])},
        "nominal_gait": evaluation_summary(run.nominal),
        "found_feasible": run.best_index is not None,
        "front": {
            "params": run.front_x.tolist(),
            "objectives": run.front_f.tolist(),
            "param_names": list(PARAM_NAMES),
            "objective_names": list(OBJECTIVE_NAMES),
        },
        "history": {"nfc": hist[:, 1].astype(int).tolist(), "best_fitness": best_scalar,
                    "archive_size": hist[:, 3].astype(int).tolist()},
        "fitness": run.fitness.as_dict(),
        "settings": run.config.model_dump() | {"algorithm_settings": res.settings},
        "robot": robot_record(run.best.trajectory.robot),
        "versions": package_versions(),
    }
    paths = [write_json(out / "result.json", doc)]
    paths.append(write_npz(out / "front.npz", params=run.front_x, objectives=run.front_f,
                           param_names=np.array(PARAM_NAMES), objective_names=np.array(OBJECTIVE_NAMES),
                           history=hist))
    if figures:
        from ..plots.results import plot_convergence, plot_pareto_front

        if len(run.front_f):
            paths.append(plot_pareto_front(run.front_f, out / "pareto_front.png",
                                           names=tuple(o.axis_label for o in OBJECTIVES), highlight=run.best_index))
        finite = np.isfinite(hist[:, 2])
        if finite.any():
            paths.append(plot_convergence({run.config.algorithm: [(hist[finite, 1], hist[finite, 2])]},
                                          out / "convergence.png"))
    return paths
