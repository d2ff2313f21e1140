"""``rungait run``: the main job on the built-in default robot (what ``make run`` calls)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import ForceOpt, RobotOpt, collect, fail_on, run_with_bar, user_errors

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
    from ..pipelines.output import check_job_output
    from ..pipelines.run import load_run_config, run_main_job

    problems = check_job_output(out, "run", force)
    overrides = {"seed": seed, "max_nfc": max_nfc, "robot": str(robot) if robot else None}
    cfg = collect(problems, lambda: load_run_config(config, overrides))
    fail_on(problems, "run")
    assert cfg is not None
    outcome = run_with_bar(cfg, progress, lambda c, cb: run_main_job(out, c, cb, log=typer.echo, force=force))
    typer.echo(f"optimised gait feasible: {outcome.feasible}")
    typer.echo(f"|M_z| beyond the friction limit: without optimisation at t = {outcome.exceed_without or 'never'}; "
               f"optimised at t = {outcome.exceed_with or 'never'}")
    typer.echo(f"report: {outcome.report}")


def register(app: typer.Typer) -> None:
    app.command("run")(run)
