"""One gait optimisation from settings to files: the engine behind ``rungait optimize`` and ``rungait run``.

``optimize_gait`` runs one seeded optimisation of the gait problem and picks the best compromise: the feasible
front member with the lowest scalar fitness (:class:`rungait.experiments.fitness.Fitness`, the same fitness the
campaigns use for BFV/VTR). ``write_optimization`` writes ``result.json``, ``front.npz`` and the figures.
"""

from __future__ import annotations

import math
import platform
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from .config import load_toml, validate_model
from .errors import ConfigError
from .experiments.fitness import Fitness, ScalarizedProblem
from .gait import PARAM_NAMES
from .io import write_json, write_npz
from .objectives import OBJECTIVE_NAMES, GaitEvaluation, evaluate_gaits
from .optim import GA, OBLMOPSO, PSO, Algorithm, OBLMOPSOSettings, Progress, Result, minimize
from .problems import GaitProblem, gait_problem

__all__ = [
    "ALGORITHMS",
    "MainJobOutcome",
    "critical_friction_coefficient",
    "friction_exceedances",
    "run_main_job",
    "OptimizationRun",
    "OptimizeConfig",
    "load_optimize_config",
    "optimize_gait",
    "package_versions",
    "write_optimization",
]

OBJECTIVE_LABELS = ("energy J_e [W]", "ZMP offset J_h [m]", "yaw J_v [N²·m²·s]")

#: name -> (optimises the Pareto front?, needs pymoo?)
ALGORITHMS: dict[str, tuple[bool, bool]] = {
    "oblpso": (True, False),
    "pso": (True, False),
    "ga": (False, False),
    "nsga2": (True, True),
    "cmaes": (False, True),
}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ProblemSection(_Strict):
    """Options of the gait problem (see :class:`rungait.objectives.EvaluationOptions` and ``GaitOptions``)."""

    sample_rate: float = Field(50.0, gt=0, allow_inf_nan=False)
    model: str = "full"
    friction_model: str = "pivot"
    flight_tolerance: float | None = Field(None, gt=0, allow_inf_nan=False)


class FitnessSection(_Strict):
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0)


class OptimizeConfig(_Strict):
    """``rungait optimize --config FILE`` (TOML). Command-line options override the file."""

    algorithm: str = "oblpso"
    seed: int = Field(0, ge=0)
    max_nfc: int = Field(2000, ge=1)
    robot: str | None = None
    problem: ProblemSection = Field(default_factory=lambda: ProblemSection.model_validate({}))
    fitness: FitnessSection = Field(default_factory=FitnessSection)
    settings: dict[str, Any] = {}

    @field_validator("algorithm")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in ALGORITHMS:
            raise ValueError(f"unknown algorithm (use one of {', '.join(ALGORITHMS)})")
        return v


def load_optimize_config(path: str | Path | None, overrides: dict[str, Any]) -> OptimizeConfig:
    """The config file (if any) with the non-None ``overrides`` applied; every problem reported at once."""
    data: dict[str, Any] = load_toml(path) if path is not None else {}
    data.update({k: v for k, v in overrides.items() if v is not None})
    return validate_model(OptimizeConfig, data, source=str(path) if path else "optimize options")


def _algorithm(cfg: OptimizeConfig) -> Algorithm:
    pareto, needs_pymoo = ALGORITHMS[cfg.algorithm]
    try:
        if cfg.algorithm == "oblpso":
            return OBLMOPSO(OBLMOPSOSettings.paper(), **cfg.settings)  # the paper's preset
        if cfg.algorithm == "pso":
            return PSO(OBLMOPSOSettings.paper(), **cfg.settings)
        if cfg.algorithm == "ga":
            return GA(**cfg.settings)
        from .optim import PymooCMAES, PymooNSGA2

        cls = PymooNSGA2 if cfg.algorithm == "nsga2" else PymooCMAES
        return cls(**cfg.settings)  # type: ignore[abstract]
    except ImportError as exc:
        raise ConfigError([f"algorithm = {cfg.algorithm!r} needs pymoo: pip install 'rungait[baselines]' ({exc})"],
                          source="optimize options") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError([f"settings for {cfg.algorithm!r}: {exc}"], source="optimize options") from None


@dataclass(frozen=True, eq=False)
class OptimizationRun:
    """The outcome of :func:`optimize_gait`.

    Attributes:
        config: the settings used. result: the optimiser's :class:`~rungait.optim.Result`.
        fitness: the scalar fitness (weights, scales from the nominal gait).
        front_x, front_f: (k, 6) parameters and (k, 3) objectives of the feasible non-dominated set.
        best_index: row of the best compromise in the front (None when nothing feasible was found).
        best: the full evaluation of the best compromise (or of the nominal gait if nothing was feasible).
        nominal: the evaluation of the nominal (domain-knowledge) gait, for "without optimisation" figures.
    """

    config: OptimizeConfig
    result: Result
    fitness: Fitness
    front_x: np.ndarray
    front_f: np.ndarray
    best_index: int | None
    best: GaitEvaluation
    nominal: GaitEvaluation


def optimize_gait(cfg: OptimizeConfig, progress: Callable[[Progress], None] | None = None) -> OptimizationRun:
    """Run one seeded optimisation of the gait problem described by ``cfg``."""
    problem: GaitProblem = gait_problem(cfg.robot, **cfg.problem.model_dump(exclude_none=True))
    fitness = Fitness.for_problem(problem, weights=cfg.fitness.weights, names=OBJECTIVE_NAMES)
    algorithm = _algorithm(cfg)
    pareto = ALGORITHMS[cfg.algorithm][0]

    def callback(p: Progress) -> None:
        if progress is not None:
            progress(p)

    if pareto:
        res = minimize(problem, algorithm, max_nfc=cfg.max_nfc, seed=cfg.seed, scalarize=fitness, callback=callback)
        front_x, front_f = np.asarray(res.X, dtype=float), np.asarray(res.F, dtype=float)
    else:
        scalar = ScalarizedProblem(problem, fitness)
        res = minimize(scalar, algorithm, max_nfc=cfg.max_nfc, seed=cfg.seed, callback=callback)
        front_x = np.asarray(res.X, dtype=float).reshape(-1, problem.n_var)
        front_f, _ = problem.evaluate(front_x) if len(front_x) else (np.zeros((0, 3)), None)
    gait_kw = problem.gait.__dict__
    nominal = evaluate_gaits(problem.reference_x, problem.robot, problem.evaluation, **gait_kw)
    if len(front_x):
        ev = evaluate_gaits(front_x, problem.robot, problem.evaluation, **gait_kw)
        score = fitness(ev.objectives, ev.constraints)
        best_index: int | None = int(np.argmin(score)) if np.isfinite(score).any() else None
    else:
        best_index = None
    best_x = front_x[best_index] if best_index is not None else problem.reference_x
    best = evaluate_gaits(best_x, problem.robot, problem.evaluation, **gait_kw)
    return OptimizationRun(cfg, res, fitness, front_x, np.asarray(front_f, dtype=float), best_index, best, nominal)


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages a result depends on, for result files and reports."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("rungait", "numpy", "scipy", "numba", "pymoo"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            continue
    return out


def _eval_summary(ev: GaitEvaluation) -> dict[str, Any]:
    return {
        "params": dict(zip(PARAM_NAMES, ev.trajectory.params[0].tolist(), strict=True)),
        "objectives": dict(zip(OBJECTIVE_NAMES, ev.objectives[0].tolist(), strict=True)),
        "constraints": ev.constraint_dict(0),
        "feasible": bool(ev.feasible[0]),
        "violated": ev.violated(0),
        "max_abs_yaw_moment_Nm": float(ev.max_abs_yaw_moment[0]),
        "min_friction_margin_Nm": float(ev.min_friction_margin[0]),
        "min_zmp_margin_m": float(ev.min_zmp_margin[0]),
    }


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
        "best_compromise": _eval_summary(run.best) | {"fitness": float(run.fitness(run.best.objectives,
                                                                                   run.best.constraints)[0])},
        "nominal_gait": _eval_summary(run.nominal),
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
        "versions": package_versions(),
    }
    paths = [write_json(out / "result.json", doc)]
    paths.append(write_npz(out / "front.npz", params=run.front_x, objectives=run.front_f,
                           param_names=np.array(PARAM_NAMES), objective_names=np.array(OBJECTIVE_NAMES),
                           history=hist))
    if figures:
        from .plots.results import plot_convergence, plot_pareto_front

        if len(run.front_f):
            paths.append(plot_pareto_front(run.front_f, out / "pareto_front.png", names=OBJECTIVE_LABELS,
                                           highlight=run.best_index))
        finite = np.isfinite(hist[:, 2])
        if finite.any():
            paths.append(plot_convergence({run.config.algorithm: [(hist[finite, 1], hist[finite, 2])]},
                                          out / "convergence.png"))
    return paths


def friction_exceedances(ev: GaitEvaluation, i: int = 0) -> list[float]:
    """Start times [s] of the intervals where the yaw moment leaves the friction bounds (the paper's list of
    "t = 1.33 s, 1.82 s, …")."""
    fr = ev.dynamics.friction
    yaw = ev.yaw_moment[i]
    with np.errstate(invalid="ignore"):
        out = (yaw > fr.upper[i]) | (yaw < fr.lower[i])
    out &= np.isfinite(yaw)
    starts = np.flatnonzero(out & ~np.concatenate([[False], out[:-1]]))
    return [round(float(ev.trajectory.t[k]), 4) for k in starts]


def critical_friction_coefficient(ev: GaitEvaluation, i: int = 0) -> float:
    """The smallest floor friction coefficient μ* at which gait ``i`` never spins: with the pivot model the limit is
    proportional to μ, so μ* = μ · max_t |M_z| / limit [-]. (With the CWC model this is an estimate.)"""
    mu = ev.options.mu if ev.options.mu is not None else ev.trajectory.robot.mu
    fr = ev.dynamics.friction
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.abs(ev.yaw_moment[i]) / fr.limit[i]
    return float(mu * np.nanmax(ratio)) if np.isfinite(ratio).any() else float("nan")


@dataclass(frozen=True)
class MainJobOutcome:
    """Paths and headline numbers of :func:`run_main_job`."""

    out_dir: Path
    report: Path
    feasible: bool
    exceed_without: list[float]
    exceed_with: list[float]
    files: list[Path]


def run_main_job(
    out_dir: str | Path,
    cfg: OptimizeConfig,
    progress: Callable[[Progress], None] | None = None,
    figure_rate: float = 100.0,
) -> MainJobOutcome:
    """The laptop-sized main job: one optimisation, then every figure, the GIF, exports and ``report.html``.

    The optimisation samples the gait at ``cfg.problem.sample_rate``; the chosen gait and the nominal gait are
    re-evaluated at ``figure_rate`` for the figures and exports, and their feasibility is reported at that rate.
    """
    from .export import trajectory_arrays, write_trajectory_csv, write_trajectory_npz
    from .io import write_text
    from .plots.animation import write_gait_gif
    from .plots.compare import plot_yaw_with_without
    from .plots.gait import plot_gait
    from .plots.stability import plot_stability
    from .report import ReportFigure, ReportSection, ReportTable, write_report

    out = Path(out_dir)
    run = optimize_gait(cfg, progress)
    files = write_optimization(run, out / "optimization")
    robot = run.best.trajectory.robot
    rate_kw = {"sample_rate": figure_rate}
    options = run.best.options
    best = evaluate_gaits(run.best.trajectory.params, robot, options, **rate_kw)
    nominal = evaluate_gaits(run.nominal.trajectory.params, robot, options, **rate_kw)
    figs = out / "figures"
    files += plot_gait(best.trajectory, figs)
    files += plot_stability(best, figs)
    ex_without, ex_with = friction_exceedances(nominal), friction_exceedances(best)
    files.append(plot_yaw_with_without(nominal, best, figs / "fig10_with_without.png", ex_without))
    files.append(write_gait_gif(best.trajectory, out / "gait.gif", zmp=best.zmp[0]))
    arrays = trajectory_arrays(best.trajectory, extra=best.export_fields(0))
    files.append(write_trajectory_npz(out / "trajectory.npz", arrays))
    files.append(write_trajectory_csv(out / "trajectory.csv", arrays))
    files.append(write_text(out / "robot.urdf", robot.to_urdf()))

    def summary_rows(ev: GaitEvaluation) -> list[list[Any]]:
        rows: list[list[Any]] = [[n, f"{v:.6g}"] for n, v in zip(PARAM_NAMES, ev.trajectory.params[0], strict=True)]
        rows += [[n, f"{v:.6g}"] for n, v in zip(OBJECTIVE_NAMES, ev.objectives[0], strict=True)]
        rows += [["feasible", bool(ev.feasible[0])], ["violated", ", ".join(ev.violated(0)) or "none"],
                 ["min ZMP margin [m]", f"{ev.min_zmp_margin[0]:.4g}"],
                 ["max |M_z| [N·m]", f"{ev.max_abs_yaw_moment[0]:.4g}"],
                 ["min friction margin [N·m]", f"{ev.min_friction_margin[0]:.4g}"],
                 ["critical floor friction μ* [-]", f"{critical_friction_coefficient(ev):.3g}"]]
        return rows

    res = run.result
    fig_dir = figs
    sections = [
        ReportSection(
            "Summary",
            text=(f"{cfg.algorithm} on the gait problem, seed {cfg.seed}, {res.nfc} evaluations at "
                  f"{cfg.problem.sample_rate:g} Hz ({res.n_nonfinite} non-finite). The best compromise is the "
                  "feasible Pareto-front member with the lowest scalar fitness (objectives normalised by the "
                  f"nominal gait, weights {list(run.fitness.weights)}). Figures and exports use {figure_rate:g} Hz. "
                  f"Yaw moment beyond the friction limit: without optimisation at t = {ex_without or 'never'}; "
                  f"optimised at t = {ex_with or 'never'}."),
            tables=(ReportTable(summary_rows(best), ["optimised gait", "value"]),
                    ReportTable(summary_rows(nominal), ["nominal (domain-knowledge) gait", "value"])),
        ),
        ReportSection("Gait (Fig. 5-7)", figures=[ReportFigure(fig_dir / n, c) for n, c in (
            ("fig5_gait_3d.png", "Fig. 5: 3D stick figure"), ("fig6_sagittal.png", "Fig. 6: sagittal view"),
            ("fig7_joint_angles.png", "Fig. 7: hip and ankle angles"))] + [ReportFigure(out / "gait.gif",
                                                                                       "sagittal animation, ZMP")]),
        ReportSection("Stability (Fig. 8-10)", figures=[ReportFigure(fig_dir / n, c) for n, c in (
            ("fig8_zmp_x.png", "Fig. 8: x-ZMP and bounds"), ("fig9_zmp_y.png", "Fig. 9: y-ZMP and bounds"),
            ("fig10_yaw_moment.png", "Fig. 10: yaw moment and friction limit"),
            ("fig10_with_without.png", "Fig. 10: with and without optimisation"),
            ("zmp_top_view.png", "footprints and ZMP path"))]),
        ReportSection("Optimisation", figures=[ReportFigure(p) for p in (
            out / "optimization" / "pareto_front.png", out / "optimization" / "convergence.png") if p.exists()]),
    ]
    report = write_report(
        out / "report.html",
        title="rungait: optimised running gait",
        sections=sections,
        settings=cfg.model_dump() | {"figure_sample_rate": figure_rate, "algorithm_settings": res.settings},
        versions=package_versions(),
        seeds={"optimisation seed": cfg.seed},
    )
    files.append(report)
    return MainJobOutcome(out, report, bool(best.feasible[0]), ex_without, ex_with, files)
