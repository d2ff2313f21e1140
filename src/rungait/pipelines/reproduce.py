"""``rungait reproduce``: the paper's whole experiment in one command.

1. The Table 2 campaign (:func:`rungait.experiments.run_campaign`): every algorithm and ablation, ``trials`` seeded
   runs each, stopped at the VTR or at MAX_NFC; resumable.
2. The optimised gait: the lowest-fitness point found by any OBL-PSO run of the campaign.
3. One OBL-MOPSO run on the three objectives, for the Pareto front.
4. Two gaits "without optimisation" for Fig. 10: the domain-knowledge nominal gait (the start of OBL-PSO), and
   the best gait of a uniform random start (``swarm_size`` seeded samples, the start of plain PSO): the feasible one
   of lowest fitness or, if none is feasible, the one of smallest total constraint violation.
5. Fig. 5–10 of the optimised gait, Fig. 10 with and without optimisation (with the instants the yaw moment
   leaves the friction bounds), the same on a floor slippery enough that the nominal gait spins (μ halfway between
   the two gaits' critical friction coefficients), convergence curves (median and IQR over the runs),
   final-fitness box plots, the Pareto front, the GIF, and ``report.html``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..experiments import CampaignConfig, VTRInfo, get_variant, load_campaign_config, load_records, run_campaign
from ..experiments.fitness import Fitness
from ..gait import PARAM_NAMES, PARAM_UNITS
from ..io import package_versions, write_json
from ..objectives import (
    OBJECTIVE_NAMES,
    OBJECTIVES,
    GaitEvaluation,
    critical_friction_coefficient,
    evaluate_gaits,
    friction_exceedances,
)
from ..optim import constraint_violation
from ..problems import gait_problem
from ..workflow import OptimizeConfig, optimize_gait
from .optimize import write_optimization
from .output import check_job_output, holds_other_job, job_directory
from .run import gait_tables
from .simulate import slippery_floor

__all__ = ["REPRODUCE_ALGORITHMS", "REPRODUCE_CAMPAIGN", "ReproduceOutcome", "aar_sentence", "random_start_gait",
           "reproduce", "reproduce_config"]

#: The rows of the reproduced Table 2: the paper's two methods (OBL-PSO and the GA), the two ablations of OBL-PSO
#: (no opposition, no domain-knowledge start), plain PSO, and the third-party baselines NSGA-II and CMA-ES (pymoo).
REPRODUCE_ALGORITHMS = ("oblpso", "oblpso-noobl", "oblpso-nodk", "pso", "ga", "nsga2", "cmaes")

#: ``reproduce``'s campaign unless a config file is given (docs/experiments.md: measured wall times). The VTR is
#: f* of 2 long runs (3000 evaluations) each of OBL-PSO and PSO, plus 5 % (the GA's reference runs end 5e-5 above
#: their f* and never set it, so they are not run; in 6000-evaluation reference runs every run was within 1e-4 of
#: its final best by evaluation 2000 and within 1e-6 by 4584: docs/experiments.md). A run is stuck when it has not
#: reached the VTR after MAX_NFC = 1500 evaluations (the mean NFCs each algorithm needs: README, Table 2).
REPRODUCE_CAMPAIGN: dict[str, Any] = {
    "algorithms": list(REPRODUCE_ALGORITHMS), "trials": 60, "max_nfc": 1500,
    "problem": "gait", "problem_options": {"sample_rate": 250.0},
    "vtr": {"rel_tol": 0.05, "reference_trials": 2, "reference_max_nfc": 3000,
            "reference_algorithms": ["oblpso", "pso"]},
}


def reproduce_config(config: str | Path | None, overrides: dict[str, Any]) -> CampaignConfig:
    """The campaign of ``reproduce``: the config file (as for ``compare``) if given, else the paper's experiment
    (:data:`REPRODUCE_CAMPAIGN`: :data:`REPRODUCE_ALGORITHMS`, 60 trials of 1500 evaluations, every core, the VTR
    from reference runs); the non-None ``overrides`` win either way."""
    given = {k: v for k, v in overrides.items() if v is not None}
    if config is None:
        defaults: dict[str, Any] = {**REPRODUCE_CAMPAIGN, "workers": min(os.cpu_count() or 1, 256)}
        given = {**defaults, **given}
    return load_campaign_config(config, given)


@dataclass(frozen=True)
class ReproduceOutcome:
    out_dir: Path
    report: Path
    table_markdown: str
    wall_s: float
    exceedances: dict[str, list[float]]
    critical_mu: dict[str, float]
    floor_mu: float
    slippery: dict[str, Any]


def random_start_gait(problem: Any, fitness: Fitness, n: int, seed: int) -> np.ndarray:
    """The best of ``n`` uniform random gaits (seeded): lowest fitness if any is feasible, else least violation."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(999_999,)))
    X = problem.xl + rng.random((n, problem.n_var)) * (problem.xu - problem.xl)
    F, G = problem.evaluate(X)
    score = fitness(F, G)
    if np.isfinite(score).any():
        return np.asarray(X[int(np.argmin(score))])
    return np.asarray(X[int(np.argmin(constraint_violation(F, G)))])


def _best_campaign_point(records: list[dict[str, Any]], algorithms: tuple[str, ...]) -> np.ndarray | None:
    best, best_x = np.inf, None
    for r in records:
        if r["algorithm"] in algorithms and r.get("best_x") is not None and r.get("best_fitness") is not None:
            if r["best_fitness"] < best:
                best, best_x = r["best_fitness"], np.asarray(r["best_x"], dtype=float)
    return best_x


def _sim_controllers() -> tuple[str, ...]:
    """``pd``, and ``wbc`` next to it when the whole-body controller's stack is installed."""
    try:
        from ..sim.wbc import load_wbc

        load_wbc()
    except ConfigError:
        return ("pd",)
    return ("pd", "wbc")


def _physics_section(out: Path, nominal_x: np.ndarray, best_x: np.ndarray, robot: Any, floors: list[float],
                     log: Callable[[str], None]) -> tuple[Any, str]:
    """The Fig. 10 claim in physics: both gaits replayed in MuJoCo on each floor (needs the [sim] extra), with
    MuJoCo's own rendering of the runs on the last floor where an offscreen OpenGL backend works. Returns the
    report section and a one-sentence verdict for the summary."""
    import warnings

    from ..report import ReportFigure, ReportSection
    from ..report_gaits import physics_verdict

    try:
        from ..sim.gl import RenderSkipped
        from ..sim.options import SimOptions
        from ..sim.replay import load_mujoco
        from ..sim.run import replay_dir, replay_key
        from .simulate import compare_gaits, render_simulation

        load_mujoco()
    except ConfigError as exc:
        why = f"Not run: {exc.problems[0]}."
        return ReportSection("Physics check in MuJoCo", text=why), f"The MuJoCo check was not run ({exc.problems[0]})."
    log("MuJoCo replays of the nominal and the optimised gait (and MuJoCo's rendering of them)")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RenderSkipped)
        # the replays on every core; MuJoCo renders (seconds each) only the two the report shows, here, so that
        # a warning saying why it cannot render reaches the report
        controllers = _sim_controllers()
        comparison = compare_gaits({"nominal": nominal_x, "optimised": best_x}, floors, robot, out_dir=out,
                                   controllers=controllers, workers=os.cpu_count() or 1)
        for gait in ("nominal", "optimised"):
            shown = replay_dir(gait, "pd", floors[-1])
            render_simulation(comparison.sims[replay_key(gait, "pd", floors[-1])], out / shown)
    render_notes = sorted({str(w.message) for w in caught if issubclass(w.category, RenderSkipped)})
    for note in render_notes:
        log(f"warning: {note}")
    write_json(out / "compare.json", comparison.as_dict())
    figures = [ReportFigure(out / f"{gait}_mu{floor:g}" / name, f"{gait}, floor μ = {floor:g}")
               for floor in floors for gait in ("nominal", "optimised")
               for name in ("sim_foot_yaw.png", "sim_trunk_path.png")]
    rendered = [ReportFigure(out / replay_dir(gait, "pd", floors[-1]) / "sim_render.gif",
                             f"MuJoCo's rendering of the {gait} gait on the floor of μ = {floors[-1]:g}")
                for gait in ("nominal", "optimised")]
    rendered = [f for f in rendered if Path(f.path).exists()]
    render_text = ("" if rendered else "\n\nNo MuJoCo rendering: " + (render_notes[0] if render_notes else
                                                                      "no GIF was written") + ".")
    plant = SimOptions()  # compare_gaits replays with the default options
    section = ReportSection("Physics check in MuJoCo", text=(
        "Replay (pd: planned torques + PD servos, open loop; wbc: the whole-body QP controller; "
        f"{plant.sample_rate:g} Hz control, {1e3 * plant.plant_step:g} ms plant step, "
        f"{1e3 * robot.contact_time_constant:g} ms sole contact) of "
        "both gaits on the assumed floor and on the slippery floor of Fig. 10, measured up to a fall. Foot yaw "
        "slip is the sum of the stance feet's |yaw change| per stance phase; the last two columns compare the runs "
        "over the time all of them survived. See docs/simulation.md for the contact model, the controllers and "
        "what a replay can and cannot show."
        + render_text), tables=(comparison.markdown(),), figures=rendered + figures)
    summaries = {name: sim.summary for name, sim in comparison.sims.items()}
    return section, physics_verdict(summaries, floors, controllers)


def _keeps_campaign(entry: Path) -> bool:
    """The entries of an old OUT that a new reproduction keeps: the campaign, and other jobs' results."""
    return entry.name == "campaign" or holds_other_job(entry)


def aar_sentence(table_md: str) -> str:
    """"OBL-PSO reached the VTR n× faster than the GA", read from Table 2's first row (empty if it cannot be read)."""
    rows = [ln for ln in table_md.splitlines() if ln.startswith("|") and "---" not in ln]
    if len(rows) < 2:
        return ""
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    first = [c.strip() for c in rows[1].strip("|").split("|")]
    col = next((i for i, h in enumerate(header) if h.startswith("AAR")), None)
    if col is None or col >= len(first) or len(first) < 2 or not first[col][:1].isdigit():
        return ""  # no AAR (e.g. no baseline run reached the VTR)
    return (f"Speed: {first[0]} reached the value to reach with an acceleration rate (AAR) of {first[col]} "
            f"against the GA ({header[col]}; see Table 2), and was stuck in {first[1]} runs.")


def reproduce(
    out_dir: str | Path,
    campaign: CampaignConfig,
    *,
    resume: bool = False,
    front_nfc: int = 3000,
    figure_rate: float = 250.0,
    progress: bool = True,
    log: Callable[[str], None] = print,
    force: bool = False,
) -> ReproduceOutcome:
    """Run the campaign and write every figure, table and the report into ``out_dir``.

    ``out_dir`` is checked first (:func:`~rungait.pipelines.output.check_job_output`: a non-empty directory of
    another job is refused unless ``force``). The campaign runs in ``out_dir/campaign`` (resumable); the rest is
    written into a staging directory that replaces ``out_dir`` when complete, keeping the campaign.
    """
    problems = check_job_output(out_dir, "reproduce", force)
    if problems:
        raise ConfigError(problems, source="reproduce output")
    t0 = time.perf_counter()
    out = Path(out_dir)
    log(f"campaign: {len(campaign.algorithms)} algorithms x {campaign.trials} trials, MAX_NFC {campaign.max_nfc}, "
        f"{campaign.workers} worker(s) on {campaign.backend}")
    outcome = run_campaign(campaign, out / "campaign", resume=resume, progress=progress)
    records = load_records(out / "campaign")
    manifest = json.loads((out / "campaign" / "manifest.json").read_text())
    fitness = Fitness.from_dict(manifest["fitness"]) if "fitness" in manifest else None

    # everything but the (resumable) campaign is written into a staging directory that replaces OUT as a whole
    # when complete, so that the report and the figures are never a mix of two runs; the campaign is kept
    with job_directory(out, "reproduce", force, keep=_keeps_campaign) as stage:
        res = _write_reproduction(stage, out, campaign, outcome.vtr, records, fitness, front_nfc, figure_rate, log,
                                  t0)
    return dataclasses.replace(res, report=out / res.report.relative_to(stage))


def _write_reproduction(stage: Path, out: Path, campaign: CampaignConfig, vtr_info: VTRInfo,
                        records: list[dict[str, Any]], fitness: Fitness | None, front_nfc: int,
                        figure_rate: float, log: Callable[[str], None], t0: float) -> ReproduceOutcome:
    """Every figure, table and the report of a reproduction into ``stage``, from the campaign in
    ``out/campaign``."""
    from ..export import trajectory_arrays, write_trajectory_npz
    from ..io import write_text
    from ..plots.animation import write_gait_gif
    from ..plots.compare import plot_yaw_with_without
    from ..plots.gait import plot_gait
    from ..plots.results import plot_convergence, plot_final_boxplots
    from ..plots.stability import plot_stability
    from ..report import ReportFigure, ReportSection, ReportTable, write_report
    from ..report_gaits import interpretation

    vtr = vtr_info.vtr
    opts = dict(campaign.problem_options)
    problem = gait_problem(**opts)
    if fitness is None:
        fitness = Fitness.for_problem(problem, names=OBJECTIVE_NAMES)
    figs = stage / "figures"
    files: list[Path] = []

    # convergence and box plots over the campaign's runs
    hist: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    finals: dict[str, np.ndarray] = {}
    for a in campaign.algorithms:
        runs = [r for r in records if r["algorithm"] == a]
        label = get_variant(a).label
        hist[label] = [(np.asarray(r["history_nfc"], dtype=float),
                        np.array([np.inf if v is None else v for v in r["history_best"]], dtype=float))
                       for r in runs if r["history_nfc"]]
        finals[label] = np.array([np.inf if r["best_fitness"] is None else r["best_fitness"] for r in runs])
    with np.errstate(invalid="ignore"):  # quantiles over runs still at +inf (nothing feasible yet) are inf
        files.append(plot_convergence(hist, figs / "convergence.png", vtr=vtr))
        files.append(plot_final_boxplots(finals, figs / "final_fitness.png", vtr=vtr))

    # one OBL-MOPSO run for the Pareto front
    log("OBL-MOPSO run for the Pareto front")
    front_cfg = OptimizeConfig.model_validate({
        "algorithm": "oblmopso", "seed": campaign.seed, "max_nfc": front_nfc,
        "problem": {k: v for k, v in opts.items() if k in ("sample_rate", "model", "friction_model")},
    })
    front = optimize_gait(front_cfg)
    files += write_optimization(front, stage / "pareto")

    # the optimised gait and the two "without" gaits, re-evaluated at the figure rate
    oblpso_names = tuple(a for a in campaign.algorithms if a.startswith("oblpso"))
    best_x = _best_campaign_point(records, oblpso_names or tuple(campaign.algorithms))
    if best_x is None:
        best_x = front.best.trajectory.params[0]
    rate = {"sample_rate": figure_rate}
    ev_opts = problem.evaluation
    best = evaluate_gaits(best_x, problem.robot, ev_opts, **rate)
    nominal = evaluate_gaits(problem.reference_x, problem.robot, ev_opts, **rate)
    x_rand = random_start_gait(problem, fitness, 100, campaign.seed)
    random_best = evaluate_gaits(x_rand, problem.robot, ev_opts, **rate)
    exceed = {"optimised": friction_exceedances(best), "nominal": friction_exceedances(nominal),
              "random start": friction_exceedances(random_best)}
    files += plot_gait(best.trajectory, figs)
    files += plot_stability(best, figs)
    files.append(plot_yaw_with_without(nominal, best, figs / "fig10_with_without_nominal.png", exceed["nominal"]))
    files.append(plot_yaw_with_without(random_best, best, figs / "fig10_with_without_random.png",
                                       exceed["random start"]))
    files.append(write_gait_gif(best.trajectory, stage / "gait.gif", zmp=best.zmp[0]))
    files.append(write_trajectory_npz(stage / "trajectory.npz",
                                      trajectory_arrays(best.trajectory, extra=best.export_fields(0))))
    files.append(write_text(stage / "robot.urdf", problem.robot.to_urdf()))

    def gait_rows(evs: dict[str, GaitEvaluation]) -> list[list[Any]]:
        rows: list[list[Any]] = []
        for i, (name, unit) in enumerate(zip(PARAM_NAMES, PARAM_UNITS, strict=True)):
            rows.append([name, unit] + [f"{ev.trajectory.params[0, i]:.5g}" for ev in evs.values()])
        for i, o in enumerate(OBJECTIVES):
            rows.append([o.name, o.unit] + [f"{ev.objectives[0, i]:.5g}" for ev in evs.values()])
        rows.append(["fitness (lower is better)", "-"]
                    + [f"{fitness(ev.objectives, ev.constraints)[0]:.5g}" for ev in evs.values()])
        rows.append(["feasible", ""] + ["yes" if ev.feasible[0] else "no" for ev in evs.values()])
        rows.append(["violated", ""] + [", ".join(ev.violated(0)) or "none" for ev in evs.values()])
        rows.append(["max |M_z|", "N·m"] + [f"{ev.max_abs_yaw_moment[0]:.4g}" for ev in evs.values()])
        rows.append(["min friction margin", "N·m"] + [f"{ev.min_friction_margin[0]:.4g}" for ev in evs.values()])
        rows.append(["critical floor friction μ*", "-"] + [f"{critical_friction_coefficient(ev):.3g}"
                                                            for ev in evs.values()])
        rows.append(["|M_z| > limit at t", "s"] + [", ".join(f"{t:.2f}" for t in v) or "never"
                                                    for v in exceed.values()])
        return rows

    evs = {"optimised": best, "nominal (DK start)": nominal, "best of random start": random_best}
    mu_star = {name: critical_friction_coefficient(ev) for name, ev in evs.items()}
    floor_mu = ev_opts.mu if ev_opts.mu is not None else problem.robot.mu
    # Fig. 10 as the paper shows it needs a floor on which the unoptimised gait spins and the optimised one does not
    # (pipelines.simulate.slippery_floor, the same floor as the MuJoCo section's).
    slippery: dict[str, Any] = {}
    mu_slip = slippery_floor({k: mu_star[k] for k in ("optimised", "nominal (DK start)")}, floor_mu)
    if mu_star["optimised"] < mu_star["nominal (DK start)"] and mu_slip is not None:
        mu_demo = mu_slip
        slip_opts = dataclasses.replace(ev_opts, mu=mu_demo)
        nom_s = evaluate_gaits(problem.reference_x, problem.robot, slip_opts, **rate)
        best_s = evaluate_gaits(best_x, problem.robot, slip_opts, **rate)
        slippery = {"mu": mu_demo, "nominal": friction_exceedances(nom_s), "optimised": friction_exceedances(best_s)}
        files.append(plot_yaw_with_without(
            nom_s, best_s, figs / "fig10_slippery_floor.png", slippery["nominal"],
            title=f"Fig. 10: yaw moment with and without optimisation, floor μ = {mu_demo:g}"))
    physics, verdict = _physics_section(stage / "simulation", problem.reference_x, best_x, problem.robot,
                                        [floor_mu] + ([slippery["mu"]] if slippery else []), log)
    wall = time.perf_counter() - t0
    table_md = (out / "campaign" / "table2.md").read_text()
    meaning = interpretation(nominal, best, sample_rate=figure_rate, floor_mu=floor_mu,
                             critical_mu=critical_friction_coefficient, physics=verdict)
    speedup = aar_sentence(table_md)
    sections = [
        ReportSection("What this means", text=meaning + (f"\n\n{speedup}" if speedup else "")),
        ReportSection("Nominal and optimised gait", text=(
            f"The optimised gait is the lowest-fitness point of any OBL-PSO run of the campaign, evaluated at "
            f"{figure_rate:g} Hz like the nominal gait. Change is (optimised − nominal) / |nominal|."),
            tables=gait_tables(nominal, best, fitness,
                               {"nominal": exceed["nominal"], "optimised": exceed["optimised"]})),
        ReportSection("Table 2", text=(
            f"{campaign.trials} seeded runs per algorithm, MAX_NFC {campaign.max_nfc}, VTR {vtr:.6g} "
            + (f"(f* {vtr_info.f_star:.6g} from pooled reference runs, plus the stated tolerance). "
               if vtr_info.f_star is not None else "(fixed in the config). ")
            + "A run is "
            "stuck when it has not reached the VTR by MAX_NFC. AAR is against the GA, as the mean of per-run "
            "ratios and as the ratio of means, with bootstrap 95 % CIs. See docs/experiments.md."),
            tables=(table_md,)),
        ReportSection("Convergence", figures=[ReportFigure(figs / "convergence.png"),
                                              ReportFigure(figs / "final_fitness.png")]),
        ReportSection("Gaits with and without optimisation", text=(
            "'nominal' is the domain-knowledge start gait; 'best of random start' is the best of 100 uniform "
            "random gaits (the start of plain PSO)."),
            tables=(ReportTable(gait_rows(evs), ["quantity", "unit", *evs]),),
            figures=[ReportFigure(figs / "fig10_with_without_nominal.png", "Fig. 10 vs the nominal gait"),
                     ReportFigure(figs / "fig10_with_without_random.png", "Fig. 10 vs the best random gait")]),
        ReportSection("Fig. 10 on a slippery floor", text=(
            f"On the assumed floor (μ = {floor_mu:g}) no gait spins. The critical friction coefficient μ* (the "
            "smallest μ at which a gait never spins) is " + ", ".join(f"{k}: {v:.3g}" for k, v in mu_star.items())
            + (f". On a floor of μ = {slippery['mu']:g} the nominal gait spins at t = "
               f"{', '.join(f'{t:.2f}' for t in slippery['nominal']) or 'never'} s and the optimised gait at "
               f"{', '.join(f'{t:.2f}' for t in slippery['optimised']) or 'no time'}." if slippery else ".")),
            figures=[ReportFigure(figs / "fig10_slippery_floor.png", "Fig. 10 on the slippery floor")]
            if slippery else []),
        ReportSection("Optimised gait (Fig. 5-10)", figures=[ReportFigure(figs / n) for n in (
            "fig5_gait_3d.png", "fig6_sagittal.png", "fig7_joint_angles.png", "fig8_zmp_x.png", "fig9_zmp_y.png",
            "fig10_yaw_moment.png", "zmp_top_view.png")] + [ReportFigure(stage / "gait.gif", "animation with ZMP")]),
        ReportSection("Pareto front of one OBL-MOPSO run", figures=[
            ReportFigure(p) for p in (stage / "pareto" / "pareto_front.png", stage / "pareto" / "convergence.png")
            if p.exists()]),
        physics,
    ]
    report = write_report(
        stage / "report.html", title="rungait: reproduction of the OBL-PSO running-gait paper", sections=sections,
        settings={"campaign": campaign.model_dump(), "front_nfc": front_nfc, "figure_sample_rate": figure_rate,
                  "wall_time_s": round(wall, 1)},
        versions=package_versions(),
        seeds={"root seed": campaign.seed, "run i": "SeedSequence(root, spawn_key=(i,))",
               "Pareto run": campaign.seed, "random start": f"SeedSequence({campaign.seed}, spawn_key=(999999,))"},
    )
    return ReproduceOutcome(out, report, table_md, time.perf_counter() - t0, exceed, mu_star, floor_mu, slippery)
