"""The ``rungait`` command line. Heavy modules are imported inside the commands so that ``--help`` is fast.

Every user error (bad file, bad ``--params``) prints each problem and exits with code 2, never a traceback.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from .errors import ConfigError

__all__ = ["app", "main"]

app = typer.Typer(
    name="rungait",
    help="Humanoid running-gait generation and OBL-PSO optimisation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
export_app = typer.Typer(help="Export the robot or a gait trajectory.", no_args_is_help=True)
app.add_typer(export_app, name="export")

F = TypeVar("F", bound=Callable[..., Any])

RobotOpt = Annotated[
    Path | None, typer.Option("--robot", help="Robot TOML file (default: the paper's Table 1 robot).")
]


def user_errors(fn: F) -> F:
    """Turn :class:`ConfigError` into a readable message on stderr and exit code 2."""

    @wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except ConfigError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=2) from None

    return wrapper  # type: ignore[return-value]


@export_app.command("urdf")
@user_errors
def export_urdf(
    out: Annotated[Path, typer.Option("--out", help="Output URDF path.")],
    robot: RobotOpt = None,
) -> None:
    """Write the robot as URDF (trunk root link for a floating base, fixed *_sole frames)."""
    from .io import write_text
    from .robot import load_robot

    r = load_robot(robot)
    write_text(out, r.to_urdf())
    typer.echo(f"wrote {out} ({r.total_mass:.4f} kg, {len(r.joint_names)} joints)")


def main() -> None:
    """Console entry point."""
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)
