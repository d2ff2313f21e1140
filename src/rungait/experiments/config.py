"""The campaign configuration: pydantic models (``extra="forbid"``), loadable from TOML, every problem at once.

TOML layout (every key optional; command-line options override the file)::

    algorithms = ["oblpso", "ga", "pso"]
    trials = 60
    max_nfc = 2000
    workers = 2
    backend = "loky"            # or "dask"
    seed = 20150901
    problem = "gait"
    stop_at_vtr = true
    baseline = "ga"             # AAR of a row = NFC_baseline / NFC_row
    reference = "oblpso"        # Mann-Whitney U and A12 are taken against this row
    bootstrap = 2000

    [problem_options]           # passed to the problem factory
    [fitness]
    weights = [1, 1, 1]         # normalised to sum 1
    # scales = [..]             # default: |F| of the domain-knowledge seed point
    [vtr]
    rel_tol = 0.02              # VTR = f* + max(abs_tol, rel_tol |f*|)
    abs_tol = 1e-9
    reference_trials = 5
    # reference_max_nfc = 8000  # default 4 x max_nfc
    # reference_algorithms = [..] # default: the campaign's algorithms
    # value = 0.5               # a fixed VTR instead (no reference runs)
    [dask]
    # address = "tcp://10.0.0.1:8786"  # default: $DASK_SCHEDULER_ADDRESS, else a LocalCluster
    timeout = 10.0
    processes = true
    [optimizer.oblmopso]        # settings for every variant of a family
    swarm_size = 40
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..config import (
    MAX_NFC_CAP,
    TRIALS_CAP,
    WORKERS_CAP,
    check_algorithm_settings,
    check_problem_options,
    load_toml,
    validate_model,
)
from ..errors import ConfigError
from ..optim.registry import ALGORITHMS as VARIANTS
from ..optim.registry import FAMILIES

__all__ = [
    "DEFAULT_ALGORITHMS",
    "CampaignConfig",
    "DaskConfig",
    "FitnessConfig",
    "VTRConfig",
    "identity_dict",
    "load_campaign_config",
]

DEFAULT_ALGORITHMS = (
    "oblpso",
    "oblpso-noobl",
    "oblpso-nodk",
    "oblpso-paper",
    "oblpso-select",
    "oblpso-dynamic",
    "oblpso-ode",
    "pso",
    "ga",
    "pymoo-ga",
    "nsga2",
    "cmaes",
)

_STRICT = ConfigDict(extra="forbid", frozen=True)


def _unknown_algorithms(names: list[str]) -> list[str]:
    return [n for n in names if n not in VARIANTS]


def _check_algorithms(names: list[str]) -> list[str]:
    bad = _unknown_algorithms(names)
    if bad:
        raise ValueError(f"unknown algorithm(s) {', '.join(map(repr, bad))} (choose from {', '.join(VARIANTS)})")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"algorithm(s) listed twice: {', '.join(dup)}")
    if not names:
        raise ValueError("at least one algorithm is needed")
    return names


def _finite(v: float | None, what: str) -> float | None:
    # tomllib reads nan and inf literals; pydantic's allow_inf_nan=False covers floats, this covers lists.
    if v is not None and not math.isfinite(v):
        raise ValueError(f"{what} must be finite, got {v!r}")
    return v


class FitnessConfig(BaseModel):
    """Weights and scales of the scalar fitness (see :mod:`rungait.experiments.fitness`)."""

    model_config = _STRICT

    weights: list[float] | None = None
    scales: list[float] | None = None

    @field_validator("weights")
    @classmethod
    def _weights(cls, v: list[float] | None) -> list[float] | None:
        if v is None:
            return v
        for x in v:
            _finite(x, "every weight")
        if not v or any(x < 0 for x in v) or sum(v) <= 0:
            raise ValueError(f"weights must be >= 0 and not all 0, got {v}")
        return v

    @field_validator("scales")
    @classmethod
    def _scales(cls, v: list[float] | None) -> list[float] | None:
        if v is None:
            return v
        if not v or any(not math.isfinite(x) or x <= 0 for x in v):
            raise ValueError(f"scales must be finite and > 0, got {v}")
        return v


class VTRConfig(BaseModel):
    """How the value to reach is set: ``f* + max(abs_tol, rel_tol * |f*|)`` from pooled reference runs."""

    model_config = _STRICT

    value: float | None = Field(default=None, allow_inf_nan=False)
    rel_tol: float = Field(default=0.02, ge=0, allow_inf_nan=False)
    abs_tol: float = Field(default=1e-9, ge=0, allow_inf_nan=False)
    reference_trials: int = Field(default=5, ge=1, le=TRIALS_CAP, strict=True)
    reference_max_nfc: int | None = Field(default=None, ge=1, le=MAX_NFC_CAP, strict=True)
    reference_algorithms: list[str] | None = None
    cache: Path | None = None

    @field_validator("reference_algorithms")
    @classmethod
    def _algs(cls, v: list[str] | None) -> list[str] | None:
        return None if v is None else _check_algorithms(v)


class DaskConfig(BaseModel):
    """Where the Dask scheduler is and how a local cluster is started."""

    model_config = _STRICT

    address: str | None = None
    timeout: float = Field(default=10.0, gt=0, le=3600, allow_inf_nan=False)
    processes: bool = True


class CampaignConfig(BaseModel):
    """A whole campaign: which algorithms, how many trials, the budget, the problem, the fitness and the VTR.

    Attributes:
        algorithms: variant names (see :mod:`rungait.experiments.variants`).
        trials: runs per algorithm (the paper: 60); trial ``i`` of every algorithm uses the same seed.
        max_nfc: evaluation budget per run (MAX_NFC); a run that has not reached the VTR by then is "stuck".
        workers: parallel worker processes (loky) or local Dask workers; ignored for a remote Dask scheduler.
        backend: ``loky`` or ``dask``.
        seed: root seed; run ``i`` uses ``SeedSequence(seed, spawn_key=(i,))``.
        problem, problem_options: problem registry name and its factory's options.
        stop_at_vtr: stop a run once it reaches the VTR (the paper's rule) or always spend ``max_nfc``.
        baseline: the denominator of AAR (the paper: the GA).
        reference: the algorithm Mann-Whitney U and A12 are computed against (the paper: OBL-PSO).
        bootstrap: bootstrap resamples for the AAR confidence intervals.
        optimizer: settings per family, applied to every variant of that family.
    """

    model_config = _STRICT

    algorithms: list[str] = Field(default_factory=lambda: list(DEFAULT_ALGORITHMS))
    trials: int = Field(default=60, ge=1, le=TRIALS_CAP, strict=True)
    max_nfc: int = Field(default=2000, ge=1, le=MAX_NFC_CAP, strict=True)
    workers: int = Field(default=1, ge=1, le=WORKERS_CAP, strict=True)
    backend: Literal["loky", "dask"] = "loky"
    seed: int = Field(default=20150901, ge=0, strict=True)
    problem: str = "gait"
    problem_options: dict[str, Any] = Field(default_factory=dict)
    stop_at_vtr: bool = True
    baseline: str = "ga"
    reference: str = "oblpso"
    bootstrap: int = Field(default=2000, ge=100, le=1_000_000, strict=True)
    fitness: FitnessConfig = Field(default_factory=FitnessConfig)
    vtr: VTRConfig = Field(default_factory=VTRConfig)
    dask: DaskConfig = Field(default_factory=DaskConfig)
    optimizer: dict[str, dict[str, Any]] = Field(default_factory=dict)

    @field_validator("algorithms")
    @classmethod
    def _algs(cls, v: list[str]) -> list[str]:
        return _check_algorithms(v)

    @field_validator("baseline", "reference")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in VARIANTS:
            raise ValueError(f"unknown algorithm {v!r} (choose from {', '.join(VARIANTS)})")
        return v

    @field_validator("optimizer")
    @classmethod
    def _families(cls, v: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        bad = [k for k in v if k not in FAMILIES]
        if bad:
            raise ValueError(f"unknown optimizer famil(ies) {', '.join(map(repr, bad))} (choose from "
                             f"{', '.join(FAMILIES)})")
        return v

    @field_validator("problem_options", "optimizer")
    @classmethod
    def _jsonable(cls, v: dict[str, Any]) -> dict[str, Any]:
        try:
            json.dumps(v, allow_nan=False, default=_no_default)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"must hold plain finite values only ({exc})") from None
        return v

    @field_validator("problem_options")
    @classmethod
    def _sizes(cls, v: dict[str, Any]) -> dict[str, Any]:
        problems = check_problem_options(v, prefix="")
        if problems:
            raise ValueError("; ".join(p.lstrip(".").removeprefix(": ") for p in problems))
        return v

    @field_validator("optimizer")
    @classmethod
    def _settings(cls, v: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        problems = [p for fam, st in v.items() if isinstance(st, dict)
                    for p in check_algorithm_settings(st, prefix=fam)]
        if problems:
            raise ValueError("; ".join(problems))
        return v

    @property
    def reference_algorithms(self) -> list[str]:
        return list(self.vtr.reference_algorithms or self.algorithms)

    @property
    def reference_max_nfc(self) -> int:
        return self.vtr.reference_max_nfc or 4 * self.max_nfc


def _no_default(o: Any) -> Any:
    raise TypeError(f"{type(o).__name__} is not a plain value")


def identity_dict(cfg: CampaignConfig) -> dict[str, Any]:
    """The settings that determine every run's result. A resumed campaign must match them exactly.

    Left out on purpose: ``algorithms`` and ``trials`` (each record names its algorithm and trial, so a campaign
    can be extended), ``workers``, ``backend`` and ``dask`` (results do not depend on where runs execute), and
    ``bootstrap``, ``baseline``, ``reference`` (the table is recomputed from the records).
    """
    return {
        "problem": cfg.problem,
        "problem_options": cfg.problem_options,
        "max_nfc": cfg.max_nfc,
        "seed": cfg.seed,
        "stop_at_vtr": cfg.stop_at_vtr,
        "fitness": cfg.fitness.model_dump(mode="json"),
        "vtr": cfg.vtr.model_dump(mode="json", exclude={"cache"})
        | {"reference_algorithms": cfg.reference_algorithms, "reference_max_nfc": cfg.reference_max_nfc},
        "optimizer": cfg.optimizer,
    }


def load_campaign_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> CampaignConfig:
    """The campaign config from an optional TOML file with ``overrides`` (non-``None`` entries) on top.

    Every problem, in the file and in the overrides, is reported in one :class:`ConfigError`.
    """
    data: dict[str, Any] = {}
    source = "campaign config"
    if path is not None:
        data = load_toml(path)
        source = str(path)
    for k, v in (overrides or {}).items():
        if v is not None:
            data[k] = v
    cfg = validate_model(CampaignConfig, data, source)
    problems: list[str] = []
    if len(cfg.fitness.weights or []) and cfg.fitness.scales and len(cfg.fitness.weights or []) != len(
        cfg.fitness.scales
    ):
        problems.append(f"fitness: {len(cfg.fitness.weights or [])} weights but {len(cfg.fitness.scales)} scales")
    if problems:
        raise ConfigError(problems, source=source)
    return cfg
