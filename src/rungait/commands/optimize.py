"""``rungait optimize``: one seeded optimisation of the running gait."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer

from ._common import ForceOpt, OutDirOpt, RobotOpt, collect, fail_on, user_errors

if TYPE_CHECKING:
    from ..optim import Progress
    from ..workflow import OptimizeConfig

__all__ = ["register"]

T = TypeVar("T")


@user_errors
def optimize(
    out: OutDirOpt,
    config: Annotated[Path | None, typer.Option(
        "--config", help="TOML file with the optimisation settings; options given here override it. "
        "Default: none.")] = None,
    algorithm: Annotated[
        str | None, typer.Option("--algorithm", help="oblmopso | mopso | ga | nsga2 | cmaes, or any "
                                 "single-objective name of 'compare' (oblpso, pso, ...). Default: the --config "
                                 "value, else oblmopso.")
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
    from ..workflow import check_job_output, optimize_gait, write_optimization_dir

    problems = check_job_output(out, "optimize", force)
    overrides = {"algorithm": algorithm, "seed": seed, "max_nfc": max_nfc, "robot": str(robot) if robot else None}
    cfg = collect(problems, lambda: load_job_config(config, overrides))
    fail_on(problems, "optimize")
    assert cfg is not None
    run = _run_with_bar(cfg, progress, optimize_gait)
    paths = write_optimization_dir(run, out, force=force)
    b = run.best
    status = "feasible" if b.feasible[0] else "INFEASIBLE (no feasible gait found; nominal gait reported)"
    typer.echo(f"{cfg.algorithm} seed {cfg.seed}: {run.result.nfc} evaluations, front of {len(run.front_x)}, "
               f"best compromise {status}")
    typer.echo("  objectives: " + ", ".join(f"{n} = {v:.5g}" for n, v in
                                            zip(b.objective_names, b.objectives[0], strict=True)))
    for p in paths:
        typer.echo(f"wrote {p}")


def load_job_config(config: Path | None, overrides: dict[str, Any]) -> OptimizeConfig:
    """The optimisation config of ``optimize`` and ``run``, with its robot file loaded once to check it.

    Raises:
        ConfigError: a bad config or robot file.
    """
    from ..robot import load_robot
    from ..workflow import load_optimize_config

    cfg = load_optimize_config(config, overrides)
    if cfg.robot is not None:
        load_robot(cfg.robot)
    return cfg


def _run_with_bar(cfg: OptimizeConfig, show: bool, fn: Callable[[OptimizeConfig, Callable[[Progress], None]], T],
                  ) -> T:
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


def register(app: typer.Typer) -> None:
    app.command("optimize")(optimize)
