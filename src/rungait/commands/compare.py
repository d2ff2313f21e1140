"""``rungait compare``: the Table 2 campaign (many seeded runs per algorithm), resumable, on loky or Dask."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ._common import collect, fail_on, user_errors

__all__ = ["register"]


def _split(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [t.strip() for t in text.split(",") if t.strip()]


@user_errors
def compare(
    out: Annotated[Path, typer.Option(
        "--out", help="Campaign directory, created if missing (runs.jsonl, manifest.json, table2.*).")],
    algorithms: Annotated[
        str | None,
        typer.Option("--algorithms", help="Comma-separated variants, e.g. oblpso,ga,pso,pymoo-ga,cmaes. "
                     "Default: the --config value, else all (see docs/experiments.md)."),
    ] = None,
    trials: Annotated[int | None, typer.Option(
        "--trials", help="Runs per algorithm, at most 1000. Default: the --config value, else 60.")] = None,
    max_nfc: Annotated[int | None, typer.Option(
        "--max-nfc", help="Evaluations per run, MAX_NFC \\[gait evaluations], at most 1,000,000. Default: the "
        "--config value, else 2000.")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", help="Parallel workers \\[processes], at most 256 (a cap: never more are used than runs remain). "
        "Default: the --config value, else 1.")] = None,
    backend: Annotated[str | None, typer.Option(
        "--backend", help="loky or dask. Default: the --config value, else loky.")] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Continue the campaign in --out.")] = False,
    config: Annotated[Path | None, typer.Option(
        "--config", help="Campaign TOML file; options given here override it. Default: none.")] = None,
    seed: Annotated[int | None, typer.Option(
        "--seed", help="Root seed of every run. Default: the --config value, else 20150901.")] = None,
    problem: Annotated[str | None, typer.Option(
        "--problem", help="gait, or toy for a smoke test. Default: the --config value, else gait.")] = None,
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Show the progress bar.")] = True,
) -> None:
    """Run every algorithm TRIALS times, then write and print Table 2 (stuck count, NFC to VTR, AAR vs the GA,
    final fitness, Mann-Whitney U and A12 vs OBL-PSO)."""
    from ..compile_notice import announce_first_compile

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..experiments import load_campaign_config, run_campaign
    from ..io import check_output_dir

    overrides = {
        "algorithms": _split(algorithms),
        "trials": trials,
        "max_nfc": max_nfc,
        "workers": workers,
        "backend": backend,
        "seed": seed,
        "problem": problem,
    }
    problems = check_output_dir(out)
    cfg = collect(problems, lambda: load_campaign_config(config, overrides))
    fail_on(problems, "compare")
    assert cfg is not None
    result = run_campaign(cfg, out, resume=resume, progress=progress)
    typer.echo(result.markdown)
    typer.echo(
        f"wrote {out / 'table2.csv'}, {out / 'table2.md'}, {out / 'runs.jsonl'} "
        f"({result.n_new} runs now, {result.n_reused} reused; {result.wall_s:.1f} s)"
    )


def register(app: typer.Typer) -> None:
    app.command("compare")(compare)
