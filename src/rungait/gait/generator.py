"""``generate_gaits``: six parameters per particle in, whole-body joint trajectories out, for N particles at once.

Pipeline (all vectorised over N particles and T samples):

1. :func:`~rungait.gait.timeline.plan_timeline` turns the parameters into knots and a contact schedule.
2. One clamped cubic spline (zero end slopes, C² everywhere) through the knots gives the base position and
   trunk pitch with analytic first and second derivatives.
3. Each swing foot follows x = x₀ + Δx·w(u), z = h(w(u)) where u is the normalised swing time, w the quintic
   smoothstep (w′ = w″ = 0 at both ends, so the sole meets stance with zero velocity and acceleration: C²) and h
   a clamped cubic spline through (0, 0), (½, swing_height), (1, 0). During stance a foot is exactly still.
4. Leg IK (analytic) gives q; the leg Jacobian gives q̇ and q̈ from the analytic twists.

Steps 2–4 and the CoM correction of the knots run in the compiled kernels of :mod:`rungait.gait._fast`; the numpy
pipeline they replace is kept here as :func:`_reference_generate_gaits` (tests/test_gait_fast.py holds the two to
1e-12).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..robot import Robot, default_robot
from . import _fast
from ._kernels import leg_ik_rates
from .com import com_offset
from .ik import _REACH, leg_ik, rot_y
from .params import as_param_batch
from .spline import _reference_evaluate, _reference_fit
from .timeline import ContactInterval, GaitOptions, Timeline, plan_timeline
from .trajectory import GaitTrajectory

__all__ = ["generate_gaits", "swing_profile"]

# numpy fit at import: the same bits as the compiled one, without compiling it when the module loads
_SWING = _reference_fit(np.array([[0.0, 0.5, 1.0]]), np.array([[[0.0], [1.0], [0.0]]]))


def swing_profile(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised swing height h(s) and its first two derivatives in s, for s in [0, 1] (any shape)."""
    y, dy, ddy = _SWING.evaluate(np.reshape(s, (1, -1)))
    shape = np.shape(s)
    return y.reshape(shape), dy.reshape(shape), ddy.reshape(shape)


def _reference_swing_profile(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`swing_profile` through the numpy spline evaluation."""
    y, dy, ddy = _reference_evaluate(_SWING, np.reshape(s, (1, -1)))
    shape = np.shape(s)
    return y.reshape(shape), dy.reshape(shape), ddy.reshape(shape)


def _smoothstep(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic 10u³ − 15u⁴ + 6u⁵ and its derivatives in u."""
    return (
        u**3 * (10 - 15 * u + 6 * u**2),
        30 * u**2 * (1 - u) ** 2,
        60 * u * (1 - u) * (1 - 2 * u),
    )


def _reference_sole_motion(
    t: np.ndarray, contacts: tuple[ContactInterval, ...], lateral: float, swing_height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration (N, T, 3) and contact flag (N, T) of one sole."""
    n = contacts[0].x.shape[0]
    tt = np.broadcast_to(t, (n, np.shape(t)[-1]))
    pos = np.zeros(tt.shape + (3,))
    vel = np.zeros_like(pos)
    acc = np.zeros_like(pos)
    pos[..., 0] = contacts[0].x[:, None]
    pos[..., 1] = lateral
    on = np.zeros(tt.shape, dtype=bool)
    for c in contacts:
        on |= (tt >= c.start[:, None]) & (tt <= c.end[:, None])
    for prev, nxt in zip(contacts[:-1], contacts[1:], strict=True):
        dur = (nxt.start - prev.end)[:, None]
        u = (tt - prev.end[:, None]) / dur
        swing = (u > 0) & (u < 1)
        after = u >= 1
        uc = np.clip(u, 0.0, 1.0)
        w, dw, ddw = _smoothstep(uc)
        dx = (nxt.x - prev.x)[:, None]
        h, dh, ddh = _reference_swing_profile(w)
        wd, wdd = dw / dur, ddw / dur**2
        pos[..., 0] = np.where(after, nxt.x[:, None], np.where(swing, prev.x[:, None] + dx * w, pos[..., 0]))
        vel[..., 0] = np.where(swing, dx * wd, vel[..., 0])
        acc[..., 0] = np.where(swing, dx * wdd, acc[..., 0])
        pos[..., 2] = np.where(swing, swing_height * h, pos[..., 2])
        vel[..., 2] = np.where(swing, swing_height * dh * wd, vel[..., 2])
        acc[..., 2] = np.where(swing, swing_height * (ddh * wd**2 + dh * wdd), acc[..., 2])
    return pos, vel, acc, on


def _reference_soles(
    t: np.ndarray, tl: Timeline, rb: Robot, opts: GaitOptions
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both soles: position, velocity, acceleration (N, T, 2, 3) and contact (N, T, 2)."""
    half_w = 0.5 * rb.spec.hip_width
    sole = [
        _reference_sole_motion(t, tl.contacts[k], lat, opts.swing_height) for k, lat in enumerate((half_w, -half_w))
    ]
    return (
        np.stack([s[0] for s in sole], axis=2),
        np.stack([s[1] for s in sole], axis=2),
        np.stack([s[2] for s in sole], axis=2),
        np.stack([s[3] for s in sole], axis=-1),
    )


def _reference_joint_angles(rb: Robot, base_pos: np.ndarray, base_rot: np.ndarray, sole_pos: np.ndarray) -> np.ndarray:
    """Leg IK for both legs: q (N, T, 12) from base poses and (flat) sole positions."""
    rt = np.swapaxes(base_rot, -1, -2)[:, :, None]
    ankle = sole_pos + np.array([0.0, 0.0, rb.ankle_height])
    u = np.einsum("ntkij,ntkj->ntki", rt, ankle - base_pos[:, :, None])
    hips = np.stack([rb.hip_offset("l"), rb.hip_offset("r")])
    ik = leg_ik(u - hips, np.broadcast_to(rt, u.shape + (3,)), rb.thigh_length, rb.shank_length)
    return ik.q.reshape(base_pos.shape[:2] + (12,))


def _reference_com_corrected_knots(tl: Timeline, rb: Robot, opts: GaitOptions) -> np.ndarray:
    """Base knots that make the whole-body CoM, not the hip centre, pass through the key states.

    The key states place the hip centre; the legs (2.4 of the robot's 3.75 kg) and the trunk lean move the CoM away
    from it. We want the CoM to keep, at every knot, the offset from the key state it has in the upright standing
    pose (the first knot), so the hip is shifted by (that offset − the current offset). The offset depends on the
    legs' pose and hence on the shift: a fixed-point iteration at the knot times only (cheap: K ≪ T samples).
    """
    knots = tl.base_knots.copy()
    kt = tl.knot_times
    soles = _reference_soles(kt, tl, rb, opts)[0]
    reference = None
    for _ in range(opts.com_iterations):
        rot = rot_y(knots[..., 3])
        offset = com_offset(rb, rot, _reference_joint_angles(rb, knots[..., :3], rot, soles))
        if reference is None:
            reference = offset[:, :1]
        knots[..., :2] = tl.base_knots[..., :2] + (reference - offset)[..., :2]
    return knots


def generate_gaits(
    params: np.ndarray | list[float], robot: Robot | None = None, options: GaitOptions | None = None, **kwargs: Any
) -> GaitTrajectory:
    """Plan N running gaits at once.

    Args:
        params: (N, 6) or (6,) ``[d_xs, d_xe, D_s, theta_trunk, H_f, S_f]`` [m, m, m, rad, m, m/s].
        robot: the robot (default: the paper's Table 1 robot).
        options: procedure options; keyword arguments override single fields (``sample_rate=200``).

    Returns:
        A :class:`GaitTrajectory` of arrays (N, T, …). Unreachable leg targets never raise: the IK projects them
        onto the reachable shell and reports the distance in ``reach_violation``.
    """
    rb, opts = _resolve(robot, options, kwargs)
    x = as_param_batch(params, opts.step_time, rb)
    tl = plan_timeline(x, rb, opts)
    t = np.ascontiguousarray(opts.sample_times())
    kt = np.ascontiguousarray(tl.knot_times, dtype=float)
    feet = _contact_arrays(tl)
    consts = _constants(rb, opts)
    knots, m = _fast.plan_base(kt, np.ascontiguousarray(tl.base_knots, dtype=float), feet, consts,
                               opts.com_iterations)
    out = _fast.sample_gaits(t, kt, knots, m, feet, consts)
    return GaitTrajectory(robot=rb, params=x, t=t, **out, knot_times=tl.knot_times, flight_time=tl.flight_time)


def _resolve(robot: Robot | None, options: GaitOptions | None, kwargs: dict[str, Any]) -> tuple[Robot, GaitOptions]:
    rb = default_robot() if robot is None else robot
    opts = options or GaitOptions()
    if kwargs:
        opts = GaitOptions(**{**opts.__dict__, **kwargs})
    return rb, opts


def _contact_arrays(tl: Timeline) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Contact starts, ends [s] and positions [m] as (2, N, C) arrays (padded) and the count per foot (2,)."""
    n = tl.knot_times.shape[0]
    width = max(len(c) for c in tl.contacts)
    arrays = np.zeros((3, 2, n, width))
    for f, foot in enumerate(tl.contacts):
        for c, ci in enumerate(foot):
            arrays[0, f, :, c], arrays[1, f, :, c], arrays[2, f, :, c] = ci.start, ci.end, ci.x
    return arrays[0], arrays[1], arrays[2], np.array([len(c) for c in tl.contacts], dtype=np.int64)


def _constants(rb: Robot, opts: GaitOptions) -> dict[str, object]:
    """Robot and option constants of the kernels, computed as the reference computes them."""
    half_w = 0.5 * rb.spec.hip_width
    a, b = float(rb.thigh_length), float(rb.shank_length)
    tree = rb.tree
    return {
        "lateral": np.array([half_w, -half_w]),
        "swing_height": float(opts.swing_height),
        "sk": np.ascontiguousarray(_SWING.knots[0]),
        "sv": np.ascontiguousarray(_SWING.values[0, :, 0]),
        "sm": np.ascontiguousarray(_SWING.second_derivatives[0, :, 0]),
        "ankle_height": float(rb.ankle_height),
        "hips": np.stack([rb.hip_offset("l"), rb.hip_offset("r")]).astype(float),
        "thigh": a,
        "shank": b,
        "c_max": (a + b) * _REACH,  # the shell of leg_ik, computed the same way
        "c_min": abs(a - b) + 1e-9 * (a + b),
        "base_mc": np.ascontiguousarray(tree.mass[0] * tree.com[0], dtype=float),
        "mass": np.ascontiguousarray(tree.mass, dtype=float),
        "com": np.ascontiguousarray(tree.com, dtype=float),
        "total_mass": float(tree.mass.sum()),
    }


def _reference_generate_gaits(
    params: np.ndarray | list[float], robot: Robot | None = None, options: GaitOptions | None = None, **kwargs: Any
) -> GaitTrajectory:
    """The numpy pipeline :func:`generate_gaits` replaced: (N, T, …) temporaries, the numpy spline and IK."""
    rb = default_robot() if robot is None else robot
    opts = options or GaitOptions()
    if kwargs:
        opts = GaitOptions(**{**opts.__dict__, **kwargs})
    x = as_param_batch(params)
    tl = plan_timeline(x, rb, opts)
    t = opts.sample_times()
    n = x.shape[0]
    knots = _reference_com_corrected_knots(tl, rb, opts)

    spline = _reference_fit(tl.knot_times, knots)
    b, bd, bdd = _reference_evaluate(spline, t)
    base_pos, base_vel, base_acc = b[..., :3], bd[..., :3], bdd[..., :3]
    pitch, pitch_d, pitch_dd = b[..., 3], bd[..., 3], bdd[..., 3]
    base_rot = rot_y(pitch)
    zeros = np.zeros_like(pitch)
    ang_vel = np.stack([zeros, pitch_d, zeros], axis=-1)
    ang_acc = np.stack([zeros, pitch_dd, zeros], axis=-1)
    quat = np.stack([zeros, np.sin(0.5 * pitch), zeros, np.cos(0.5 * pitch)], axis=-1)

    sole_pos, sole_vel, sole_acc, contact = _reference_soles(t, tl, rb, opts)

    # Relative targets in the base frame; the soles stay flat, so the foot rotation is the identity.
    rt = np.swapaxes(base_rot, -1, -2)[:, :, None]  # (N, T, 1, 3, 3) base-from-world
    w_b = np.einsum("ntij,ntj->nti", rt[:, :, 0], ang_vel)[:, :, None]  # body-frame ω
    wd_b = np.einsum("ntij,ntj->nti", rt[:, :, 0], ang_acc)[:, :, None]
    ankle = sole_pos + np.array([0.0, 0.0, rb.ankle_height])
    rel = ankle - base_pos[:, :, None]
    rel_d = sole_vel - base_vel[:, :, None]
    rel_dd = sole_acc - base_acc[:, :, None]
    u = np.einsum("ntkij,ntkj->ntki", rt, rel)
    u_d_world = np.einsum("ntkij,ntkj->ntki", rt, rel_d)
    u_d = u_d_world - np.cross(w_b, u)
    u_dd = np.einsum("ntkij,ntkj->ntki", rt, rel_dd) - np.cross(w_b, u_d_world) - np.cross(wd_b, u) - np.cross(w_b, u_d)
    hips = np.stack([rb.hip_offset("l"), rb.hip_offset("r")])
    foot_rot = np.broadcast_to(rt, u.shape + (3,))
    w_b2 = np.broadcast_to(w_b, u.shape)
    twist = np.concatenate([u_d, -w_b2], axis=-1)
    twist_rate = np.concatenate([u_dd, np.broadcast_to(-wd_b, u.shape)], axis=-1)
    # compiled kernel, identical to leg_ik + leg_rates (tests/test_gait_kernels.py) and ~7x cheaper
    q, qd, qdd, reach = leg_ik_rates(u - hips, foot_rot, twist, twist_rate, rb.thigh_length, rb.shank_length)

    def joints(a: np.ndarray) -> np.ndarray:
        return a.reshape(n, t.shape[0], 12)

    return GaitTrajectory(
        robot=rb,
        params=x,
        t=t,
        base_pos=base_pos,
        base_rot=base_rot,
        base_quat=quat,
        base_lin_vel=base_vel,
        base_ang_vel=ang_vel,
        base_lin_acc=base_acc,
        base_ang_acc=ang_acc,
        q=joints(q),
        qd=joints(qd),
        qdd=joints(qdd),
        contact=contact,
        sole_pos=sole_pos,
        sole_vel=sole_vel,
        sole_acc=sole_acc,
        reach_violation=reach,
        knot_times=tl.knot_times,
        flight_time=tl.flight_time,
    )
