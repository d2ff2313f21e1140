"""The ``rungait`` command line.

Commands live in :mod:`rungait.commands`, one module per area, each with a ``register(app)``; they are found
here by module discovery. Heavy modules are imported inside the commands so that ``--help`` stays fast. Every
user error prints each problem and exits with code 2, never a traceback.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import typer

from . import commands

__all__ = ["app", "main"]

app = typer.Typer(
    name="rungait",
    help="Humanoid running-gait generation and OBL-PSO optimisation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

for _mod in sorted(m.name for m in pkgutil.iter_modules(commands.__path__) if not m.name.startswith("_")):
    importlib.import_module(f"{commands.__name__}.{_mod}").register(app)


def main() -> None:
    """Console entry point."""
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)
