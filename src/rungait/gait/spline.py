"""Batched clamped cubic spline (the paper's eq. 6–10, corrected).

For knots t_0 < … < t_n with values f_i and end slopes m_0, m_n, the second derivatives M_i solve

    2 M_0 + M_1                       = d_0 = 6/h_0 · ((f_1 − f_0)/h_0 − m_0)
    μ_i M_{i−1} + 2 M_i + λ_i M_{i+1} = d_i = 6/(h_{i−1} + h_i) · ((f_{i+1} − f_i)/h_i − (f_i − f_{i−1})/h_{i−1})
    M_{n−1} + 2 M_n                   = d_n = 6/h_{n−1} · (m_n − (f_n − f_{n−1})/h_{n−1})

with h_i = t_{i+1} − t_i, μ_i = h_{i−1}/(h_{i−1} + h_i), λ_i = h_i/(h_{i−1} + h_i), for i = 1 … n−1. The paper's
eq. 9 swaps μ and λ, its eq. 10 runs the interior index over 0 … n−1, and its eq. 6 writes (t − t_{i+1})³ where
(t − t_i)³ is meant; see docs/model.md.

Every particle may have its own knot times: knots are (N, K), values (N, K, D). The tridiagonal systems are solved
by a Thomas sweep. :meth:`ClampedCubicSpline.fit` and :meth:`ClampedCubicSpline.evaluate` run compiled numba loops
(one particle, or one sample, per iteration; no temporaries), tested against ``scipy.interpolate.CubicSpline``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["ClampedCubicSpline"]


@dataclass(frozen=True, eq=False)
class ClampedCubicSpline:
    """A batch of clamped cubic splines. Build with :meth:`fit`.

    Attributes:
        knots: (N, K) strictly increasing knot times.
        values: (N, K, D) knot values.
        second_derivatives: (N, K, D) the M_i of eq. 6.
    """

    knots: np.ndarray
    values: np.ndarray
    second_derivatives: np.ndarray

    @classmethod
    def fit(
        cls,
        knots: np.ndarray,
        values: np.ndarray,
        start_slope: np.ndarray | float = 0.0,
        end_slope: np.ndarray | float = 0.0,
    ) -> ClampedCubicSpline:
        """Fit splines through ``values`` at ``knots`` with the given end slopes, (N, D) or scalars."""
        t, f, m0, mn = _checked_inputs(knots, values, start_slope, end_slope)
        m0, mn = np.ascontiguousarray(m0), np.ascontiguousarray(mn)
        n_batch, k, d = f.shape
        t, f = np.ascontiguousarray(t), np.ascontiguousarray(f)
        m = np.empty((n_batch, k, d))
        _fit_rows(t, f, m0, mn, m)
        return cls(knots=t, values=f, second_derivatives=m)

    @property
    def shape(self) -> tuple[int, int, int]:
        """(N, K, D)."""
        n, k, d = self.values.shape
        return n, k, d

    def interval(self, t: np.ndarray) -> np.ndarray:
        """Index i of the knot interval [t_i, t_{i+1}] holding each sample; ``t`` is (T,) or (N, T)."""
        tt = np.broadcast_to(np.asarray(t, dtype=float), (self.knots.shape[0], np.shape(t)[-1]))
        idx = (tt[:, :, None] >= self.knots[:, None, 1:-1]).sum(axis=-1)
        return idx

    def evaluate(
        self, t: np.ndarray, interval: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, first and second derivative at ``t`` (T,) or (N, T): each (N, T, D).

        ``interval`` forces the cubic piece used (to take one-sided limits at a knot); by default it is the piece
        holding each sample. Outside the knots the end cubics are extrapolated.
        """
        n, k, d = self.values.shape
        tt = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=float), (n, np.shape(t)[-1])))
        if interval is None:
            iv = np.zeros((0, 0), dtype=np.int64)  # empty: search the interval of each sample
        else:
            iv = np.ascontiguousarray(np.broadcast_to(interval, tt.shape), dtype=np.int64)
            if iv.size and (iv.min() < 0 or iv.max() > k - 2):
                raise ValueError(f"interval indices must lie in [0, {k - 2}]; got {iv.min()} … {iv.max()}")
        y, dy, ddy = np.empty((3, n, tt.shape[1], d))
        _evaluate_rows(np.ascontiguousarray(self.knots, dtype=float), np.ascontiguousarray(self.values, dtype=float),
                       np.ascontiguousarray(self.second_derivatives, dtype=float), tt, iv, y, dy, ddy)
        return y, dy, ddy


def _checked_inputs(
    knots: np.ndarray, values: np.ndarray, start_slope: np.ndarray | float, end_slope: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Knots (N, K), values (N, K, D) and end slopes broadcast to (N, D), or a ValueError naming the problem."""
    t = np.asarray(knots, dtype=float)
    f = np.asarray(values, dtype=float)
    if t.ndim != 2 or f.ndim != 3 or f.shape[:2] != t.shape:
        raise ValueError(f"need knots (N, K) and values (N, K, D); got {t.shape} and {f.shape}")
    n_batch, k, d = f.shape
    if k < 2:
        raise ValueError("a spline needs at least two knots")
    h = np.diff(t, axis=1)
    if not np.all(h > 0):
        bad = np.argwhere(~(h > 0))[0]
        raise ValueError(f"knot times must increase strictly: particle {bad[0]}, knots {bad[1]} and {bad[1] + 1}")
    m0 = np.broadcast_to(np.asarray(start_slope, dtype=float), (n_batch, d))
    mn = np.broadcast_to(np.asarray(end_slope, dtype=float), (n_batch, d))
    return t, f, m0, mn


@njit(cache=True, error_model="numpy")
def _fit_rows(t, f, m0, mn, m):  # pragma: no cover - numba
    """Second derivatives ``m`` (N, K, D) of the clamped splines, one particle and one dimension at a time."""
    n_batch, k, d = f.shape
    cp = np.empty(k)
    dp = np.empty(k)
    for p in range(n_batch):
        for j in range(d):
            # row 0: 2 M_0 + M_1 = rhs_0
            h0 = t[p, 1] - t[p, 0]
            s_prev = (f[p, 1, j] - f[p, 0, j]) / h0
            cp[0] = 1.0 / 2.0
            dp[0] = 6.0 / h0 * (s_prev - m0[p, j]) / 2.0
            h_prev = h0
            for i in range(1, k - 1):
                h_i = t[p, i + 1] - t[p, i]
                s_i = (f[p, i + 1, j] - f[p, i, j]) / h_i
                hsum = h_prev + h_i
                a_i = h_prev / hsum
                c_i = h_i / hsum
                rhs = 6.0 / hsum * (s_i - s_prev)
                denom = 2.0 - a_i * cp[i - 1]
                cp[i] = c_i / denom
                dp[i] = (rhs - a_i * dp[i - 1]) / denom
                h_prev, s_prev = h_i, s_i
            # last row: M_{n-1} + 2 M_n = rhs_n (sub-diagonal 1, no super-diagonal)
            rhs = 6.0 / h_prev * (mn[p, j] - s_prev)
            denom = 2.0 - 1.0 * cp[k - 2]
            dp[k - 1] = (rhs - 1.0 * dp[k - 2]) / denom
            m[p, k - 1, j] = dp[k - 1]
            for i in range(k - 2, -1, -1):
                m[p, i, j] = dp[i] - cp[i] * m[p, i + 1, j]


@njit(cache=True, error_model="numpy")
def _interval(knots, p, t):  # pragma: no cover - numba
    """Number of interior knots of particle ``p`` at or before ``t``: the piece holding ``t`` (0 for NaN)."""
    lo, hi = 1, knots.shape[1] - 1  # count the knots[p, 1:-1] <= t by bisection (they increase strictly)
    while lo < hi:
        mid = (lo + hi) // 2
        if knots[p, mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    return lo - 1


@njit(cache=True, error_model="numpy")
def _piece(t0, t1, f0, f1, m0, m1, t):  # pragma: no cover - numba
    """Value, slope and curvature at ``t`` of the cubic piece over [t0, t1] (the expressions of the reference)."""
    return _piece_cubed(t0, t1, f0, f1, m0, m1, t, (t1 - t) ** 3.0, (t - t0) ** 3.0)


@njit(cache=True, error_model="numpy")
def _piece_cubed(t0, t1, f0, f1, m0, m1, t, u3, v3):  # pragma: no cover - numba
    """:func:`_piece` given u³ = (t1 − t)³ and v³ = (t − t0)³, which a caller may take from numpy's ``**`` for
    the reference's exact bits."""
    h = t1 - t0
    u = t1 - t
    v = t - t0
    y = (m0 * u3 + m1 * v3) / (6 * h) + (f0 - m0 * (h * h) / 6) * u / h + (f1 - m1 * (h * h) / 6) * v / h
    dy = (-m0 * (u * u) + m1 * (v * v)) / (2 * h) + (f1 - f0) / h - (m1 - m0) * h / 6
    ddy = (m0 * u + m1 * v) / h
    return y, dy, ddy


@njit(cache=True, error_model="numpy")
def _evaluate_rows(knots, values, m, t, iv, y, dy, ddy):  # pragma: no cover - numba
    """Fill ``y``, ``dy``, ``ddy`` (N, T, D) at ``t`` (N, T); ``iv`` (N, T) forces the pieces unless it is empty."""
    n, n_t = t.shape
    d = values.shape[2]
    search = iv.size == 0
    for p in range(n):
        for s in range(n_t):
            ts = t[p, s]
            i = _interval(knots, p, ts) if search else iv[p, s]
            t0, t1 = knots[p, i], knots[p, i + 1]
            for j in range(d):
                y[p, s, j], dy[p, s, j], ddy[p, s, j] = _piece(
                    t0, t1, values[p, i, j], values[p, i + 1, j], m[p, i, j], m[p, i + 1, j], ts)
