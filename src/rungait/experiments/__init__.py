"""rungait.experiments: the paper's Table 2 as a reproducible, resumable, parallel campaign.

- :mod:`.fitness`: the scalar fitness behind BFV/VTR (normalised weighted sum, +inf when infeasible);
- :mod:`.vtr`: the value to reach from pooled reference runs, cached;
- the algorithms are the entries of the one registry, :mod:`rungait.optim.registry` (here ``VARIANTS``);
- :mod:`.campaign`: the campaign (tasks, resume, the manifest's content), in parts: :mod:`.seeding` (the seeds),
  :mod:`.store` (``runs.jsonl`` and ``manifest.json``), :mod:`.backends` (joblib on loky or Dask);
- :mod:`.stats` and :mod:`.table`: stuck count, NFC, AAR with bootstrap CIs, MWU, A12; CSV and Markdown;
- :mod:`.config`: the campaign config (pydantic, TOML).

See ``docs/experiments.md``. Nothing here imports the CLI or plotting.
"""

from __future__ import annotations

from ..optim.registry import ALGORITHMS as VARIANTS
from ..optim.registry import AlgorithmSpec as Variant
from ..optim.registry import Family, Space
from ..optim.registry import algorithm_names as variant_names
from ..optim.registry import get_algorithm as get_variant
from .campaign import (
    CampaignOutcome,
    CampaignPlan,
    RunTask,
    campaign_tasks,
    execute_campaign,
    execute_task,
    outcomes_from_records,
    prepare_campaign,
    rebuild_run,
    run_campaign,
)
from .config import DEFAULT_ALGORITHMS, CampaignConfig, DaskConfig, FitnessConfig, VTRConfig, load_campaign_config
from .fitness import Fitness, ScalarizedProblem, first_column_fitness, reference_point
from .problems import ToyGaitProblem, build_problem, get_problem, problem_names, register_problem
from .seeding import Stage, reference_seed, run_seed
from .stats import AlgorithmStats, Interval, RunOutcome, a12, convergence_matrix, mann_whitney_p, quantile, summarize
from .store import RunStore, load_records
from .table import table_csv, table_markdown, table_rows, write_tables
from .vtr import VTRInfo, load_vtr_cache, pooled_vtr, save_vtr_cache

__all__ = [
    "DEFAULT_ALGORITHMS",
    "VARIANTS",
    "AlgorithmStats",
    "CampaignConfig",
    "CampaignOutcome",
    "CampaignPlan",
    "DaskConfig",
    "Family",
    "Fitness",
    "FitnessConfig",
    "Interval",
    "RunOutcome",
    "RunStore",
    "RunTask",
    "ScalarizedProblem",
    "Space",
    "Stage",
    "ToyGaitProblem",
    "VTRConfig",
    "VTRInfo",
    "Variant",
    "a12",
    "build_problem",
    "campaign_tasks",
    "convergence_matrix",
    "execute_campaign",
    "execute_task",
    "load_records",
    "first_column_fitness",
    "get_problem",
    "get_variant",
    "load_campaign_config",
    "load_vtr_cache",
    "mann_whitney_p",
    "outcomes_from_records",
    "pooled_vtr",
    "prepare_campaign",
    "problem_names",
    "quantile",
    "rebuild_run",
    "reference_point",
    "reference_seed",
    "register_problem",
    "run_campaign",
    "run_seed",
    "save_vtr_cache",
    "summarize",
    "table_csv",
    "table_markdown",
    "table_rows",
    "variant_names",
    "write_tables",
]
