"""Opposition-based learning (Tizhoosh 2005; Rahnamayan, Tizhoosh & Salama 2008, ODE).

The opposite of ``x`` in the box ``[a, b]`` is ``a + b - x`` (paper eq. 6-7). With ``static`` bounds the box is the
problem's ``[xl, xu]``, as in the paper's Algorithm 1 (line 17). With ``dynamic`` bounds it is the current
population's per-variable min/max, as in Rahnamayan's ODE generation jumping, which keeps the opposite inside the
region the swarm already occupies, so that a converged swarm is not thrown back to the far side of the box.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from .pareto import rank_crowding_order

__all__ = [
    "OppositionBounds",
    "OppositionMode",
    "opposite",
    "opposition_box",
    "worst_indices",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


class OppositionBounds(StrEnum):
    """Which box the opposite point is reflected in."""

    STATIC = "static"
    DYNAMIC = "dynamic"


class OppositionMode(StrEnum):
    """What happens to the opposite points once evaluated.

    ``REPLACE``: each of the N_op worst particles jumps to its opposite (the paper).
    ``SELECT``: the best N of P U OP survive (rank, then crowding), as in ODE; an opposite takes over the slot of a
    particle it beats, and a bad opposite is discarded.
    """

    REPLACE = "replace"
    SELECT = "select"


def opposite(X: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """Opposite points ``lo + hi - X``, clipped to ``[lo, hi]`` against round-off; an involution for X in the box."""
    return np.clip(lo + hi - X, lo, hi)


def opposition_box(
    X: FloatArray, xl: FloatArray, xu: FloatArray, bounds: OppositionBounds
) -> tuple[FloatArray, FloatArray]:
    """The box ``(lo, hi)`` the opposite is taken in: the problem bounds, or the population's min/max."""
    if bounds is OppositionBounds.STATIC:
        return xl, xu
    return X.min(axis=0), X.max(axis=0)


def worst_indices(F: FloatArray, cv: FloatArray, n_op: int) -> IntArray:
    """Indices of the ``n_op`` worst rows.

    "Worst" for several objectives: the last non-domination front (constraint domination) first and, within a
    front, the smallest crowding distance first (the most redundant point). For one objective it is the feasibility
    order: infeasible rows by decreasing violation, then feasible rows by decreasing ``F``.
    """
    order, _, _ = rank_crowding_order(F, cv)
    return order[::-1][:n_op].astype(np.intp)
