"""One call from gait parameters to a measured replay, and the unoptimised-vs-optimised comparison.

This module writes nothing, and this package never imports :mod:`rungait.plots`: a replay's files, figures and
GIFs are written by :mod:`rungait.pipelines.simulate`."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..objectives import GaitEvaluation, evaluate_gaits
from ..robot import Robot, default_robot
from .metrics import Measurements, measure
from .options import Controller, SimOptions
from .replay import Reference, SimRecord, reference_from_plan, replay

__all__ = [
    "Comparison",
    "Simulation",
    "common_window",
    "compare_gaits",
    "compare_rows",
    "replay_dir",
    "replay_key",
    "simulate_gait",
]


@dataclass(frozen=True, eq=False)
class Simulation:
    """A planned gait, its replay and what was measured.

    Attributes:
        plan: the gait's evaluation, sampled once per simulation step. reference: what the controller followed.
        record: the replay. measurements: derived arrays and ``summary`` (the content of ``sim.json``).
        options: the simulation options. robot: the robot.
    """

    plan: GaitEvaluation
    reference: Reference
    record: SimRecord
    measurements: Measurements
    options: SimOptions
    robot: Robot

    @property
    def summary(self) -> dict[str, Any]:
        return self.measurements.summary

    @property
    def mu(self) -> float:
        return self.robot.mu if self.options.friction is None else float(self.options.friction)


def simulate_gait(params: np.ndarray, robot: Robot | None = None, options: SimOptions | None = None) -> Simulation:
    """Plan the gait ``params`` (6,) at one sample per step, replay it in MuJoCo and measure the run.

    The plan's friction limit and the floor both use ``options.friction`` (default: the robot's μ).
    """
    rb = default_robot() if robot is None else robot
    opts = options or SimOptions()
    if opts.friction is not None:
        rb = dataclasses.replace(rb, spec=rb.spec.model_copy(update={"friction_coefficient": float(opts.friction)}))
    plan = evaluate_gaits(np.asarray(params, float).reshape(1, 6), rb, sample_rate=opts.sample_rate)
    ref = reference_from_plan(plan)
    rec = replay(ref, rb, opts)
    meas = measure(rec, ref, rb, opts)
    summary = dict(meas.summary)
    summary["params"] = plan.trajectory.params[0].tolist()
    summary["plan_feasible"] = bool(plan.feasible[0])
    summary["plan_max_abs_yaw_moment_Nm"] = float(plan.max_abs_yaw_moment[0])
    return Simulation(plan=plan, reference=ref, record=rec, measurements=dataclasses.replace(meas, summary=summary),
                      options=opts, robot=rb)


_COMPARE_COLUMNS = (
    ("fell", "fell"), ("fall_time_s", "fall time [s]"), ("simulated_s", "simulated [s]"),
    ("distance_m", "distance [m]"), ("total_abs_foot_yaw_deg", "total foot yaw slip [deg]"),
    ("total_slip_mm", "total foot slip [mm]"), ("peak_moment_over_limit", "peak M_z/limit"),
    ("cop_error_rms_mm", "CoP error RMS [mm]"), ("cop_error_max_mm", "CoP error max [mm]"),
    ("max_abs_foot_yaw_deg", "max foot yaw in a stance [deg]"), ("planned_distance_m", "planned distance [m]"),
    ("yaw_moment_ratio_rms", "yaw moment RMS ratio"), ("yaw_moment_correlation", "yaw moment correlation"),
    ("touchdown_error_ms_max", "max touchdown error [ms]"),
)


def common_window(sims: dict[str, Simulation]) -> float:
    """The time [s] all the runs reached upright: the earliest fall, or the end of the shortest run."""
    return min(float(sim.record.t[-1]) for sim in sims.values())


def _windowed(sim: Simulation, t_end: float) -> tuple[float, float | None]:
    """Total |foot yaw change| of the stance phases up to ``t_end`` [deg] (a phase still running then is cut
    there), and the peak M_z/limit ratio up to then."""
    m, t = sim.measurements, sim.record.t
    last = int(np.searchsorted(t, t_end + 1e-12)) - 1
    yaw = 0.0
    for p in sim.summary["stance_phases"]:
        a = int(np.searchsorted(t, p["start_s"] - 1e-12))
        if a > last:
            continue
        b = min(int(np.searchsorted(t, p["end_s"] - 1e-12)), last)
        foot = "lr".index(p["foot"])
        yaw += abs(float(m.foot_yaw[b, foot] - m.foot_yaw[a, foot]))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.abs(m.foot_moment[: last + 1]) / m.foot_limit[: last + 1]
    finite = ratio[np.isfinite(ratio)]
    return float(np.degrees(yaw)), (float(finite.max()) if finite.size else None)


def compare_rows(sims: dict[str, Simulation]) -> tuple[list[str], list[list[Any]], float]:
    """Header and rows of the comparison table, one row per labelled simulation, and the common window [s]
    (:func:`common_window`) over which the last two columns compare the runs like for like."""
    t_w = common_window(sims)
    header = ["gait", "controller", "floor mu"] + [label for _, label in _COMPARE_COLUMNS]
    header += [f"foot yaw slip to {t_w:.2f} s [deg]", f"peak M_z/limit to {t_w:.2f} s"]
    rows = []
    for name, sim in sims.items():
        s = sim.summary
        gait = name.split(" ")[0]
        rows.append([gait, sim.options.controller.value, sim.mu] + [s[key] for key, _ in _COMPARE_COLUMNS]
                    + list(_windowed(sim, t_w)))
    return header, rows, t_w


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")


@dataclass(frozen=True, eq=False)
class Comparison:
    """Several gaits replayed on several floors with one or more controllers (see :func:`compare_gaits`).

    Attributes:
        sims: ``"<gait> <controller> mu=<μ>"`` → its :class:`Simulation`. floors: the floor friction coefficients [-].
        header, rows: the table of :func:`compare_rows`. window: the common window [s].
    """

    sims: dict[str, Simulation]
    floors: list[float]
    header: list[str]
    rows: list[list[Any]]
    window: float

    def markdown(self) -> str:
        lines = ["| " + " | ".join(self.header) + " |", "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in self.rows]
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        return {"floors": self.floors, "common_window_s": self.window,
                "rows": [dict(zip(self.header, row, strict=True)) for row in self.rows]}


def replay_key(gait: str, controller: str, floor: float) -> str:
    """The key of one replay in :attr:`Comparison.sims`: ``<gait> <controller> mu=<μ>``."""
    return f"{gait} {controller} mu={floor:g}"


def replay_dir(gait: str, controller: str, floor: float) -> str:
    """The directory name of one replay of :func:`compare_gaits`: ``<gait>_mu<μ>`` for ``pd``, else
    ``<gait>_<controller>_mu<μ>``."""
    return f"{gait}_mu{floor:g}" if controller == "pd" else f"{gait}_{controller}_mu{floor:g}"


def compare_gaits(gaits: dict[str, np.ndarray], floors: list[float], robot: Robot | None = None,
                  options: SimOptions | None = None, controllers: tuple[str, ...] | None = None,
                  write: Callable[[Simulation, str], object] | None = None, workers: int = 1) -> Comparison:
    """Replay every gait on every floor with every controller (default: ``options.controller``); with ``write``,
    call ``write(sim, replay_dir(...))`` after each replay (:func:`rungait.pipelines.simulate.compare_gaits`
    writes each replay's files and figures that way).

    ``workers`` > 1 runs the replays (and ``write``) in that many processes (joblib's loky, one thread each); a
    replay is a pure function of its gait, floor and options, so the results are the same as in one process.
    """
    rb = default_robot() if robot is None else robot
    opts = options or SimOptions()
    ctrls = controllers if controllers else (opts.controller.value,)
    tasks = [(replay_key(name, ctrl, floor), replay_dir(name, ctrl, floor), x,
              dataclasses.replace(opts, friction=float(floor), controller=Controller(ctrl)))
             for floor in floors for ctrl in ctrls for name, x in gaits.items()]

    def one(where: str, x: np.ndarray, run_opts: SimOptions) -> Simulation:
        sim = simulate_gait(x, rb, run_opts)
        if write is not None:
            write(sim, where)
        return sim

    n_jobs = min(int(workers), len(tasks))
    if n_jobs > 1:
        from joblib import Parallel, delayed, parallel_config

        with parallel_config(backend="loky", n_jobs=n_jobs, inner_max_num_threads=1):
            done = Parallel()(delayed(one)(where, x, o) for _, where, x, o in tasks)
    else:
        done = [one(where, x, o) for _, where, x, o in tasks]
    sims = {key: sim for (key, *_), sim in zip(tasks, done, strict=True)}
    header, rows, window = compare_rows(sims)
    return Comparison(sims=sims, floors=[float(f) for f in floors], header=header, rows=rows, window=window)
