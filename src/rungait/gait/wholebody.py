"""The whole body from the CoM plan: the base solved from the CoM, the trunk rotated so that the angular momentum
about the CoM is conserved in flight (resolved momentum control, Kajita et al., IROS 2003).

The procedure, on a planning grid of nodes (every phase boundary plus a fixed number of nodes per phase):

=====  ======================================================================================================
step   what
=====  ======================================================================================================
1      trunk orientation e = (roll, pitch, yaw) [rad] (ZYX), nominally (0, θ_trunk ramp, 0)
2      base position p [m] from the CoM: p ← p + K⁻¹(c_plan − c(p, e, soles)), a fixed point over leg IK and
       forward kinematics (K: the CoM's sensitivity to the base with the soles held, a constant of the robot)
3      a clamped quintic spline through the nodes' (p, e) (C⁴ inside a phase, C² where one starts:
       :class:`~rungait.gait.spline.ClampedQuinticSpline`) gives ṗ, p̈, ė, ë; the legs follow by IK and the leg
       Jacobian (:func:`joint_motion`)
4      at the flight nodes, Newton–Euler gives the wrench W the motion would need; W is affine in the base
       acceleration a_b = (p̈, ω̇), W = W₀ + A a_b with A from six unit accelerations at zero velocity (the
       centroidal momentum matrix of the body with its soles following their plan). The Newton step
       δa = −A⁻¹W, integrated twice from each take-off (δe = δė = 0 there), corrects the flight trunk
       orientation; in the next stance a quintic returns it to nominal by take-off, matching angle, rate and
       acceleration at both ends. Steps 2–4 repeat ``momentum_iterations`` times.
5      in single support: a trunk-yaw correction, zero with rate and acceleration at the stance ends (and at the
       start a yaw the start's double support builds up), that minimises the stance feet's friction use, the
       yaw moment about the ZMP over the rigid sole's limit (``stance_yaw_iterations`` damped Gauss–Newton
       steps, :func:`_stance_yaw`); then the base is re-solved
=====  ======================================================================================================

At the fixed point W = 0 at every flight node: c̈ = g and L̇_G = 0. Between nodes the spline interpolates; the
residual there is measured, not assumed (tests/test_gait_physics.py, docs/model.md §4).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..dynamics.friction import rigid_yaw_bounds
from ..dynamics.kinematics import tree_arrays
from ..dynamics.newton_euler import InverseDynamics, inverse_dynamics
from ..dynamics.zmp import FZ_MIN_FRACTION, zmp_and_yaw
from ..robot import Robot
from ..robot.mjcf import sole_contact
from ..threads import map_rows
from ._kernels import (
    euler_kinematics,
    integrate_to_zero,
    leg_arrays,
    leg_motion,
    matvec,
    normal_equations,
    normal_rhs,
    polynomial_grid,
    solve_base_nodes,
)
from .com import ComPlan, quintic_hermite, standing_offset
from .feet import sole_motion
from .spline import ClampedQuinticSpline
from .timeline import PHASE_DOUBLE, PHASE_FLIGHT, PHASE_STANCE, GaitOptions, Timeline

__all__ = ["BaseMotion", "BasePlan", "euler_motion", "euler_rotation", "joint_motion", "phase_breaks", "plan_nodes",
           "resolve_base", "nominal_orientation"]

_YAW_EXCURSION = 0.2  # [rad]: an rms trunk yaw that weighs like 5 % of the friction limit used (rms)
_YAW_TERMS = 2  # interior shape functions per stance of the trunk-yaw correction
_YAW_STRIDE = 2  # the stance-yaw loop evaluates every second stance node
_YAW_DAMPING = 0.5  # the share of the Gauss–Newton step of the stance trunk yaw taken per iteration
_BASE_ITERATIONS = 1  # fixed-point iterations of the base position per momentum iteration (first: twice as many)


@dataclass(frozen=True, eq=False)
class BaseMotion:
    """Base (trunk) motion, world frame, shapes (N, T, …): position p [m], ṗ [m/s], p̈ [m/s²], rotation (world
    from base), quaternion ``x y z w``, ω [rad/s], ω̇ [rad/s²]."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    rot: np.ndarray
    quat: np.ndarray
    ang_vel: np.ndarray
    ang_acc: np.ndarray


def euler_motion(e: np.ndarray, ed: np.ndarray, edd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                          np.ndarray]:
    """ZYX Euler angles e = (roll φ, pitch θ, yaw ψ) with rates: rotation R = Rz(ψ)Ry(θ)Rx(φ) (…, 3, 3), unit
    quaternion ``x y z w`` (…, 4), world angular velocity ω (…, 3) [rad/s] and acceleration ω̇ (…, 3) [rad/s²]
    (compiled: :func:`rungait.gait._kernels.euler_kinematics`)."""
    rot, quat, w, wd = euler_kinematics(e, ed, edd)
    return rot, quat, w, wd


def euler_rotation(e: np.ndarray) -> np.ndarray:
    """The rotation R = Rz(ψ)Ry(θ)Rx(φ) (…, 3, 3) of ZYX Euler angles e = (roll φ, pitch θ, yaw ψ) (…, 3) [rad]:
    :func:`euler_motion`'s first output, without the rates."""
    return euler_kinematics(e)[0]


def _euler_from_omega(e: np.ndarray, w: np.ndarray) -> np.ndarray:
    """ė for a world angular velocity ω at ZYX angles e (the inverse of ω = E(e) ė)."""
    th, ps = e[..., 1], e[..., 2]
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
    dph = (cp * w[..., 0] + sp * w[..., 1]) / ct
    dth = -sp * w[..., 0] + cp * w[..., 1]
    dps = w[..., 2] + st * dph
    return np.stack([dph, dth, dps], axis=-1)


def joint_motion(robot: Robot, base: BaseMotion, sole_pos: np.ndarray, sole_vel: np.ndarray, sole_acc: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint angles, rates and accelerations (…, 12) [rad, rad/s, rad/s²] and the reach violation (…, 2) [m] of
    the legs for a base motion and flat soles (…, 2, 3) (world-fixed orientation: the identity); compiled
    (:func:`rungait.gait._kernels.leg_motion`)."""
    return leg_motion((base.pos, base.rot, base.vel, base.acc, base.ang_vel, base.ang_acc),
                      (sole_pos, sole_vel, sole_acc), leg_arrays(robot))


def nominal_orientation(t: np.ndarray, theta: np.ndarray, options: GaitOptions) -> tuple[np.ndarray, ...]:
    """Trunk Euler angles (roll, pitch, yaw) and rates (N, T, 3) of the plan before the momentum correction: the
    pitch ramps C² from 0 to θ_trunk over the start's double support and back over the stop's, roll = yaw = 0."""
    t_st, end = options.step_time, options.duration
    tt = np.broadcast_to(np.asarray(t, dtype=float), (theta.shape[0], np.shape(t)[-1]))
    up = np.clip(tt / t_st, 0.0, 1.0)
    down = np.clip((end - tt) / t_st, 0.0, 1.0)
    w = up**3 * (10 - 15 * up + 6 * up**2) * down**3 * (10 - 15 * down + 6 * down**2)
    dw_up = np.where((tt > 0) & (tt < t_st), 30 * up**2 * (1 - up) ** 2 / t_st, 0.0)
    dw_dn = np.where((tt > end - t_st) & (tt < end), -30 * down**2 * (1 - down) ** 2 / t_st, 0.0)
    ddw_up = np.where((tt > 0) & (tt < t_st), 60 * up * (1 - up) * (1 - 2 * up) / t_st**2, 0.0)
    ddw_dn = np.where((tt > end - t_st) & (tt < end), 60 * down * (1 - down) * (1 - 2 * down) / t_st**2, 0.0)
    # the two ramps never overlap (the procedure has running steps between them)
    dw, ddw = dw_up + dw_dn, ddw_up + ddw_dn
    e, ed, edd = (np.zeros(tt.shape + (3,)) for _ in range(3))
    e[..., 1], ed[..., 1], edd[..., 1] = theta[:, None] * w, theta[:, None] * dw, theta[:, None] * ddw
    return e, ed, edd


def node_fractions(m: int) -> np.ndarray:
    """(m,) where a phase's m planning nodes sit, as fractions of the phase [-] (the first at its start): half
    uniform, half Chebyshev, denser at the phase ends. The same numbers for every gait."""
    u = np.arange(m) / m
    return 0.5 * u + 0.25 * (1.0 - np.cos(np.pi * u))


def plan_nodes(tl: Timeline, options: GaitOptions) -> tuple[np.ndarray, np.ndarray]:
    """Planning grid: node times (N, K) [s] and, per node, the phase index (K,) (a boundary node belongs to the
    phase it starts; the last node to the last phase)."""
    per_kind = {PHASE_DOUBLE: options.nodes_per_double, PHASE_STANCE: options.nodes_per_stance,
                PHASE_FLIGHT: options.nodes_per_flight}
    times, phase = [], []
    for ph, kind in enumerate(tl.kind):
        m = per_kind[int(kind)]
        s = node_fractions(m)
        t0, t1 = tl.bounds[:, ph], tl.bounds[:, ph + 1]
        times.append(t0[:, None] + (t1 - t0)[:, None] * s[None, :])
        phase += [ph] * m
    times.append(tl.bounds[:, -1:])
    phase.append(tl.n_phases - 1)
    return np.concatenate(times, axis=1), np.array(phase, dtype=np.int64)


def solve_base(robot: Robot, com: np.ndarray, rot: np.ndarray, sole: np.ndarray, guess: np.ndarray,
               iterations: int, inv: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Base positions (…, 3) [m] that put the whole-body CoM at ``com`` for the given trunk rotations and soles,
    and the inverse Jacobian used.

    Chord Newton: the inverse of the 3 × 3 Jacobian ∂c/∂p (forward differences at the guess unless ``inv`` is
    given) is reused by every iteration, so the error shrinks by a constant factor < 1 per iteration near the
    solution. Compiled, one node per loop iteration (:func:`rungait.gait._kernels.solve_base_nodes`).
    """
    return solve_base_nodes(com, rot, sole, guess, iterations, leg_arrays(robot), tree_arrays(robot), inv)


def _spline_motion(nodes: np.ndarray, p: np.ndarray, e: np.ndarray, t: np.ndarray, breaks: np.ndarray
                   ) -> BaseMotion:
    """Clamped quintic spline of (p, e) through the nodes (at rest at both ends, C² only at ``breaks``),
    evaluated at ``t``."""
    return _evaluate_motion(ClampedQuinticSpline.fit(nodes, np.concatenate([p, e], axis=-1), breaks=breaks), t)


def phase_breaks(phase: np.ndarray) -> np.ndarray:
    """(K,) bool: the nodes where a phase starts (the contact changes), where the base spline is only C²."""
    out = np.zeros(phase.shape, dtype=bool)
    out[1:-1] = phase[1:-1] != phase[:-2]
    return out


def _evaluate_motion(spline: ClampedQuinticSpline, t: np.ndarray) -> BaseMotion:
    """The base motion of a spline of (p, e) at ``t``."""
    return _motion_of(*spline.evaluate(t))


def _motion_of(y: np.ndarray, dy: np.ndarray, ddy: np.ndarray) -> BaseMotion:
    """The base motion of (p, e) (…, 6) and its first two time derivatives."""
    rot, quat, w, wd = euler_motion(y[..., 3:], dy[..., 3:], ddy[..., 3:])
    return BaseMotion(y[..., :3], dy[..., :3], ddy[..., :3], rot, quat, w, wd)


class _Motion:
    """The fields inverse_dynamics reads, from a base motion and joint motion."""

    def __init__(self, base: BaseMotion, q: np.ndarray | None, qd: np.ndarray, qdd: np.ndarray,
                 contact: np.ndarray):
        self.base_pos, self.base_rot, self.base_ang_vel = base.pos, base.rot, base.ang_vel
        self.base_lin_acc, self.base_ang_acc = base.acc, base.ang_acc
        self.q, self.qd, self.qdd, self.contact = q, qd, qdd, contact


def _needed(robot: Robot, base: BaseMotion, soles: tuple[np.ndarray, np.ndarray, np.ndarray],
            contact: np.ndarray | None = None) -> InverseDynamics:
    """At nodes (…): the inverse dynamics of the motion, with its ground wrench W (…, 6) [N, N·m about the origin]
    (in flight: the residual) and its contact wrenches split over the feet in ``contact`` (…, 2) (default: none).
    The legs follow by :func:`joint_motion`'s kernel, which gives the joint angles' cosines and sines (cos q, sin q)
    in place of q: all Newton–Euler needs, without the IK's arctangents and the tree's sines."""
    cs, qd, qdd, _ = leg_motion((base.pos, base.rot, base.vel, base.acc, base.ang_vel, base.ang_acc), soles,
                                leg_arrays(robot), cos_sin=True)
    if contact is None:
        contact = np.zeros(qd.shape[:-1] + (2,), dtype=bool)
    return inverse_dynamics(_Motion(base, None, qd, qdd, contact), robot, cos_sin=cs)


def _wrench_map(robot: Robot, base: BaseMotion, pos: np.ndarray, axes: tuple[int, ...] = tuple(range(6))
                ) -> np.ndarray:
    """A (…, 6, len(axes)) with W(a_b + δa) = W(a_b) + A δa for base accelerations δa = (δp̈, δω̇) [m/s², rad/s²]
    with the soles' motion held: the centroidal momentum matrix of the body whose soles follow their plan (the
    columns ``axes`` of it)."""
    # unit accelerations at zero velocity: one variant per axis stacked in front of a first one without
    k = len(axes) + 1
    unit = np.zeros((k,) + base.pos.shape[:-1] + (6,))
    for i, ax in enumerate(axes):
        unit[i + 1, ..., ax] = 1.0
    zero3 = np.zeros((k,) + base.pos.shape)
    rot_k = np.broadcast_to(base.rot, (k,) + base.rot.shape)
    pos_k = np.broadcast_to(base.pos, (k,) + base.pos.shape)
    still = BaseMotion(pos_k, zero3, unit[..., :3], rot_k, np.zeros((k,) + base.quat.shape), zero3, unit[..., 3:])
    z2 = np.zeros((k,) + pos.shape)
    w_k = _needed(robot, still, (np.broadcast_to(pos, z2.shape), z2, z2)).ground_wrench
    return np.moveaxis(w_k[1:] - w_k[:1], 0, -1)  # (…, 6 wrench, len(axes) acceleration)


def _hermite(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, v1: np.ndarray, a1: np.ndarray,
             dur: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Quintic from (p0, v0, a0) at s = 0 to (p1, v1, a1) at s = 1 over ``dur`` [s] (each (N, 3): angle, rate,
    acceleration), at s (M,): (N, M, 3)."""
    coef = quintic_hermite(p0, v0, a0, p1, v1, a1, dur[:, None])  # (N, 3, D)
    return np.swapaxes(polynomial_grid(coef, s), 1, 2)


def _integrate(t: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Twice integrate accelerations a (N, M, D) over times t (N, M) from zero (trapezoid rule), then add the
    constant rate that makes the angle zero again at the last node: angles and rates (N, M, D) (compiled:
    :func:`rungait.gait._kernels.integrate_to_zero`)."""
    return integrate_to_zero(t, a)


def _correction(tl: Timeline, nodes: np.ndarray, phase: np.ndarray, dedd: np.ndarray) -> np.ndarray:
    """Trunk-angle increments (N, K, 3) [rad] from angular-acceleration corrections ``dedd`` at the flight nodes.

    Each flight: twice integrated from its take-off, with the take-off rate that brings the trunk back to its
    orientation at landing (the flight swings it symmetrically). Each stance: a quintic that matches angle, rate
    and acceleration of the flights on both sides (the foot supplies that moment). The running trunk
    pitch oscillation is centred on the nominal lean; the start and stop stances blend into and out of it.
    """
    n = nodes.shape[0]
    out = np.zeros(nodes.shape + (3,))
    zero = np.zeros((n, 3))
    ends: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    starts: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for ph in range(tl.n_phases):
        if tl.kind[ph] != PHASE_FLIGHT:
            continue
        idx = np.nonzero(phase == ph)[0]
        idx = np.append(idx, idx[-1] + 1)  # the landing node
        t = nodes[:, idx]
        e, v = _integrate(t, dedd[:, idx])
        out[:, idx[:-1]] = e[:, :-1]
        a = dedd[:, idx]
        ends[ph] = (e[:, -1], v[:, -1], a[:, -1])
        starts[ph] = (v[:, 0], a[:, 0])
    stances = [ph for ph in range(tl.n_phases) if tl.kind[ph] == PHASE_STANCE]
    first, stop = stances[0], stances[-1]

    def blend(ph: int, p0: np.ndarray, p1: np.ndarray) -> None:
        idx = np.nonzero(phase == ph)[0]
        t0, t1 = tl.bounds[:, ph], tl.bounds[:, ph + 1]
        _, v0, a0 = ends.get(ph - 1, (zero,) * 3)
        v1, a1 = starts.get(ph + 1, (zero,) * 2)
        # the nodes' own fractions of the phase, the same for every gait (recovering them from the node times as
        # (t − t0)/(t1 − t0) differs per gait by rounding, and one row's would serve the whole batch)
        out[:, idx] = _hermite(p0, v0, a0, p1, v1, a1, t1 - t0, node_fractions(idx.size))

    for ph in stances[1:-1]:
        blend(ph, zero, zero)
    # centre the running trunk pitch oscillation on the nominal lean: the flights and the running stances move by
    # the mean pitch increment over them, the start and stop stances blend into and out of that offset
    running = (phase > first) & (phase < stop)
    offset = zero.copy()
    # a C-contiguous copy: numpy sums each row pairwise whatever the batch (the fancy-indexed view is F-ordered, and
    # numpy's order of summation over it depends on how many rows there are: a gait's plan then depended on its batch)
    offset[:, 1] = np.ascontiguousarray(out[:, running, 1]).mean(axis=1)
    out[:, running, 1] -= offset[:, 1:2]
    blend(first, zero, -offset)
    blend(stop, -offset, zero)
    return out


def _yaw_design(tl: Timeline, nodes: np.ndarray, phase: np.ndarray, k: int, m_st: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """The linear map from the trunk-yaw correction's coefficients z (N, Z) to its angle at every node and to its
    second time derivative at the single-support stance nodes.

    On every single-support stance (normalised time s): k shape functions s^(3+i)(1 − s)³ that vanish with two
    derivatives at both ends, so the flights and their boundary states are untouched. The start's first stance
    may in addition begin with a trunk-yaw angle, rate and acceleration (ψ₀, r₀, a₀) that the start's double
    support builds up from rest (quintic Hermite functions): the first swing's forward acceleration, right after
    the foot lifts, is where the start needs the trunk's counter-rotation most, and only a trunk already turning can
    give it there.

    Returns Φ (N, K, Z) [rad per coefficient] and Φ̈ at the stance nodes (N, S, M, Z) [rad/s² per coefficient]
    (S stances of M nodes each, in order)."""
    n = nodes.shape[0]
    st_ph = np.nonzero(tl.kind == PHASE_STANCE)[0]
    n_s = st_ph.size
    n_z = n_s * k + 3
    phi = np.zeros((n, nodes.shape[1], n_z))
    phi_dd = np.zeros((n, n_s, m_st, n_z))

    def local(ph: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        idx = np.nonzero(phase == ph)[0]
        t0, t1 = tl.bounds[:, ph], tl.bounds[:, ph + 1]
        return idx, (nodes[:, idx] - t0[:, None]) / (t1 - t0)[:, None], (t1 - t0)[:, None]

    for j, ph in enumerate(st_ph):
        idx, u, d = local(int(ph))
        for i in range(k):
            phi[:, idx, j * k + i] = u ** (3 + i) * (1 - u) ** 3
            phi_dd[:, j, :, j * k + i] = ((3 + i) * (2 + i) * u ** (1 + i) * (1 - u) ** 3
                                          - 6 * (3 + i) * u ** (2 + i) * (1 - u) ** 2
                                          + 6 * u ** (3 + i) * (1 - u)) / d**2
    # the start: (ψ₀, r₀, a₀) at the end of its double support, reached from rest and released to zero by the
    # first stance's take-off (each quintic matches angle, rate and acceleration at both ends)
    first = int(st_ph[0])
    if first > 0 and tl.kind[first - 1] == PHASE_DOUBLE:
        c = n_s * k
        idx, u, d = local(first - 1)  # from rest at u = 0 to the state at u = 1
        phi[:, idx, c] = 10 * u**3 - 15 * u**4 + 6 * u**5
        phi[:, idx, c + 1] = d * (-4 * u**3 + 7 * u**4 - 3 * u**5)
        phi[:, idx, c + 2] = d**2 * (0.5 * u**3 - u**4 + 0.5 * u**5)
        idx, u, d = local(first)  # from the state at u = 0 to zero at u = 1
        phi[:, idx, c] = 1 - 10 * u**3 + 15 * u**4 - 6 * u**5
        phi[:, idx, c + 1] = d * (u - 6 * u**3 + 8 * u**4 - 3 * u**5)
        phi[:, idx, c + 2] = d**2 * (0.5 * u**2 - 1.5 * u**3 + 1.5 * u**4 - 0.5 * u**5)
        phi_dd[:, 0, :, c] = (-60 * u + 180 * u**2 - 120 * u**3) / d**2
        phi_dd[:, 0, :, c + 1] = (-36 * u + 96 * u**2 - 60 * u**3) / d
        phi_dd[:, 0, :, c + 2] = 1 - 9 * u + 18 * u**2 - 10 * u**3
    return phi, phi_dd


def _stance_yaw_step(w: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], a_col: np.ndarray, phi: np.ndarray,
                     phi_dd: np.ndarray, h: np.ndarray, h_all: np.ndarray, psi: np.ndarray, weight: float,
                     a_psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The merit (N,) and one damped Gauss–Newton step (N, Z) of the trunk-yaw coefficients that minimise (each gait
    on its own row: no quantity mixes rows)

        J = rms_stance(u) + (0.05 / 0.2 rad) · rms_all(ψ),

    with u = (M_z − m)/h_μ the share of the friction limit that the yaw moment about the ZMP uses (m, h_μ: the
    centre and half width of the rigid sole's friction bounds at μ = 1, so max u is the critical friction), rms
    over the stance time where the ZMP is defined, and ψ the trunk yaw at every node (a trunk that yaws 0.2 rad
    rms costs as much as 5 % of the friction limit). The step minimises the linearised sum of squares.

    ``w`` (N, S, M, 6): the wrenches the motion needs at the stance nodes; ``bounds`` (lower, upper) (N, S, M)
    there [N·m]; ``a_col`` (N, S, M, 6): ∂W/∂ω̇_z (the yaw column of the wrench map at each stance node);
    ``phi``, ``phi_dd``: :func:`_yaw_design`; ``h`` (N, S, M) and ``h_all`` (N, K): quadrature weights [s];
    ``psi`` (N, K) [rad]; ``weight`` m g [N]; ``a_psi`` (N, Z, Z): Φᵀ diag(h_all) Φ (:func:`normal_equations`),
    which does not change between iterations."""
    n = w.shape[0]
    lower, upper = bounds
    half = np.maximum(0.5 * (upper - lower), 0.004 * weight)  # floored: 20 % of m g at a 2 cm yaw radius
    zmp, yaw = zmp_and_yaw(w)
    u = (yaw - 0.5 * (upper + lower)) / half
    px, py = zmp[..., 0], zmp[..., 1]
    # ∂u/∂ψ̈ with the ZMP and the bounds held (a partial derivative: the yaw column of the wrench map moves the
    # ZMP too, which the next iteration sees)
    du = (a_col[..., 5] - px * a_col[..., 1] + py * a_col[..., 0]) / half
    # where the ZMP is undefined (f_z below FZ_MIN_FRACTION m g: touchdown and take-off) nothing is checked
    defined = np.isfinite(u) & np.isfinite(du) & (w[..., 2] > FZ_MIN_FRACTION * weight)
    u, h = np.where(defined, u, 0.0), np.where(defined, h, 0.0)
    g = (np.where(defined, du, 0.0)[..., None] * phi_dd).reshape(n, -1, phi.shape[-1])
    ok = np.isfinite(g).all(axis=(1, 2)) & np.isfinite(psi).all(axis=1)
    g, psi = np.where(ok[:, None, None], g, 0.0), np.where(ok[:, None], psi, 0.0)
    r, hh = u.reshape(n, -1), h.reshape(n, -1)
    lam = (0.05 / _YAW_EXCURSION) ** 2 * np.sum(hh, axis=1) / np.sum(h_all, axis=1)
    a_u, b_u = normal_equations(g, hh, r)
    b_psi = normal_rhs(phi, h_all, psi)
    normal = a_u + lam[:, None, None] * a_psi
    rhs = b_u + lam[:, None] * b_psi
    t_st = np.maximum(np.sum(hh, axis=1), 1e-12)
    cost = np.sqrt(np.sum(hh * r**2, axis=1) / t_st)
    cost += 0.05 / _YAW_EXCURSION * np.sqrt(np.sum(h_all * psi**2, axis=1) / np.sum(h_all, axis=1))
    cost = np.where(ok & np.isfinite(cost), cost, np.inf)
    normal = normal + 1e-12 * np.eye(phi.shape[-1])
    step = np.where(ok[:, None], -_YAW_DAMPING * _solve_rows(normal, rhs), 0.0)
    return cost, step


def _solve_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x (N, Z) with a x = b for each row (a (N, Z, Z), b (N, Z)); a row whose system numpy finds singular (a gait
    the legs cannot follow gives entries of 1e100 and more) gets x = 0, the others the batched solve's exact x."""
    try:
        return np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        x = np.zeros_like(b)
        for i in range(a.shape[0]):  # only on this failure path: find the rows that are solvable
            try:
                x[i] = np.linalg.solve(a[i], b[i])
            except np.linalg.LinAlgError:
                pass
        return x


def _stance_yaw(robot: Robot, options: GaitOptions, tl: Timeline, nodes: np.ndarray, phase: np.ndarray,
                p: np.ndarray, e: np.ndarray, soles: tuple[np.ndarray, ...], breaks: np.ndarray) -> np.ndarray:
    """The trunk angles (N, K, 3) with the stance trunk-yaw correction (:func:`_yaw_design`) that minimises the
    stance feet's friction use (:func:`_stance_yaw_step`), ``stance_yaw_iterations`` damped Gauss–Newton steps.

    Each step is evaluated at the next iteration; a gait whose objective rose goes back half way to its best
    coefficients instead of stepping on, and each gait keeps its best. The base is not re-solved inside the loop
    (a yaw of the trunk about its origin barely moves the CoM; the caller polishes the base afterwards)."""
    n = nodes.shape[0]
    st_ph = np.nonzero(tl.kind == PHASE_STANCE)[0]
    st = np.nonzero(tl.kind[phase] == PHASE_STANCE)[0]
    m_all = options.nodes_per_stance
    phi, phi_dd = _yaw_design(tl, nodes, phase, _YAW_TERMS, m_all)
    # every _YAW_STRIDE-th stance node is evaluated (the correction is smooth; its design holds at every node)
    sel = np.arange(0, m_all, _YAW_STRIDE if m_all >= 2 * _YAW_STRIDE else 1)  # at least two nodes per stance
    m_st = sel.size
    st = st.reshape(st_ph.size, m_all)[:, sel].ravel()
    phi_dd = phi_dd[:, :, sel]
    h_all = np.gradient(nodes, axis=1)
    h_st = np.gradient(nodes[:, st].reshape(n, st_ph.size, m_st), axis=-1)
    st_soles = tuple(x[:, st] for x in soles[:3])
    contact = soles[3][:, st]
    floor = sole_contact(robot)
    weight = robot.total_mass * robot.gravity
    z = best = np.zeros((n, phi.shape[-1]))
    best_cost = np.full(n, np.inf)
    a_yaw = None
    a_psi = normal_equations(phi, h_all, np.zeros(h_all.shape))[0]  # the yaw term's matrix: the same every iteration
    # the loop changes the trunk yaw only: the other five coordinates are fitted and evaluated once (the fit solves
    # each coordinate on its own, so the motion is the same, bit for bit, as a fit of all six per iteration)
    held = ClampedQuinticSpline.fit(nodes, np.concatenate([p, e[..., :2]], axis=-1), breaks=breaks
                                    ).evaluate(nodes[:, st])
    for it in range(options.stance_yaw_iterations + 1):
        yaw = e[..., 2:] + matvec(phi, z)[..., None]
        turned = ClampedQuinticSpline.fit(nodes, yaw, breaks=breaks).evaluate(nodes[:, st])
        motion = _motion_of(*(np.concatenate([h, r], axis=-1) for h, r in zip(held, turned, strict=True)))
        inv_st = _needed(robot, motion, st_soles, contact)  # type: ignore[arg-type]
        w = inv_st.ground_wrench
        zmp = zmp_and_yaw(w)[0]
        bounds = rigid_yaw_bounds(inv_st.contact_wrench, inv_st.sole_pos, inv_st.sole_rot, zmp, 1.0, floor.points,
                                  floor.torsion_length, robot.sole_rectangle)
        if a_yaw is None:  # ∂W/∂ω̇_z at every stance node, from the first iteration's motion
            a_yaw = _wrench_map(robot, motion, st_soles[0], (5,))[..., 0].reshape(n, st_ph.size, m_st, 6)
        shape = (n, st_ph.size, m_st)
        cost, gn = _stance_yaw_step(w.reshape(shape + (6,)), (bounds[0].reshape(shape), bounds[1].reshape(shape)),
                                    a_yaw, phi, phi_dd, h_st, h_all, yaw[..., 0], weight, a_psi)
        better = cost < best_cost
        best_cost = np.where(better, cost, best_cost)
        best = np.where(better[:, None], z, best)
        if it == options.stance_yaw_iterations:
            break
        z = np.where(better[:, None], z + gn, 0.5 * (best + z))
    e = e.copy()
    e[..., 2] += matvec(phi, best)
    return e


@dataclass(frozen=True, eq=False)
class BasePlan:
    """The solved base at the planning nodes: node times (N, K) [s], base positions (N, K, 3) [m], trunk ZYX
    angles (N, K, 3) [rad] and (K,) the nodes where a phase starts (:func:`phase_breaks`); :meth:`motion` splines
    them to any times."""

    nodes: np.ndarray
    pos: np.ndarray
    angles: np.ndarray
    breaks: np.ndarray

    @staticmethod
    def concatenate(parts: list[BasePlan]) -> BasePlan:
        """One plan of the gaits of ``parts`` in order (the parts share their phase breaks)."""
        if len(parts) == 1:
            return parts[0]
        nodes, pos, angles = (np.concatenate([getattr(p, f) for p in parts]) for f in ("nodes", "pos", "angles"))
        return BasePlan(nodes, pos, angles, parts[0].breaks)

    @cached_property
    def spline(self) -> ClampedQuinticSpline:
        """The clamped quintic spline of (p, e) through the nodes (at rest at both ends, C² only at
        :attr:`breaks`), fitted once."""
        with np.errstate(all="ignore"):
            return ClampedQuinticSpline.fit(self.nodes, np.concatenate([self.pos, self.angles], axis=-1),
                                            breaks=self.breaks)

    def motion(self, t: np.ndarray) -> BaseMotion:
        """The base motion at times ``t`` (T,) or (N, T) [s], from :attr:`spline`."""
        with np.errstate(all="ignore"):
            return _evaluate_motion(self.spline, t)


def resolve_base(robot: Robot, options: GaitOptions, tl: Timeline, com: ComPlan, theta: np.ndarray) -> BasePlan:
    """The base solved at the planning nodes (steps 1–5 of the table above). Gaits the legs cannot follow give
    non-finite or wild values, never an exception. Each gait is solved on its own: a batch is split into row chunks
    on threads (:func:`rungait.threads.map_rows`), with the same result bit for bit."""

    def solve(rows: slice) -> BasePlan:
        with np.errstate(all="ignore"):
            return _resolve_base(robot, options, tl.rows(rows), com.rows(rows), theta[rows])

    return BasePlan.concatenate(map_rows(solve, theta.shape[0]))


def _resolve_base(robot: Robot, options: GaitOptions, tl: Timeline, com: ComPlan, theta: np.ndarray) -> BasePlan:
    nodes, phase = plan_nodes(tl, options)
    breaks = phase_breaks(phase)
    c = com.evaluate(nodes)[0]
    soles = sole_motion(nodes, tl, robot.hip_width, options.swing_height)
    e = nominal_orientation(nodes, theta, options)[0]
    rot = euler_rotation(e)
    guess = c - np.array([0.0, 0.0, standing_offset(robot)])
    p, inv = solve_base(robot, c, rot, soles[0], guess, 2 * _BASE_ITERATIONS)
    fl = np.nonzero(tl.kind[phase] == PHASE_FLIGHT)[0]
    fl_all = np.unique(np.concatenate([fl, fl + 1]))  # with the landing nodes
    fl_soles = tuple(x[:, fl_all] for x in soles[:3])
    # the wrench map of each flight is taken at its middle node and serves all its nodes (and its landing node):
    # it only sets the Newton step, not the fixed point W = 0, and it changes little over one flight
    fl_phase = np.where(tl.kind[phase[fl_all]] == PHASE_FLIGHT, phase[fl_all], phase[fl_all] - 1)
    flights = np.unique(fl_phase)
    rep = np.array([np.nonzero(fl_phase == f)[0][np.count_nonzero(fl_phase == f) // 2] for f in flights])
    owner = np.searchsorted(flights, fl_phase)  # position in fl_all → its flight's entry in rep
    a_inv = None
    for _ in range(options.momentum_iterations):
        motion = _spline_motion(nodes, p, e, nodes[:, fl_all], breaks)
        w = _needed(robot, motion, fl_soles).ground_wrench  # type: ignore[arg-type]
        if a_inv is None:  # quasi-Newton: the map of the first iteration serves them all
            mid = BaseMotion(*(getattr(motion, f)[:, rep] for f in BaseMotion.__dataclass_fields__))
            a = _wrench_map(robot, mid, fl_soles[0][:, rep])
            ok = np.isfinite(a).all(axis=(-1, -2))
            ok &= np.abs(np.linalg.det(np.where(ok[..., None, None], a, np.eye(6)))) > 1e-12
            # a flight whose map is singular or non-finite (legs off their shell) gets no correction
            a_inv = np.where(ok[..., None, None], np.linalg.inv(np.where(ok[..., None, None], a, np.eye(6))), 0.0)
            a_inv = a_inv[:, owner]
        delta = -matvec(a_inv, w)
        dedd = np.zeros(nodes.shape + (3,))
        dedd[:, fl_all] = _euler_from_omega(e[:, fl_all], delta[..., 3:])
        step = _correction(tl, nodes, phase, dedd)
        # a gait whose legs cannot follow (an IK projected onto its shell, a singular leg) can make the Newton step
        # blow up: such a step is dropped, the gait keeps its trunk, and the flight-residual constraint rejects it
        step = np.where(np.isfinite(step).all(axis=(1, 2), keepdims=True), np.clip(step, -0.5, 0.5), 0.0)
        e = e + step
        rot = euler_rotation(e)
        p, _ = solve_base(robot, c, rot, soles[0], p, 1, inv)
    polish = 1 if options.momentum_iterations else 0
    if options.stance_yaw_iterations:  # the trunk yaw moves the CoM a little: a second base iteration for it
        e = _stance_yaw(robot, options, tl, nodes, phase, p, e, soles, breaks)
        rot = euler_rotation(e)
        polish += 1
    if polish:  # polish the base for the final trunk angles
        p, _ = solve_base(robot, c, rot, soles[0], p, polish, inv)
    return BasePlan(nodes, p, e, breaks)

