"""``rungait simulate``: MuJoCo replays written to disk (``sim.json``, ``sim.npz``, the figures, the stick-figure
GIF and optionally MuJoCo's own rendering), and the nominal-vs-optimised comparison on the robot's floor and on a
slippery one. :mod:`rungait.sim` is the library that plans, replays and measures; this module writes."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import write_json, write_npz, write_text
from ..robot import Robot
from ..sim.options import SimOptions
from ..sim.run import Comparison, Simulation
from ..sim.run import compare_gaits as compare_replays

__all__ = [
    "render_simulation",
    "compare_gaits",
    "compare_job",
    "optimised_params",
    "slippery_floor",
    "write_simulation",
    "write_simulation_data",
]


def write_simulation_data(sim: Simulation, out_dir: str | Path) -> list[Path]:
    """Write ``sim.json`` (the summary) and ``sim.npz`` (the record and the measured arrays) into ``out_dir``."""
    out = Path(out_dir)
    r, m = sim.record, sim.measurements
    paths = [write_json(out / "sim.json", sim.summary)]
    paths.append(write_npz(
        out / "sim.npz", t=r.t, qpos=r.qpos, qvel=r.qvel, tau=r.tau, foot_wrench=r.foot_wrench, sole_pos=r.sole_pos,
        sole_rot=r.sole_rot, trunk_rot=r.trunk_rot, contact=m.contact, cop=m.cop, planned_zmp=m.planned_zmp,
        foot_yaw=m.foot_yaw, foot_moment=m.foot_moment, foot_limit=m.foot_limit, yaw_moment=m.yaw_moment,
        planned_yaw_moment=m.planned_yaw_moment, q_error=m.q_error, q_ref=sim.reference.q[: r.t.shape[0]],
        planned_base_pos=sim.reference.base_pos[: r.t.shape[0]], joint_names=np.array(sim.robot.joint_names),
    ))
    return paths


def write_simulation(sim: Simulation, out_dir: str | Path, figures: bool = True, render: bool = False) -> list[Path]:
    """Write ``sim.json``, ``sim.npz`` and (``figures``) the replay's figures and stick-figure GIF into ``out_dir``.

    With ``render``, also ``sim_render.gif``, MuJoCo's own offscreen rendering (about 70 ms a frame with software
    EGL here); where MuJoCo cannot render, a warning says why and the other files are still written.
    """
    out = Path(out_dir)
    paths = write_simulation_data(sim, out)
    if figures:
        from ..plots.simulation import plot_simulation

        paths += plot_simulation(sim, out)
    if render:
        paths += render_simulation(sim, out)
    return paths


def render_simulation(sim: Simulation, out_dir: str | Path) -> list[Path]:
    """Write ``sim_render.gif``, MuJoCo's own offscreen rendering of the replay, into ``out_dir`` (the path in a
    list); where MuJoCo cannot render, warn why and return an empty list."""
    from ..plots.render import RenderUnavailable, write_rendered_gif

    try:
        return [write_rendered_gif(sim, Path(out_dir) / "sim_render.gif")]
    except RenderUnavailable as exc:
        from ..sim.gl import RenderSkipped

        warnings.warn(f"sim_render.gif not written: {exc}", RenderSkipped, stacklevel=2)
        return []


def compare_gaits(gaits: dict[str, np.ndarray], floors: list[float], robot: Robot | None = None,
                  options: SimOptions | None = None, out_dir: str | Path | None = None,
                  figures: bool = True, render: bool = False,
                  controllers: tuple[str, ...] | None = None, workers: int = 1) -> Comparison:
    """:func:`rungait.sim.run.compare_gaits` (every gait on every floor with every controller); with ``out_dir``,
    write each replay with :func:`write_simulation` to ``out_dir/<replay_dir(...)>/`` as soon as it has run.

    ``render`` also writes MuJoCo's rendering of each replay (seconds per replay). ``workers`` > 1 replays (and
    writes) in that many processes."""
    if out_dir is None:
        return compare_replays(gaits, floors, robot, options, controllers=controllers, workers=workers)
    root = Path(out_dir)

    def write(sim: Simulation, name: str) -> None:
        write_simulation(sim, root / name, figures=figures, render=render)

    return compare_replays(gaits, floors, robot, options, controllers=controllers, write=write, workers=workers)


def optimised_params(robot: Robot, seed: int, log: Callable[[str], None] = print) -> np.ndarray:
    """The best-compromise gait of a fresh default optimisation (``rungait optimize`` with ``seed``)."""
    from ..workflow import load_optimize_config, optimize_gait

    cfg = load_optimize_config(None, {"seed": seed, "robot": robot.source if robot.source != "<memory>" else None})
    log(f"optimising the gait first ({cfg.algorithm}, seed {seed}); pass --result FILE to reuse one")
    return np.asarray(optimize_gait(cfg).best.trajectory.params[0])


def slippery_floor(critical: dict[str, float], floor: float | None = None) -> float | None:
    """The slippery test floor of the comparison (and of the report's Fig. 10) [-]: a floor on which the plan says
    that the gait needing more friction spins and the other does not (the Fig. 10 claim). Halfway between the
    smaller critical friction μ*_lo and the larger μ*_hi, or, when μ*_hi is above the assumed ``floor`` (the first
    gait already spins there), halfway between μ*_lo and ``floor``, so that the test floor is slipperier than the
    assumed one. None when both gaits need the same."""
    lo, hi = sorted(critical.values())
    if floor is not None and lo < floor < hi:
        hi = floor
    return round(0.5 * (lo + hi), 4) if lo < hi else None


def compare_job(out: str | Path, robot: Robot, options: SimOptions, optimised: np.ndarray | None, seed: int = 0,
                figures: bool = True, render: bool = False,
                log: Callable[[str], None] = print) -> tuple[Comparison, dict[str, float]]:
    """Replay the nominal and the optimised gait (``optimised``, else a fresh optimisation with ``seed``) on the
    robot's floor and on :func:`slippery_floor`, with ``pd``, ``wbc`` (when installed) and ``options.controller``;
    write every replay and ``compare.json`` / ``compare.md`` into ``out``.

    Returns the comparison and the planned critical friction coefficient of each gait.
    """
    from ..gait import nominal_params
    from ..objectives import critical_friction_coefficient, evaluate_gaits

    out = Path(out)
    gaits = {
        "nominal": nominal_params(robot),
        "optimised": optimised if optimised is not None else optimised_params(robot, seed, log),
    }
    mu0 = robot.mu if options.friction is None else options.friction
    critical = {name: critical_friction_coefficient(evaluate_gaits(x, robot, mu=mu0)) for name, x in gaits.items()}
    floors = [mu0]
    slippery = slippery_floor(critical, mu0)
    if slippery is not None:
        floors.append(slippery)
    controllers = ["pd"]
    try:
        from ..sim.wbc import load_wbc

        load_wbc(options.wbc.solver)
        controllers.append("wbc")
    except ConfigError as exc:
        log(f"wbc not compared: {exc.problems[0]}")
    if options.controller.value not in controllers:
        controllers.append(options.controller.value)
    comparison = compare_gaits(gaits, floors, robot, options, out_dir=out, figures=figures, render=render,
                               controllers=tuple(controllers))
    doc: dict[str, Any] = comparison.as_dict() | {"critical_friction_planned": critical,
                                                  "gaits": {k: v.tolist() for k, v in gaits.items()}}
    write_json(out / "compare.json", doc)
    write_text(out / "compare.md", comparison.markdown() + "\n")
    return comparison, critical
