"""Compiled leg IK and joint rates (:func:`leg_ik_rates`; :func:`~rungait.gait.ik.leg_ik` is its angles only) in
one numba pass, and the planner's other node kernels (whole-body CoM, base solve, leg motion, phase polynomials).

One leg-sample is one loop iteration that touches only scalars (:func:`_leg_sample`: scalars in, scalars out), and the
leg kernel and the whole-body CoM run those iterations over blocks of 16 samples or nodes held in their own scratch
(:func:`_motion_range`, :func:`_com_block`), which the compiler turns into SIMD instructions (the CoM's tree
recursion stays scalar). The closed-form IK
gives each joint angle's cosine and sine without trigonometry, and the leg's 6×6 Jacobian system splits into two
3 × 3 systems (the hip's three axes meet in a point, the ankle's two pass through the ankle point), solved by
their adjugates for both q̇ = J⁻¹ξ and q̈ = J⁻¹(ξ̇ − J̇q̇), with J̇q̇ from the chain's recursion.

Compiled with ``error_model="numpy"``: a float division does not test for zero (a zero determinant gives inf and is
reported: :func:`leg_ik_rates` raises like ``numpy.linalg.solve``, :func:`leg_motion` gives NaN rates), which also
saves ~10 % of the time. No ``fastmath``.
The angles, rates and accelerations are tested against Pinocchio's forward kinematics, frame velocity and classical
acceleration (tests/test_gait_ik.py: 1e-10 rad, 1e-9 rad/s, 1e-8 rad/s²). Samples are independent, so the
parallel and the serial paths give bit-identical results for any thread count.
"""

from __future__ import annotations

import math
import weakref
from typing import Any, NamedTuple

import numba
import numpy as np
from numba import njit, prange

from ..config import PARALLEL_MIN_SAMPLES
from ..dynamics.kinematics import TreeArrays, tree_poses_block
from ..robot import Robot

__all__ = ["REACH", "JACOBIAN_STEP", "LegArrays", "euler_kinematics", "integrate_to_zero", "leg_arrays",
           "leg_ik_rates", "leg_motion", "matvec", "normal_equations", "normal_rhs", "phase_polynomials",
           "polynomial_grid", "phase_crossing", "polynomial_product", "polynomial_values", "solve_base_nodes",
           "whole_body_com", "PARALLEL_MIN_SAMPLES"]

# Never drive the knee to full extension: the Jacobian is singular there. The reachable shell is
# |hip − ankle| ≤ (A + B)·REACH; farther targets are projected onto it and reported.
REACH = 1.0 - 1e-6

#: samples per block of :func:`_motion_range`'s scratch
LEG_BLOCK = 16
#: planning nodes per block of the whole-body CoM and the base solve (:func:`_com_block`)
NODE_BLOCK = 16

#: below this many planning nodes per thread the node kernels (whole-body CoM, base solve) run serially: a node
#: costs several leg-samples (two leg IKs and the tree's forward kinematics per pass), so the threshold is lower
#: than :data:`PARALLEL_MIN_SAMPLES` (both measured by benchmarks/bench_threshold.py)
PARALLEL_MIN_NODES = 1024


class LegArrays(NamedTuple):
    """The legs' geometry as the kernels take it (one argument; numba types a named tuple).

    Attributes:
        hips: (2, 3) hip joint centres in the base frame, left then right [m]. ankle_height: ankle above the
            sole [m]. thigh, shank: link lengths A and B [m]. c_max, c_min: the reachable shell of the
            hip–ankle distance, (A + B)·REACH and |A − B| + 10⁻⁹(A + B) [m].
    """

    hips: np.ndarray
    ankle_height: float
    thigh: float
    shank: float
    c_max: float
    c_min: float


def _leg_tuple(hips: np.ndarray, ankle_height: float, thigh: float, shank: float) -> LegArrays:
    a, b = float(thigh), float(shank)
    h = np.array(hips, dtype=np.float64, order="C")
    h.flags.writeable = False  # always read-only: one numba type
    return LegArrays(h, float(ankle_height), a, b, (a + b) * REACH, abs(a - b) + 1e-9 * (a + b))


_LEGS: weakref.WeakKeyDictionary[Robot, LegArrays] = weakref.WeakKeyDictionary()


def leg_arrays(robot: Robot) -> LegArrays:
    """The robot's :class:`LegArrays`, built once per robot (it is immutable) and cached."""
    out = _LEGS.get(robot)
    if out is None:
        out = _leg_tuple(np.stack([robot.hip_offset("l"), robot.hip_offset("r")]), robot.ankle_height,
                         robot.thigh_length, robot.shank_length)
        _LEGS[robot] = out
    return out


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _leg_solve(ank, fr, leg):  # pragma: no cover - numba
    """Inverse kinematics (leg_ik) of one leg-sample, the ankle target ``ank`` (3 scalars) and the foot rotation
    ``fr`` (9 scalars, row-major), as the cosine and sine of each joint angle, without an angle:
    ``cs`` = (cos, sin) of hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll (12 values), the reach
    violation [m], and ``parts``, the arguments :func:`_angles_of` takes the angles from. Only square roots and
    divisions (each angle's cosine and sine are the normalised arguments of its arctangent), so that the forward
    kinematics and the leg Jacobian that follow need no trigonometry. Inlined into every caller, as are the other
    per-sample helpers: a call that passes arrays costs their reference counting, ~40 % of a leg-sample."""
    a, b, c_max, c_min = leg.thigh, leg.shank, leg.c_max, leg.c_min
    # r = foot_rotᵀ (−ankle): the hip seen from the ankle, in the foot frame. Negate before the products, as numpy
    # does, so that even the signed zeros of a target exactly at the hip match.
    f00, f01, f02, f10, f11, f12, f20, f21, f22 = fr
    x0, x1, x2 = -ank[0], -ank[1], -ank[2]
    r0 = f00 * x0 + f10 * x1 + f20 * x2
    r1 = f01 * x0 + f11 * x1 + f21 * x2
    r2 = f02 * x0 + f12 * x1 + f22 * x2
    c_raw = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    violation = max(c_raw - c_max, 0.0) + max(c_min - c_raw, 0.0)
    c = min(max(c_raw, c_min), c_max)  # np.clip order: lower bound first, then upper
    scale = c / max(c_raw, 1e-300)  # project onto the shell; r = 0 stays 0 (no division by zero)
    r0 *= scale
    r1 *= scale
    r2 *= scale
    # knee = π − acos(u) ∈ [0, π]: cos = −u, sin = √(1 − u²) ≥ 0
    u = min(max((a * a + b * b - c * c) / (2 * a * b), -1.0), 1.0)
    ck, sk = -u, math.sqrt((1.0 - u) * (1.0 + u))
    # α = asin(a sin(knee) / c) ∈ [−π/2, π/2]: cos α ≥ 0
    sa = min(max(a * sk / c, -1.0), 1.0)
    ca = math.sqrt((1.0 - sa) * (1.0 + sa))
    # ankle roll = atan2(r1, r2), wrapped into [−π/2, π/2] (the foot may face either way along the shank)
    hr = math.sqrt(r1 * r1 + r2 * r2)
    sgn = 1.0 if r2 > 0.0 else (-1.0 if r2 < 0.0 else 0.0)  # np.sign, including sign(0) = 0
    if r2 != 0.0:
        car, sar = sgn * r2 / hr, sgn * r1 / hr
    elif r1 != 0.0:
        car, sar = 0.0, (1.0 if r1 > 0.0 else -1.0)
    else:
        car, sar = 1.0, 0.0
    # ankle pitch = −β − α, β = atan2(r0, sign(r2)·|(r1, r2)|)
    shr = sgn * hr
    hb = math.sqrt(r0 * r0 + shr * shr)
    cb, sb = (shr / hb, r0 / hb) if hb > 0.0 else (1.0, 0.0)
    cap, sap = cb * ca - sb * sa, -(sb * ca + cb * sa)
    # rr = foot_rot · Rx(−roll) · Ry(−pitch − knee): only the five entries the hip angles need
    cx, sx = car, -sar
    cy, sy = cap * ck - sap * sk, -(sap * ck + cap * sk)
    rr01 = f01 * cx + f02 * sx
    rr11 = f11 * cx + f12 * sx
    rr21 = f21 * cx + f22 * sx
    m20 = f20
    m22 = f21 * (-sx) + f22 * cx
    rr20 = m20 * cy + m22 * (-sy)
    rr22 = m20 * sy + m22 * cy
    # hip yaw = atan2(−rr01, rr11), hip roll = atan2(rr21, ·), hip pitch = atan2(−rr20, rr22)
    hz = math.sqrt(rr01 * rr01 + rr11 * rr11)
    cz, sz = (rr11 / hz, -rr01 / hz) if hz > 0.0 else (1.0, 0.0)
    xr = -rr01 * sz + rr11 * cz
    hx = math.sqrt(rr21 * rr21 + xr * xr)
    c1, s1 = (xr / hx, rr21 / hx) if hx > 0.0 else (1.0, 0.0)
    hp = math.sqrt(rr20 * rr20 + rr22 * rr22)
    c2, s2 = (rr22 / hp, -rr20 / hp) if hp > 0.0 else (1.0, 0.0)
    cs = (cz, sz, c1, s1, c2, s2, ck, sk, cap, sap, car, sar)
    parts = (u, sa, r0, shr, r1, r2, rr01, rr11, rr21, xr, rr20, rr22)
    return cs, violation, parts


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _angles_of(parts):  # pragma: no cover - numba
    """The six joint angles [rad] (hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll) from the ``parts``
    of :func:`_leg_solve`."""
    u, sa, r0, shr, r1, r2, rr01, rr11, rr21, xr, rr20, rr22 = parts
    knee = math.pi - math.acos(u)
    ankle_roll = math.atan2(r1, r2)
    # keep the roll in [−π/2, π/2] (two sequential wraps as in numpy)
    if ankle_roll > math.pi / 2:
        ankle_roll = ankle_roll - math.pi
    if ankle_roll < -math.pi / 2:
        ankle_roll = ankle_roll + math.pi
    ankle_pitch = -math.atan2(r0, shr) - math.asin(sa)
    hip_yaw = math.atan2(-rr01, rr11)
    hip_roll = math.atan2(rr21, xr)
    hip_pitch = math.atan2(-rr20, rr22)
    return hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _leg_sample(ank, fr, tw, tr, leg):  # pragma: no cover - numba
    """One leg-sample: the IK's (cos, sin) of the joint angles, the reach violation, the IK's ``parts`` (for
    :func:`_angles_of`), q̇ and q̈ (6 scalars each) and whether the leg is exactly singular, from the ankle target
    ``ank`` (3 scalars), the foot rotation ``fr`` (9, row-major), the twist ``tw`` and its rate ``tr`` (6 each):
    scalars in, scalars out, nothing stored between the steps, so that a caller's loop over samples can run as SIMD
    instructions (:func:`_store_leg` writes the result).

    The rates solve J q̇ = ξ in the leg's structure (docs/model.md §4, *Inverse kinematics*). The three hip axes
    meet at the hip and the two ankle axes pass through the ankle point p, so with the twist taken about the hip,
    ξ₀ = (v − ω × p, ω), the linear rows hold the knee and ankle joints only:

        [k × z₃, p × z₄, p × z₅] (q̇₃, q̇₄, q̇₅) = v − ω × p,      [z₀, z₁, z₂] (q̇₀, q̇₁, q̇₂) = ω − Σⱼ₌₃⁵ zⱼ q̇ⱼ

    (k the knee point; every point relative to the hip), two 3 × 3 solves by their adjugates. q̈ solves the same
    two systems with ξ̇ − J̇q̇, the bias taken by the chain's recursion (ω_<j the angular velocity of the links
    before joint j, żⱼ = ω_<j × zⱼ):

        J̇q̇ = (Σⱼ [żⱼ × (p − pⱼ) + zⱼ × (ṗ − ṗⱼ)] q̇ⱼ,  Σⱼ żⱼ q̇ⱼ),  ṗⱼ = 0 (hip), ω_<3 × k (knee), ṗ (ankle).

    A leg whose system is exactly singular (a zero determinant) is flagged."""
    a, b = leg.thigh, leg.shank
    cs, violation, parts = _leg_solve(ank, fr, leg)

    # ---- the chain: joint axes and points relative to the hip, base frame ----
    # R1 = Rz(q0); R2 = R1 Rx(q1); R3 = R2 Ry(q2); R4 = R3 Ry(q3); R5 = R4 Ry(q4). Columns kept as scalars.
    c0, s0, c1, s1, c2, s2, c3, s3, c4, s4, _, _ = cs  # cos/sin of each angle, from the IK
    # axes: z0 = ẑ (hip yaw), z1 = R1 x̂ (hip roll), z2 = z3 = z4 = R2 ŷ (the pitch axes), z5 = R5 x̂ (ankle roll)
    z1x, z1y = c0, s0
    a0x, a0y, a0z = c0, s0, 0.0  # R2's columns
    a1x, a1y, a1z = -s0 * c1, c0 * c1, s1
    a2x, a2y, a2z = -s0 * (-s1), c0 * (-s1), c1
    # R3 = R2 Ry(q2): col0 = c col0 − s col2; col2 = s col0 + c col2 (col1 unchanged)
    b0x, b0y, b0z = a0x * c2 + a2x * (-s2), a0y * c2 + a2y * (-s2), a0z * c2 + a2z * (-s2)
    b2x, b2y, b2z = a0x * s2 + a2x * c2, a0y * s2 + a2y * c2, a0z * s2 + a2z * c2
    d0x, d0y, d0z = b0x * c3 + b2x * (-s3), b0y * c3 + b2y * (-s3), b0z * c3 + b2z * (-s3)
    d2x, d2y, d2z = b0x * s3 + b2x * c3, b0y * s3 + b2y * c3, b0z * s3 + b2z * c3
    z5x = d0x * c4 + d2x * (-s4)  # ankle-roll axis: R5's x column
    z5y = d0y * c4 + d2y * (-s4)
    z5z = d0z * c4 + d2z * (-s4)
    kx, ky, kz = -a * b2x, -a * b2y, -a * b2z  # knee point
    px, py, pz = kx - b * d2x, ky - b * d2y, kz - b * d2z  # ankle point

    # ---- the two 3 × 3 systems, by their adjugates ----
    # M = [m3 m4 m5]: m3 = k × z3, m4 = p × z4, m5 = p × z5 (z3 = z4 = a1)
    m3x, m3y, m3z = ky * a1z - kz * a1y, kz * a1x - kx * a1z, kx * a1y - ky * a1x
    m4x, m4y, m4z = py * a1z - pz * a1y, pz * a1x - px * a1z, px * a1y - py * a1x
    m5x, m5y, m5z = py * z5z - pz * z5y, pz * z5x - px * z5z, px * z5y - py * z5x
    # rows of M⁻¹ · det M: m4 × m5, m5 × m3, m3 × m4
    u0x, u0y, u0z = m4y * m5z - m4z * m5y, m4z * m5x - m4x * m5z, m4x * m5y - m4y * m5x
    u1x, u1y, u1z = m5y * m3z - m5z * m3y, m5z * m3x - m5x * m3z, m5x * m3y - m5y * m3x
    u2x, u2y, u2z = m3y * m4z - m3z * m4y, m3z * m4x - m3x * m4z, m3x * m4y - m3y * m4x
    det_m = m3x * u0x + m3y * u0y + m3z * u0z
    # Z = [z0 z1 z2] = [ẑ, (c0, s0, 0), a1]: rows of Z⁻¹ · det Z: z1 × a1, a1 × ẑ, ẑ × z1
    w0x, w0y, w0z = z1y * a1z, -z1x * a1z, z1x * a1y - z1y * a1x
    w1x, w1y = a1y, -a1x
    w2x, w2y = -z1y, z1x
    det_z = w0z  # ẑ · (z1 × a1) = cos(hip roll)
    # leg_ik_rates raises, as numpy.linalg.solve would; leg_motion gives NaN rates
    singular = (det_m == 0.0) | (det_z == 0.0)
    inv_m = 1.0 / det_m
    inv_z = 1.0 / det_z

    geo = (px, py, pz, a1x, a1y, a1z, z5x, z5y, z5z, u0x, u0y, u0z, u1x, u1y, u1z, u2x, u2y, u2z, inv_m,
           w0x, w0y, w0z, w1x, w1y, w2x, w2y, inv_z)

    # ---- q̇ = J⁻¹ ξ ----
    vx, vy, vz = tw[0], tw[1], tw[2]
    r0, r1, r2, r3, r4, r5 = _rates_of(geo, vx, vy, vz, tw[3], tw[4], tw[5])

    # ---- J̇ q̇ by the chain's recursion; ṗ = v ----
    # ω_<1 = z0 q̇0 = (0, 0, r0); ż1 = ω_<1 × z1
    t1x, t1y, t1z = -r0 * z1y, r0 * z1x, 0.0
    o2x, o2y, o2z = z1x * r1, z1y * r1, r0  # ω_<2
    t2x, t2y, t2z = o2y * a1z - o2z * a1y, o2z * a1x - o2x * a1z, o2x * a1y - o2y * a1x  # ż2
    o3x, o3y, o3z = o2x + a1x * r2, o2y + a1y * r2, o2z + a1z * r2  # ω_<3
    t3x, t3y, t3z = o3y * a1z - o3z * a1y, o3z * a1x - o3x * a1z, o3x * a1y - o3y * a1x  # ż3
    o4x, o4y, o4z = o3x + a1x * r3, o3y + a1y * r3, o3z + a1z * r3  # ω_<4
    t4x, t4y, t4z = o4y * a1z - o4z * a1y, o4z * a1x - o4x * a1z, o4x * a1y - o4y * a1x  # ż4
    o5x, o5y, o5z = o4x + a1x * r4, o4y + a1y * r4, o4z + a1z * r4  # ω_<5
    t5x, t5y, t5z = o5y * z5z - o5z * z5y, o5z * z5x - o5x * z5z, o5x * z5y - o5y * z5x  # ż5
    bax = t1x * r1 + t2x * r2 + t3x * r3 + t4x * r4 + t5x * r5
    bay = t1y * r1 + t2y * r2 + t3y * r3 + t4y * r4 + t5y * r5
    baz = t1z * r1 + t2z * r2 + t3z * r3 + t4z * r4 + t5z * r5
    # linear: hip joints (pⱼ = 0): Σ (żⱼ × p) q̇ⱼ + ω_<3 × ṗ; knee: [ż3 × (p − k) + z3 × (ṗ − ω_<3 × k)] q̇3;
    # the ankle joints sit at p and move with it: nothing
    sx, sy, sz = t1x * r1 + t2x * r2, t1y * r1 + t2y * r2, t1z * r1 + t2z * r2
    blx = (sy * pz - sz * py) + (o3y * vz - o3z * vy)
    bly = (sz * px - sx * pz) + (o3z * vx - o3x * vz)
    blz = (sx * py - sy * px) + (o3x * vy - o3y * vx)
    ex, ey, ez = px - kx, py - ky, pz - kz
    nx = vx - (o3y * kz - o3z * ky)  # ṗ − ṗ_knee
    ny = vy - (o3z * kx - o3x * kz)
    nz = vz - (o3x * ky - o3y * kx)
    blx += ((t3y * ez - t3z * ey) + (a1y * nz - a1z * ny)) * r3
    bly += ((t3z * ex - t3x * ez) + (a1z * nx - a1x * nz)) * r3
    blz += ((t3x * ey - t3y * ex) + (a1x * ny - a1y * nx)) * r3

    # ---- q̈ = J⁻¹ (ξ̇ − J̇ q̇), the same two systems ----
    accs = _rates_of(geo, tr[0] - blx, tr[1] - bly, tr[2] - blz, tr[3] - bax, tr[4] - bay, tr[5] - baz)
    return cs, violation, parts, (r0, r1, r2, r3, r4, r5), accs, singular


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _store_leg(o, sample, outs):  # pragma: no cover - numba
    """Write a :func:`_leg_sample` result to row ``o`` of ``outs`` = (q, qd, qdd (M', 6), viol (M',), singular (M',)
    bool, cq, sq (M', 6)). ``q`` with no rows skips the angles (their arctangents), ``cq`` and ``sq`` with rows also
    get the angles' cosines and sines."""
    q, qd, qdd, viol, singular, cq, sq = outs
    cs, violation, parts, rates, accs, sing = sample
    viol[o] = violation
    if q.shape[0]:
        q[o, 0], q[o, 1], q[o, 2], q[o, 3], q[o, 4], q[o, 5] = _angles_of(parts)
    if cq.shape[0]:
        for j in range(6):
            cq[o, j] = cs[2 * j]
            sq[o, j] = cs[2 * j + 1]
    for j in range(6):
        qd[o, j] = rates[j]
        qdd[o, j] = accs[j]
    singular[o] = sing


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _leg_row(i, ins, leg, outs):  # pragma: no cover - numba
    """Row ``i`` of ``ins`` = (ankle (M, 3), foot_rot (M, 3, 3), twist (M, 6), twist_rate (M, 6)) into row ``i`` of
    ``outs`` (:func:`_store_leg`)."""
    ankle, foot_rot, twist, twist_rate = ins
    fr = (foot_rot[i, 0, 0], foot_rot[i, 0, 1], foot_rot[i, 0, 2], foot_rot[i, 1, 0], foot_rot[i, 1, 1],
          foot_rot[i, 1, 2], foot_rot[i, 2, 0], foot_rot[i, 2, 1], foot_rot[i, 2, 2])
    tw = (twist[i, 0], twist[i, 1], twist[i, 2], twist[i, 3], twist[i, 4], twist[i, 5])
    tr = (twist_rate[i, 0], twist_rate[i, 1], twist_rate[i, 2], twist_rate[i, 3], twist_rate[i, 4],
          twist_rate[i, 5])
    _store_leg(i, _leg_sample((ankle[i, 0], ankle[i, 1], ankle[i, 2]), fr, tw, tr, leg), outs)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rates_of(geo, vx, vy, vz, wx, wy, wz):  # pragma: no cover - numba
    """The joint rates (or accelerations) for a twist (or its rate less J̇q̇) (v, ω) of the ankle point and the foot:
    :func:`_leg_sample`'s two 3 × 3 systems by their adjugates. ``geo`` = (the ankle point p, the pitch axis, the
    ankle-roll axis, the rows of M's adjugate and 1/det M, the rows of Z's adjugate and 1/det Z)."""
    (px, py, pz, a1x, a1y, a1z, z5x, z5y, z5z, u0x, u0y, u0z, u1x, u1y, u1z, u2x, u2y, u2z, inv_m,
     w0x, w0y, w0z, w1x, w1y, w2x, w2y, inv_z) = geo
    hx, hy, hz = vx - (wy * pz - wz * py), vy - (wz * px - wx * pz), vz - (wx * py - wy * px)  # v − ω × p
    r3 = (u0x * hx + u0y * hy + u0z * hz) * inv_m
    r4 = (u1x * hx + u1y * hy + u1z * hz) * inv_m
    r5 = (u2x * hx + u2y * hy + u2z * hz) * inv_m
    gx = wx - (a1x * (r3 + r4) + z5x * r5)
    gy = wy - (a1y * (r3 + r4) + z5y * r5)
    gz = wz - (a1z * (r3 + r4) + z5z * r5)
    r0 = (w0x * gx + w0y * gy + w0z * gz) * inv_z
    r1 = (w1x * gx + w1y * gy) * inv_z
    r2 = (w2x * gx + w2y * gy) * inv_z
    return r0, r1, r2, r3, r4, r5


@njit(cache=True, nogil=True, error_model="numpy")
def _leg_rows(lo, hi, ins, leg, outs):  # pragma: no cover - numba
    """Rows lo … hi − 1 of :func:`leg_ik_rates` (a function of its own, not inlined into the parallel loop: numba's
    parallel pass cannot analyse the leg-sample's tuples and refuses to compile them there)."""
    for i in range(lo, hi):
        _leg_row(i, ins, leg, outs)


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _parallel(ins, leg, n_chunks, outs):  # pragma: no cover - numba
    m = ins[0].shape[0]
    step = (m + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):
        # each sample writes only its own output rows, so the split cannot change results
        _leg_rows(ch * step, min(m, (ch + 1) * step), ins, leg, outs)


def _flat(x: np.ndarray, shape: tuple[int, ...], m: int, *tail: int) -> np.ndarray:
    """Broadcast to ``shape + tail``, then a contiguous float64 ``(m, *tail)`` array (copies only when needed).

    Always returned read-only: numba types read-only and writable arrays differently, and ``broadcast_to`` yields
    either depending on whether a copy was needed, so without this one call could compile up to 16 variants.
    """
    if isinstance(x, np.ndarray) and x.shape == shape + tail and x.dtype == np.float64 and x.flags.c_contiguous:
        out = x.reshape(m, *tail).view()  # the common case: no broadcast, no copy
    else:
        out = np.ascontiguousarray(np.broadcast_to(x, shape + tail), dtype=np.float64).reshape(m, *tail).view()
    out.flags.writeable = False
    return out


def leg_ik_rates(
    ankle: np.ndarray,
    foot_rot: np.ndarray,
    twist: np.ndarray,
    twist_rate: np.ndarray,
    thigh: float,
    shank: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint angles, velocities, accelerations and reach violation of a 6-DoF leg, compiled.

    The joint angles of :func:`~rungait.gait.ik.leg_ik` (see :mod:`rungait.gait.ik` for the conventions) with
    q̇ = J⁻¹ξ and q̈ = J⁻¹(ξ̇ − J̇q̇). Leading dimensions ``...`` are arbitrary and broadcast against each other.

    Args:
        ankle: (..., 3) ankle target relative to the hip joint, base frame [m].
        foot_rot: (..., 3, 3) foot orientation in the base frame.
        twist: (..., 6) relative twist ξ = [v; ω] of the ankle point and the foot w.r.t. the base, base
            coordinates [m/s, rad/s].
        twist_rate: (..., 6) its time derivative in the same coordinates [m/s², rad/s²].
        thigh, shank: link lengths A and B [m].

    Returns:
        ``(q, qd, qdd, reach_violation)``: (..., 6) joint angles [rad] (hip yaw, hip roll, hip pitch, knee, ankle
        pitch, ankle roll), velocities [rad/s], accelerations [rad/s²], and (...) the distance the target lies
        outside the reachable shell [m], 0 when reachable. Unreachable targets are projected onto the shell, so
        the angles stay finite; so do the rates, unless the projected leg is exactly singular (below).

    Raises:
        numpy.linalg.LinAlgError: if the Jacobian of some sample is exactly singular, as ``numpy.linalg.solve``
            (with thigh = shank: a target within about a nanometre of the hip, which folds the knee completely).
    """
    ankle, foot_rot = np.asarray(ankle), np.asarray(foot_rot)
    twist, twist_rate = np.asarray(twist), np.asarray(twist_rate)
    if ankle.shape[-1:] != (3,) or foot_rot.shape[-2:] != (3, 3):
        raise ValueError(f"ankle must be (..., 3) and foot_rot (..., 3, 3), got {ankle.shape} and {foot_rot.shape}")
    if twist.shape[-1:] != (6,) or twist_rate.shape[-1:] != (6,):
        raise ValueError(f"twist and twist_rate must be (..., 6), got {twist.shape} and {twist_rate.shape}")
    shape = np.broadcast_shapes(ankle.shape[:-1], foot_rot.shape[:-2], twist.shape[:-1], twist_rate.shape[:-1])
    m = math.prod(shape)
    ins = (_flat(ankle, shape, m, 3), _flat(foot_rot, shape, m, 3, 3), _flat(twist, shape, m, 6),
           _flat(twist_rate, shape, m, 6))
    # the same shell as leg_ik, computed the same way
    leg = _leg_tuple(np.zeros((2, 3)), 0.0, thigh, shank)
    q, qd, qdd = np.empty((m, 6)), np.empty((m, 6)), np.empty((m, 6))
    viol = np.empty(m)
    singular = np.zeros(m, dtype=np.bool_)
    outs = (q, qd, qdd, viol, singular, np.empty((0, 6)), np.empty((0, 6)))
    # one chunk per thread; below PARALLEL_MIN_SAMPLES the serial loop is faster
    n_chunks = min(numba.get_num_threads(), m // PARALLEL_MIN_SAMPLES)
    if n_chunks >= 2:
        _parallel(ins, leg, n_chunks, outs)
    else:
        _leg_rows(0, m, ins, leg, outs)
    if singular.any():
        raise np.linalg.LinAlgError("Singular matrix")
    return q.reshape(*shape, 6), qd.reshape(*shape, 6), qdd.reshape(*shape, 6), viol.reshape(shape)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _com_block(n, p, br, sole, leg, tree, scratch, out, reach):  # pragma: no cover - numba
    """Whole-body CoM ``out`` (3, ·) [m] and the worst leg's reach violation ``reach`` (·) [m] of a block of ``n``
    base poses, ``p`` (3, ·) and the rotations ``br`` (9, ·) (row-major), with flat soles at ``sole`` (6, ·) (left
    x y z, right x y z): both legs' IK, then the tree's forward kinematics
    (:func:`rungait.dynamics.kinematics.tree_poses_block`) on the angles' cosines and sines from the IK, then the
    mass-weighted sum. ``scratch`` = (cq, sq (B − 1, ·), rot (B, 9, ·), pos (B, 3, ·)). Structure of arrays, the
    block's poses in the innermost loops: with the caller's own arrays (this is inlined into it), the compiler runs
    the IK loop as SIMD instructions (the tree recursion stays scalar)."""
    cq, sq, rot, pos = scratch
    hips, ankle_h = leg.hips, leg.ankle_height
    mass, com = tree.mass, tree.com
    for f in range(2):  # one leg at a time: the loop over the block is then the innermost
        o = 6 * f
        h0, h1, h2 = hips[f, 0], hips[f, 1], hips[f, 2]
        for j in range(n):
            # Rᵀ: the flat sole's orientation in the base frame
            fr = (br[0, j], br[3, j], br[6, j], br[1, j], br[4, j], br[7, j], br[2, j], br[5, j], br[8, j])
            d0 = sole[o // 2, j] - p[0, j]
            d1 = sole[o // 2 + 1, j] - p[1, j]
            d2 = sole[o // 2 + 2, j] + ankle_h - p[2, j]
            ank = (fr[0] * d0 + fr[1] * d1 + fr[2] * d2 - h0, fr[3] * d0 + fr[4] * d1 + fr[5] * d2 - h1,
                   fr[6] * d0 + fr[7] * d1 + fr[8] * d2 - h2)
            cs, v, _ = _leg_solve(ank, fr, leg)
            cq[o, j], sq[o, j], cq[o + 1, j], sq[o + 1, j], cq[o + 2, j], sq[o + 2, j] = cs[:6]
            cq[o + 3, j], sq[o + 3, j], cq[o + 4, j], sq[o + 4, j], cq[o + 5, j], sq[o + 5, j] = cs[6:]
            reach[j] = max(0.0 if f == 0 else reach[j], v)  # the worst leg
    for j in range(n):
        for r in range(3):
            pos[0, r, j] = p[r, j]
        for r in range(9):
            rot[0, r, j] = br[r, j]
    tree_poses_block(tree, n, cq, sq, rot, pos)
    for j in range(n):
        out[0, j] = 0.0
        out[1, j] = 0.0
        out[2, j] = 0.0
    for bb in range(mass.shape[0]):
        mb = mass[bb]
        k0, k1, k2 = com[bb, 0], com[bb, 1], com[bb, 2]
        for j in range(n):
            out[0, j] += mb * (pos[bb, 0, j] + rot[bb, 0, j] * k0 + rot[bb, 1, j] * k1 + rot[bb, 2, j] * k2)
            out[1, j] += mb * (pos[bb, 1, j] + rot[bb, 3, j] * k0 + rot[bb, 4, j] * k1 + rot[bb, 5, j] * k2)
            out[2, j] += mb * (pos[bb, 2, j] + rot[bb, 6, j] * k0 + rot[bb, 7, j] * k1 + rot[bb, 8, j] * k2)
    total = tree.total_mass
    for j in range(n):
        out[0, j] = out[0, j] / total
        out[1, j] = out[1, j] / total
        out[2, j] = out[2, j] / total


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _gather_nodes(i0, n, base_pos, base_rot, sole, p, br, so):  # pragma: no cover - numba
    """Rows i0 … i0 + n − 1 of the base positions (M, 3), rotations (M, 3, 3) and soles (M, 2, 3) into a block's
    ``p`` (3, ·), ``br`` (9, ·) and ``so`` (6, ·)."""
    for j in range(n):
        i = i0 + j
        for r in range(3):
            p[r, j] = base_pos[i, r]
            for c in range(3):
                br[3 * r + c, j] = base_rot[i, r, c]
            so[r, j] = sole[i, 0, r]
            so[3 + r, j] = sole[i, 1, r]


@njit(cache=True, nogil=True, error_model="numpy")
def _com_range(lo, hi, base_pos, base_rot, sole, leg, tree, out, reach):  # pragma: no cover - numba
    """Rows lo … hi − 1 of :func:`whole_body_com`, in blocks of :data:`NODE_BLOCK` nodes."""
    nb = tree.parent.shape[0]
    scratch = (np.empty((nb - 1, NODE_BLOCK)), np.empty((nb - 1, NODE_BLOCK)), np.empty((nb, 9, NODE_BLOCK)),
               np.empty((nb, 3, NODE_BLOCK)))
    p, br, so = np.empty((3, NODE_BLOCK)), np.empty((9, NODE_BLOCK)), np.empty((6, NODE_BLOCK))
    c, rc = np.empty((3, NODE_BLOCK)), np.empty(NODE_BLOCK)
    for i0 in range(lo, hi, NODE_BLOCK):
        n = min(NODE_BLOCK, hi - i0)
        _gather_nodes(i0, n, base_pos, base_rot, sole, p, br, so)
        _com_block(n, p, br, so, leg, tree, scratch, c, rc)
        for j in range(n):
            out[i0 + j, 0], out[i0 + j, 1], out[i0 + j, 2], reach[i0 + j] = c[0, j], c[1, j], c[2, j], rc[j]


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _com_parallel(n_chunks, base_pos, base_rot, sole, leg, tree, out, reach):  # pragma: no cover - numba
    m = base_pos.shape[0]
    step = (m + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):  # each node writes only its own row: the same bits for any split
        _com_range(ch * step, min(m, (ch + 1) * step), base_pos, base_rot, sole, leg, tree, out, reach)


def _nodes(base_pos: np.ndarray, base_rot: np.ndarray, sole: np.ndarray) -> tuple[tuple[int, ...], int, np.ndarray,
                                                                                   np.ndarray, np.ndarray]:
    shape = base_pos.shape[:-1]
    m = math.prod(shape)
    return (shape, m, _flat(base_pos, shape, m, 3), _flat(base_rot, shape, m, 3, 3), _flat(sole, shape, m, 2, 3))


def whole_body_com(base_pos: np.ndarray, base_rot: np.ndarray, sole: np.ndarray, leg: LegArrays, tree: TreeArrays
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Whole-body CoM (…, 3) [m] and the worst leg's reach violation (…) [m] for base poses (…, 3), (…, 3, 3) and
    flat soles (…, 2, 3) [m]; ``leg`` and ``tree`` are the robot's :func:`leg_arrays` and
    :func:`~rungait.dynamics.kinematics.tree_arrays`."""
    shape, m, bp, br, so = _nodes(base_pos, base_rot, sole)
    out = np.empty((m, 3))
    reach = np.empty(m)
    n_chunks = min(numba.get_num_threads(), m // PARALLEL_MIN_NODES)
    if n_chunks >= 2:
        _com_parallel(n_chunks, bp, br, so, leg, tree, out, reach)
    else:
        _com_range(0, m, bp, br, so, leg, tree, out, reach)
    return out.reshape(shape + (3,)), reach.reshape(shape)


#: forward-difference step of the CoM Jacobian ∂c/∂p [m]
JACOBIAN_STEP = 1e-5


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _inverse_jacobian(j, inv):  # pragma: no cover - numba
    """``inv`` ← j⁻¹ for the 3 × 3 CoM Jacobian ``j``; a Jacobian that is not finite or has |det| ≤ 10⁻⁹ (legs the
    IK cannot follow) is replaced by 0.65·I, the standing one's order of magnitude, so that such a gait is planned
    (and rejected by its constraints), never an exception."""
    finite = True
    for r in range(3):
        for c in range(3):
            if not math.isfinite(j[r, c]):
                finite = False
    c00 = j[1, 1] * j[2, 2] - j[1, 2] * j[2, 1]
    c01 = j[1, 2] * j[2, 0] - j[1, 0] * j[2, 2]
    c02 = j[1, 0] * j[2, 1] - j[1, 1] * j[2, 0]
    det = j[0, 0] * c00 + j[0, 1] * c01 + j[0, 2] * c02
    if not finite or not abs(det) > 1e-9:
        for r in range(3):
            for c in range(3):
                inv[r, c] = 1.0 / 0.65 if r == c else 0.0
        return
    inv[0, 0] = c00 / det
    inv[1, 0] = c01 / det
    inv[2, 0] = c02 / det
    inv[0, 1] = (j[0, 2] * j[2, 1] - j[0, 1] * j[2, 2]) / det
    inv[1, 1] = (j[0, 0] * j[2, 2] - j[0, 2] * j[2, 0]) / det
    inv[2, 1] = (j[0, 1] * j[2, 0] - j[0, 0] * j[2, 1]) / det
    inv[0, 2] = (j[0, 1] * j[1, 2] - j[0, 2] * j[1, 1]) / det
    inv[1, 2] = (j[0, 2] * j[1, 0] - j[0, 0] * j[1, 2]) / det
    inv[2, 2] = (j[0, 0] * j[1, 1] - j[0, 1] * j[1, 0]) / det


@njit(cache=True, nogil=True, error_model="numpy")
def _solve_range(lo, hi, target, base_rot, sole, guess, iterations, fresh, leg, tree, pos, inv
                 ):  # pragma: no cover - numba
    """Rows lo … hi − 1 of :func:`solve_base_nodes`, in blocks of :data:`NODE_BLOCK` nodes: each step (the CoM at
    the guess, at its three offsets, at each iterate) for the whole block at once (:func:`_com_block`); each node's
    arithmetic, and its order, that of the node alone."""
    nb = tree.parent.shape[0]
    scratch = (np.empty((nb - 1, NODE_BLOCK)), np.empty((nb - 1, NODE_BLOCK)), np.empty((nb, 9, NODE_BLOCK)),
               np.empty((nb, 3, NODE_BLOCK)))
    p, br, so = np.empty((3, NODE_BLOCK)), np.empty((9, NODE_BLOCK)), np.empty((6, NODE_BLOCK))
    d = np.empty((3, NODE_BLOCK))
    c, e = np.empty((3, NODE_BLOCK)), np.empty((3, NODE_BLOCK))
    rc = np.empty(NODE_BLOCK)
    jac_all = np.empty((3, 3, NODE_BLOCK))
    jac = np.empty((3, 3))
    h = JACOBIAN_STEP
    for i0 in range(lo, hi, NODE_BLOCK):
        n = min(NODE_BLOCK, hi - i0)
        _gather_nodes(i0, n, guess, base_rot, sole, p, br, so)
        _com_block(n, p, br, so, leg, tree, scratch, c, rc)
        if fresh:  # ∂c/∂p by forward differences at the guess
            for a in range(3):
                for j in range(n):
                    for r in range(3):
                        d[r, j] = p[r, j] + (h if r == a else 0.0)
                _com_block(n, d, br, so, leg, tree, scratch, e, rc)
                for j in range(n):
                    for r in range(3):
                        jac_all[r, a, j] = (e[r, j] - c[r, j]) / h
            for j in range(n):
                for r in range(3):
                    for a in range(3):
                        jac[r, a] = jac_all[r, a, j]
                _inverse_jacobian(jac, inv[i0 + j])
        for it in range(iterations):
            if it:
                _com_block(n, p, br, so, leg, tree, scratch, c, rc)
            for j in range(n):
                i = i0 + j
                v0, v1, v2 = target[i, 0] - c[0, j], target[i, 1] - c[1, j], target[i, 2] - c[2, j]
                for r in range(3):
                    p[r, j] = p[r, j] + (inv[i, r, 0] * v0 + inv[i, r, 1] * v1 + inv[i, r, 2] * v2)
        for j in range(n):
            for r in range(3):
                pos[i0 + j, r] = p[r, j]


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _solve_parallel(n_chunks, target, base_rot, sole, guess, iterations, fresh, leg, tree, pos, inv
                    ):  # pragma: no cover - numba
    m = target.shape[0]
    step = (m + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):  # each node writes only its own rows: the same bits for any split
        _solve_range(ch * step, min(m, (ch + 1) * step), target, base_rot, sole, guess, iterations, fresh, leg, tree,
                     pos, inv)


def solve_base_nodes(target: np.ndarray, base_rot: np.ndarray, sole: np.ndarray, guess: np.ndarray, iterations: int,
                     leg: LegArrays, tree: TreeArrays, inv: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Base positions (…, 3) [m] that put the whole-body CoM at ``target`` (…, 3) for trunk rotations (…, 3, 3)
    and flat soles (…, 2, 3), and the inverse Jacobian (…, 3, 3) used: ``iterations`` chord-Newton steps
    p ← p + K⁻¹(c_target − c(p)) from ``guess``, in one compiled pass per node.

    K = ∂c/∂p (soles held) is taken by forward differences of :data:`JACOBIAN_STEP` at the guess unless ``inv``
    (K⁻¹ from an earlier call) is given; a Jacobian that is not finite or singular becomes 0.65·I (the gait is
    planned and its constraints reject it, never an exception).
    """
    shape, m, tg, br, so = _nodes(target, base_rot, sole)
    gs = _flat(guess, shape, m, 3)
    pos = np.empty((m, 3))
    fresh = inv is None
    k_inv = np.empty((m, 3, 3)) if inv is None else np.array(np.broadcast_to(inv, shape + (3, 3)),
                                                              dtype=np.float64).reshape(m, 3, 3)
    n_chunks = min(numba.get_num_threads(), m // PARALLEL_MIN_NODES)
    args = (tg, br, so, gs, int(iterations), fresh, leg, tree, pos, k_inv)
    if n_chunks >= 2:
        _solve_parallel(n_chunks, *args)
    else:
        _solve_range(0, m, *args)
    return pos.reshape(shape + (3,)), k_inv.reshape(shape + (3, 3))


@njit(cache=True, nogil=True, error_model="numpy")
def _motion_range(lo, hi, base, soles, leg, outs):  # pragma: no cover - numba
    """Rows lo … hi − 1 of :func:`leg_motion`: the ankle target and its twist in the base frame from the base and
    sole motion (world frame), then :func:`_leg_sample` for each leg. ``base`` = (position, rotation, velocity,
    acceleration, ω, ω̇), ``soles`` = (position, velocity, acceleration), ``outs`` as for :func:`_store_leg`.

    One leg at a time, in blocks of :data:`LEG_BLOCK` samples: a first loop gathers the block's inputs into this
    call's own scratch, the second, which holds scalars only and reads and writes nothing but that scratch, the
    compiler runs as SIMD instructions over several samples at once (reading the inputs in place, or written as one
    loop over the samples with both legs inside, it does not), and a third writes the block to the outputs. Each
    sample's arithmetic and its order are those of one sample alone, so the results do not depend on the blocks."""
    bp, br, bv, ba, bw, bwd = base
    sp, sv, sa = soles
    hips, ankle_h = leg.hips, leg.ankle_height
    # one block's scratch, allocated here: the compiler then knows that it overlaps nothing else
    blk_in = np.empty((24, LEG_BLOCK))
    blk_cs = np.empty((12, LEG_BLOCK))
    blk_parts = np.empty((12, LEG_BLOCK))
    blk_qd = np.empty((6, LEG_BLOCK))
    blk_qdd = np.empty((6, LEG_BLOCK))
    blk_viol = np.empty(LEG_BLOCK)
    blk_sing = np.empty(LEG_BLOCK, dtype=np.bool_)
    nblk = (hi - lo + LEG_BLOCK - 1) // LEG_BLOCK
    for fb in range(2 * nblk):
        f = fb // nblk
        i0 = lo + (fb % nblk) * LEG_BLOCK
        h0, h1, h2 = hips[f, 0], hips[f, 1], hips[f, 2]
        n = min(LEG_BLOCK, hi - i0)
        # the block's inputs, gathered into this call's scratch: the loop below then reads nothing else
        for j in range(n):
            i = i0 + j
            for r in range(3):
                for c in range(3):
                    blk_in[3 * r + c, j] = br[i, c, r]  # Rᵀ: base-from-world, also the flat sole's orientation
                blk_in[9 + r, j] = bw[i, r]
                blk_in[12 + r, j] = bwd[i, r]
                blk_in[15 + r, j] = sp[i, f, r] - bp[i, r]
                blk_in[18 + r, j] = sv[i, f, r] - bv[i, r]
                blk_in[21 + r, j] = sa[i, f, r] - ba[i, r]
            blk_in[17, j] = sp[i, f, 2] + ankle_h - bp[i, 2]
        for j in range(n):
            x = blk_in[:, j]
            fr = (x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8])
            f00, f01, f02, f10, f11, f12, f20, f21, f22 = fr
            # ω and ω̇ in base coordinates
            w0 = f00 * x[9] + f01 * x[10] + f02 * x[11]
            w1 = f10 * x[9] + f11 * x[10] + f12 * x[11]
            w2 = f20 * x[9] + f21 * x[10] + f22 * x[11]
            e0 = f00 * x[12] + f01 * x[13] + f02 * x[14]
            e1 = f10 * x[12] + f11 * x[13] + f12 * x[14]
            e2 = f20 * x[12] + f21 * x[13] + f22 * x[14]
            # world offsets of the ankle from the base: position, velocity, acceleration
            d0, d1, d2 = x[15], x[16], x[17]
            v0, v1, v2 = x[18], x[19], x[20]
            g0, g1, g2 = x[21], x[22], x[23]
            u0 = f00 * d0 + f01 * d1 + f02 * d2
            u1 = f10 * d0 + f11 * d1 + f12 * d2
            u2 = f20 * d0 + f21 * d1 + f22 * d2
            p0 = f00 * v0 + f01 * v1 + f02 * v2  # Rᵀ ḋ
            p1 = f10 * v0 + f11 * v1 + f12 * v2
            p2 = f20 * v0 + f21 * v1 + f22 * v2
            # u̇ = Rᵀḋ − ω_b × u
            ud0 = p0 - (w1 * u2 - w2 * u1)
            ud1 = p1 - (w2 * u0 - w0 * u2)
            ud2 = p2 - (w0 * u1 - w1 * u0)
            # ü = Rᵀd̈ − ω_b × Rᵀḋ − ω̇_b × u − ω_b × u̇
            a0 = f00 * g0 + f01 * g1 + f02 * g2
            a1 = f10 * g0 + f11 * g1 + f12 * g2
            a2 = f20 * g0 + f21 * g1 + f22 * g2
            a0 -= (w1 * p2 - w2 * p1) + (e1 * u2 - e2 * u1) + (w1 * ud2 - w2 * ud1)
            a1 -= (w2 * p0 - w0 * p2) + (e2 * u0 - e0 * u2) + (w2 * ud0 - w0 * ud2)
            a2 -= (w0 * p1 - w1 * p0) + (e0 * u1 - e1 * u0) + (w0 * ud1 - w1 * ud0)
            cs, violation, parts, rates, accs, sing = _leg_sample(
                (u0 - h0, u1 - h1, u2 - h2), fr, (ud0, ud1, ud2, -w0, -w1, -w2), (a0, a1, a2, -e0, -e1, -e2), leg)
            (blk_cs[0, j], blk_cs[1, j], blk_cs[2, j], blk_cs[3, j], blk_cs[4, j], blk_cs[5, j], blk_cs[6, j],
             blk_cs[7, j], blk_cs[8, j], blk_cs[9, j], blk_cs[10, j], blk_cs[11, j]) = cs
            (blk_parts[0, j], blk_parts[1, j], blk_parts[2, j], blk_parts[3, j], blk_parts[4, j], blk_parts[5, j],
             blk_parts[6, j], blk_parts[7, j], blk_parts[8, j], blk_parts[9, j], blk_parts[10, j],
             blk_parts[11, j]) = parts
            blk_qd[0, j], blk_qd[1, j], blk_qd[2, j], blk_qd[3, j], blk_qd[4, j], blk_qd[5, j] = rates
            blk_qdd[0, j], blk_qdd[1, j], blk_qdd[2, j], blk_qdd[3, j], blk_qdd[4, j], blk_qdd[5, j] = accs
            blk_viol[j] = violation
            blk_sing[j] = sing
        # then a sample at a time into the outputs (and the angles' arctangents, if wanted)
        for j in range(n):
            cj, tj = blk_cs[:, j], blk_parts[:, j]
            sample = ((cj[0], cj[1], cj[2], cj[3], cj[4], cj[5], cj[6], cj[7], cj[8], cj[9], cj[10], cj[11]),
                      blk_viol[j],
                      (tj[0], tj[1], tj[2], tj[3], tj[4], tj[5], tj[6], tj[7], tj[8], tj[9], tj[10], tj[11]),
                      (blk_qd[0, j], blk_qd[1, j], blk_qd[2, j], blk_qd[3, j], blk_qd[4, j], blk_qd[5, j]),
                      (blk_qdd[0, j], blk_qdd[1, j], blk_qdd[2, j], blk_qdd[3, j], blk_qdd[4, j], blk_qdd[5, j]),
                      blk_sing[j])
            _store_leg(2 * (i0 + j) + f, sample, outs)


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _motion_parallel(n_chunks, base, soles, leg, outs):  # pragma: no cover - numba
    m = base[0].shape[0]
    step = (m + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):  # each sample writes only its own rows: the same bits for any split
        _motion_range(ch * step, min(m, (ch + 1) * step), base, soles, leg, outs)


def leg_motion(base: tuple[np.ndarray, ...], soles: tuple[np.ndarray, np.ndarray, np.ndarray], leg: LegArrays,
               cos_sin: bool = False) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
    """Both legs' joint angles, rates and accelerations (…, 12) [rad, rad/s, rad/s²] and reach violation (…, 2)
    [m] for a base motion and flat soles (world frame), compiled in one pass.

    Args:
        base: (position (…, 3) [m], rotation world-from-base (…, 3, 3), velocity [m/s], acceleration [m/s²],
            angular velocity ω [rad/s], angular acceleration ω̇ [rad/s²], each (…, 3)), world frame.
        soles: sole position, velocity, acceleration (…, 2, 3) [m, m/s, m/s²] (left, right; flat soles).
        leg: the legs' geometry (:func:`leg_arrays`).
        cos_sin: return the angles' cosines and sines ``(cos q, sin q)`` (each (…, 12)) in place of q, without
            the angles (what Newton–Euler needs: :func:`rungait.dynamics.inverse_dynamics`'s ``cos_sin``).

    The ankle target relative to the hip, in the base frame, is u = Rᵀ(s + h ẑ − p) − hip, with
    u̇ = Rᵀ(ṡ − ṗ) − ω_b × u and ü = Rᵀ(s̈ − p̈) − ω_b × Rᵀ(ṡ − ṗ) − ω̇_b × u − ω_b × u̇ (ω_b = Rᵀω); the foot
    twist relative to the base is (u̇, −ω_b). Then :func:`leg_ik_rates` per leg.

    A leg whose Jacobian is exactly singular (an ankle target within about a nanometre of the hip folds the knee
    completely when thigh = shank) gets NaN rates and accelerations, never an exception: the planner's steps drop
    non-finite corrections and the evaluation scores such a gait infeasible (its ``finite`` constraint).
    """
    pos, rot, vel, acc, w, wd = base
    shape = np.broadcast_shapes(pos.shape[:-1], rot.shape[:-2], soles[0].shape[:-2])
    m = math.prod(shape)
    bases = (_flat(pos, shape, m, 3), _flat(rot, shape, m, 3, 3), _flat(vel, shape, m, 3), _flat(acc, shape, m, 3),
             _flat(w, shape, m, 3), _flat(wd, shape, m, 3))
    sole = (_flat(soles[0], shape, m, 2, 3), _flat(soles[1], shape, m, 2, 3), _flat(soles[2], shape, m, 2, 3))
    q, qd, qdd = np.empty((0 if cos_sin else 2 * m, 6)), np.empty((2 * m, 6)), np.empty((2 * m, 6))
    cq, sq = (np.empty((2 * m, 6)), np.empty((2 * m, 6))) if cos_sin else (q[:0], q[:0])
    viol = np.empty(2 * m)
    singular = np.zeros(2 * m, dtype=np.bool_)
    outs = (q, qd, qdd, viol, singular, cq, sq)
    n_chunks = min(numba.get_num_threads(), (2 * m) // PARALLEL_MIN_SAMPLES)
    if n_chunks >= 2:
        _motion_parallel(n_chunks, bases, sole, leg, outs)
    else:
        _motion_range(0, m, bases, sole, leg, outs)
    if singular.any():
        qd[singular] = np.nan
        qdd[singular] = np.nan
    angles = (cq.reshape(shape + (12,)), sq.reshape(shape + (12,))) if cos_sin else q.reshape(shape + (12,))
    return angles, qd.reshape(shape + (12,)), qdd.reshape(shape + (12,)), viol.reshape(shape + (2,))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _phase_at(bounds, coef, p, t, ax):  # pragma: no cover - numba
    """Value, d/dt and d²/dt² of axis ``ax`` of gait ``p``'s piecewise polynomial at time ``t`` (a time on a
    boundary takes the later phase)."""
    n_inner = bounds.shape[1] - 2
    deg = coef.shape[3]
    ph = 0
    for j in range(n_inner):
        if t >= bounds[p, j + 1]:
            ph += 1
    t0 = bounds[p, ph]
    dur = bounds[p, ph + 1] - t0
    s = (t - t0) / dur
    # Horner for the value, the first derivative and half the second, in one pass
    y = coef[p, ph, ax, deg - 1]
    d1 = 0.0
    d2 = 0.0
    for j in range(deg - 2, -1, -1):
        d2 = d2 * s + d1
        d1 = d1 * s + y
        y = y * s + coef[p, ph, ax, j]
    return y, d1 / dur, 2.0 * d2 / (dur * dur)


@njit(cache=True, nogil=True, error_model="numpy")
def _phase_poly_rows(lo, hi, bounds, coef, tt, pos, vel, acc):  # pragma: no cover - numba
    n_t = tt.shape[1]
    for p in range(lo, hi):
        for k in range(n_t):
            for ax in range(3):
                pos[p, k, ax], vel[p, k, ax], acc[p, k, ax] = _phase_at(bounds, coef, p, tt[p, k], ax)


@njit(cache=True, nogil=True, error_model="numpy")
def _crossing_rows(bounds, coef, lo, hi, ax, target, rising, steps, out):  # pragma: no cover - numba
    n, e = lo.shape
    for p in range(n):
        for j in range(e):
            a, b = lo[p, j], hi[p, j]
            for _ in range(steps):
                mid = 0.5 * (a + b)
                above = _phase_at(bounds, coef, p, mid, ax)[2] >= target[j]
                if above == rising[j]:
                    b = mid
                else:
                    a = mid
            out[p, j] = b if rising[j] else a


def phase_crossing(bounds: np.ndarray, coef: np.ndarray, lo: np.ndarray, hi: np.ndarray, axis: int,
                   target: np.ndarray, rising: np.ndarray, steps: int) -> np.ndarray:
    """(N, E) the instants [s] in [lo, hi] (N, E) where the second time derivative of axis ``axis`` of the
    piecewise polynomials of :func:`phase_polynomials` crosses ``target`` (E,) (upwards where ``rising`` (E,)),
    by ``steps`` bisection steps each, compiled: ``hi`` (rising) or ``lo`` (falling) where it stays below."""
    lo_, hi_ = (np.ascontiguousarray(v, dtype=np.float64) for v in (lo, hi))
    out = np.empty(lo_.shape)
    _crossing_rows(np.ascontiguousarray(bounds, dtype=np.float64), np.ascontiguousarray(coef, dtype=np.float64),
                   lo_, hi_, int(axis), np.ascontiguousarray(target, dtype=np.float64),
                   np.ascontiguousarray(rising, dtype=np.bool_), int(steps), out)
    return out


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _phase_poly_parallel(n_chunks, bounds, coef, tt, pos, vel, acc):  # pragma: no cover - numba
    n = tt.shape[0]
    step = (n + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):
        _phase_poly_rows(ch * step, min(n, (ch + 1) * step), bounds, coef, tt, pos, vel, acc)


def phase_polynomials(bounds: np.ndarray, coef: np.ndarray, t: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Piecewise polynomials in normalised phase time: value, d/dt and d²/dt² (N, T, 3) at times ``t`` (N, T) [s].

    ``bounds`` (N, P + 1) are the phase boundaries [s] and ``coef`` (N, P, 3, D) the ascending coefficients of
    each phase's polynomial in s = (t − t₀)/(t₁ − t₀); a time on a boundary takes the later phase.
    """
    bounds = np.ascontiguousarray(bounds, dtype=np.float64)
    coef = np.ascontiguousarray(coef, dtype=np.float64)
    tt = np.ascontiguousarray(t, dtype=np.float64)
    n, n_t = tt.shape
    if bounds.shape[0] != n or coef.shape[:2] != (n, bounds.shape[1] - 1) or coef.shape[2] != 3:
        raise ValueError(f"inconsistent shapes: bounds {bounds.shape}, coef {coef.shape}, t {tt.shape}")
    pos, vel, acc = (np.empty((n, n_t, 3)) for _ in range(3))
    n_chunks = min(numba.get_num_threads(), n, (n * n_t) // PARALLEL_MIN_SAMPLES)
    if n_chunks >= 2:
        _phase_poly_parallel(n_chunks, bounds, coef, tt, pos, vel, acc)
    else:
        _phase_poly_rows(0, n, bounds, coef, tt, pos, vel, acc)
    return pos, vel, acc


@njit(cache=True, nogil=True, error_model="numpy")
def _euler_rows(e, ed, edd, rates, rot, quat, w, wd):  # pragma: no cover - numba
    """Rows of :func:`euler_kinematics`: R (and with ``rates`` the quaternion, ω, ω̇) of ZYX angles, row by row."""
    for i in range(e.shape[0]):
        ph, th, ps = e[i, 0], e[i, 1], e[i, 2]
        cf, sf, ct, st, cp, sp = math.cos(ph), math.sin(ph), math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
        rot[i, 0, 0], rot[i, 0, 1], rot[i, 0, 2] = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
        rot[i, 1, 0], rot[i, 1, 1], rot[i, 1, 2] = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
        rot[i, 2, 0], rot[i, 2, 1], rot[i, 2, 2] = -st, ct * sf, ct * cf
        if not rates:
            continue
        dph, dth, dps = ed[i, 0], ed[i, 1], ed[i, 2]
        ddph, ddth, ddps = edd[i, 0], edd[i, 1], edd[i, 2]
        c1, s1, c2, s2 = math.cos(ph / 2), math.sin(ph / 2), math.cos(th / 2), math.sin(th / 2)
        c3, s3 = math.cos(ps / 2), math.sin(ps / 2)
        quat[i, 0] = s1 * c2 * c3 - c1 * s2 * s3
        quat[i, 1] = c1 * s2 * c3 + s1 * c2 * s3
        quat[i, 2] = c1 * c2 * s3 - s1 * s2 * c3
        quat[i, 3] = c1 * c2 * c3 + s1 * s2 * s3
        w[i, 0] = -sp * dth + cp * ct * dph
        w[i, 1] = cp * dth + sp * ct * dph
        w[i, 2] = dps - st * dph
        wd[i, 0] = -cp * dps * dth - sp * ddth - sp * dps * ct * dph - cp * st * dth * dph + cp * ct * ddph
        wd[i, 1] = -sp * dps * dth + cp * ddth + cp * dps * ct * dph - sp * st * dth * dph + sp * ct * ddph
        wd[i, 2] = ddps - ct * dth * dph - st * ddph


def euler_kinematics(e: np.ndarray, ed: np.ndarray | None = None, edd: np.ndarray | None = None
                     ) -> tuple[np.ndarray, ...]:
    """ZYX Euler angles e = (roll φ, pitch θ, yaw ψ) (…, 3) [rad] → R = Rz(ψ)Ry(θ)Rx(φ) (…, 3, 3); with the rates
    ė [rad/s] and ë [rad/s²] (…, 3) also the unit quaternion ``x y z w`` (…, 4), the world angular velocity ω
    (…, 3) [rad/s] and acceleration ω̇ (…, 3) [rad/s²]. Compiled, one row per loop iteration."""
    e = np.asarray(e, dtype=np.float64)
    shape = e.shape[:-1]
    m = math.prod(shape)
    ee = _flat(e, shape, m, 3)
    rates = ed is not None and edd is not None
    eds = _flat(ed, shape, m, 3) if ed is not None and edd is not None else ee
    edds = _flat(edd, shape, m, 3) if ed is not None and edd is not None else ee
    rot = np.empty((m, 3, 3))
    quat, w, wd = (np.empty((m, 4)), np.empty((m, 3)), np.empty((m, 3))) if rates else \
        (np.empty((0, 4)), np.empty((0, 3)), np.empty((0, 3)))
    _euler_rows(ee, eds, edds, rates, rot, quat, w, wd)
    if not rates:
        return (rot.reshape(shape + (3, 3)),)
    return rot.reshape(shape + (3, 3)), quat.reshape(shape + (4,)), w.reshape(shape + (3,)), wd.reshape(shape + (3,))


@njit(cache=True, nogil=True, error_model="numpy")
def _matvec_rows(m, v, out):  # pragma: no cover - numba
    for i in range(m.shape[0]):
        for r in range(m.shape[1]):
            s = m[i, r, 0] * v[i, 0]
            for k in range(1, m.shape[2]):
                s = s + m[i, r, k] * v[i, k]
            out[i, r] = s


def matvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Matrix (…, r, c) times vector (…, c) → (…, r), one row per loop iteration, the products summed left to
    right (the same bits whatever the leading shape, unlike a BLAS or SIMD path chosen by shape and alignment)."""
    shape = np.broadcast_shapes(m.shape[:-2], v.shape[:-1])
    n_r, n_c = m.shape[-2:]
    rows = math.prod(shape)
    out = np.empty((rows, n_r))
    _matvec_rows(_flat(m, shape, rows, n_r, n_c), _flat(v, shape, rows, n_c), out)
    return out.reshape(shape + (n_r,))


@njit(cache=True, nogil=True, error_model="numpy")
def _normal_rows(g, w, r, a, b, with_matrix):  # pragma: no cover - numba
    n_m, n_z = g.shape[1], g.shape[2]
    for i in range(g.shape[0]):
        for p in range(n_z):
            sb = 0.0
            for m in range(n_m):
                sb = sb + g[i, m, p] * w[i, m] * r[i, m]
            b[i, p] = sb
            if not with_matrix:
                continue
            for q in range(p, n_z):
                sa = 0.0
                for m in range(n_m):
                    sa = sa + g[i, m, p] * w[i, m] * g[i, m, q]
                a[i, p, q] = sa
                a[i, q, p] = sa


def normal_equations(g: np.ndarray, w: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The normal equations of weighted least squares per batch row: A = Gᵀ W G (N, Z, Z) and b = Gᵀ W r (N, Z)
    for G (N, M, Z), weights w (N, M) and residuals r (N, M), summed left to right over M (the same bits whatever
    the batch, unlike a BLAS path chosen by shape, alignment and thread count)."""
    return _normal(g, w, r, True)


def normal_rhs(g: np.ndarray, w: np.ndarray, r: np.ndarray) -> np.ndarray:
    """b = Gᵀ W r of :func:`normal_equations` alone, the same bits, for a G and w whose A does not change."""
    return _normal(g, w, r, False)[1]


def _normal(g: np.ndarray, w: np.ndarray, r: np.ndarray, with_matrix: bool) -> tuple[np.ndarray, np.ndarray]:
    g = np.ascontiguousarray(g, dtype=np.float64)
    w = np.ascontiguousarray(w, dtype=np.float64)
    r = np.ascontiguousarray(r, dtype=np.float64)
    if g.ndim != 3 or w.shape != g.shape[:2] or r.shape != g.shape[:2]:
        raise ValueError(f"normal_equations needs G (N, M, Z) and w, r (N, M), got {g.shape}, {w.shape}, {r.shape}")
    n, _, n_z = g.shape
    a, b = np.empty((n, n_z, n_z) if with_matrix else (0, 0, 0)), np.empty((n, n_z))
    _normal_rows(g, w, r, a, b, with_matrix)
    return a, b


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _horner(c, r, s):  # pragma: no cover - numba
    """Row r of the ascending coefficients c (R, D) at s, by Horner's rule from the highest power (no fused
    multiply-add: the same bits as numpy's ``y * s + c``)."""
    deg = c.shape[1]
    y = c[r, deg - 1] * 1.0
    for j in range(deg - 2, -1, -1):
        y = y * s + c[r, j]
    return y


@njit(cache=True, nogil=True, error_model="numpy")
def _horner_rows(c, s, out):  # pragma: no cover - numba
    for r in range(c.shape[0]):
        out[r] = _horner(c, r, s[r])


@njit(cache=True, nogil=True, error_model="numpy")
def _horner_at(c, s, out):  # pragma: no cover - numba
    for r in range(c.shape[0]):
        out[r] = _horner(c, r, s)


@njit(cache=True, nogil=True, error_model="numpy")
def _horner_grid(c, s, out):  # pragma: no cover - numba
    for r in range(c.shape[0]):
        for k in range(s.shape[0]):
            out[r, k] = _horner(c, r, s[k])


def polynomial_values(c: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Polynomials with ascending coefficients c (…, D) at s, broadcast against c[..., 0]; compiled Horner
    (:func:`polynomial_grid` for every row at every point of one grid)."""
    c = np.asarray(c, dtype=np.float64)
    d = c.shape[-1]
    if np.ndim(s) == 0:
        shape = c.shape[:-1]
        m = math.prod(shape)
        out = np.empty(m)
        _horner_at(np.ascontiguousarray(c).reshape(m, d), float(s), out)
        return out.reshape(shape)
    shape = np.broadcast_shapes(c.shape[:-1], np.shape(s))
    m = math.prod(shape)
    out = np.empty(m)
    _horner_rows(_flat(c, shape, m, d), _flat(np.asarray(s), shape, m), out)
    return out.reshape(shape)


def polynomial_grid(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Polynomials with ascending coefficients c (…, D) at every point of s (M,): (…, M), compiled Horner."""
    c = np.asarray(c, dtype=np.float64)
    shape, d = c.shape[:-1], c.shape[-1]
    m = math.prod(shape)
    out = np.empty((m, np.shape(s)[0]))
    _horner_grid(np.ascontiguousarray(c).reshape(m, d), np.ascontiguousarray(s, dtype=np.float64), out)
    return out.reshape(shape + (out.shape[1],))


@njit(cache=True, nogil=True, error_model="numpy")
def _zero_end_rows(t, a, e, v):  # pragma: no cover - numba
    n, m, d = a.shape
    for i in range(n):
        span = t[i, m - 1] - t[i, 0]
        for k in range(d):
            v[i, 0, k] = 0.0
            e[i, 0, k] = 0.0
            for j in range(1, m):  # trapezoids summed in order, as numpy's cumsum
                h = 0.5 * (t[i, j] - t[i, j - 1])
                inc = h * (a[i, j, k] + a[i, j - 1, k])
                v[i, j, k] = inc if j == 1 else v[i, j - 1, k] + inc
                inc = h * (v[i, j, k] + v[i, j - 1, k])
                e[i, j, k] = inc if j == 1 else e[i, j - 1, k] + inc
            rate = -e[i, m - 1, k] / span
            for j in range(m):
                e[i, j, k] = e[i, j, k] + rate * (t[i, j] - t[i, 0])
                v[i, j, k] = v[i, j, k] + rate


def integrate_to_zero(t: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Twice integrate accelerations a (N, M, D) over times t (N, M) from zero (trapezoid rule), then add the
    constant rate that brings the angle back to zero at the last time: angles and rates (N, M, D); compiled."""
    t = np.ascontiguousarray(t, dtype=np.float64)
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim != 3 or t.shape != a.shape[:2]:
        raise ValueError(f"t must be (N, M) and a (N, M, D), got {t.shape} and {a.shape}")
    e, v = np.empty(a.shape), np.empty(a.shape)
    _zero_end_rows(t, a, e, v)
    return e, v


@njit(cache=True, nogil=True, error_model="numpy")
def _poly_mul_rows(a, b, out):  # pragma: no cover - numba
    """out ← a·b row by row for ascending coefficients (R, D), truncated to D terms; the terms of b above its
    highest coefficient that is non-zero in any row are skipped, and the products are added in order of b's
    power (numpy's ``out[..., j:] += a[..., :D − j] * b[..., j]``, so the same bits)."""
    n, d = a.shape
    nb = 1
    for r in range(n):
        for j in range(d):
            if b[r, j] != 0.0 and j + 1 > nb:
                nb = j + 1
    for r in range(n):
        for k in range(d):
            out[r, k] = 0.0
        for j in range(nb):
            for k in range(d - j):
                out[r, j + k] += a[r, k] * b[r, j]


def polynomial_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The product of polynomials with ascending coefficients a, b (…, D), truncated to D coefficients and
    broadcast over the leading axes; compiled."""
    shape = np.broadcast_shapes(np.shape(a), np.shape(b))
    d = shape[-1]
    m = math.prod(shape[:-1])
    out = np.empty((m, d))
    _poly_mul_rows(_flat(a, shape[:-1], m, d), _flat(b, shape[:-1], m, d), out)
    return out.reshape(shape)
