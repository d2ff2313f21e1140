"""rungait.optim: general-purpose (multi-objective) optimisers with ask/tell, exact NFC accounting and seeds.

It knows nothing about robots: any :class:`Problem` with box bounds and a batched ``evaluate`` works. pymoo is an
optional extra used only by :mod:`rungait.optim.pymoo_adapters`. See ``docs/optim.md``.
"""

from __future__ import annotations

from .base import Algorithm, make_rng
from .ga import GA, GASettings
from .indicators import hypervolume, hypervolume_2d, igd
from .minimize import default_scalarize, minimize
from .oblmopso import OBLMOPSO, OBLMOPSOSettings, Velocity
from .opposition import OppositionBounds, OppositionMode, opposite
from .pareto import (
    Archive,
    constraint_violation,
    crowding_distance,
    dominance_matrix,
    dominates,
    non_dominated_mask,
    non_dominated_sort,
)
from .problem import CountingProblem, FunctionProblem, Problem, validate_bounds
from .pso import PSO
from .pymoo_adapters import PymooAlgorithm, PymooCMAES, PymooGA, PymooNSGA2, to_pymoo_problem
from .result import HistoryEntry, Progress, Result, Status

__all__ = [
    "GA",
    "OBLMOPSO",
    "PSO",
    "Algorithm",
    "Archive",
    "CountingProblem",
    "FunctionProblem",
    "GASettings",
    "HistoryEntry",
    "OBLMOPSOSettings",
    "OppositionBounds",
    "OppositionMode",
    "Problem",
    "Progress",
    "PymooAlgorithm",
    "PymooCMAES",
    "PymooGA",
    "PymooNSGA2",
    "Result",
    "Status",
    "Velocity",
    "constraint_violation",
    "crowding_distance",
    "default_scalarize",
    "dominance_matrix",
    "dominates",
    "hypervolume",
    "hypervolume_2d",
    "igd",
    "make_rng",
    "minimize",
    "non_dominated_mask",
    "non_dominated_sort",
    "opposite",
    "to_pymoo_problem",
    "validate_bounds",
]
