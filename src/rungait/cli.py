"""The ``rungait`` command line.

Commands live in :mod:`rungait.commands`, one module per area, each with a ``register(app)``; they are found
here by module discovery. Heavy modules are imported inside the commands so that ``--help`` stays fast. Every
user error prints each problem and exits with code 2, never a traceback.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import signal
import sys
from types import FrameType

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


def _exit_now(signum: int, frame: FrameType | None) -> None:
    """A Ctrl-C (or SIGTERM) once the command has finished, while the interpreter shuts down (worker pools,
    atexit hooks): exit at once with 128 + the signal, without a traceback. Results are already in place (they
    are written atomically), so there is nothing left to clean up."""
    for stream, text in ((sys.stdout, ""), (sys.stderr, "interrupted\n")):
        try:
            stream.write(text)
            stream.flush()
        except (OSError, ValueError):  # a closed stream: the exit code is what matters
            pass
    os._exit(128 + signum)


_INTERRUPTED = False


def _interrupt(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C or SIGTERM during the work: unwind (temporary files and directories are removed on the way) and
    remember it, so that an error the interruption causes inside a library still ends as exit 130."""
    global _INTERRUPTED
    _INTERRUPTED = True
    raise KeyboardInterrupt


_terminate = _interrupt  # SIGTERM is handled like Ctrl-C


def main() -> None:
    """Console entry point: exit 130 on Ctrl-C (or SIGTERM), at any moment, never with a traceback."""
    from .allocator import tune_allocator

    tune_allocator()  # keep the evaluations' temporaries on the heap (rungait.allocator; results unchanged)
    try:
        signal.signal(signal.SIGINT, _interrupt)
        signal.signal(signal.SIGTERM, _interrupt)
        try:
            app()
        except KeyboardInterrupt:
            sys.exit(130)
        except Exception:
            if _INTERRUPTED:  # e.g. a library that turned the KeyboardInterrupt into another error
                sys.stderr.write("interrupted\n")
                sys.exit(130)
            raise
        finally:
            # from here on the command is over: a late Ctrl-C or SIGTERM ends the process without a traceback
            signal.signal(signal.SIGINT, _exit_now)
            signal.signal(signal.SIGTERM, _exit_now)
    except KeyboardInterrupt:  # a second Ctrl-C while the first was being handled
        sys.exit(130)
