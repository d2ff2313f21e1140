"""rungait.optim: general-purpose (multi-objective) optimisers with ask/tell, exact NFC accounting and seeds.

It knows nothing about robots: any :class:`Problem` with box bounds and a batched ``evaluate`` works. pymoo is an
optional extra used only by :mod:`rungait.optim.pymoo_adapters`. See ``docs/optim.md``.
"""

from __future__ import annotations

from .base import Algorithm, make_rng
from .ga import GA, GASettings
from .indicators import hypervolume, hypervolume_2d, igd
from .minimize import as_problem, default_scalarize, minimize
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
from .pymoo_adapters import (
    PymooAlgorithm,
    PymooCMAES,
    PymooGA,
    PymooMOEAD,
    PymooNSGA2,
    PymooNSGA3,
    PymooProblem,
    from_pymoo,
    reference_directions,
    to_pymoo_problem,
)
from .registry import ALGORITHMS, AlgorithmSpec, build_algorithm, get_algorithm
from .result import HistoryEntry, LeastInfeasible, Progress, Result, Status

__all__ = [
    "ALGORITHMS",
    "AlgorithmSpec",
    "build_algorithm",
    "get_algorithm",
    "GA",
    "OBLMOPSO",
    "PSO",
    "Algorithm",
    "Archive",
    "CountingProblem",
    "FunctionProblem",
    "GASettings",
    "HistoryEntry",
    "LeastInfeasible",
    "OBLMOPSOSettings",
    "OppositionBounds",
    "OppositionMode",
    "Problem",
    "Progress",
    "PymooAlgorithm",
    "PymooCMAES",
    "PymooGA",
    "PymooMOEAD",
    "PymooNSGA2",
    "PymooNSGA3",
    "PymooProblem",
    "Result",
    "Status",
    "Velocity",
    "constraint_violation",
    "crowding_distance",
    "as_problem",
    "default_scalarize",
    "dominance_matrix",
    "dominates",
    "from_pymoo",
    "hypervolume",
    "hypervolume_2d",
    "igd",
    "make_rng",
    "minimize",
    "non_dominated_mask",
    "non_dominated_sort",
    "opposite",
    "reference_directions",
    "to_pymoo_problem",
    "validate_bounds",
]
