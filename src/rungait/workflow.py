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

from .config import MAX_NFC_CAP, PROBLEM_SAMPLE_RATE_CAP, check_algorithm_settings, load_toml, validate_model
from .errors import ConfigError
from .experiments.fitness import Fitness, ScalarizedProblem
from .gait import PARAM_NAMES
from .io import atomic_directory, check_output_dir, job_of, write_json, write_npz
from .objectives import OBJECTIVE_NAMES, GaitEvaluation, evaluate_gaits
from .optim import Algorithm, Progress, Result, minimize
from .optim.registry import ALGORITHMS, algorithm_names, get_algorithm
from .problems import GaitProblem, gait_problem
from .robot import Robot

__all__ = [
    "MainJobOutcome",
    "critical_friction_coefficient",
    "friction_exceedances",
    "run_main_job",
    "OptimizationRun",
    "OptimizeConfig",
    "load_optimize_config",
    "optimize_gait",
    "check_job_output",
    "robot_from_record",
    "robot_record",
    "package_versions",
    "write_optimization",
    "write_optimization_dir",
]

OBJECTIVE_LABELS = ("energy J_e [W]", "ZMP offset J_h [m]", "yaw J_v [N²·m²·s]")

class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ProblemSection(_Strict):
    """Options of the gait problem (see :class:`rungait.objectives.EvaluationOptions` and ``GaitOptions``)."""

    sample_rate: float = Field(250.0, gt=0, le=PROBLEM_SAMPLE_RATE_CAP, allow_inf_nan=False, strict=True)
    model: str = "full"
    friction_model: str = "pivot"
    flight_tolerance: float | None = Field(None, gt=0, allow_inf_nan=False, strict=True)
    # the optimised gait keeps 5 mm between its ZMP and the sole's edge, verified at 1 kHz
    zmp_safety: float = Field(0.005, ge=0, lt=0.05, allow_inf_nan=False, strict=True)


class FitnessSection(_Strict):
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @field_validator("weights")
    @classmethod
    def _weights(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(math.isfinite(w) and w >= 0 for w in v) or sum(v) <= 0:
            raise ValueError(f"weights must be finite, >= 0 and not all 0, got {list(v)}")
        return v


class OptimizeConfig(_Strict):
    """``rungait optimize --config FILE`` (TOML). Command-line options override the file."""

    algorithm: str = "oblmopso"
    seed: int = Field(0, ge=0, strict=True)
    max_nfc: int = Field(2000, ge=1, le=MAX_NFC_CAP, strict=True)
    robot: str | None = None
    problem: ProblemSection = Field(default_factory=lambda: ProblemSection.model_validate({}))
    fitness: FitnessSection = Field(default_factory=FitnessSection)
    settings: dict[str, Any] = {}

    @field_validator("settings")
    @classmethod
    def _settings(cls, v: dict[str, Any]) -> dict[str, Any]:
        problems = check_algorithm_settings(v)
        if problems:
            raise ValueError("; ".join(problems))
        return v

    @field_validator("algorithm")
    @classmethod
    def _known(cls, v: str) -> str:
        try:
            get_algorithm(v, where="optimize")
        except KeyError:
            raise ValueError(f"unknown algorithm (use one of {', '.join(algorithm_names('optimize'))})") from None
        return v


def load_optimize_config(path: str | Path | None, overrides: dict[str, Any]) -> OptimizeConfig:
    """The config file (if any) with the non-None ``overrides`` applied; every problem reported at once."""
    data: dict[str, Any] = load_toml(path) if path is not None else {}
    data.update({k: v for k, v in overrides.items() if v is not None})
    return validate_model(OptimizeConfig, data, source=str(path) if path else "optimize options")


def _algorithm(cfg: OptimizeConfig) -> Algorithm:
    try:
        return ALGORITHMS[cfg.algorithm].build(cfg.settings)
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


#: the rate at which the chosen gait's feasibility is verified [Hz]
VERIFY_RATE = 1000.0


def optimize_gait(cfg: OptimizeConfig, progress: Callable[[Progress], None] | None = None) -> OptimizationRun:
    """Run one seeded optimisation of the gait problem described by ``cfg``."""
    problem: GaitProblem = gait_problem(cfg.robot, **cfg.problem.model_dump(exclude_none=True))
    fitness = Fitness.for_problem(problem, weights=cfg.fitness.weights, names=OBJECTIVE_NAMES)
    algorithm = _algorithm(cfg)
    pareto = ALGORITHMS[cfg.algorithm].pareto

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
        # the best compromise must also be feasible when checked at 1 kHz: a touchdown transient can fall between
        # the optimisation's samples (docs/model.md §4, "Sampling")
        dense = evaluate_gaits(front_x, problem.robot, problem.evaluation, **{**gait_kw, "sample_rate": VERIFY_RATE})
        score = np.where(dense.feasible, score, np.inf)
        best_index: int | None = int(np.argmin(score)) if np.isfinite(score).any() else None
    else:
        best_index = None
    best_x = front_x[best_index] if best_index is not None else problem.reference_x
    best = evaluate_gaits(best_x, problem.robot, problem.evaluation, **gait_kw)
    return OptimizationRun(cfg, res, fitness, front_x, np.asarray(front_f, dtype=float), best_index, best, nominal)


def _spec_hash(spec_json: dict[str, Any]) -> str:
    import hashlib
    import json

    return hashlib.sha256(json.dumps(spec_json, sort_keys=True, separators=(",", ":"),
                                     allow_nan=False).encode()).hexdigest()


def robot_record(robot: Robot) -> dict[str, Any]:
    """The robot as ``result.json`` stores it: its whole content (``spec``), the sha256 of that content, its name
    and the file it was loaded from (for information only; the content is what counts)."""
    spec = robot.spec.model_dump(mode="json")
    return {"name": robot.name, "source": robot.source, "sha256": _spec_hash(spec), "spec": spec}


def robot_from_record(rec: Any) -> Robot:
    """The robot of a :func:`robot_record`, validated as a robot file is; its sha256 must match its content.

    Raises:
        ConfigError: no robot record, an invalid one, or a content that does not match its hash.
    """
    from .robot.model import RobotSpec

    if not isinstance(rec, dict) or not isinstance(rec.get("spec"), dict) or not isinstance(rec.get("sha256"), str):
        raise ConfigError(["robot: missing (the file was written by an older rungait, which kept only a relative "
                           "path; re-run 'rungait optimize' to record the robot)"], source="result.json")
    spec = validate_model(RobotSpec, rec["spec"], source="result.json robot")
    if _spec_hash(spec.model_dump(mode="json")) != rec["sha256"]:
        raise ConfigError(["robot.spec: does not match robot.sha256 (the robot was edited after the run)"],
                          source="result.json")
    return Robot(spec=spec, source=str(rec.get("source", "<result.json>")))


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


#: files that identify a results directory written before the job marker existed
_LEGACY_SIGNATURE = {"run": ("report.html", "optimization/result.json"), "optimize": ("result.json", "front.npz")}
_COMMAND = {"run": "rungait run", "optimize": "rungait optimize"}


def _holds_other_job(entry: Path) -> bool:
    """A subdirectory with another rungait job's results (kept when a job directory is replaced)."""
    return entry.is_dir() and any((entry / f).exists() for f in (
        ".rungait-job.json", "manifest.json", "report.html", "result.json", "campaign/manifest.json"))


def _is_job_dir(out: Path, job: str) -> bool:
    return job_of(out) == job or all((out / f).exists() for f in _LEGACY_SIGNATURE[job])


def check_job_output(out: str | Path, job: str, force: bool = False) -> list[str]:
    """Problems with ``out`` as the results directory of ``job`` (``run`` or ``optimize``), found before any work.

    ``out`` must be a directory that can be created and written. A non-empty ``out`` is refused unless it holds
    this job's earlier results or ``force`` is given (subdirectories holding another rungait job's results are
    kept either way), the same rule as ``compare``, which refuses a campaign directory without ``--resume``.
    """
    p = Path(out)
    problems = check_output_dir(p)
    if problems or not p.is_dir():
        return problems
    entries = sorted(e.name for e in p.iterdir() if not _holds_other_job(e))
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


def write_optimization_dir(run: OptimizationRun, out_dir: str | Path, figures: bool = True,
                           force: bool = False) -> list[Path]:
    """:func:`write_optimization` into ``out_dir`` atomically: the files are written into a temporary sibling that
    replaces ``out_dir`` only when complete (see :func:`rungait.io.atomic_directory`)."""
    problems = check_job_output(out_dir, "optimize", force)
    if problems:
        raise ConfigError(problems, source="optimize output")
    final = Path(out_dir)
    with atomic_directory(final, "optimize", keep=_holds_other_job) as stage:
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
        "robot": robot_record(run.best.trajectory.robot),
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
    """The smallest floor friction coefficient μ* at which gait ``i`` neither slides nor spins [-]
    (:attr:`GaitEvaluation.critical_friction`)."""
    return float(ev.critical_friction[i])


def _floor_mu(ev: GaitEvaluation) -> float:
    """The floor friction coefficient the evaluation assumed [-]."""
    return float(ev.options.mu if ev.options.mu is not None else ev.trajectory.robot.mu)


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
    figure_rate: float = 250.0,
    log: Callable[[str], None] | None = None,
    force: bool = False,
) -> MainJobOutcome:
    """The laptop-sized main job: one optimisation, then every figure, the GIF, exports and ``report.html``.
    ``log``, if given, is told what is being written after the optimisation.

    The optimisation samples the gait at ``cfg.problem.sample_rate``; the chosen gait and the nominal gait are
    re-evaluated at ``figure_rate`` for the figures and exports, and their feasibility is reported at that rate.

    ``out_dir`` is checked before the work (:func:`check_job_output`; ``force`` replaces a directory of another
    job) and written atomically: everything goes into a temporary sibling that replaces ``out_dir`` when complete.
    """
    problems = check_job_output(out_dir, "run", force)
    if problems:
        raise ConfigError(problems, source="run output")
    final = Path(out_dir)
    run = optimize_gait(cfg, progress)
    if log is not None:
        log(f"writing the results to {final}: optimisation files, Fig. 5-10, gait.gif, exports and report.html")
    with atomic_directory(final, "run", keep=_holds_other_job) as stage:
        outcome = _write_main_job(stage, cfg, run, figure_rate, shown=final)

    def moved(p: Path) -> Path:
        return final / p.relative_to(stage)

    return MainJobOutcome(final, moved(outcome.report), outcome.feasible, outcome.exceed_without, outcome.exceed_with,
                          [moved(p) for p in outcome.files])


def _write_main_job(out: Path, cfg: OptimizeConfig, run: OptimizationRun, figure_rate: float,
                    shown: Path | None = None) -> MainJobOutcome:
    """Every file of the main job into ``out`` (a staging directory; ``shown`` is where it ends up, for the text)."""
    from .export import trajectory_arrays, write_trajectory_csv, write_trajectory_npz
    from .io import write_text
    from .plots.animation import write_gait_gif
    from .plots.compare import plot_yaw_with_without
    from .plots.gait import plot_gait
    from .plots.stability import plot_stability
    from .report import ReportFigure, ReportSection, ReportTable, write_report
    from .report_gaits import COMPARISON_HEADERS, comparison_rows, fmt, interpretation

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

    res = run.result
    fig_dir = figs
    weights = ", ".join(fmt(w, 3) for w in run.fitness.weights)
    meaning = interpretation(nominal, best, sample_rate=figure_rate, floor_mu=_floor_mu(best),
                             critical_mu=critical_friction_coefficient,
                             physics="MuJoCo was not run by this command: 'rungait simulate --compare --result "
                                     f"{(shown or out) / 'optimization' / 'result.json'}' replays both gaits in the "
                                     "physics "
                                     "engine (extra [sim]).")
    sections = [
        ReportSection("What this means", text=meaning),
        ReportSection(
            "Nominal and optimised gait",
            text=(f"{cfg.algorithm} on the gait problem, seed {cfg.seed}, {res.nfc} evaluations at "
                  f"{cfg.problem.sample_rate:g} Hz ({res.n_nonfinite} non-finite). The optimised gait is the "
                  "Pareto-front member, feasible at this rate and when checked at 1 kHz, with the lowest "
                  "scalar fitness (objectives normalised by the "
                  f"nominal gait, weights {weights}). The table, the figures and the exports use {figure_rate:g} Hz. "
                  "Change is (optimised − nominal) / |nominal|."),
            tables=(ReportTable(comparison_rows(nominal, best, run.fitness, critical_friction_coefficient,
                                                {"nominal": ex_without, "optimised": ex_with}),
                                COMPARISON_HEADERS),),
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
        ReportSection("Optimisation", figures=[ReportFigure(p, c) for p, c in (
            (out / "optimization" / "pareto_front.png", "Pareto front of the run (the star is the optimised gait)"),
            (out / "optimization" / "convergence.png", "best-so-far scalar fitness against evaluations"))
            if p.exists()]),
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
