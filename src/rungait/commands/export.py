"""``rungait export urdf|trajectory``."""

from __future__ import annotations

import typer

from ._common import OutOpt, RobotOpt, user_errors

__all__ = ["register"]

export_app = typer.Typer(help="Export the robot or a gait trajectory.", no_args_is_help=True)


@export_app.command("urdf")
@user_errors
def export_urdf(out: OutOpt, robot: RobotOpt = None) -> None:
    """Write the robot as URDF (trunk root link for a floating base, fixed *_sole frames)."""
    from ..io import write_text
    from ..robot import load_robot

    r = load_robot(robot)
    write_text(out, r.to_urdf())
    typer.echo(f"wrote {out} ({r.total_mass:.4f} kg, {len(r.joint_names)} joints)")


def register(app: typer.Typer) -> None:
    app.add_typer(export_app, name="export")
