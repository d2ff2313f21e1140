"""One gait optimisation, from its settings to the chosen gait: the engine behind ``rungait optimize``,
``rungait run`` and ``rungait simulate --compare``.

``optimize_gait`` runs one seeded optimisation of the gait problem and picks the best compromise: the feasible
front member with the lowest scalar fitness (:class:`rungait.experiments.fitness.Fitness`, the same fitness the
campaigns use for BFV/VTR). It writes nothing: :mod:`rungait.pipelines.optimize` writes ``result.json``,
``front.npz`` and the figures.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from .config import (
    MAX_NFC_CAP,
    PROBLEM_SAMPLE_RATE_CAP,
    SAMPLE_RATE_MIN,
    check_algorithm_settings,
    load_toml,
    validate_model,
)
from .dynamics.friction import DEFAULT_FRICTION_MODEL
from .errors import ConfigError
from .experiments.fitness import Fitness, ScalarizedProblem
from .objectives import (  # the two friction analyses are re-exported: benchmarks and scripts import them here
    OBJECTIVE_NAMES,
    GaitEvaluation,
    critical_friction_coefficient,
    evaluate_gaits,
    friction_exceedances,
)
from .optim import Algorithm, Progress, Result, minimize
from .optim.registry import ALGORITHMS, algorithm_names, get_algorithm
from .problems import GaitProblem, gait_problem

__all__ = [
    "VERIFY_RATE",
    "OptimizationRun",
    "OptimizeConfig",
    "critical_friction_coefficient",
    "friction_exceedances",
    "load_optimize_config",
    "optimize_gait",
]

class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ProblemSection(_Strict):
    """Options of the gait problem (see :class:`rungait.objectives.EvaluationOptions` and ``GaitOptions``)."""

    sample_rate: float = Field(250.0, ge=SAMPLE_RATE_MIN, le=PROBLEM_SAMPLE_RATE_CAP, allow_inf_nan=False, strict=True)
    model: str = "full"
    friction_model: str = DEFAULT_FRICTION_MODEL
    flight_tolerance: float | None = Field(None, gt=0, allow_inf_nan=False, strict=True)
    momentum_tolerance: float | None = Field(None, gt=0, allow_inf_nan=False, strict=True)
    cone_fz_min_fraction: float | None = Field(None, ge=0, lt=1, allow_inf_nan=False, strict=True)
    # the optimised gait keeps 5 mm between its ZMP and the sole's edge, verified at 1 kHz
    zmp_safety: float = Field(0.005, ge=0, lt=0.05, allow_inf_nan=False, strict=True)


class FitnessSection(_Strict):
    weights: tuple[float, ...] = (1.0,) * len(OBJECTIVE_NAMES)

    @field_validator("weights")
    @classmethod
    def _weights(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if len(v) != len(OBJECTIVE_NAMES):
            raise ValueError(f"needs {len(OBJECTIVE_NAMES)} entries, one per objective ({', '.join(OBJECTIVE_NAMES)}), "
                             f"got {len(v)}")
        if not all(math.isfinite(w) and w >= 0 for w in v) or sum(v) <= 0:
            raise ValueError(f"weights must be finite, >= 0 and not all 0, got {list(v)}")
        return v


class OptimizeConfig(_Strict):
    """``rungait optimize --config FILE`` (TOML). Command-line options override the file."""

    algorithm: str = "oblmopso"
    seed: int = Field(0, ge=0, strict=True)
    max_nfc: int = Field(2000, ge=1, le=MAX_NFC_CAP, strict=True)
    robot: str | None = None
    problem: ProblemSection = Field(default_factory=lambda: ProblemSection.model_validate({}))
    fitness: FitnessSection = Field(default_factory=FitnessSection)
    settings: dict[str, Any] = {}

    @field_validator("settings")
    @classmethod
    def _settings(cls, v: dict[str, Any], info: ValidationInfo) -> dict[str, Any]:
        problems = check_algorithm_settings(v)
        if problems:
            raise ValueError("; ".join(problems))
        name = info.data.get("algorithm")  # validated before the settings; absent when it is unknown
        if isinstance(name, str) and name in ALGORITHMS:
            # the optimiser checks its own settings when it is built: now, before any output or evaluation
            try:
                ALGORITHMS[name].build(v)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"for {name!r}: {exc}") from None
        return v

    @field_validator("algorithm")
    @classmethod
    def _known(cls, v: str) -> str:
        try:
            get_algorithm(v, where="optimize")
        except KeyError:
            raise ValueError(f"unknown algorithm (use one of {', '.join(algorithm_names('optimize'))})") from None
        return v


def load_optimize_config(path: str | Path | None, overrides: dict[str, Any]) -> OptimizeConfig:
    """The config file (if any) with the non-None ``overrides`` applied; every problem reported at once."""
    data: dict[str, Any] = load_toml(path) if path is not None else {}
    data.update({k: v for k, v in overrides.items() if v is not None})
    return validate_model(OptimizeConfig, data, source=str(path) if path else "optimize options")


def _algorithm(cfg: OptimizeConfig) -> Algorithm:
    try:
        return ALGORITHMS[cfg.algorithm].build(cfg.settings)
    except ImportError as exc:
        raise ConfigError([f"algorithm = {cfg.algorithm!r} needs pymoo: pip install 'rungait[baselines]' ({exc})"],
                          source="optimize options") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError([f"settings for {cfg.algorithm!r}: {exc}"], source="optimize options") from None


@dataclass(frozen=True, eq=False)
class OptimizationRun:
    """The outcome of :func:`optimize_gait`.

    Attributes:
        config: the settings used. result: the optimiser's :class:`~rungait.optim.Result`.
        fitness: the scalar fitness (weights, scales from the nominal gait).
        front_x, front_f: (k, 6) parameters and (k, n_obj) objectives of the feasible non-dominated set.
        best_index: row of the best compromise in the front (None when nothing feasible was found).
        best: the full evaluation of the best compromise (or of the nominal gait if nothing was feasible).
        nominal: the evaluation of the nominal (domain-knowledge) gait, for "without optimisation" figures.
    """

    config: OptimizeConfig
    result: Result
    fitness: Fitness
    front_x: np.ndarray
    front_f: np.ndarray
    best_index: int | None
    best: GaitEvaluation
    nominal: GaitEvaluation


#: the rate at which the chosen gait's feasibility is verified [Hz]
VERIFY_RATE = 1000.0


def optimize_gait(cfg: OptimizeConfig, progress: Callable[[Progress], None] | None = None,
                  log: Callable[[str], None] | None = None) -> OptimizationRun:
    """Run one seeded optimisation of the gait problem described by ``cfg``; ``log``, if given, is told of the
    1 kHz check of the front after the optimisation (a few seconds without a progress bar)."""
    problem: GaitProblem = gait_problem(cfg.robot, **cfg.problem.model_dump(exclude_none=True))
    fitness = Fitness.for_problem(problem, weights=cfg.fitness.weights, names=OBJECTIVE_NAMES)
    algorithm = _algorithm(cfg)
    pareto = ALGORITHMS[cfg.algorithm].pareto

    def callback(p: Progress) -> None:
        if progress is not None:
            progress(p)

    if pareto:
        res = minimize(problem, algorithm, max_nfc=cfg.max_nfc, seed=cfg.seed, scalarize=fitness, callback=callback)
        front_x, front_f = np.asarray(res.X, dtype=float), np.asarray(res.F, dtype=float)
    else:
        scalar = ScalarizedProblem(problem, fitness)
        res = minimize(scalar, algorithm, max_nfc=cfg.max_nfc, seed=cfg.seed, callback=callback)
        front_x = np.asarray(res.X, dtype=float).reshape(-1, problem.n_var)
        front_f, _ = problem.evaluate(front_x) if len(front_x) else (np.zeros((0, problem.n_obj)), None)
    gait_kw = problem.gait.__dict__
    nominal = evaluate_gaits(problem.reference_x, problem.robot, problem.evaluation, **gait_kw)
    if len(front_x):
        ev = evaluate_gaits(front_x, problem.robot, problem.evaluation, **gait_kw)
        score = fitness(ev.objectives, ev.constraints)
        # the best compromise must also be feasible when checked at 1 kHz: a touchdown transient can fall between
        # the optimisation's samples (docs/model.md §4, "Sampling")
        if log is not None:
            log(f"checking the {len(front_x)} gaits of the front at {VERIFY_RATE:g} Hz before choosing one")
        dense = evaluate_gaits(front_x, problem.robot, problem.evaluation, **{**gait_kw, "sample_rate": VERIFY_RATE})
        score = np.where(dense.feasible, score, np.inf)
        best_index: int | None = int(np.argmin(score)) if np.isfinite(score).any() else None
    else:
        best_index = None
    best_x = front_x[best_index] if best_index is not None else problem.reference_x
    best = evaluate_gaits(best_x, problem.robot, problem.evaluation, **gait_kw)
    return OptimizationRun(cfg, res, fitness, front_x, np.asarray(front_f, dtype=float), best_index, best, nominal)
