"""``rungait simulate``: replay a planned gait in MuJoCo and measure falls, slip, CoP and yaw (extra ``[sim]``)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import ConfigError, FieldProblem
from ._common import ForceOpt, ParamsOpt, RobotOpt, collect, resolve_params, user_errors

if TYPE_CHECKING:
    import numpy as np

    from ..robot import Robot
    from ..sim.run import Simulation

__all__ = ["register"]


def _grid(text: str, problems: list[str]) -> tuple[int, int] | None:
    if text.strip().lower() == "box":
        return None
    try:
        nx, ny = (int(v) for v in text.lower().split("x"))
    except ValueError:
        problems.append(f"--sole-grid = {text!r}: write NXxNY (e.g. 8x5) or 'box'")
        return None
    if nx < 1 or ny < 1:
        problems.append(f"--sole-grid = {text!r}: needs at least one point per side")
        return None
    return nx, ny


@contextmanager
def _render_warnings() -> Iterator[None]:
    """Print "sim_render.gif not written: why" once, as a plain line on stderr, instead of a Python warning."""
    from ..sim.gl import RenderSkipped

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RenderSkipped)
        yield
    seen: set[str] = set()
    for w in caught:
        msg = str(w.message)
        if not issubclass(w.category, RenderSkipped):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        elif msg not in seen:
            seen.add(msg)
            typer.echo(f"warning: {msg}", err=True)


def _print_summary(sim: Simulation) -> None:
    s = sim.summary
    fall = f"fell at {s['fall_time_s']:.3f} s" if s["fell"] else "did not fall"
    typer.echo(f"{fall}; {s['simulated_s']:.3f} s simulated, {s['distance_m']:.3f} m covered "
               f"(plan: {s['planned_distance_to_end_of_sim_m']:.3f} m by then)")
    typer.echo(f"  foot yaw slip: total {s['total_abs_foot_yaw_deg']:.3g} deg over {len(s['stance_phases'])} stance "
               f"phases, peak |M_z|/limit {s['peak_moment_over_limit'] or float('nan'):.3g}")
    if s["cop_error_rms_mm"] is not None:
        typer.echo(f"  CoP vs planned ZMP: RMS {s['cop_error_rms_mm']:.3g} mm, max {s['cop_error_max_mm']:.3g} mm")
    typer.echo(f"  tracking max {s['tracking_max_deg']:.3g} deg; real-time factor {s['real_time_factor']:.3g} "
               f"at a {1e3 * s['timestep_s']:g} ms step" + (f" ({s['physics_substeps']} MuJoCo steps each)"
                                                             if s["physics_substeps"] > 1 else ""))
    if s["yaw_moment_ratio_rms"] is not None:
        corr = s["yaw_moment_correlation"]
        typer.echo(f"  stance yaw moment vs plan: RMS ratio {s['yaw_moment_ratio_rms']:.3g}, correlation "
                   f"{corr if corr is None else format(corr, '.3g')}; largest touchdown error "
                   f"{s['touchdown_error_ms_max']} ms" + (f" ({s['missed_touchdowns']} planned touchdowns never "
                                                           "happened)" if s["missed_touchdowns"] else ""))
    if s["qp_solves"]:
        typer.echo(f"  QP: {s['qp_solves']} solves, median {s['qp_solve_time_us_median']:.0f} us, p99 "
                   f"{s['qp_solve_time_us_p99']:.0f} us, {s['qp_failures']} failures")


@user_errors
def simulate(
    out: Annotated[Path, typer.Option("--out", help="Output directory (created if missing).")],
    params: ParamsOpt = None,
    robot: RobotOpt = None,
    controller: Annotated[str, typer.Option("--controller", help="'pd' (planned torques + PD), "
                                                               "'computed-torque' (inverse dynamics + PD) or 'wbc' "
                                                               "(whole-body QP controller).")] = "pd",
    wbc: Annotated[list[str] | None, typer.Option(
        "--wbc", help="A whole-body controller setting KEY=VALUE (repeatable, each KEY once; with --controller "
        "wbc or --compare), e.g. --wbc com_frequency=20 --wbc solver=daqp; see docs/simulation.md. Default: the "
        "settings documented there.")] = None,
    mu: Annotated[float | None, typer.Option(
        "--mu", help="Floor friction coefficient μ \\[-]. Default: the robot file's (0.6 for the built-in robot).")
    ] = None,
    timestep: Annotated[float, typer.Option("--timestep", help="Control period \\[s]: the controller's and the "
                                            "plan's sampling step.")] = 1e-3,
    physics_substeps: Annotated[int, typer.Option(
        "--physics-substeps", help="MuJoCo steps per control period \\[-], at most 16: the plant integrates at "
        "timestep / N with the command held in between (2: a 0.5 ms plant under the 1 kHz controller).")] = 2,
    kp: Annotated[float, typer.Option("--kp", help="Servo stiffness \\[N·m/rad].")] = 30.0,
    kv: Annotated[float, typer.Option("--kv", help="Servo damping \\[N·m·s/rad].")] = 0.75,
    torque_limit: Annotated[float, typer.Option("--torque-limit", help="Joint torque limit \\[N·m]; 0 = none.")] = 8.0,
    sole_grid: Annotated[str, typer.Option("--sole-grid", help="Sole contact points per foot, NXxNY "
                                                                 "\\[points along x, along y], at most 50 per side "
                                                                 "and 400 in all, or 'box'.")] = "8x5",
    compare: Annotated[bool, typer.Option(
        "--compare", help="Replay the nominal and the optimised gait side by side on the robot's floor and on a "
        "slippery test floor.")] = False,
    result: Annotated[Path | None, typer.Option(
        "--result", help="With --compare: result.json of 'rungait optimize' or 'run' holding the optimised "
        "gait. Default: optimise first (see --seed).")
    ] = None,
    seed: Annotated[int, typer.Option(
        "--seed", help="With --compare and neither --params nor --result: seed of the optimisation run first.")] = 0,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Write the figures and the GIF.")] = True,
    render: Annotated[bool, typer.Option(
        "--render/--no-render", help="Also write sim_render.gif, MuJoCo's own offscreen rendering of the run (EGL, "
        "else OSMesa; about 4 s). Where neither works a warning says so and the stick-figure GIF remains.")] = True,
    force: ForceOpt = False,
) -> None:
    """Replay the planned gait in MuJoCo from its initial state and write sim.json, sim.npz and figures to OUT."""
    from ..compile_notice import announce_first_compile

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..sim.replay import load_mujoco

    load_mujoco()  # fail fast, with the install command, before any work
    from ..robot import load_robot
    from ..sim import SimOptions

    problems: list[str] = []
    grid = _grid(sole_grid, problems)
    wbc_settings = _wbc_settings(wbc or [], problems)
    if wbc and not compare and controller in ("pd", "computed-torque"):
        problems.append(f"--wbc {', '.join(wbc)} with --controller {controller}: --wbc settings apply to "
                        "--controller wbc (or --compare); add --controller wbc or --compare, or drop --wbc")
    if result is not None and not compare:
        problems.append("--result is only used with --compare: add --compare or drop --result")
    if result is not None and params is not None:
        problems.append("--result and --params both name the optimised gait: give one of them")
    from ..pipelines.output import check_job_output

    problems += check_job_output(out, "simulate", force)
    if torque_limit < 0:
        problems.append(f"--torque-limit = {torque_limit!r}: must be >= 0 (0 = no limit)")
    r = x = options = from_result = None
    try:
        r = load_robot(robot)
    except ConfigError as exc:
        problems += [f"--robot: {p}" for p in exc.problems]
    if result is not None and compare:
        from ..pipelines.results import read_result_gait

        loaded = collect(problems, lambda: read_result_gait(result, r if robot is not None else None))
        if loaded is not None:
            from_result, r = loaded
    if r is not None:
        try:
            x = resolve_params(params, r)
        except ConfigError as exc:
            problems += [f"--params: {p}" for p in exc.problems]
    try:
        options = SimOptions(timestep=timestep, physics_substeps=physics_substeps,
                             controller=controller, kp=kp, kv=kv,  # type: ignore[arg-type]
                             friction=mu, torque_limit=torque_limit if torque_limit > 0 else None, sole_grid=grid,
                             **({"wbc": wbc_settings} if wbc_settings is not None else {}))
    except ConfigError as exc:
        problems += [_as_flag(d) if d is not None else p for p, d in zip(exc.problems, exc.fields, strict=True)]
    if r is not None and options is not None:  # the wbc settings that depend on the robot (--compare runs wbc too)
        from ..sim.options import plant_problems
        from ..sim.wbc import settings_problems

        problems += [_as_flag(d) for d in settings_problems(options.wbc, r, options.sole_grid)]
        problems += [_as_flag(d) for d in plant_problems(options, r)]
    if problems:
        raise ConfigError(problems, source="simulate")
    assert r is not None and x is not None and options is not None
    if options.controller.value == "wbc":
        from ..sim.wbc import load_wbc

        load_wbc(options.wbc.solver)  # fail fast, with the install command
    if not compare:
        from ..pipelines.output import job_directory
        from ..pipelines.simulate import write_simulation
        from ..sim.run import simulate_gait

        sim = simulate_gait(x, r, options)
        with _render_warnings(), job_directory(out, "simulate", force) as stage:
            paths = [out / p.relative_to(stage) for p in write_simulation(sim, stage, figures=figures, render=render)]
        _print_summary(sim)
        for p in paths:
            typer.echo(f"wrote {p}")
        return
    _compare(out, r, options, x if params is not None else from_result, seed, figures, render, force)


_FLAGS = {"timestep": "--timestep", "physics_substeps": "--physics-substeps", "controller": "--controller",
          "kp": "--kp", "kv": "--kv", "friction": "--mu",
          "torque_limit": "--torque-limit", "sole_grid": "--sole-grid"}


def _wbc_settings(items: list[str], problems: list[str]) -> Any:
    """``--wbc KEY=VALUE`` items as a :class:`~rungait.sim.options.WbcSettings` (None if there are none or one
    is bad; the problems are appended)."""
    import dataclasses

    from ..sim.options import WbcSettings

    if not items:
        return None
    names = [f.name for f in dataclasses.fields(WbcSettings)]
    values: dict[str, Any] = {}
    ok = True
    seen: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in names:
            problems.append(f"--wbc {item!r}: unknown setting {key!r}; write KEY=VALUE with KEY one of "
                            + ", ".join(names))
            ok = False
            continue
        if key in seen:
            problems.append(f"--wbc {item!r}: {key} is already set by --wbc {seen[key]!r}; give each setting once")
            ok = False
            continue
        seen[key] = item
        if key == "solver":
            values[key] = value.strip()
            continue
        try:
            values[key] = float(value)
        except ValueError:
            problems.append(f"--wbc {key}={value}: not a number")
            ok = False
    if not ok:
        return None
    bad = WbcSettings(**values).problems()
    if bad:
        problems += [_as_flag(d) for d in bad]
        return None
    return WbcSettings(**values)


def _as_flag(problem: FieldProblem) -> str:
    """A :class:`SimOptions` problem, named by its command-line option."""
    if problem.field.startswith("wbc."):
        return f"--wbc {problem.field[4:]}={problem.value!r}: {problem.why}"
    flag = _FLAGS.get(problem.field)
    return f"{flag} = {problem.value!r}: {problem.why}" if flag else str(problem)


def _compare(out: Path, robot: Robot, options: Any, optimised: np.ndarray | None, seed: int,
             figures: bool, render: bool, force: bool) -> None:
    from ..pipelines.output import job_directory
    from ..pipelines.simulate import compare_job

    with _render_warnings(), job_directory(out, "simulate", force) as stage:
        comparison, critical = compare_job(stage, robot, options, optimised, seed, figures=figures, render=render,
                                           log=typer.echo)
    typer.echo("planned critical floor friction: " + ", ".join(f"{k} {v:.3g}" for k, v in critical.items()))
    typer.echo(comparison.markdown())
    typer.echo(f"wrote {out / 'compare.json'} and {out / 'compare.md'}")


def register(app: typer.Typer) -> None:
    app.command("simulate")(simulate)
