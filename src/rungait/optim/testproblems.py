"""Batched benchmark problems: ZDT1-3 (Zitzler, Deb & Thiele 2000), DTLZ2 (Deb et al. 2002), sphere, Ackley,
Rastrigin, and a constrained sphere. Definitions match pymoo's, so fronts and indicators are comparable.

``pareto_front(n)`` returns ``n`` (roughly) points of the true front, for IGD and for HV normalisation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .pareto import constraint_violation, non_dominated_mask
from .problem import Problem

__all__ = [
    "DTLZ2",
    "ZDT1",
    "ZDT2",
    "ZDT3",
    "Ackley",
    "ConstrainedSphere",
    "Rastrigin",
    "Sphere",
]

FloatArray = NDArray[np.float64]


class _ZDT(Problem):
    def __init__(self, n_var: int = 30) -> None:
        super().__init__(np.zeros(n_var), np.ones(n_var), n_obj=2, name=type(self).__name__)

    def _g(self, X: FloatArray) -> FloatArray:
        return 1.0 + 9.0 * X[:, 1:].sum(axis=1) / (self.n_var - 1)

    def _f2(self, f1: FloatArray, g: FloatArray) -> FloatArray:
        raise NotImplementedError

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        f1 = X[:, 0]
        g = self._g(X)
        return np.column_stack([f1, self._f2(f1, g)]), np.zeros((X.shape[0], 0))

    def pareto_front(self, n: int = 1000) -> FloatArray:
        f1 = np.linspace(0.0, 1.0, n)
        return np.column_stack([f1, self._f2(f1, np.ones(n))])


class ZDT1(_ZDT):
    """ZDT1: convex front ``f2 = 1 - sqrt(f1)``; x in [0, 1]^n_var."""

    def _f2(self, f1: FloatArray, g: FloatArray) -> FloatArray:
        return g * (1.0 - np.sqrt(f1 / g))


class ZDT2(_ZDT):
    """ZDT2: concave front ``f2 = 1 - f1^2``; x in [0, 1]^n_var."""

    def _f2(self, f1: FloatArray, g: FloatArray) -> FloatArray:
        return g * (1.0 - (f1 / g) ** 2)


class ZDT3(_ZDT):
    """ZDT3: disconnected front ``f2 = 1 - sqrt(f1) - f1 sin(10 pi f1)`` (non-dominated part); x in [0, 1]^n_var."""

    def _f2(self, f1: FloatArray, g: FloatArray) -> FloatArray:
        return g * (1.0 - np.sqrt(f1 / g) - f1 / g * np.sin(10.0 * np.pi * f1))

    def pareto_front(self, n: int = 1000) -> FloatArray:
        # The non-dominated part of the curve is a union of five pieces: sample densely, then filter.
        f1 = np.linspace(0.0, 1.0, 20 * n)
        F = np.column_stack([f1, self._f2(f1, np.ones_like(f1))])
        F = F[non_dominated_mask(F, np.zeros(len(F)))] if len(F) <= 4000 else _nd_2d(F)
        step = max(1, len(F) // n)
        return F[::step]


def _nd_2d(F: FloatArray) -> FloatArray:
    """Non-dominated rows of a 2-objective set in O(N log N) (sorted sweep)."""
    order = np.lexsort((F[:, 1], F[:, 0]))
    Fs = F[order]
    best = np.minimum.accumulate(Fs[:, 1])
    keep = np.ones(len(Fs), dtype=bool)
    keep[1:] = Fs[1:, 1] < best[:-1]
    return Fs[keep]


class DTLZ2(Problem):
    """DTLZ2: spherical front ``sum(f^2) = 1``, f >= 0; ``n_var = n_obj + k - 1`` variables in [0, 1]."""

    def __init__(self, n_obj: int = 3, k: int = 10) -> None:
        n_var = n_obj + k - 1
        super().__init__(np.zeros(n_var), np.ones(n_var), n_obj=n_obj, name="DTLZ2")

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        m = self.n_obj
        g = np.sum((X[:, m - 1 :] - 0.5) ** 2, axis=1)
        theta = X[:, : m - 1] * (np.pi / 2)
        N = X.shape[0]
        F = np.empty((N, m))
        for i in range(m - 1, -1, -1):
            # f_i = (1+g) * prod_{j < m-1-i} cos(theta_j) * sin(theta_{m-1-i}) (the last f has no sine)
            k = m - 1 - i
            c = np.prod(np.cos(theta[:, :k]), axis=1) if k > 0 else np.ones(N)
            s = np.sin(theta[:, k]) if k < m - 1 else np.ones(N)
            F[:, i] = (1 + g) * c * s
        return F, np.zeros((N, 0))

    def pareto_front(self, n: int = 1000) -> FloatArray:
        # Points on the positive orthant of the unit sphere from a simplex lattice (Das & Dennis), normalised.
        m = self.n_obj
        p = 1
        while _n_lattice(m, p + 1) <= n:
            p += 1
        W = _simplex_lattice(m, p)
        return W / np.linalg.norm(W, axis=1, keepdims=True)


def _n_lattice(m: int, p: int) -> int:
    from math import comb

    return comb(p + m - 1, m - 1)


def _simplex_lattice(m: int, p: int) -> FloatArray:
    rows: list[list[int]] = []

    def rec(prefix: list[int], left: int, dims: int) -> None:
        if dims == 1:
            rows.append(prefix + [left])
            return
        for i in range(left + 1):
            rec(prefix + [i], left - i, dims - 1)

    rec([], p, m)
    return np.asarray(rows, dtype=float) / p


class Sphere(Problem):
    """Sphere ``sum(x^2)``, minimum 0 at the origin; x in [-100, 100]^D."""

    def __init__(self, n_var: int = 10, bound: float = 100.0) -> None:
        super().__init__(np.full(n_var, -bound), np.full(n_var, bound), name="Sphere")

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.sum(X**2, axis=1)[:, None], np.zeros((X.shape[0], 0))


class Ackley(Problem):
    """Ackley (a=20, b=0.2, c=2 pi), minimum 0 at the origin; x in [-32.768, 32.768]^D."""

    def __init__(self, n_var: int = 10, bound: float = 32.768) -> None:
        super().__init__(np.full(n_var, -bound), np.full(n_var, bound), name="Ackley")

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = X.shape[1]
        a = -20.0 * np.exp(-0.2 * np.sqrt(np.sum(X**2, axis=1) / d))
        b = -np.exp(np.sum(np.cos(2 * np.pi * X), axis=1) / d)
        return (a + b + 20.0 + np.e)[:, None], np.zeros((X.shape[0], 0))


class Rastrigin(Problem):
    """Rastrigin ``10 D + sum(x^2 - 10 cos(2 pi x))``, minimum 0 at the origin; x in [-5.12, 5.12]^D."""

    def __init__(self, n_var: int = 10, bound: float = 5.12) -> None:
        super().__init__(np.full(n_var, -bound), np.full(n_var, bound), name="Rastrigin")

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        f = 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2 * np.pi * X), axis=1)
        return f[:, None], np.zeros((X.shape[0], 0))


class ConstrainedSphere(Problem):
    """Sphere subject to ``sum(x) >= 1`` (G = 1 - sum(x) <= 0); optimum x = 1/D, f = 1/D; x in [-5, 5]^D.

    The unconstrained optimum (the origin) is infeasible, so an optimiser that ignores G ends at f = 0 instead.
    """

    def __init__(self, n_var: int = 5) -> None:
        super().__init__(np.full(n_var, -5.0), np.full(n_var, 5.0), n_obj=1, n_constr=1, name="ConstrainedSphere")

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.sum(X**2, axis=1)[:, None], (1.0 - X.sum(axis=1))[:, None]

    def optimum(self) -> float:
        return 1.0 / self.n_var

    def violation(self, X: FloatArray) -> FloatArray:
        F, G = self.evaluate(X)
        return constraint_violation(F, G)
