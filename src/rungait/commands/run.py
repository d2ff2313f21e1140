"""``rungait run``: the main job on the built-in default robot (what ``make run`` calls)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import ForceOpt, RobotOpt, collect, fail_on, user_errors

__all__ = ["register"]


@user_errors
def run(
    out: Annotated[Path, typer.Option("--out", help="Output directory (created if missing).")] = Path("results"),
    config: Annotated[Path | None, typer.Option(
        "--config", help="TOML optimisation settings, as for 'rungait optimize'; options given here override "
        "it. Default: none.")
    ] = None,
    seed: Annotated[int | None, typer.Option(
        "--seed", help="Optimisation seed. Default: the --config value, else 0.")] = None,
    max_nfc: Annotated[int | None, typer.Option(
        "--max-nfc", help="Evaluation budget \\[gait evaluations], at most 1,000,000. Default: the --config value, "
        "else 3000.")] = None,
    robot: RobotOpt = None,
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Show a progress bar.")] = True,
    force: ForceOpt = False,
) -> None:
    """One OBL-MOPSO optimisation of the gait, then Fig. 5-10, the GIF, the exports and report.html in OUT."""
    from ..workflow import check_job_output, run_main_job
    from .optimize import _run_with_bar, load_job_config

    problems = check_job_output(out, "run", force)
    overrides = {"seed": seed, "max_nfc": 3000 if max_nfc is None else max_nfc, "robot": str(robot) if robot else None}
    cfg = collect(problems, lambda: load_job_config(config, overrides))
    fail_on(problems, "run")
    assert cfg is not None
    outcome = _run_with_bar(cfg, progress, lambda c, cb: run_main_job(out, c, cb, log=typer.echo, force=force))
    typer.echo(f"optimised gait feasible: {outcome.feasible}")
    typer.echo(f"|M_z| beyond the friction limit: without optimisation at t = {outcome.exceed_without or 'never'}; "
               f"optimised at t = {outcome.exceed_with or 'never'}")
    typer.echo(f"report: {outcome.report}")


def register(app: typer.Typer) -> None:
    app.command("run")(run)
