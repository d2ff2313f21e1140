"""``rungait run``: the laptop-sized main job → one optimisation, then every figure, the GIF, the exports and
``report.html`` (what ``make run`` calls)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io import atomic_directory, package_versions
from ..objectives import critical_friction_coefficient, evaluate_gaits, floor_mu, friction_exceedances
from ..optim import Progress
from ..workflow import OptimizationRun, OptimizeConfig, optimize_gait
from .optimize import load_job_config, write_optimization
from .output import check_job_output, holds_other_job

__all__ = ["RUN_MAX_NFC", "MainJobOutcome", "gait_tables", "load_run_config", "run_main_job"]


#: the evaluation budget of the main job when none is given on the command line [gait evaluations]
RUN_MAX_NFC = 3000


def load_run_config(config: str | Path | None, overrides: dict[str, Any]) -> OptimizeConfig:
    """The optimisation config of the main job: as for ``optimize`` (:func:`.optimize.load_job_config`), with a
    budget of :data:`RUN_MAX_NFC` unless ``overrides`` gives one (it wins over the config file's too)."""
    budget = overrides.get("max_nfc")
    return load_job_config(config, {**overrides, "max_nfc": RUN_MAX_NFC if budget is None else budget})


def gait_tables(nominal: Any, optimised: Any, fitness: Any, exceedances: dict[str, list[float]]) -> tuple[Any, ...]:
    """The report tables of a nominal and an optimised :class:`~rungait.objectives.GaitEvaluation`: their comparison
    (:func:`~rungait.report_gaits.comparison_rows`, ``exceedances`` the times |M_z| is beyond the friction limit
    per gait) and, when the plans have flights, the change of L_G over each flight (``run`` and ``reproduce``)."""
    from ..report import ReportTable
    from ..report_gaits import COMPARISON_HEADERS, FLIGHT_CAPTION, FLIGHT_HEADERS, comparison_rows, flight_rows

    per_flight = flight_rows(nominal, optimised)
    return (ReportTable(comparison_rows(nominal, optimised, fitness, critical_friction_coefficient, exceedances),
                        COMPARISON_HEADERS),
            *([ReportTable(per_flight, FLIGHT_HEADERS, caption=FLIGHT_CAPTION)] if per_flight else []))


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
    run = optimize_gait(cfg, progress, log)
    if log is not None:
        log(f"writing the results to {final}: optimisation files, Fig. 5-10, gait.gif, exports and report.html")
    with atomic_directory(final, "run", keep=holds_other_job) as stage:
        outcome = _write_main_job(stage, cfg, run, figure_rate, shown=final)

    def moved(p: Path) -> Path:
        return final / p.relative_to(stage)

    return MainJobOutcome(final, moved(outcome.report), outcome.feasible, outcome.exceed_without, outcome.exceed_with,
                          [moved(p) for p in outcome.files])


def _write_main_job(out: Path, cfg: OptimizeConfig, run: OptimizationRun, figure_rate: float,
                    shown: Path | None = None) -> MainJobOutcome:
    """Every file of the main job into ``out`` (a staging directory; ``shown`` is where it ends up, for the text)."""
    from ..export import trajectory_arrays, write_trajectory_csv, write_trajectory_npz
    from ..io import write_text
    from ..plots.animation import write_gait_gif
    from ..plots.compare import plot_yaw_with_without
    from ..plots.gait import plot_gait
    from ..plots.stability import plot_stability
    from ..report import ReportFigure, ReportSection, write_report
    from ..report_gaits import fmt, interpretation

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
    meaning = interpretation(nominal, best, sample_rate=figure_rate, floor_mu=floor_mu(best),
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
            tables=gait_tables(nominal, best, run.fitness, {"nominal": ex_without, "optimised": ex_with}),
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
