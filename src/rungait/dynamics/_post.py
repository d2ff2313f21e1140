"""Compiled post-processing of the Newton–Euler results: the work of :func:`~rungait.dynamics.analyse_motion`
after the kernel, in one loop over the flattened samples.

One pass computes the ZMP (full and point-mass, masked), the yaw moment about it, the
support polygon and the ZMP's signed distance to it, and the flight residual: every sample is one loop iteration
over scalars, writing each output once. This is the only implementation of these quantities.

Sums over time run in sample order. Samples are independent, so the chunked parallel loop gives the same bits for
any thread count. The results are tested against Pinocchio (tests/test_dynamics_pinocchio.py) and against physical
invariants (tests/test_dynamics_physics.py), not against a second implementation.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange

from ..config import PARALLEL_MIN_SAMPLES
from .support import distance_sample, hull_sample
from .zmp import zmp_point

# hull_sample, distance_sample and zmp_point are compiled into this file's kernels, and numba's on-disk cache of a
# kernel is keyed on its own file only: a change to them must come with a change here (this comment was last
# edited when zmp_point became the one implementation of the ZMP formula and the kernel learned to output the
# residual moment vector, 2026-12-16)

__all__ = ["PARALLEL_MIN_SAMPLES", "FlightSums", "PostInputs", "PostOutputs", "postprocess", "series_sum"]


@njit(cache=True, nogil=True)
def series_sum(a, s, n):  # pragma: no cover - numba
    """Σ a[s : s + n], summed in order [same units as a]."""
    r = 0.0
    for i in range(s, s + n):
        r += a[i]
    return r


class PostInputs(NamedTuple):
    """What the post-processing kernel reads, flattened to ``m`` samples (one argument; numba types a named tuple).

    Attributes:
        wrench: (m, 6) ground wrench [f, n] about the origin [N, N·m]. rotm: (m, 3) rotational moment, the full
            minus the point-mass moment [N·m].
        com: (m, 3) whole-body CoM [m]. sole_pos: (m, 2, 3) sole-frame origins [m]. sole_rot: (m, 2, 3, 3)
            their rotations. sole_center: (m, 2, 3) sole centres [m]. contact: (m, 2) bool, left and right.
        local: (4, 3) sole-rectangle corners in the sole frame [m]. fz_min: ZMP masking threshold on f_z [N].
    """

    wrench: np.ndarray
    rotm: np.ndarray
    com: np.ndarray
    sole_pos: np.ndarray
    sole_rot: np.ndarray
    sole_center: np.ndarray
    contact: np.ndarray
    local: np.ndarray
    fz_min: float


class PostOutputs(NamedTuple):
    """What the post-processing kernel writes, one row per sample (the field names are the keys
    :func:`postprocess` returns).

    Attributes:
        valid: (m,) bool, the ZMP is defined. zmp, zmp_pm: (m, 2) full and point-mass ZMP [m].
        yaw, yaw_pm: (m,) yaw moments about them [N·m]. vertices: (m, 8, 2) support polygon [m]. vertex_count:
            (m,) int64 its vertex count.
        center: (m, 2) J_h support centre [m]. margin: (m,) signed distance of the full ZMP to the polygon [m].
        force, moment: (m,) flight residual norms, 0 on contact samples [N, N·m]. moment_rate: (m, 3) the
            residual moment L̇_G = n_O − c × f itself (world axes), 0 on contact samples [N·m].
    """

    valid: np.ndarray
    zmp: np.ndarray
    zmp_pm: np.ndarray
    yaw: np.ndarray
    yaw_pm: np.ndarray
    vertices: np.ndarray
    vertex_count: np.ndarray
    center: np.ndarray
    margin: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    moment_rate: np.ndarray


class FlightSums(NamedTuple):
    """Per gait (G,): ∫ force dt [N·s], ∫ moment dt [N·m·s], flight duration [s], relative residual [-], and the
    largest ∫ moment dt of one flight (one run of flight samples) [N·m·s]."""

    force_integral: np.ndarray
    moment_integral: np.ndarray
    flight_duration: np.ndarray
    relative: np.ndarray
    moment_integral_max: np.ndarray


@njit(cache=True, nogil=True)
def _post_range(lo, hi, ins, outs, pts, hull):  # pragma: no cover - numba
    """Samples ``lo`` to ``hi`` of :class:`PostInputs` ``ins`` into :class:`PostOutputs` ``outs``; ``pts``
    (8, 2) and ``hull`` (17, 2) are the caller's scratch."""
    wrench, rotm, com = ins.wrench, ins.rotm, ins.com
    sole_pos, sole_rot, solec, contact, local = ins.sole_pos, ins.sole_rot, ins.sole_center, ins.contact, ins.local
    fz_min = ins.fz_min
    valid, zmp, zmp_pm, yaw, yaw_pm = outs.valid, outs.zmp, outs.zmp_pm, outs.yaw, outs.yaw_pm
    verts, count, center = outs.vertices, outs.vertex_count, outs.center
    margin, force, moment, moment_rate = outs.margin, outs.force, outs.moment, outs.moment_rate
    nan = np.nan
    for i in range(lo, hi):
        cl = contact[i, 0]
        cr = contact[i, 1]
        fx = wrench[i, 0]
        fy = wrench[i, 1]
        fz = wrench[i, 2]
        # ZMP where a foot touches and f_z > fz_min (full and point-mass), and the yaw moment about it
        ok = (cl or cr) and fz > fz_min
        valid[i] = ok
        if ok:  # the point-mass ZMP: the same with the links' rotational-inertia moments taken out
            zx, zy, mz = zmp_point(fx, fy, fz, wrench[i, 3], wrench[i, 4], wrench[i, 5])
            px, py, mz_pm = zmp_point(fx, fy, fz, wrench[i, 3] - rotm[i, 0], wrench[i, 4] - rotm[i, 1],
                                      wrench[i, 5] - rotm[i, 2])
        else:
            zx = zy = mz = px = py = mz_pm = nan
        zmp[i, 0] = zx
        zmp[i, 1] = zy
        zmp_pm[i, 0] = px
        zmp_pm[i, 1] = py
        yaw[i] = mz
        yaw_pm[i] = mz_pm
        # support_polygon (hull and J_h centre) and signed_distance of the full ZMP
        hull_sample(i, sole_pos, sole_rot, local, contact, verts, count, pts, hull)
        wl = 1.0 if cl else 0.0
        wr = 1.0 if cr else 0.0
        nc = wl + wr
        if nc == 0:
            center[i, 0] = nan
            center[i, 1] = nan
        else:
            center[i, 0] = (wl * solec[i, 0, 0] + wr * solec[i, 1, 0]) / nc
            center[i, 1] = (wl * solec[i, 0, 1] + wr * solec[i, 1, 1]) / nc
        margin[i] = distance_sample(verts, count, i, zx, zy)
        # flight_residual: ‖m(c̈ − g)‖ and ‖n_O − c × f‖ on flight samples
        if cl or cr:
            force[i] = 0.0
            moment[i] = 0.0
            moment_rate[i, 0] = 0.0
            moment_rate[i, 1] = 0.0
            moment_rate[i, 2] = 0.0
        else:
            cx = com[i, 0]
            cy = com[i, 1]
            cz = com[i, 2]
            gx = wrench[i, 3] - (cy * fz - cz * fy)
            gy = wrench[i, 4] - (cz * fx - cx * fz)
            gz = wrench[i, 5] - (cx * fy - cy * fx)
            force[i] = np.sqrt(fx * fx + fy * fy + fz * fz)
            moment[i] = np.sqrt(gx * gx + gy * gy + gz * gz)
            moment_rate[i, 0] = gx
            moment_rate[i, 1] = gy
            moment_rate[i, 2] = gz


@njit(cache=True, nogil=True)
def _post_serial(ins, outs):  # pragma: no cover - numba
    pts = np.empty((8, 2))
    hull = np.empty((17, 2))
    _post_range(0, ins.wrench.shape[0], ins, outs, pts, hull)


@njit(cache=True, nogil=True, parallel=True)
def _post_parallel(n_chunks, ins, outs):  # pragma: no cover - numba
    m = ins.wrench.shape[0]
    step = (m + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):
        # scratch, once per chunk; each sample writes only its own output rows
        pts = np.empty((8, 2))
        hull = np.empty((17, 2))
        _post_range(ch * step, min(m, (ch + 1) * step), ins, outs, pts, hull)


@njit(cache=True, nogil=True)
def _flight_sums(force, moment, contact, n_t, dt, weight, sums):  # pragma: no cover - numba
    """Per gait (rows of ``n_t`` samples) into :class:`FlightSums` ``sums``: ∫ force and moment dt over the flight
    samples (rectangle rule), flight duration, relative residual, and the largest ∫ moment dt over one flight."""
    fi, mi, dur, rel = sums.force_integral, sums.moment_integral, sums.flight_duration, sums.relative
    mx = sums.moment_integral_max
    for p in range(fi.shape[0]):
        s = p * n_t
        nf = 0
        best = 0.0
        run = 0.0
        bad = False
        for j in range(s, s + n_t):
            if not (contact[j, 0] or contact[j, 1]):
                nf += 1
                v = moment[j]
                if not math.isfinite(v):
                    bad = True
                run += v
            else:
                if run > best:
                    best = run
                run = 0.0
        if run > best:
            best = run
        mx[p] = np.nan if bad else best * dt
        fi[p] = series_sum(force, s, n_t) * dt
        mi[p] = series_sum(moment, s, n_t) * dt
        d = nf * dt
        dur[p] = d
        rel[p] = fi[p] / (weight * d) if d > 0 else 0.0


def postprocess(
    wrench: np.ndarray, rotm: np.ndarray, com: np.ndarray, sole_pos: np.ndarray,
    sole_rot: np.ndarray, sole_center: np.ndarray, contact: np.ndarray, rectangle: tuple[float, float, float, float],
    fz_min: float, dt: float, weight: float,
) -> dict[str, np.ndarray]:
    """Every per-sample quantity of ``analyse_motion`` after the kernel but the friction bounds
    (:func:`rungait.dynamics.friction.friction_moment_limit`), for samples of shape ``contact.shape[:-1]``. Time is
    the last sample axis (the flight sums reduce over it).
    """
    shape = contact.shape[:-1]
    m = int(np.prod(shape))
    n_t = int(shape[-1])
    x0, x1, y0, y1 = rectangle
    local = np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])
    outs = PostOutputs(
        valid=np.empty(m, dtype=np.bool_), zmp=np.empty((m, 2)), zmp_pm=np.empty((m, 2)), yaw=np.empty(m),
        yaw_pm=np.empty(m), vertices=np.empty((m, 8, 2)),
        vertex_count=np.empty(m, dtype=np.int64), center=np.empty((m, 2)), margin=np.empty(m), force=np.empty(m),
        moment=np.empty(m), moment_rate=np.empty((m, 3)),
    )

    def flat(x: np.ndarray, *tail: int) -> np.ndarray:
        return np.ascontiguousarray(x, dtype=np.float64).reshape(m, *tail)

    use = np.ascontiguousarray(contact, dtype=np.bool_).reshape(m, 2)
    ins = PostInputs(
        wrench=flat(wrench, 6), rotm=flat(rotm, 3), com=flat(com, 3),
        sole_pos=flat(sole_pos, 2, 3), sole_rot=flat(sole_rot, 2, 3, 3), sole_center=flat(sole_center, 2, 3),
        contact=use, local=local, fz_min=float(fz_min))
    n_chunks = min(numba.get_num_threads(), m // PARALLEL_MIN_SAMPLES)
    if n_chunks >= 2:
        _post_parallel(n_chunks, ins, outs)
    else:
        _post_serial(ins, outs)
    g = m // n_t
    sums = FlightSums(np.empty(g), np.empty(g), np.empty(g), np.empty(g), np.empty(g))
    _flight_sums(outs.force, outs.moment, use, n_t, float(dt), float(weight), sums)
    tails = {"zmp": (2,), "zmp_pm": (2,), "vertices": (8, 2), "center": (2,), "moment_rate": (3,)}
    res = {k: v.reshape(*shape, *tails.get(k, ())) for k, v in outs._asdict().items() if v.size or m == 0}
    res.update({k: v.reshape(shape[:-1]) for k, v in sums._asdict().items()})
    return res
