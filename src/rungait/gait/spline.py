"""Batched clamped quintic spline: the base motion's interpolant through the planning nodes.

The paper interpolates its key states with clamped cubic splines (eq. 6–10; docs/model.md lists their
corrections). The first versions of this project splined the base through its planning nodes the same way. A cubic's
jerk jumps at every knot, so the acceleration of the motion, the wrench it needs and its ZMP have a kink at every
node. A kink hides between samples: the estimate h²/8·|f″| from second differences does not see it (a review found
gaits whose 250 Hz verdict was kinder than the 1 kHz one, each at the last stance node before a take-off). The
quintic spline here is C⁴ inside each phase, so the motion's acceleration is C² there, and only C² at the nodes where
a phase starts (``breaks``: the contact changes there, and the CoM plan's own jerk jumps).

Every particle may have its own knot times: knots are (N, K), values (N, K, D). :meth:`ClampedQuinticSpline.fit` and
:meth:`ClampedQuinticSpline.evaluate` run compiled numba loops (one particle, or one sample, per iteration), tested
against ``scipy.interpolate.make_interp_spline(k=5)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["ClampedQuinticSpline"]


def _checked_inputs(knots: np.ndarray, values: np.ndarray, *ends: np.ndarray | float) -> tuple[np.ndarray, ...]:
    """Knots (N, K), values (N, K, D) and the end states broadcast to contiguous (N, D), or a ValueError naming
    the problem."""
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
    return (t, f) + tuple(np.ascontiguousarray(np.broadcast_to(np.asarray(e, dtype=float), (n_batch, d)))
                          for e in ends)


@njit(cache=True, nogil=True, error_model="numpy")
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


@dataclass(frozen=True, eq=False)
class ClampedQuinticSpline:
    """A batch of clamped quintic splines, C⁴ at every interior knot but the breaks: the base motion's interpolant (its
    acceleration is C², so the wrench the motion needs and the ZMP have no kinks at the knots; a cubic's jerk jumps
    there). Build with :meth:`fit`.

    Each piece over [t_i, t_{i+1}] (h = t_{i+1} − t_i, τ = t − t_i) is the quintic Hermite of the values f, rates v
    and accelerations a at its ends:

        p(τ) = f_i + v_i τ + a_i τ²/2 + c₃ τ³ + c₄ τ⁴ + c₅ τ⁵,
        c₃ = (10 Y − 4 V h + A h²/2)/h³,  c₄ = (−15 Y + 7 V h − A h²)/h⁴,  c₅ = (6 Y − 3 V h + A h²/2)/h⁵,
        Y = f_{i+1} − f_i − v_i h − a_i h²/2,  V = v_{i+1} − v_i − a_i h,  A = a_{i+1} − a_i.

    The interior (v_i, a_i) follow from continuity of p‴ and p⁗ at every interior knot (two equations per knot),
    with v and a given at both ends: a block-tridiagonal system of 2 × 2 blocks, solved by a block Thomas sweep
    (compiled: the matrix sweep once per particle, the right-hand sides once per dimension). The end conditions are
    scipy's ``make_interp_spline(t, f, k=5, bc_type=([(1, v₀), (2, a₀)], [(1, v_n), (2, a_n)]))``, the reference of
    the tests. At a break knot the spline is only C²: its two equations are p⁗ = 0 on either side (the jerk may
    jump), in place of the continuity of p‴ and p⁗: the quintic counterpart of a natural spline's end condition,
    chosen for what it measures (docs/model.md, *Splines*). Break flags on the first and last knot are ignored.

    Accuracy: the (v, a) form of the system is badly conditioned where one interval is far shorter than its
    neighbours: the accelerations are within ~1e-8 relative for adjacent spacing ratios up to 1e4, 2e-7 at 1e5
    and 5e-4 at 1e6 (the planner's nodes stay within ~1e2 of each other).

    Attributes:
        knots: (N, K) strictly increasing knot times [s]. values: (N, K, D). rates, accelerations: (N, K, D) the
        v_i and a_i. coefficients: (N, K − 1, D, 3) each piece's (c₃, c₄, c₅).
    """

    knots: np.ndarray
    values: np.ndarray
    rates: np.ndarray
    accelerations: np.ndarray
    coefficients: np.ndarray

    @classmethod
    def fit(cls, knots: np.ndarray, values: np.ndarray, start_slope: np.ndarray | float = 0.0,
            end_slope: np.ndarray | float = 0.0, start_acc: np.ndarray | float = 0.0,
            end_acc: np.ndarray | float = 0.0, breaks: np.ndarray | None = None) -> ClampedQuinticSpline:
        """Fit splines through ``values`` (N, K, D) at ``knots`` (N, K) with the given end rates and accelerations,
        (N, D) or scalars (default: at rest at both ends); ``breaks`` (K,) bool marks the interior knots where the
        spline is only C² (default: none)."""
        t, f, v0, vn, a0, an = _checked_inputs(knots, values, start_slope, end_slope, start_acc, end_acc)
        n_batch, k, d = f.shape
        if breaks is not None and (np.shape(breaks) != (k,) or np.asarray(breaks).dtype != np.bool_):
            raise ValueError(f"breaks: need a ({k},) bool array (one flag per knot), got {np.shape(breaks)} "
                             f"{np.asarray(breaks).dtype}")
        t, f = np.array(t, dtype=float, order="C"), np.array(f, dtype=float, order="C")  # owned: the caller may
        # change its arrays afterwards, and the rates and coefficients were solved for these
        v, a = np.empty((n_batch, k, d)), np.empty((n_batch, k, d))
        brk = np.zeros(k, dtype=np.bool_) if breaks is None else np.ascontiguousarray(breaks, dtype=np.bool_)
        _fit_quintic_rows(t, f, v0, vn, a0, an, brk, v, a)
        c = np.empty((n_batch, k - 1, d, 3))
        _quintic_coefficients(t, f, v, a, c)
        return cls(knots=t, values=f, rates=v, accelerations=a, coefficients=c)

    def evaluate(self, t: np.ndarray, interval: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, first and second derivative at ``t`` (T,) or (N, T): each (N, T, D).

        ``interval`` forces the piece used (to take one-sided limits at a knot); by default it is the piece holding
        each sample. Outside the knots the end quintics are extrapolated."""
        n, k, d = self.values.shape
        tt = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=float), (n, np.shape(t)[-1])))
        if interval is None:
            iv = np.zeros((0, 0), dtype=np.int64)
        else:
            iv = np.ascontiguousarray(np.broadcast_to(interval, tt.shape), dtype=np.int64)
            if iv.size and (iv.min() < 0 or iv.max() > k - 2):
                raise ValueError(f"interval indices must lie in [0, {k - 2}]; got {iv.min()} … {iv.max()}")
        y, dy, ddy = np.empty((3, n, tt.shape[1], d))
        _evaluate_quintic_rows(self.knots, self.values, self.rates, self.accelerations, self.coefficients, tt, iv, y,
                               dy, ddy)
        return y, dy, ddy


@njit(cache=True, nogil=True, error_model="numpy")
def _fit_quintic_rows(t, f, v0, vn, a0, an, brk, v, a):  # pragma: no cover - numba
    """Rates ``v`` and accelerations ``a`` (N, K, D) of the clamped quintic splines.

    At interior knot i (left piece hL, ΔL = f_i − f_{i−1}; right piece hR, ΔR = f_{i+1} − f_i), p‴ and p⁗ continuous:

        −24/hL² v_{i−1} − 3/hL a_{i−1} + 36(1/hR² − 1/hL²) v_i + 9(1/hL + 1/hR) a_i + 24/hR² v_{i+1} − 3/hR a_{i+1}
            = 60 (ΔR/hR³ − ΔL/hL³)
        −168/hL³ v_{i−1} − 24/hL² a_{i−1} − 192(1/hL³ + 1/hR³) v_i + 36(1/hL² − 1/hR²) a_i − 168/hR³ v_{i+1}
            + 24/hR² a_{i+1} = −360 (ΔL/hL⁴ + ΔR/hR⁴)

    in the unknowns x_i = (v_i, a_i h̄_i), h̄_i = (hL + hR)/2 (the acceleration scaled to a rate, for conditioning),
    i = 1 … K − 2; the known ends move to the right-hand side. Block Thomas: C'_i = (D_i − B_i C'_{i−1})⁻¹ C_i,
    r'_i = (D_i − B_i C'_{i−1})⁻¹ (r_i − B_i r'_{i−1}), then x_i = r'_i − C'_i x_{i+1} backwards. The matrix
    sweep depends on the knots only: it runs once per particle, and the right-hand sides once per dimension."""
    n_batch, k, d = f.shape
    cp = np.empty((k, 2, 2))  # C'_i, the same for every dimension (the matrix depends on the knots only)
    mi = np.empty((k, 4))  # (D_i − B_i C'_{i−1})⁻¹, row-major
    bm = np.empty((k, 4))  # B_i, row-major
    pw = np.empty((k, 4))  # 1/hL, 1/hR, 1/hL³, 1/hR³
    ce = np.empty(4)  # C_{K−2}, for the known end
    rp = np.empty((k, 2))
    for p in range(n_batch):
        for j in range(d):
            v[p, 0, j], a[p, 0, j] = v0[p, j], a0[p, j]
            v[p, k - 1, j], a[p, k - 1, j] = vn[p, j], an[p, j]
        if k == 2:
            continue
        sl1 = sr1 = 0.0
        for i in range(1, k - 1):  # the matrix sweep, once per particle
            hl = t[p, i] - t[p, i - 1]
            hr = t[p, i + 1] - t[p, i]
            il, ir = 1.0 / hl, 1.0 / hr
            il2, ir2 = il * il, ir * ir
            il3, ir3 = il2 * il, ir2 * ir
            sc = 0.5 * (hl + hr)  # a_i = x_i[1] / sc
            sl = 0.5 * (hl + (t[p, i - 1] - t[p, i - 2] if i >= 2 else hl))
            sr = 0.5 * (hr + (t[p, i + 2] - t[p, i + 1] if i + 2 <= k - 1 else hr))
            # block rows: equation 3 and 4; columns: (v, a·scale) of i−1, i, i+1
            b00, b01 = -24.0 * il2, -3.0 * il / sl
            b10, b11 = -168.0 * il3, -24.0 * il2 / sl
            d00, d01 = 36.0 * (ir2 - il2), 9.0 * (il + ir) / sc
            d10, d11 = -192.0 * (il3 + ir3), 36.0 * (il2 - ir2) / sc
            c00, c01 = 24.0 * ir2, -3.0 * ir / sr
            c10, c11 = -168.0 * ir3, 24.0 * ir2 / sr
            if brk[i]:  # C² only: p⁗ = 0 on both sides (row 0: the left piece's, row 1: the right piece's)
                b00, b01, d00, d01, c00, c01 = b10, b11, -192.0 * il3, 36.0 * il2 / sc, 0.0, 0.0
                b10, b11, d10, d11 = 0.0, 0.0, 192.0 * ir3, 36.0 * ir2 / sc
                c10, c11 = 168.0 * ir3, -24.0 * ir2 / sr
            if i == 1:
                sl1 = sl
                m00, m01, m10, m11 = d00, d01, d10, d11
            else:
                q = cp[i - 1]
                m00 = d00 - (b00 * q[0, 0] + b01 * q[1, 0])
                m01 = d01 - (b00 * q[0, 1] + b01 * q[1, 1])
                m10 = d10 - (b10 * q[0, 0] + b11 * q[1, 0])
                m11 = d11 - (b10 * q[0, 1] + b11 * q[1, 1])
            if i == k - 2:
                sr1 = sr
                ce[0], ce[1], ce[2], ce[3] = c00, c01, c10, c11
            det = m00 * m11 - m01 * m10
            i00, i01, i10, i11 = m11 / det, -m01 / det, -m10 / det, m00 / det
            cp[i, 0, 0] = i00 * c00 + i01 * c10
            cp[i, 0, 1] = i00 * c01 + i01 * c11
            cp[i, 1, 0] = i10 * c00 + i11 * c10
            cp[i, 1, 1] = i10 * c01 + i11 * c11
            mi[i, 0], mi[i, 1], mi[i, 2], mi[i, 3] = i00, i01, i10, i11
            bm[i, 0], bm[i, 1], bm[i, 2], bm[i, 3] = b00, b01, b10, b11
            pw[i, 0], pw[i, 1], pw[i, 2], pw[i, 3] = il, ir, il3, ir3
        for j in range(d):  # the right-hand sides and the back substitution, per dimension
            for i in range(1, k - 1):
                il, ir, il3, ir3 = pw[i, 0], pw[i, 1], pw[i, 2], pw[i, 3]
                b00, b01, b10, b11 = bm[i, 0], bm[i, 1], bm[i, 2], bm[i, 3]
                dl = f[p, i, j] - f[p, i - 1, j]
                dr = f[p, i + 1, j] - f[p, i, j]
                if brk[i]:
                    r0 = -360.0 * dl * il3 * il
                    r1 = 360.0 * dr * ir3 * ir
                else:
                    r0 = 60.0 * (dr * ir3 - dl * il3)
                    r1 = -360.0 * (dl * il3 * il + dr * ir3 * ir)
                if i == 1:  # the known start: (v_0, a_0) unscaled
                    r0 -= b00 * v[p, 0, j] + b01 * sl1 * a[p, 0, j]
                    r1 -= b10 * v[p, 0, j] + b11 * sl1 * a[p, 0, j]
                    s0, s1 = r0, r1
                else:
                    s0 = r0 - (b00 * rp[i - 1, 0] + b01 * rp[i - 1, 1])
                    s1 = r1 - (b10 * rp[i - 1, 0] + b11 * rp[i - 1, 1])
                if i == k - 2:  # the known end
                    s0 -= ce[0] * v[p, k - 1, j] + ce[1] * sr1 * a[p, k - 1, j]
                    s1 -= ce[2] * v[p, k - 1, j] + ce[3] * sr1 * a[p, k - 1, j]
                rp[i, 0] = mi[i, 0] * s0 + mi[i, 1] * s1
                rp[i, 1] = mi[i, 2] * s0 + mi[i, 3] * s1
            x0, x1 = rp[k - 2, 0], rp[k - 2, 1]
            for i in range(k - 2, 0, -1):
                if i < k - 2:
                    x0n, x1n = x0, x1
                    x0 = rp[i, 0] - (cp[i, 0, 0] * x0n + cp[i, 0, 1] * x1n)
                    x1 = rp[i, 1] - (cp[i, 1, 0] * x0n + cp[i, 1, 1] * x1n)
                sc = 0.5 * ((t[p, i] - t[p, i - 1]) + (t[p, i + 1] - t[p, i]))
                v[p, i, j] = x0
                a[p, i, j] = x1 / sc


@njit(cache=True, nogil=True, error_model="numpy")
def _quintic_coefficients(t, f, v, a, c):  # pragma: no cover - numba
    """``c`` (N, K − 1, D, 3): each piece's (c₃, c₄, c₅) from its ends' (f, v, a) (the class docstring)."""
    n_batch, k, d = f.shape
    for p in range(n_batch):
        for i in range(k - 1):
            h = t[p, i + 1] - t[p, i]
            ih = 1.0 / h
            ih2 = ih * ih
            ih3 = ih2 * ih
            for j in range(d):
                yy = f[p, i + 1, j] - f[p, i, j] - v[p, i, j] * h - 0.5 * a[p, i, j] * h * h
                vv = v[p, i + 1, j] - v[p, i, j] - a[p, i, j] * h
                aa = a[p, i + 1, j] - a[p, i, j]
                c[p, i, j, 0] = (10.0 * yy - 4.0 * vv * h + 0.5 * aa * h * h) * ih3
                c[p, i, j, 1] = (-15.0 * yy + 7.0 * vv * h - aa * h * h) * ih3 * ih
                c[p, i, j, 2] = (6.0 * yy - 3.0 * vv * h + 0.5 * aa * h * h) * ih3 * ih2


@njit(cache=True, nogil=True, error_model="numpy")
def _evaluate_quintic_rows(knots, values, rates, accs, coef, t, iv, y, dy, ddy):  # pragma: no cover - numba
    """Fill ``y``, ``dy``, ``ddy`` (N, T, D) at ``t`` (N, T); ``iv`` (N, T) forces the pieces unless it is empty."""
    n, n_t = t.shape
    d = values.shape[2]
    search = iv.size == 0
    for p in range(n):
        for s in range(n_t):
            ts = t[p, s]
            i = _interval(knots, p, ts) if search else iv[p, s]
            tau = ts - knots[p, i]
            for j in range(d):
                v0, a0 = rates[p, i, j], accs[p, i, j]
                c3, c4, c5 = coef[p, i, j, 0], coef[p, i, j, 1], coef[p, i, j, 2]
                y[p, s, j] = values[p, i, j] + tau * (v0 + tau * (0.5 * a0 + tau * (c3 + tau * (c4 + tau * c5))))
                dy[p, s, j] = v0 + tau * (a0 + tau * (3.0 * c3 + tau * (4.0 * c4 + tau * 5.0 * c5)))
                ddy[p, s, j] = a0 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5))
