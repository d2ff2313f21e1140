"""Compiled gait generation: the work of :func:`~rungait.gait.generate_gaits` in numba loops over samples.

The numpy pipeline (kept in :mod:`rungait.gait.generator` as the ``_reference_…`` functions) builds dozens of
(N, T, 2, 3[, 3]) temporaries per call: rotation stacks, broadcast foot rotations, ``np.where`` chains over every
swing, einsum transforms; at batch 40 that cost several times the dynamics. Here the arithmetic runs in scalar
loops that allocate nothing, and the outputs are written once.

The results are meant to be the reference's bits, not just close: near an unreachable target the joint rates are
cond(J)-amplified (|q̈| up to ~1e13 rad/s²), so a one-ulp change of a leg target would move q̈ by far more than
1e-12. Therefore

* every expression is the reference's, in its order, without ``fastmath``: einsum sums start from 0 and run
  j = 0, 1, 2 where numpy's strided einsum loop does, and (j = 0 + j = 2) + j = 1 where its contiguous SIMD loop
  does; 3×3 ``matmul`` is the fused multiply-add chain numpy's BLAS uses; ``np.cross`` in its component order;
* the functions numpy evaluates with its own SIMD (SVML) code and which differ from the C library in the last
  ulp — ``**`` (``pow``), ``arccos``, ``arcsin``, ``arctan2`` — are still evaluated by numpy, on whole arrays,
  between the compiled passes (sin, cos, sqrt and hypot agree bit for bit and stay inside the kernels);
* the leg IK + rates are the compiled kernel of :mod:`rungait.gait._kernels` that the reference also calls.

Passes: soles and spline bases (where the ``**3`` operands are known) → numpy ``**3`` → swing bases → numpy
``**3`` → CoM fixed point at the K knots (five short passes around numpy's inverse trigonometry per iteration) →
Thomas sweep → the per-sample kernel (base spline, base rotation and quaternion, both soles, relative targets and
twists in the base frame, leg IK + rates). Samples are independent, so the chunked parallel loop gives the same
bits for any thread count.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba import njit, prange
from numba.core import types
from numba.extending import intrinsic

from ._kernels import _leg_sample_io
from .spline import _fit_rows, _interval, _piece_cubed

__all__ = ["PARALLEL_MIN_SAMPLES", "plan_base", "sample_gaits"]

#: below this many samples per thread the serial loop is used: waking the thread pool costs more than it saves
PARALLEL_MIN_SAMPLES = 1024
#: below this many knots per thread the per-knot passes of :func:`plan_base` run on one thread
_COM_MIN_KNOTS = 128


@intrinsic
def _fma(typingctx, a, b, c):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """a·b + c rounded once (llvm.fma): numpy's 3×3 matmul accumulates this way."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        dbl = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [dbl], ir.FunctionType(dbl, [dbl, dbl, dbl]))
        return builder.call(fn, args)

    return sig, codegen


@njit(cache=True, error_model="numpy")
def _mm(a, b, out):  # pragma: no cover - numba
    """out = a @ b for 3×3 matrices, as numpy's matmul rounds it."""
    for i in range(3):
        for k in range(3):
            out[i, k] = _fma(a[i, 2], b[2, k], _fma(a[i, 1], b[1, k], a[i, 0] * b[0, k]))  # type: ignore[call-arg]


@njit(cache=True, error_model="numpy")
def _dot_seq(p0, p1, p2, q0, q1, q2):  # pragma: no cover - numba
    """Σ p_j q_j as numpy's strided einsum loop sums it."""
    return ((0.0 + p0 * q0) + p1 * q1) + p2 * q2


@njit(cache=True, error_model="numpy")
def _dot_simd(p0, p1, p2, q0, q1, q2):  # pragma: no cover - numba
    """Σ p_j q_j as numpy's contiguous einsum loop sums three terms (lanes 0 + 2, then 1 + the zero lane)."""
    return ((p0 * q0 + p2 * q2) + (p1 * q1 + 0.0)) + 0.0


@njit(cache=True, error_model="numpy")
def _rot(axis, c, s, out):  # pragma: no cover - numba
    """rot_x (axis 0), rot_y (1) or rot_z (2) from the cosine and sine, as :mod:`rungait.gait.ik` stacks them."""
    for i in range(3):
        for k in range(3):
            out[i, k] = 0.0
    if axis == 0:
        out[0, 0], out[1, 1], out[1, 2], out[2, 1], out[2, 2] = 1.0, c, -s, s, c
    elif axis == 1:
        out[0, 0], out[0, 2], out[1, 1], out[2, 0], out[2, 2] = c, s, 1.0, -s, c
    else:
        out[0, 0], out[0, 1], out[1, 0], out[1, 1], out[2, 2] = c, -s, s, c, 1.0


# ---------------------------------------------------------------- soles and spline: the operands of numpy's **3


@njit(cache=True, error_model="numpy")
def _bases(t2, kt, cs, ce, nc, iv, u, v, sw, us):  # pragma: no cover - numba
    """Per sample of ``t2`` (1 or N, T): the spline piece ``iv`` and its u = t_{i+1} − t, v = t − t_i (N, T); per
    foot the active swing ``sw`` (−1: none) and its normalised time ``us`` (N, T, 2), 0 when none."""
    n, n_t = iv.shape
    for p in range(n):
        row = p if t2.shape[0] > 1 else 0
        for j in range(n_t):
            t = t2[row, j]
            i = _interval(kt, p, t)
            iv[p, j] = i
            u[p, j] = kt[p, i + 1] - t
            v[p, j] = t - kt[p, i]
            for f in range(2):
                sw[p, j, f] = -1
                us[p, j, f] = 0.0
                for c in range(nc[f] - 1):  # later swings win, as in the reference's np.where chain
                    x = (t - ce[f, p, c]) / (cs[f, p, c + 1] - ce[f, p, c])
                    if x > 0 and x < 1:
                        sw[p, j, f] = c
                        us[p, j, f] = x


@njit(cache=True, error_model="numpy")
def _swing_bases(sw, us, us3, sk, w, su, sv):  # pragma: no cover - numba
    """Smoothstep w = u³(10 − 15u + 6u²) of the active swings and the u, v of the swing-height spline piece."""
    n, n_t = sw.shape[0], sw.shape[1]
    for p in range(n):
        for j in range(n_t):
            for f in range(2):
                x = us[p, j, f]
                ww = us3[p, j, f] * (10 - 15 * x + 6 * (x * x))
                i = 1 if ww >= sk[1] else 0
                w[p, j, f] = ww
                su[p, j, f] = sk[i + 1] - ww
                sv[p, j, f] = ww - sk[i]


@njit(cache=True, error_model="numpy")
def _sole(p, j, f, t, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, sw, us, w, su3, sv3):  # pragma: no cover
    """Sole ``f`` of particle ``p`` at sample ``j`` (time ``t`` [s]): x, y, z [m], ẋ, ż [m/s], ẍ, z̈ [m/s²], contact."""
    on = False
    for c in range(nc[f]):
        if t >= cs[f, p, c] and t <= ce[f, p, c]:
            on = True
    px, pz, vx, vz, ax, az = cx[f, p, 0], 0.0, 0.0, 0.0, 0.0, 0.0
    active = sw[p, j, f]
    for c in range(nc[f] - 1):  # x: the reference's np.where chain, pair by pair
        if (t - ce[f, p, c]) / (cs[f, p, c + 1] - ce[f, p, c]) >= 1:
            px = cx[f, p, c + 1]
        elif c == active:
            px = cx[f, p, c] + (cx[f, p, c + 1] - cx[f, p, c]) * w[p, j, f]
    c = active
    if c >= 0:
        dur = cs[f, p, c + 1] - ce[f, p, c]
        x = us[p, j, f]
        ww = w[p, j, f]
        dw = 30 * (x * x) * ((1 - x) * (1 - x))
        ddw = 60 * x * (1 - x) * (1 - 2 * x)
        dx = cx[f, p, c + 1] - cx[f, p, c]
        i = 1 if ww >= sk[1] else 0
        h, dh, ddh = _piece_cubed(sk[i], sk[i + 1], svals[i], svals[i + 1], sm[i], sm[i + 1], ww,
                                  su3[p, j, f], sv3[p, j, f])
        wd, wdd = dw / dur, ddw / (dur * dur)
        vx = dx * wd
        ax = dx * wdd
        pz = swing_height * h
        vz = swing_height * dh * wd
        az = swing_height * (ddh * (wd * wd) + dh * wdd)
    return px, lateral[f], pz, vx, vz, ax, az, on


def _cubed_bases(t2: np.ndarray, kt: np.ndarray, feet: tuple[np.ndarray, ...], sk: np.ndarray) -> dict[str, np.ndarray]:
    """The spline pieces, swing states and every cube of the reference, for sample times ``t2`` (1 or N, T)."""
    cs, ce, _, nc = feet
    n, n_t = kt.shape[0], t2.shape[1]
    b = {"iv": np.empty((n, n_t), dtype=np.int64), "u": np.empty((n, n_t)), "v": np.empty((n, n_t)),
         "sw": np.empty((n, n_t, 2), dtype=np.int64), "us": np.empty((n, n_t, 2))}
    _bases(t2, kt, cs, ce, nc, b["iv"], b["u"], b["v"], b["sw"], b["us"])
    b["u3"], b["v3"], b["us3"] = b["u"] ** 3, b["v"] ** 3, b["us"] ** 3
    b["w"], b["su"], b["sv"] = np.empty((n, n_t, 2)), np.empty((n, n_t, 2)), np.empty((n, n_t, 2))
    _swing_bases(b["sw"], b["us"], b["us3"], sk, b["w"], b["su"], b["sv"])
    b["su3"], b["sv3"] = b["su"] ** 3, b["sv"] ** 3
    return b


# ---------------------------------------------------------------- CoM fixed point at the knots


@njit(cache=True, error_model="numpy")
def _soles_at_knots(kt, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, sw, us, w, su3, sv3, ankle_height,
                    ank):  # pragma: no cover - numba
    """Ankle points (N, K, 2, 3) over the soles at the knot times [m]."""
    _soles_at_knots_range(0, kt.shape[0], kt, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, sw, us, w, su3,
                          sv3, ankle_height, ank)


@njit(cache=True, parallel=True, error_model="numpy")
def _soles_at_knots_parallel(n_chunks, kt, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, sw, us, w, su3,
                             sv3, ankle_height, ank):  # pragma: no cover - numba
    n = kt.shape[0]
    step = (n + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):  # each gait writes only its own rows: the same bits for any split
        _soles_at_knots_range(ch * step, min(n, (ch + 1) * step), kt, cs, ce, cx, nc, lateral, swing_height, sk,
                              svals, sm, sw, us, w, su3, sv3, ankle_height, ank)


@njit(cache=True, error_model="numpy")
def _soles_at_knots_range(lo, hi, kt, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, sw, us, w, su3, sv3,
                          ankle_height, ank):  # pragma: no cover - numba
    n_k = kt.shape[1]
    for p in range(lo, hi):
        for k in range(n_k):
            for f in range(2):
                sx, sy, sz, _, _, _, _, _ = _sole(p, k, f, kt[p, k], cs, ce, cx, nc, lateral, swing_height, sk,
                                                  svals, sm, sw, us, w, su3, sv3)
                ank[p, k, f, 0], ank[p, k, f, 1], ank[p, k, f, 2] = sx + 0.0, sy + 0.0, sz + ankle_height


@njit(cache=True, error_model="numpy")
def _ik_reach(knots, ank, hips, a, b, c_max, c_min, r, c_out, x_out):  # pragma: no cover - numba
    """leg_ik up to its arccos: the target in the foot frame projected onto the shell (r), |r|, the arccos operand."""
    n, n_k = knots.shape[0], knots.shape[1]
    for p in range(n):
        for k in range(n_k):
            co, si = math.cos(knots[p, k, 3]), math.sin(knots[p, k, 3])
            for f in range(2):
                e0 = ank[p, k, f, 0] - knots[p, k, 0]
                e1 = ank[p, k, f, 1] - knots[p, k, 1]
                e2 = ank[p, k, f, 2] - knots[p, k, 2]
                # u = rot_yᵀ e (strided einsum), the target relative to the hip, negated for leg_ik's r = Rfᵀ(−x)
                x0 = -(_dot_seq(co, 0.0, -si, e0, e1, e2) - hips[f, 0])
                x1 = -(_dot_seq(0.0, 1.0, 0.0, e0, e1, e2) - hips[f, 1])
                x2 = -(_dot_seq(si, 0.0, co, e0, e1, e2) - hips[f, 2])
                r0 = _dot_simd(co, 0.0, si, x0, x1, x2)
                r1 = _dot_simd(0.0, 1.0, 0.0, x0, x1, x2)
                r2 = _dot_simd(-si, 0.0, co, x0, x1, x2)
                c_raw = math.sqrt((r0 * r0 + r1 * r1) + r2 * r2)
                c = min(max(c_raw, c_min), c_max)
                scale = c / max(c_raw, 1e-300)
                r[p, k, f, 0], r[p, k, f, 1], r[p, k, f, 2] = r0 * scale, r1 * scale, r2 * scale
                c_out[p, k, f] = c
                x_out[p, k, f] = min(max((a * a + b * b - c * c) / (2 * a * b), -1.0), 1.0)


@njit(cache=True, error_model="numpy")
def _ik_knee(acos_x, c, r, a, knee, y, z):  # pragma: no cover - numba
    """Knee angle [rad], the arcsin operand and the signed |r_yz| of leg_ik."""
    n, n_k = c.shape[0], c.shape[1]
    for p in range(n):
        for k in range(n_k):
            for f in range(2):
                kn = np.pi - acos_x[p, k, f]
                knee[p, k, f] = kn
                y[p, k, f] = min(max(a * math.sin(np.pi - kn) / c[p, k, f], -1.0), 1.0)
                r2 = r[p, k, f, 2]
                sgn = 1.0 if r2 > 0.0 else (-1.0 if r2 < 0.0 else 0.0)
                z[p, k, f] = sgn * math.hypot(r[p, k, f, 1], r[p, k, f, 2])


@njit(cache=True, error_model="numpy")
def _ik_hip(knots, roll, pitch_raw, alpha, knee, q, rr):  # pragma: no cover - numba
    """Ankle roll and pitch into q[..., 5], q[..., 4], and rr = Rf · rot_x(−roll) · rot_y(−pitch − knee)."""
    _ik_hip_range(0, knots.shape[0], knots, roll, pitch_raw, alpha, knee, q, rr)


@njit(cache=True, parallel=True, error_model="numpy")
def _ik_hip_parallel(n_chunks, knots, roll, pitch_raw, alpha, knee, q, rr):  # pragma: no cover - numba
    n = knots.shape[0]
    step = (n + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):  # each gait writes only its own rows: the same bits for any split
        _ik_hip_range(ch * step, min(n, (ch + 1) * step), knots, roll, pitch_raw, alpha, knee, q, rr)


@njit(cache=True, error_model="numpy")
def _ik_hip_range(lo, hi, knots, roll, pitch_raw, alpha, knee, q, rr):  # pragma: no cover - numba
    n_k = knots.shape[1]
    fr = np.empty((3, 3))
    rx = np.empty((3, 3))
    ry = np.empty((3, 3))
    tmp = np.empty((3, 3))
    out = np.empty((3, 3))
    for p in range(lo, hi):
        for k in range(n_k):
            co, si = math.cos(knots[p, k, 3]), math.sin(knots[p, k, 3])
            _rot(1, co, -si, fr)  # rot_y(pitch)ᵀ: the foot rotation of flat soles, base frame
            for f in range(2):
                ar = roll[p, k, f]
                if ar > np.pi / 2:
                    ar = ar - np.pi
                if ar < -np.pi / 2:
                    ar = ar + np.pi
                ap = -pitch_raw[p, k, f] - alpha[p, k, f]
                q[p, k, f, 5], q[p, k, f, 4], q[p, k, f, 3] = ar, ap, knee[p, k, f]
                _rot(0, math.cos(-ar), math.sin(-ar), rx)
                ang = -ap - knee[p, k, f]
                _rot(1, math.cos(ang), math.sin(ang), ry)
                _mm(fr, rx, tmp)
                _mm(tmp, ry, out)
                for i in range(3):
                    for m in range(3):
                        rr[p, k, f, i, m] = out[i, m]


@njit(cache=True, error_model="numpy")
def _ik_roll_arg(yaw, rr, arg):  # pragma: no cover - numba
    """The second arctan2 operand of leg_ik's hip roll."""
    n, n_k = yaw.shape[0], yaw.shape[1]
    for p in range(n):
        for k in range(n_k):
            for f in range(2):
                cz, sz = math.cos(yaw[p, k, f]), math.sin(yaw[p, k, f])
                arg[p, k, f] = -rr[p, k, f, 0, 1] * sz + rr[p, k, f, 1, 1] * cz


@njit(cache=True, error_model="numpy")
def _com_update(it, knots, bk, q, hips, thigh, shank, base_mc, mass, com, total_mass, ref):  # pragma: no cover
    """com.com_offset at every knot and the fixed-point update of the x, y knots (ref: the first knot's offset)."""
    _com_update_range(0, knots.shape[0], it, knots, bk, q, hips, thigh, shank, base_mc, mass, com, total_mass, ref)


@njit(cache=True, parallel=True, error_model="numpy")
def _com_update_parallel(n_chunks, it, knots, bk, q, hips, thigh, shank, base_mc, mass, com, total_mass,
                         ref):  # pragma: no cover - numba
    """:func:`_com_update` in chunks of gaits (each gait writes only its own rows: the same bits)."""
    n = knots.shape[0]
    step = (n + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):
        _com_update_range(ch * step, min(n, (ch + 1) * step), it, knots, bk, q, hips, thigh, shank, base_mc, mass,
                          com, total_mass, ref)


@njit(cache=True, error_model="numpy")
def _com_update_range(lo, hi, it, knots, bk, q, hips, thigh, shank, base_mc, mass, com, total_mass,
                      ref):  # pragma: no cover - numba
    n_k = knots.shape[1]
    axes = (2, 0, 1, 1, 1, 0)  # hip yaw z, hip roll x, hip pitch y, knee y, ankle pitch y, ankle roll x
    rot = np.empty((3, 3))
    el = np.empty((3, 3))
    nxt = np.empty((3, 3))
    for p in range(lo, hi):
        for k in range(n_k):
            acc0, acc1, acc2 = base_mc[0] * 1.0, base_mc[1] * 1.0, base_mc[2] * 1.0
            for f in range(2):
                ox, oy, oz = 0.0, 0.0, 0.0
                for j in range(6):
                    ang = q[p, k, f, j]
                    _rot(axes[j], math.cos(ang), math.sin(ang), el)
                    if j == 0:
                        for r in range(3):
                            for c in range(3):
                                rot[r, c] = el[r, c]
                    else:
                        if j == 3:  # knee link origin: −A · R3[:, 2] (R3: the rotation before this product)
                            ox, oy, oz = -thigh * rot[0, 2], -thigh * rot[1, 2], -thigh * rot[2, 2]
                        elif j == 4:  # ankle: knee − B · R4[:, 2]
                            ox, oy, oz = ox - shank * rot[0, 2], oy - shank * rot[1, 2], oz - shank * rot[2, 2]
                        _mm(rot, el, nxt)
                        for r in range(3):
                            for c in range(3):
                                rot[r, c] = nxt[r, c]
                    bb = 1 + 6 * f + j
                    mb = mass[bb]
                    acc0 = acc0 + mb * ((hips[f, 0] + ox) + _dot_simd(rot[0, 0], rot[0, 1], rot[0, 2], com[bb, 0],
                                                                       com[bb, 1], com[bb, 2]))
                    acc1 = acc1 + mb * ((hips[f, 1] + oy) + _dot_simd(rot[1, 0], rot[1, 1], rot[1, 2], com[bb, 0],
                                                                       com[bb, 1], com[bb, 2]))
                    acc2 = acc2 + mb * ((hips[f, 2] + oz) + _dot_simd(rot[2, 0], rot[2, 1], rot[2, 2], com[bb, 0],
                                                                       com[bb, 1], com[bb, 2]))
            a0, a1, a2 = acc0 / total_mass, acc1 / total_mass, acc2 / total_mass
            co, si = math.cos(knots[p, k, 3]), math.sin(knots[p, k, 3])
            off0 = _dot_simd(co, 0.0, si, a0, a1, a2)  # rot_y(pitch) · a
            off1 = _dot_simd(0.0, 1.0, 0.0, a0, a1, a2)
            if it == 0 and k == 0:
                ref[p, 0], ref[p, 1] = off0, off1
            knots[p, k, 0] = bk[p, k, 0] + (ref[p, 0] - off0)
            knots[p, k, 1] = bk[p, k, 1] + (ref[p, 1] - off1)


def plan_base(kt: np.ndarray, bk: np.ndarray, feet: tuple[np.ndarray, ...], consts: dict[str, object],
              iterations: int) -> tuple[np.ndarray, np.ndarray]:
    """CoM-corrected knots (N, K, 4) [m, rad] and the second derivatives (N, K, 4) of their clamped spline."""
    cs, ce, cx, nc = feet
    g = consts
    a, b = g["thigh"], g["shank"]
    knots = bk.copy()
    if iterations:
        sb = _cubed_bases(kt, kt, feet, g["sk"])  # type: ignore[arg-type]
        n, n_k = kt.shape
        ank = np.empty((n, n_k, 2, 3))
        # the per-knot passes below cost ~1 µs per knot: split the gaits over the threads when there are enough
        n_chunks = min(numba.get_num_threads(), (n * n_k) // _COM_MIN_KNOTS, n)
        sole_args = (kt, cs, ce, cx, nc, g["lateral"], g["swing_height"], g["sk"], g["sv"], g["sm"], sb["sw"],
                     sb["us"], sb["w"], sb["su3"], sb["sv3"], g["ankle_height"], ank)
        if n_chunks >= 2:
            _soles_at_knots_parallel(n_chunks, *sole_args)
        else:
            _soles_at_knots(*sole_args)
        r, c, x = np.empty((n, n_k, 2, 3)), np.empty((n, n_k, 2)), np.empty((n, n_k, 2))
        knee, y, z = np.empty((n, n_k, 2)), np.empty((n, n_k, 2)), np.empty((n, n_k, 2))
        q, rr, arg = np.empty((n, n_k, 2, 6)), np.empty((n, n_k, 2, 3, 3)), np.empty((n, n_k, 2))
        ref = np.empty((n, 2))
        for it in range(iterations):
            _ik_reach(knots, ank, g["hips"], a, b, g["c_max"], g["c_min"], r, c, x)
            _ik_knee(np.arccos(x), c, r, a, knee, y, z)
            hip_args = (knots, np.arctan2(r[..., 1], r[..., 2]), np.arctan2(r[..., 0], z), np.arcsin(y), knee, q, rr)
            if n_chunks >= 2:
                _ik_hip_parallel(n_chunks, *hip_args)
            else:
                _ik_hip(*hip_args)
            q[..., 0] = np.arctan2(-rr[..., 0, 1], rr[..., 1, 1])
            _ik_roll_arg(q[..., 0], rr, arg)
            q[..., 1] = np.arctan2(rr[..., 2, 1], arg)
            q[..., 2] = np.arctan2(-rr[..., 2, 0], rr[..., 2, 2])
            com_args = (it, knots, bk, q, g["hips"], g["thigh"], g["shank"], g["base_mc"], g["mass"], g["com"],
                        g["total_mass"], ref)
            if n_chunks >= 2:
                _com_update_parallel(n_chunks, *com_args)
            else:
                _com_update(*com_args)
    m = np.empty_like(knots)
    zero = np.zeros((knots.shape[0], knots.shape[2]))  # the base starts and ends at rest
    _fit_rows(kt, knots, zero, zero, m)
    return knots, m


# ---------------------------------------------------------------- the samples


@njit(cache=True, error_model="numpy")
def _sample_range(lo, hi, t, kt, knots, m, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, ankle_height, hips,
                  thigh, shank, c_max, c_min, iv, u3, v3, sw, us, w, su3, sv3,
                  base_pos, base_rot, quat, base_vel, ang_vel, base_acc, ang_acc, q, qd, qdd, contact,
                  sole_pos, sole_vel, sole_acc, reach, singular):  # pragma: no cover - numba
    """Samples ``lo … hi−1`` of the flattened (N, T) grid; ``q``, ``qd``, ``qdd`` are (N·T·2, 6), ``reach``
    and ``singular`` (N·T·2,)."""
    n_t = t.shape[0]
    # one-row inputs of the leg kernel and its scratch, once per range: the loop allocates nothing
    fr = np.empty((1, 3, 3))
    ank = np.empty((1, 3))
    tw = np.empty((1, 6))
    twr = np.empty((1, 6))
    ax6 = np.empty((6, 3))
    pt = np.empty((6, 3))
    lu = np.empty((6, 6))
    piv = np.empty(6, dtype=np.int64)
    y = np.empty(6)
    b = np.empty(4)
    bd = np.empty(4)
    bdd = np.empty(4)
    for s in range(lo, hi):
        p = s // n_t
        j = s - p * n_t
        ts = t[j]
        i = iv[p, j]
        t0, t1 = kt[p, i], kt[p, i + 1]
        for d in range(4):
            b[d], bd[d], bdd[d] = _piece_cubed(t0, t1, knots[p, i, d], knots[p, i + 1, d], m[p, i, d],
                                               m[p, i + 1, d], ts, u3[p, j], v3[p, j])
        pitch, pd, pdd = b[3], bd[3], bdd[3]
        c, sn = math.cos(pitch), math.sin(pitch)
        for d in range(3):
            base_pos[p, j, d] = b[d]
            base_vel[p, j, d] = bd[d]
            base_acc[p, j, d] = bdd[d]
        base_rot[p, j, 0, 0], base_rot[p, j, 0, 1], base_rot[p, j, 0, 2] = c, 0.0, sn
        base_rot[p, j, 1, 0], base_rot[p, j, 1, 1], base_rot[p, j, 1, 2] = 0.0, 1.0, 0.0
        base_rot[p, j, 2, 0], base_rot[p, j, 2, 1], base_rot[p, j, 2, 2] = -sn, 0.0, c
        ang_vel[p, j, 0], ang_vel[p, j, 1], ang_vel[p, j, 2] = 0.0, pd, 0.0
        ang_acc[p, j, 0], ang_acc[p, j, 1], ang_acc[p, j, 2] = 0.0, pdd, 0.0
        quat[p, j, 0], quat[p, j, 1] = 0.0, math.sin(0.5 * pitch)
        quat[p, j, 2], quat[p, j, 3] = 0.0, math.cos(0.5 * pitch)
        # rot_y(pitch)ᵀ: base-from-world, and the foot rotation of the flat soles in the base frame
        fr[0, 0, 0], fr[0, 0, 1], fr[0, 0, 2] = c, 0.0, -sn
        fr[0, 1, 0], fr[0, 1, 1], fr[0, 1, 2] = 0.0, 1.0, 0.0
        fr[0, 2, 0], fr[0, 2, 1], fr[0, 2, 2] = sn, 0.0, c
        # body-frame ω and ω̇
        w0, w1, w2 = _dot_seq(c, 0.0, -sn, 0.0, pd, 0.0), _dot_seq(0.0, 1.0, 0.0, 0.0, pd, 0.0), \
            _dot_seq(sn, 0.0, c, 0.0, pd, 0.0)
        e0, e1, e2 = _dot_seq(c, 0.0, -sn, 0.0, pdd, 0.0), _dot_seq(0.0, 1.0, 0.0, 0.0, pdd, 0.0), \
            _dot_seq(sn, 0.0, c, 0.0, pdd, 0.0)
        for f in range(2):
            px, py, pz, vx, vz, accx, accz, on = _sole(p, j, f, ts, cs, ce, cx, nc, lateral, swing_height, sk,
                                                       svals, sm, sw, us, w, su3, sv3)
            contact[p, j, f] = on
            sole_pos[p, j, f, 0], sole_pos[p, j, f, 1], sole_pos[p, j, f, 2] = px, py, pz
            sole_vel[p, j, f, 0], sole_vel[p, j, f, 1], sole_vel[p, j, f, 2] = vx, 0.0, vz
            sole_acc[p, j, f, 0], sole_acc[p, j, f, 1], sole_acc[p, j, f, 2] = accx, 0.0, accz
            # relative targets in the base frame
            r0, r1, r2 = (px + 0.0) - b[0], (py + 0.0) - b[1], (pz + ankle_height) - b[2]
            d0, d1, d2 = vx - bd[0], 0.0 - bd[1], vz - bd[2]
            a0, a1, a2 = accx - bdd[0], 0.0 - bdd[1], accz - bdd[2]
            u0, u1, u2 = _dot_seq(c, 0.0, -sn, r0, r1, r2), _dot_seq(0.0, 1.0, 0.0, r0, r1, r2), \
                _dot_seq(sn, 0.0, c, r0, r1, r2)
            g0, g1, g2 = _dot_seq(c, 0.0, -sn, d0, d1, d2), _dot_seq(0.0, 1.0, 0.0, d0, d1, d2), \
                _dot_seq(sn, 0.0, c, d0, d1, d2)  # world-frame relative velocity in base axes
            h0, h1, h2 = _dot_seq(c, 0.0, -sn, a0, a1, a2), _dot_seq(0.0, 1.0, 0.0, a0, a1, a2), \
                _dot_seq(sn, 0.0, c, a0, a1, a2)
            ud0 = g0 - (w1 * u2 - w2 * u1)
            ud1 = g1 - (w2 * u0 - w0 * u2)
            ud2 = g2 - (w0 * u1 - w1 * u0)
            udd0 = ((h0 - (w1 * g2 - w2 * g1)) - (e1 * u2 - e2 * u1)) - (w1 * ud2 - w2 * ud1)
            udd1 = ((h1 - (w2 * g0 - w0 * g2)) - (e2 * u0 - e0 * u2)) - (w2 * ud0 - w0 * ud2)
            udd2 = ((h2 - (w0 * g1 - w1 * g0)) - (e0 * u1 - e1 * u0)) - (w0 * ud1 - w1 * ud0)
            ank[0, 0], ank[0, 1], ank[0, 2] = u0 - hips[f, 0], u1 - hips[f, 1], u2 - hips[f, 2]
            tw[0, 0], tw[0, 1], tw[0, 2], tw[0, 3], tw[0, 4], tw[0, 5] = ud0, ud1, ud2, -w0, -w1, -w2
            twr[0, 0], twr[0, 1], twr[0, 2], twr[0, 3], twr[0, 4], twr[0, 5] = udd0, udd1, udd2, -e0, -e1, -e2
            _leg_sample_io(0, 2 * s + f, ank, fr, tw, twr, thigh, shank, c_max, c_min,
                           q, qd, qdd, reach, singular, ax6, pt, lu, piv, y)


@njit(cache=True, parallel=True, error_model="numpy")
def _sample_parallel(n_chunks, t, kt, knots, m, cs, ce, cx, nc, lateral, swing_height, sk, svals, sm, ankle_height,
                     hips, thigh, shank, c_max, c_min, iv, u3, v3, sw, us, w, su3, sv3,
                     base_pos, base_rot, quat, base_vel, ang_vel, base_acc, ang_acc, q, qd, qdd, contact,
                     sole_pos, sole_vel, sole_acc, reach, singular):  # pragma: no cover - numba
    total = knots.shape[0] * t.shape[0]
    step = (total + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):
        # each sample writes only its own output rows, so the split cannot change results
        _sample_range(ch * step, min(total, (ch + 1) * step), t, kt, knots, m, cs, ce, cx, nc, lateral, swing_height,
                      sk, svals, sm, ankle_height, hips, thigh, shank, c_max, c_min, iv, u3, v3, sw, us, w, su3, sv3,
                      base_pos, base_rot, quat, base_vel, ang_vel, base_acc, ang_acc, q, qd, qdd, contact,
                      sole_pos, sole_vel, sole_acc, reach, singular)


_SAMPLE_CONSTS = ("lateral", "swing_height", "sk", "sv", "sm", "ankle_height", "hips", "thigh", "shank", "c_max",
                  "c_min")


def sample_gaits(t: np.ndarray, kt: np.ndarray, knots: np.ndarray, m: np.ndarray, feet: tuple[np.ndarray, ...],
                 consts: dict[str, object], threads: int | None = None) -> dict[str, np.ndarray]:
    """Every per-sample output of ``generate_gaits`` for sample times ``t`` (T,) [s], keyed by field name."""
    n, n_t = knots.shape[0], t.shape[0]
    sb = _cubed_bases(t[None, :], kt, feet, consts["sk"])  # type: ignore[arg-type]
    out = {
        "base_pos": np.empty((n, n_t, 3)), "base_rot": np.empty((n, n_t, 3, 3)), "base_quat": np.empty((n, n_t, 4)),
        "base_lin_vel": np.empty((n, n_t, 3)), "base_ang_vel": np.empty((n, n_t, 3)),
        "base_lin_acc": np.empty((n, n_t, 3)), "base_ang_acc": np.empty((n, n_t, 3)),
        "q": np.empty((n, n_t, 12)), "qd": np.empty((n, n_t, 12)), "qdd": np.empty((n, n_t, 12)),
        "contact": np.empty((n, n_t, 2), dtype=np.bool_), "sole_pos": np.empty((n, n_t, 2, 3)),
        "sole_vel": np.empty((n, n_t, 2, 3)), "sole_acc": np.empty((n, n_t, 2, 3)),
        "reach_violation": np.empty((n, n_t, 2)),
    }
    singular = np.zeros(n * n_t * 2, dtype=np.bool_)
    outs = (out["base_pos"], out["base_rot"], out["base_quat"], out["base_lin_vel"], out["base_ang_vel"],
            out["base_lin_acc"], out["base_ang_acc"], out["q"].reshape(-1, 6), out["qd"].reshape(-1, 6),
            out["qdd"].reshape(-1, 6), out["contact"], out["sole_pos"], out["sole_vel"], out["sole_acc"],
            out["reach_violation"].reshape(-1), singular)
    args = (t, kt, knots, m, *feet, *(consts[k] for k in _SAMPLE_CONSTS),
            *(sb[k] for k in ("iv", "u3", "v3", "sw", "us", "w", "su3", "sv3")), *outs)
    n_chunks = min(numba.get_num_threads() if threads is None else threads, (n * n_t) // PARALLEL_MIN_SAMPLES)
    if n_chunks >= 2:
        _sample_parallel(n_chunks, *args)
    else:
        _sample_range(0, n * n_t, *args)
    if singular.any():
        raise np.linalg.LinAlgError("Singular matrix")
    return out
