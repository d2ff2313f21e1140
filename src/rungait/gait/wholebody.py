"""The whole body from the CoM plan: the base solved from the CoM, the trunk rotated so that the angular momentum
about the CoM is conserved in flight (resolved momentum control, Kajita et al., IROS 2003).

The procedure, on a planning grid of nodes (every phase boundary plus a fixed number of nodes per phase):

=====  ======================================================================================================
step   what
=====  ======================================================================================================
1      trunk orientation e = (roll, pitch, yaw) [rad] (ZYX), nominally (0, θ_trunk ramp, 0)
2      base position p [m] from the CoM: p ← p + K⁻¹(c_plan − c(p, e, soles)), a fixed point over leg IK and
       forward kinematics (K: the CoM's sensitivity to the base with the soles held, a constant of the robot)
3      a clamped cubic spline through the nodes' (p, e) gives ṗ, p̈, ė, ë; the legs follow by IK and the leg
       Jacobian (:func:`joint_motion`)
4      at the flight nodes, Newton–Euler gives the wrench W the motion would need; W is affine in the base
       acceleration a_b = (p̈, ω̇), W = W₀ + A a_b with A from six unit accelerations at zero velocity (the
       centroidal momentum matrix of the body with its soles following their plan). The Newton step
       δa = −A⁻¹W, integrated twice from each take-off (δe = δė = 0 there), corrects the flight trunk
       orientation; in the next stance a quintic returns it to nominal by take-off, matching angle, rate and
       acceleration at both ends. Steps 2–4 repeat ``momentum_iterations`` times.
=====  ======================================================================================================

At the fixed point W = 0 at every flight node: c̈ = g and L̇_G = 0. Between nodes the spline interpolates; the
residual there is measured, not assumed (tests/test_gait_physics.py, docs/model.md §4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics.kinematics import tree_arrays
from ..dynamics.newton_euler import inverse_dynamics
from ..robot import Robot
from ._kernels import (
    euler_kinematics,
    integrate_to_zero,
    leg_arrays,
    leg_motion,
    matvec,
    polynomial_grid,
    solve_base_nodes,
)
from .com import ComPlan, quintic_hermite, standing_offset
from .feet import sole_motion
from .spline import ClampedCubicSpline
from .timeline import PHASE_DOUBLE, PHASE_FLIGHT, PHASE_STANCE, GaitOptions, Timeline

__all__ = ["BaseMotion", "euler_motion", "euler_rotation", "joint_motion", "plan_nodes", "resolve_base",
           "nominal_orientation"]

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


def plan_nodes(tl: Timeline, options: GaitOptions) -> tuple[np.ndarray, np.ndarray]:
    """Planning grid: node times (N, K) [s] and, per node, the phase index (K,) (a boundary node belongs to the
    phase it starts; the last node to the last phase)."""
    per_kind = {PHASE_DOUBLE: options.nodes_per_double, PHASE_STANCE: options.nodes_per_stance,
                PHASE_FLIGHT: options.nodes_per_flight}
    times, phase = [], []
    for ph, kind in enumerate(tl.kind):
        m = per_kind[int(kind)]
        u = np.arange(m) / m
        s = 0.5 * u + 0.25 * (1.0 - np.cos(np.pi * u))  # half uniform, half Chebyshev: denser at the phase ends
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


def _spline_motion(nodes: np.ndarray, p: np.ndarray, e: np.ndarray, t: np.ndarray) -> BaseMotion:
    """Clamped cubic spline of (p, e) through the nodes (at rest at both ends), evaluated at ``t``."""
    spline = ClampedCubicSpline.fit(nodes, np.concatenate([p, e], axis=-1))
    y, dy, ddy = spline.evaluate(t)
    rot, quat, w, wd = euler_motion(y[..., 3:], dy[..., 3:], ddy[..., 3:])
    return BaseMotion(y[..., :3], dy[..., :3], ddy[..., :3], rot, quat, w, wd)


class _Motion:
    """The fields inverse_dynamics reads, from a base motion and joint motion."""

    def __init__(self, base: BaseMotion, q: np.ndarray | None, qd: np.ndarray, qdd: np.ndarray,
                 contact: np.ndarray):
        self.base_pos, self.base_rot, self.base_ang_vel = base.pos, base.rot, base.ang_vel
        self.base_lin_acc, self.base_ang_acc = base.acc, base.ang_acc
        self.q, self.qd, self.qdd, self.contact = q, qd, qdd, contact


def _leg_cos_sin(robot: Robot, base: BaseMotion, pos: np.ndarray, vel: np.ndarray, acc: np.ndarray
                 ) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray, np.ndarray]:
    """:func:`joint_motion` with the angles' cosines and sines (cos q, sin q) in place of q: all the Newton–Euler
    pass needs, without the IK's arctangents and the tree's sines."""
    cs, qd, qdd, _ = leg_motion((base.pos, base.rot, base.vel, base.acc, base.ang_vel, base.ang_acc),
                                (pos, vel, acc), leg_arrays(robot), cos_sin=True)
    return cs, qd, qdd


def _flight_wrench(robot: Robot, base: BaseMotion, soles: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """At flight nodes (…): the wrench W (…, 6) the motion needs [N, N·m about the origin]."""
    cs, qd, qdd = _leg_cos_sin(robot, base, *soles)
    contact = np.zeros(qd.shape[:-1] + (2,), dtype=bool)
    return inverse_dynamics(_Motion(base, None, qd, qdd, contact), robot, cos_sin=cs).ground_wrench


def _wrench_map(robot: Robot, base: BaseMotion, pos: np.ndarray) -> np.ndarray:
    """A (…, 6, 6) with W(a_b + δa) = W(a_b) + A δa for base accelerations δa = (δp̈, δω̇) [m/s², rad/s²] with the
    soles' motion held: the centroidal momentum matrix of the body whose soles follow their plan."""
    # unit accelerations at zero velocity: 7 variants stacked in front (0: none)
    unit = np.zeros((7,) + base.pos.shape[:-1] + (6,))
    for i in range(6):
        unit[i + 1, ..., i] = 1.0
    zero3 = np.zeros((7,) + base.pos.shape)
    rot7 = np.broadcast_to(base.rot, (7,) + base.rot.shape)
    pos7 = np.broadcast_to(base.pos, (7,) + base.pos.shape)
    still = BaseMotion(pos7, zero3, unit[..., :3], rot7, np.zeros((7,) + base.quat.shape), zero3, unit[..., 3:])
    z2 = np.zeros((7,) + pos.shape)
    cs7, qd7, qdd7 = _leg_cos_sin(robot, still, np.broadcast_to(pos, z2.shape), z2, z2)
    c7 = np.zeros(qd7.shape[:-1] + (2,), dtype=bool)
    w7 = inverse_dynamics(_Motion(still, None, qd7, qdd7, c7), robot, cos_sin=cs7).ground_wrench
    return np.moveaxis(w7[1:] - w7[:1], 0, -1)  # (…, 6 wrench, 6 acceleration)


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
        s = (nodes[:, idx] - t0[:, None]) / (t1 - t0)[:, None]
        _, v0, a0 = ends.get(ph - 1, (zero,) * 3)
        v1, a1 = starts.get(ph + 1, (zero,) * 2)
        out[:, idx] = _hermite(p0, v0, a0, p1, v1, a1, t1 - t0, s[0])

    for ph in stances[1:-1]:
        blend(ph, zero, zero)
    # centre the running trunk pitch oscillation on the nominal lean: the flights and the running stances move by
    # the mean pitch increment over them, the start and stop stances blend into and out of that offset
    running = (phase > first) & (phase < stop)
    offset = zero.copy()
    offset[:, 1] = out[:, running, 1].mean(axis=1)
    out[:, running, 1] -= offset[:, 1:2]
    blend(first, zero, -offset)
    blend(stop, -offset, zero)
    return out


def resolve_base(robot: Robot, options: GaitOptions, tl: Timeline, com: ComPlan, theta: np.ndarray,
                 t: np.ndarray) -> tuple[BaseMotion, np.ndarray, np.ndarray]:
    """Base motion at the sample times ``t`` (T,), the planning nodes (N, K) [s] and the trunk angles at them
    (N, K, 3) [rad]. Gaits the legs cannot follow give non-finite or wild values, never an exception."""
    with np.errstate(all="ignore"):
        return _resolve_base(robot, options, tl, com, theta, t)


def _resolve_base(robot: Robot, options: GaitOptions, tl: Timeline, com: ComPlan, theta: np.ndarray,
                  t: np.ndarray) -> tuple[BaseMotion, np.ndarray, np.ndarray]:
    nodes, phase = plan_nodes(tl, options)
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
        motion = _spline_motion(nodes, p, e, nodes[:, fl_all])
        w = _flight_wrench(robot, motion, fl_soles)  # type: ignore[arg-type]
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
    if options.momentum_iterations:  # polish the base for the final trunk angles
        p, _ = solve_base(robot, c, rot, soles[0], p, 1, inv)
    return _spline_motion(nodes, p, e, t), nodes, e

