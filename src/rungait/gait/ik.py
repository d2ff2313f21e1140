"""Analytic, batched inverse kinematics of a 6-DoF leg, its forward kinematics and joint rates.

The leg is hip yaw (z), hip roll (x), hip pitch (y), knee (y), ankle pitch (y), ankle roll (x); the three hip axes
meet at the hip joint and the two ankle axes at the ankle, so the closed form of Kajita et al. (*Introduction to
Humanoid Robotics*, 2014, §2.5) applies. Everything is expressed in the base (trunk) frame, which makes the leg a
fixed-base chain; the base motion enters only through the relative target.

Joint rates come from the geometric Jacobian J(q) of the ankle point and foot orientation relative to the base:
q̇ = J⁻¹ ξ and q̈ = J⁻¹ (ξ̇ − J̇ q̇), with ξ the relative twist from the analytic spline derivatives. No finite
differences anywhere. Leading dimensions ``...`` are arbitrary, typically (N, T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LegIK", "leg_fk", "leg_ik", "leg_jacobian", "leg_link_frames", "leg_rates", "rot_x", "rot_y", "rot_z"]

# Never drive the knee to full extension: the Jacobian is singular there. The reachable shell is
# |hip − ankle| ≤ (A + B)·_REACH; farther targets are projected onto it and reported.
_REACH = 1.0 - 1e-6


def rot_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _mv(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", m, v)


@dataclass(frozen=True, eq=False)
class LegIK:
    """Result of :func:`leg_ik`.

    Attributes:
        q: (..., 6) joint angles [rad], hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll.
        reach_violation: (...) how far the ankle target lies beyond the reachable shell, or inside the minimum
            distance |A − B| [m]; 0 when reachable.
    """

    q: np.ndarray
    reach_violation: np.ndarray


def leg_ik(ankle: np.ndarray, foot_rot: np.ndarray, thigh: float, shank: float) -> LegIK:
    """Joint angles placing the ankle at ``ankle`` (…, 3) with foot orientation ``foot_rot`` (…, 3, 3).

    Both are relative to the hip joint, in the base frame. Unreachable targets are projected onto the reachable
    shell (so q stays finite) and the distance is returned in ``reach_violation``.
    """
    a, b = thigh, shank
    r = np.einsum("...ji,...j->...i", foot_rot, -ankle)  # hip seen from the ankle, in the foot frame
    c_raw = np.linalg.norm(r, axis=-1)
    c_max, c_min = (a + b) * _REACH, abs(a - b) + 1e-9 * (a + b)
    violation = np.maximum(c_raw - c_max, 0.0) + np.maximum(c_min - c_raw, 0.0)
    c = np.clip(c_raw, c_min, c_max)
    r = r * (c / np.maximum(c_raw, 1e-300))[..., None]
    knee = np.pi - np.arccos(np.clip((a * a + b * b - c * c) / (2 * a * b), -1.0, 1.0))
    alpha = np.arcsin(np.clip(a * np.sin(np.pi - knee) / c, -1.0, 1.0))
    ankle_roll = np.arctan2(r[..., 1], r[..., 2])
    ankle_roll = np.where(ankle_roll > np.pi / 2, ankle_roll - np.pi, ankle_roll)
    ankle_roll = np.where(ankle_roll < -np.pi / 2, ankle_roll + np.pi, ankle_roll)
    ankle_pitch = -np.arctan2(r[..., 0], np.sign(r[..., 2]) * np.hypot(r[..., 1], r[..., 2])) - alpha
    rr = foot_rot @ rot_x(-ankle_roll) @ rot_y(-ankle_pitch - knee)
    hip_yaw = np.arctan2(-rr[..., 0, 1], rr[..., 1, 1])
    cz, sz = np.cos(hip_yaw), np.sin(hip_yaw)
    hip_roll = np.arctan2(rr[..., 2, 1], -rr[..., 0, 1] * sz + rr[..., 1, 1] * cz)
    hip_pitch = np.arctan2(-rr[..., 2, 0], rr[..., 2, 2])
    q = np.stack([hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll], axis=-1)
    return LegIK(q=q, reach_violation=violation)


def leg_link_frames(q: np.ndarray, thigh: float, shank: float) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Rotations (6 × (…, 3, 3)) and origins (6 × (…, 3)) of the six leg links (hip-yaw link … foot) relative to the
    hip joint, base frame. A link's origin is its joint's point."""
    r1 = rot_z(q[..., 0])
    r2 = r1 @ rot_x(q[..., 1])
    r3 = r2 @ rot_y(q[..., 2])
    r4 = r3 @ rot_y(q[..., 3])
    r5 = r4 @ rot_y(q[..., 4])
    r6 = r5 @ rot_x(q[..., 5])
    zero = np.zeros(q.shape[:-1] + (3,))
    knee = -thigh * r3[..., :, 2]
    ankle = knee - shank * r4[..., :, 2]
    return [r1, r2, r3, r4, r5, r6], [zero, zero, zero, knee, ankle, ankle]


def _chain(q: np.ndarray, thigh: float, shank: float) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Joint axes (6 × (…, 3)), joint points (6 × (…, 3)) and the foot rotation, relative to the hip, base frame."""
    (r1, r2, r3, r4, r5, r6), points = leg_link_frames(q, thigh, shank)
    ez = np.zeros(q.shape[:-1] + (3,))
    ez[..., 2] = 1.0
    # the axis of joint i is fixed in the link before it: yaw about z of the base, roll about x of link 1, …
    axes = [ez, r1[..., :, 0], r2[..., :, 1], r3[..., :, 1], r4[..., :, 1], r5[..., :, 0]]
    return axes, points, r6


def leg_fk(q: np.ndarray, thigh: float, shank: float) -> tuple[np.ndarray, np.ndarray]:
    """Ankle position (…, 3) and foot rotation (…, 3, 3) relative to the hip joint, in the base frame."""
    _, points, rot = _chain(q, thigh, shank)
    return points[4], rot


def leg_jacobian(q: np.ndarray, thigh: float, shank: float) -> np.ndarray:
    """Geometric Jacobian (…, 6, 6): rows [ankle linear velocity; foot angular velocity], base frame."""
    axes, points, _ = _chain(q, thigh, shank)
    p = points[4]
    cols = [np.concatenate([np.cross(ax, p - pt), ax], axis=-1) for ax, pt in zip(axes, points, strict=True)]
    return np.stack(cols, axis=-1)


def leg_rates(
    q: np.ndarray, twist: np.ndarray, twist_rate: np.ndarray, thigh: float, shank: float
) -> tuple[np.ndarray, np.ndarray]:
    """Joint velocities and accelerations (…, 6) from the relative twist ξ = [v; ω] (…, 6) and its derivative.

    ξ is the ankle's linear and the foot's angular velocity relative to the base, in base coordinates, and
    ``twist_rate`` its time derivative in the same (rotating) coordinates.
    """
    axes, points, _ = _chain(q, thigh, shank)
    jac = np.stack(
        [np.concatenate([np.cross(ax, points[4] - pt), ax], axis=-1) for ax, pt in zip(axes, points, strict=True)],
        axis=-1,
    )
    qd = np.linalg.solve(jac, twist[..., None])[..., 0]
    # J̇ q̇: axis i turns with the links before it; point velocities follow from the earlier joints.
    omega = np.zeros_like(twist[..., :3])
    p = points[4]
    pdot = sum(np.cross(ax, p - pt) * qd[..., i, None] for i, (ax, pt) in enumerate(zip(axes, points, strict=True)))
    bias_lin = np.zeros_like(omega)
    bias_ang = np.zeros_like(omega)
    point_vel = [np.zeros_like(omega) for _ in range(6)]
    for i in range(6):
        for k in range(i):
            point_vel[i] = point_vel[i] + np.cross(axes[k], points[i] - points[k]) * qd[..., k, None]
        axis_dot = np.cross(omega, axes[i])
        bias_ang = bias_ang + axis_dot * qd[..., i, None]
        bias_lin = bias_lin + (np.cross(axis_dot, p - points[i]) + np.cross(axes[i], pdot - point_vel[i])) * qd[
            ..., i, None
        ]
        omega = omega + axes[i] * qd[..., i, None]
    bias = np.concatenate([bias_lin, bias_ang], axis=-1)
    qdd = np.linalg.solve(jac, (twist_rate - bias)[..., None])[..., 0]
    return qd, qdd
