"""Quality indicators for minimisation fronts: exact hypervolume (2 and 3 objectives) and IGD.

These are self-contained so that tests and users do not need pymoo; the tests cross-check them against pymoo's
``HV`` and ``IGD``. Points that do not strictly dominate the reference point contribute nothing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["hypervolume", "hypervolume_2d", "igd"]

FloatArray = NDArray[np.float64]


def hypervolume_2d(F: ArrayLike, ref: ArrayLike) -> float:
    """Exact area dominated by ``F (N, 2)`` and bounded by ``ref (2,)``."""
    P = np.asarray(F, dtype=float).reshape(-1, 2)
    r = np.asarray(ref, dtype=float)
    P = P[np.all(P < r, axis=1)]
    if len(P) == 0:
        return 0.0
    P = P[np.lexsort((P[:, 1], P[:, 0]))]
    # Sweep in f1; keep only the staircase (each step lowers f2).
    best = np.minimum.accumulate(P[:, 1])
    keep = np.ones(len(P), dtype=bool)
    keep[1:] = P[1:, 1] < best[:-1]
    P = P[keep]
    widths = np.diff(np.append(P[:, 0], r[0]))
    return float(np.sum(widths * (r[1] - P[:, 1])))


def hypervolume(F: ArrayLike, ref: ArrayLike) -> float:
    """Exact hypervolume for 2 or 3 objectives (3: slices along f3, each an exact 2-D area)."""
    P = np.asarray(F, dtype=float)
    r = np.asarray(ref, dtype=float)
    if P.ndim != 2 or P.shape[1] != r.shape[0]:
        raise ValueError(f"F must be (N, {r.shape[0]}), got {P.shape}")
    m = r.shape[0]
    if m == 2:
        return hypervolume_2d(P, r)
    if m != 3:
        raise ValueError(f"exact hypervolume is implemented for 2 or 3 objectives, got {m}; use pymoo's HV")
    P = P[np.all(P < r, axis=1)]
    if len(P) == 0:
        return 0.0
    P = P[np.argsort(P[:, 2], kind="stable")]
    z = np.append(P[:, 2], r[2])
    total = 0.0
    for i in range(len(P)):
        depth = z[i + 1] - z[i]
        if depth > 0:
            total += depth * hypervolume_2d(P[: i + 1, :2], r[:2])
    return float(total)


def igd(F: ArrayLike, front: ArrayLike) -> float:
    """Inverted generational distance: mean over ``front`` points of the Euclidean distance to the nearest ``F``."""
    A = np.asarray(F, dtype=float)
    Z = np.asarray(front, dtype=float)
    if len(A) == 0:
        return float("inf")
    d = np.sqrt(((Z[:, None, :] - A[None, :, :]) ** 2).sum(axis=2))
    return float(d.min(axis=1).mean())
