"""Real-coded variation operators, vectorised over the population, bounded versions as in Deb's NSGA-II code.

- SBX, simulated binary crossover (Deb & Agrawal 1995), with the bound-aware spread factor of Deb & Beyer (2001).
- Polynomial mutation (Deb & Goyal 1996), bound-aware form (Deb 2001, also pymoo's ``PM`` and jMetal's).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._checks import distribution_index_problem

__all__ = ["polynomial_mutation", "sbx_crossover"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def _check_eta(eta: float) -> None:
    problem = distribution_index_problem("eta", eta)
    if problem is not None:
        raise ValueError(problem)


def sbx_crossover(
    P1: FloatArray,
    P2: FloatArray,
    xl: FloatArray,
    xu: FloatArray,
    rng: np.random.Generator,
    *,
    eta: float = 15.0,
    prob: float = 0.9,
    prob_var: float = 0.5,
) -> tuple[FloatArray, FloatArray]:
    """Two children per pair of parents ``(n, d)``; a pair crosses with ``prob``, each variable with ``prob_var``."""
    _check_eta(eta)
    n, d = P1.shape
    C1, C2 = P1.copy(), P2.copy()
    do = (rng.random((n, 1)) < prob) & (rng.random((n, d)) < prob_var) & (np.abs(P1 - P2) > 1e-14)
    y1 = np.minimum(P1, P2)
    y2 = np.maximum(P1, P2)
    span = np.where(do, y2 - y1, 1.0)
    u = rng.random((n, d))
    e1 = 1.0 / (eta + 1.0)

    def betaq(beta: FloatArray) -> FloatArray:
        alpha = 2.0 - beta ** (-(eta + 1.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(u <= 1.0 / alpha, (u * alpha) ** e1, (1.0 / (2.0 - u * alpha)) ** e1)

    c1 = 0.5 * (y1 + y2 - betaq(1.0 + 2.0 * (y1 - xl) / span) * span)
    c2 = 0.5 * (y1 + y2 + betaq(1.0 + 2.0 * (xu - y2) / span) * span)
    c1 = np.clip(c1, xl, xu)
    c2 = np.clip(c2, xl, xu)
    # Which child inherits which side is random, otherwise child 1 would always be the lower one.
    swap = rng.random((n, d)) < 0.5
    c1, c2 = np.where(swap, c2, c1), np.where(swap, c1, c2)
    C1 = np.where(do, c1, C1)
    C2 = np.where(do, c2, C2)
    return C1, C2


def polynomial_mutation(
    X: FloatArray,
    xl: FloatArray,
    xu: FloatArray,
    rng: np.random.Generator,
    *,
    eta: float = 20.0,
    prob_var: float | None = None,
    rows: BoolArray | None = None,
) -> FloatArray:
    """Mutate each variable with ``prob_var`` (default ``1 / n_var``), only in ``rows`` if given."""
    _check_eta(eta)
    n, d = X.shape
    pm = 1.0 / d if prob_var is None else prob_var
    do = rng.random((n, d)) < pm
    if rows is not None:
        do &= rows[:, None]
    span = xu - xl
    d1 = (X - xl) / span
    d2 = (xu - X) / span
    u = rng.random((n, d))
    mp = 1.0 / (eta + 1.0)
    lo = u < 0.5
    val_lo = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1) ** (eta + 1.0)
    val_hi = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2) ** (eta + 1.0)
    dq = np.where(lo, np.maximum(val_lo, 0.0) ** mp - 1.0, 1.0 - np.maximum(val_hi, 0.0) ** mp)
    return np.where(do, np.clip(X + dq * span, xl, xu), X)
