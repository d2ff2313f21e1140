"""Options and error handling shared by every command."""

from __future__ import annotations

from collections.abc import Callable
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer

from ..errors import ConfigError

if TYPE_CHECKING:
    import numpy as np

    from ..optim import Progress
    from ..robot import Robot
    from ..workflow import OptimizeConfig

__all__ = ["ForceOpt", "OutDirOpt", "OutFileOpt", "OutOpt", "ParamsOpt", "RobotOpt", "collect", "fail_on",
           "resolve_params", "run_with_bar", "user_errors"]

F = TypeVar("F", bound=Callable[..., Any])
T = TypeVar("T")

RobotOpt = Annotated[
    Path | None, typer.Option("--robot", help="Robot TOML file. Default: the paper's Table 1 robot (built in).")
]
ParamsOpt = Annotated[
    str | None,
    typer.Option(
        "--params",
        help="Six comma-separated gait parameters (d_xs, d_xe, D_s, theta_trunk, H_f, S_f) in "
        "\\[m, m, m, rad, m, m/s]. Default: the nominal domain-knowledge gait.",
    ),
]
OutOpt = Annotated[Path, typer.Option("--out", help="Output path.")]
#: ``--out`` for commands that write several files into a directory, and for those that write one file.
OutDirOpt = Annotated[Path, typer.Option("--out", help="Output directory (created if missing).")]
OutFileOpt = Annotated[Path, typer.Option("--out", help="Output file (its directory is created if missing).")]
ForceOpt = Annotated[bool, typer.Option(
    "--force", help="Replace the contents of a non-empty --out that another job wrote (subdirectories holding "
    "another rungait job's results are kept).")]


def collect(problems: list[str], load: Callable[[], T]) -> T | None:
    """``load()``, or None with its :class:`ConfigError`'s problems appended to ``problems`` (so that the output
    checks and the config checks are reported together)."""
    try:
        return load()
    except ConfigError as exc:
        problems += exc.problems
        return None


def fail_on(problems: list[str], source: str) -> None:
    """Raise one :class:`ConfigError` listing ``problems``, if there are any."""
    if problems:
        raise ConfigError(problems, source=source)


def user_errors(fn: F) -> F:
    """Turn :class:`ConfigError` (every invalid input) and :class:`OSError` (a full disk, a read-only or
    forbidden path) into a readable message on stderr and exit code 2, with no traceback."""

    @wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from ..io import describe_os_error

        try:
            return fn(*args, **kwargs)
        except ConfigError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=2) from None
        except MemoryError:
            typer.echo("error: out of memory (ask for fewer samples, trials or evaluations)", err=True)
            raise typer.Exit(code=2) from None
        except OSError as exc:
            typer.echo(f"error: cannot read or write {describe_os_error(exc)}; existing results were left "
                       "unchanged", err=True)
            raise typer.Exit(code=2) from None

    return wrapper  # type: ignore[return-value]


def run_with_bar(cfg: OptimizeConfig, show: bool,
                 fn: Callable[[OptimizeConfig, Callable[[Progress], None]], T]) -> T:
    """Run ``fn(cfg, on_progress)`` with a tqdm bar over the evaluation budget.

    A cold run first compiles the numba kernels (one notice says so), so the bar is created only when the first
    batch of evaluations has been counted: its rate and ETA measure evaluations, not the compilation.
    """
    from tqdm import tqdm

    from ..compile_notice import announce_first_compile

    announce_first_compile(lambda m: typer.echo(m, err=True))
    bar: list[Any] = []

    def update(p: Progress) -> None:
        if not bar:
            bar.append(tqdm(total=cfg.max_nfc, initial=p.nfc, unit="eval", desc=cfg.algorithm, disable=not show,
                            dynamic_ncols=True))
        else:
            bar[0].update(p.nfc - bar[0].n)
        bar[0].set_postfix(best=f"{p.best_scalar:.4g}", archive=p.archive_size, refresh=p.nfc >= p.max_nfc)
        if p.nfc >= p.max_nfc:  # the budget is spent: close the bar before the caller prints what comes next
            bar[0].close()

    try:
        return fn(cfg, update)
    finally:
        if bar:
            bar[0].close()


def resolve_params(text: str | None, robot: Robot | None = None) -> np.ndarray:
    """The (6,) parameters from ``--params``, or the documented nominal gait when it is absent."""
    from ..gait import nominal_params, parse_params

    if text is None:
        return nominal_params(robot)
    return parse_params(text, robot)
