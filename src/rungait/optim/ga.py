"""GA: a real-coded, elitist genetic algorithm on the same ask/tell API (the paper's comparison baseline).

Generation: binary tournament selection -> SBX crossover -> polynomial mutation -> (mu + lambda) survival.
Fitness order is Deb's feasibility rules for one objective, and (front, crowding) under constraint domination for
several (then it is NSGA-II without duplicate elimination). Defaults follow Deb's NSGA-II code and pymoo's GA:
population 100, offspring 100, SBX eta_c = 15 with probability 0.9 per pair and 0.5 per variable, polynomial
mutation eta_m = 20 with probability 1 / n_var per variable. The start population is uniform in the box.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._checks import distribution_index_problem, int_problem, probability_problem
from .base import Algorithm
from .operators import polynomial_mutation, sbx_crossover
from .pareto import non_dominated_mask, rank_crowding_order

__all__ = ["GA", "GASettings"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class GASettings:
    """Settings of :class:`GA`.

    Attributes:
        pop_size: population size (mu).
        n_offspring: children per generation (lambda); rounded up to an even number.
        eta_c, prob_c, prob_c_var: SBX distribution index, probability per pair and per variable.
        eta_m: polynomial-mutation distribution index.
        prob_m: per-variable mutation probability (``None``: 1 / n_var).
    """

    pop_size: int = 100
    n_offspring: int = 100
    eta_c: float = 15.0
    prob_c: float = 0.9
    prob_c_var: float = 0.5
    eta_m: float = 20.0
    prob_m: float | None = None

    def __post_init__(self) -> None:
        checks = [
            int_problem("pop_size", self.pop_size, 2),
            int_problem("n_offspring", self.n_offspring, 1),
            distribution_index_problem("eta_c", self.eta_c),
            probability_problem("prob_c", self.prob_c),
            probability_problem("prob_c_var", self.prob_c_var),
            distribution_index_problem("eta_m", self.eta_m),
            None if self.prob_m is None else probability_problem("prob_m", self.prob_m),
        ]
        problems = [c for c in checks if c is not None]
        if problems:
            raise ValueError("invalid GA settings: " + "; ".join(problems))


class GA(Algorithm):
    """Real-coded GA with SBX, polynomial mutation and binary tournament; see the module docstring."""

    name = "GA"

    def __init__(self, settings: GASettings | None = None, **overrides: Any) -> None:
        super().__init__()
        base = settings if settings is not None else GASettings()
        self.settings = dataclasses.replace(base, **overrides) if overrides else base

    def settings_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self.settings)

    def _setup(self) -> None:
        p = self.problem
        assert p is not None
        self.pop_X = np.zeros((0, p.n_var))
        self.pop_F = np.zeros((0, p.n_obj))
        self.pop_G = np.zeros((0, p.n_constr))
        self.pop_cv = np.zeros(0)
        self._pos = np.zeros(0, dtype=np.intp)

    def _ask(self) -> FloatArray:
        p = self.problem
        assert p is not None
        s = self.settings
        need = s.pop_size - self.pop_X.shape[0]
        if need > 0:
            return p.xl + self.rng.random((need, p.n_var)) * (p.xu - p.xl)
        n_pairs = (s.n_offspring + 1) // 2
        # Binary tournament: the smaller position in the fitness order wins.
        cand = self.rng.integers(0, s.pop_size, size=(2 * n_pairs, 2))
        a, b = cand[:, 0], cand[:, 1]
        parents = np.where(self._pos[a] <= self._pos[b], a, b)
        P1 = self.pop_X[parents[:n_pairs]]
        P2 = self.pop_X[parents[n_pairs:]]
        C1, C2 = sbx_crossover(P1, P2, p.xl, p.xu, self.rng, eta=s.eta_c, prob=s.prob_c, prob_var=s.prob_c_var)
        C = np.concatenate([C1, C2])[: s.n_offspring]
        return polynomial_mutation(C, p.xl, p.xu, self.rng, eta=s.eta_m, prob_var=s.prob_m)

    def _tell(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        s = self.settings
        filling = self.pop_X.shape[0] < s.pop_size
        self.pop_X = np.concatenate([self.pop_X, X])
        self.pop_F = np.concatenate([self.pop_F, F])
        self.pop_G = np.concatenate([self.pop_G, G])
        self.pop_cv = np.concatenate([self.pop_cv, cv])
        if filling and self.pop_X.shape[0] < s.pop_size:
            return
        order, _, _ = rank_crowding_order(self.pop_F, self.pop_cv)
        keep = order[: s.pop_size]
        self.pop_X, self.pop_F = self.pop_X[keep], self.pop_F[keep]
        self.pop_G, self.pop_cv = self.pop_G[keep], self.pop_cv[keep]
        # After truncation the population is stored best first, so its fitness position is its index.
        self._pos = np.arange(s.pop_size, dtype=np.intp)
        if not filling:
            self.n_iter += 1

    def result_set(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        finite = np.isfinite(self.pop_cv)
        nd = np.zeros(len(self.pop_cv), dtype=bool)
        nd[finite] = non_dominated_mask(self.pop_F[finite], self.pop_cv[finite])
        return self.pop_X[nd].copy(), self.pop_F[nd].copy(), self.pop_G[nd].copy()
