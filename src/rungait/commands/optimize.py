"""``rungait optimize``: one seeded optimisation of the running gait."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import ForceOpt, OutDirOpt, RobotOpt, collect, fail_on, run_with_bar, user_errors

__all__ = ["register"]

@user_errors
def optimize(
    out: OutDirOpt,
    config: Annotated[Path | None, typer.Option(
        "--config", help="TOML file with the optimisation settings; options given here override it. "
        "Default: none.")] = None,
    algorithm: Annotated[
        str | None, typer.Option("--algorithm", help="oblmopso | mopso | ga | nsga2 | cmaes, or another "
                                 "algorithm of 'compare' (docs/experiments.md; oblpso and pso are now called "
                                 "oblmopso and mopso here). Default: the --config value, else oblmopso.")
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Root seed. Default: the --config value, else 0.")] = None,
    max_nfc: Annotated[int | None, typer.Option(
        "--max-nfc", help="Evaluation budget \\[gait evaluations], at most 1,000,000. Default: the --config value, "
        "else 2000.")] = None,
    robot: RobotOpt = None,
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Show a progress bar.")] = True,
    force: ForceOpt = False,
) -> None:
    """Optimise the gait and write result.json, front.npz and the Pareto-front and convergence figures to OUT."""
    from ..pipelines.optimize import load_job_config, optimize_job
    from ..pipelines.output import check_job_output

    problems = check_job_output(out, "optimize", force)
    overrides = {"algorithm": algorithm, "seed": seed, "max_nfc": max_nfc, "robot": str(robot) if robot else None}
    cfg = collect(problems, lambda: load_job_config(config, overrides))
    fail_on(problems, "optimize")
    assert cfg is not None
    run, paths = run_with_bar(cfg, progress, lambda c, cb: optimize_job(c, out, cb, force=force, log=typer.echo))
    b = run.best
    status = "feasible" if b.feasible[0] else "INFEASIBLE (no feasible gait found; nominal gait reported)"
    typer.echo(f"{cfg.algorithm} seed {cfg.seed}: {run.result.nfc} evaluations, front of {len(run.front_x)}, "
               f"best compromise {status}")
    typer.echo("  objectives: " + ", ".join(f"{n} = {v:.5g}" for n, v in
                                            zip(b.objective_names, b.objectives[0], strict=True)))
    for p in paths:
        typer.echo(f"wrote {p}")


def register(app: typer.Typer) -> None:
    app.command("optimize")(optimize)
