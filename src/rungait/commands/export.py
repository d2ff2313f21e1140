"""``rungait export urdf|mjcf|trajectory``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import OutFileOpt, ParamsOpt, RobotOpt, fail_on, resolve_params, user_errors

__all__ = ["register"]

export_app = typer.Typer(help="Export the robot or a gait trajectory.", no_args_is_help=True)


@export_app.command("urdf")
@user_errors
def export_urdf(out: OutFileOpt, robot: RobotOpt = None) -> None:
    """Write the robot as URDF (trunk root link for a floating base, fixed *_sole frames)."""
    _write_robot(out, robot, "urdf")


@export_app.command("mjcf")
@user_errors
def export_mjcf(out: OutFileOpt, robot: RobotOpt = None) -> None:
    """Write the robot as MJCF (free joint on the trunk, hinge ranges, sole boxes with a grid of contact points
    whose torsional friction gives the uniform-pressure spin limit, *_sole sites, torque motors)."""
    _write_robot(out, robot, "mjcf")


def _write_robot(out: Path, robot: Path | None, fmt: str) -> None:
    from ..io import check_output_file, write_text
    from ..robot import load_robot

    fail_on(check_output_file(out), f"export {fmt}")
    r = load_robot(robot)
    write_text(out, r.to_urdf() if fmt == "urdf" else r.to_mjcf())
    typer.echo(f"wrote {out} ({r.total_mass:.4f} kg, {len(r.joint_names)} joints)")


@export_app.command("trajectory")
@user_errors
def export_trajectory(
    out: Annotated[Path, typer.Option(
        "--out", help="Output file (.npz); with --csv the CSV is written next to it with the suffix .csv.")],
    params: ParamsOpt = None,
    robot: RobotOpt = None,
    csv: Annotated[bool, typer.Option("--csv", help="Also write a controller-friendly CSV next to the NPZ.")] = False,
    sample_rate: Annotated[float, typer.Option(
        "--sample-rate", help="Samples per second \\[Hz], 10 to 10000.")] = 100.0,
) -> None:
    """Write one gait's joint trajectories and its dynamics (ZMP, yaw moment, friction limit, torques, ground
    wrench) as NPZ, optionally also a CSV of the joint trajectories."""
    from ..compile_notice import announce_first_compile
    from ..config import check_sample_rate
    from ..errors import ConfigError

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..export import trajectory_arrays, write_trajectory_csv, write_trajectory_npz
    from ..io import check_output_file
    from ..objectives import evaluate_gaits
    from ..robot import load_robot

    problems = check_output_file(out)
    if csv:
        problems += check_output_file(out.with_suffix(".csv"), "--csv file")
    bad_rate = check_sample_rate(sample_rate, "--sample-rate")
    if bad_rate is not None:
        problems.append(bad_rate)
    r = x = None
    try:
        r = load_robot(robot)
        x = resolve_params(params, r)
    except ConfigError as exc:
        problems += exc.problems
    fail_on(problems, "export trajectory")
    assert r is not None and x is not None
    ev = evaluate_gaits(x, r, sample_rate=sample_rate)
    arrays = trajectory_arrays(ev.trajectory, extra=ev.export_fields(0))
    write_trajectory_npz(out, arrays)
    typer.echo(f"wrote {out} ({arrays['t'].shape[0]} samples, {len(arrays['joint_names'])} joints)")
    if csv:
        path = out.with_suffix(".csv")
        write_trajectory_csv(path, arrays)
        typer.echo(f"wrote {path}")


def register(app: typer.Typer) -> None:
    app.add_typer(export_app, name="export")
