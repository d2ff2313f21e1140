"""``rungait reproduce``: the campaign, every figure and the report."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import ForceOpt, collect, fail_on, user_errors

__all__ = ["register"]


@user_errors
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="Output directory (created if missing).")] = Path(
        "results/reproduce"),
    config: Annotated[Path | None, typer.Option(
        "--config", help="Campaign TOML, as for 'rungait compare'; it replaces the defaults below, and options "
        "given here override it.")] = None,
    trials: Annotated[int | None, typer.Option(
        "--trials", help="Runs per algorithm, at most 1000. Default: 60.")] = None,
    max_nfc: Annotated[int | None, typer.Option(
        "--max-nfc", help="Budget per run \\[gait evaluations], at most 1,000,000. Default: 1500.")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Parallel workers \\[processes], at most 256 (a cap: never more are used than runs "
        "remain). Default: all cores.")] = None,
    backend: Annotated[str | None, typer.Option("--backend", help="loky or dask. Default: loky.")] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Root seed. Default: 20150901.")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Reuse finished runs in OUT/campaign.")] = False,
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Show progress bars.")] = True,
    force: ForceOpt = False,
) -> None:
    """Rerun the paper's experiment: Table 2 over seeded runs with baselines and ablations, Fig. 5-10 with and
    without optimisation, convergence curves, box plots, the Pareto front, the GIF and report.html."""
    from ..compile_notice import announce_first_compile

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..pipelines.output import check_job_output
    from ..pipelines.reproduce import reproduce as run_reproduce
    from ..pipelines.reproduce import reproduce_config

    overrides: dict[str, object] = {"trials": trials, "max_nfc": max_nfc, "workers": workers, "backend": backend,
                                    "seed": seed}
    problems = check_job_output(out, "reproduce", force)
    cfg = collect(problems, lambda: reproduce_config(config, overrides))
    fail_on(problems, "reproduce")
    assert cfg is not None
    res = run_reproduce(out, cfg, resume=resume, progress=progress, log=typer.echo, force=force)
    typer.echo(res.table_markdown)
    for name, times in res.exceedances.items():
        typer.echo(f"|M_z| beyond the friction limit ({name}): {', '.join(f'{t:.2f}' for t in times) or 'never'}")
    for name, mu in res.critical_mu.items():
        typer.echo(f"critical floor friction μ* ({name}): {mu:.3g} (the floor's μ = {res.floor_mu:g})")
    if res.slippery:
        typer.echo(f"on a floor of μ = {res.slippery['mu']:g}: nominal gait spins at t = "
                   f"{', '.join(f'{t:.2f}' for t in res.slippery['nominal']) or 'never'}; optimised at t = "
                   f"{', '.join(f'{t:.2f}' for t in res.slippery['optimised']) or 'never'}")
    typer.echo(f"wall time {res.wall_s:.0f} s; report: {res.report}")


def register(app: typer.Typer) -> None:
    app.command("reproduce")(reproduce)
