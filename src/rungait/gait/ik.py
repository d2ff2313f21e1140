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

from ._kernels import leg_ik_rates

__all__ = ["LegIK", "leg_chain", "leg_fk", "leg_ik", "leg_jacobian", "leg_link_frames", "rot_x", "rot_y", "rot_z"]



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
    shell (so q stays finite) and the distance is returned in ``reach_violation``. The compiled kernel of
    :func:`rungait.gait._kernels.leg_ik_rates`, without the rates.
    """
    zero = np.zeros(np.shape(ankle)[:-1] + (6,))
    q, _, _, reach = leg_ik_rates(ankle, foot_rot, zero, zero, thigh, shank)
    return LegIK(q=q, reach_violation=reach)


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


def leg_chain(q: np.ndarray, thigh: float, shank: float) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Joint axes (6 × (…, 3)), joint points (6 × (…, 3)) and the foot rotation, relative to the hip, base frame."""
    (r1, r2, r3, r4, r5, r6), points = leg_link_frames(q, thigh, shank)
    ez = np.zeros(q.shape[:-1] + (3,))
    ez[..., 2] = 1.0
    # the axis of joint i is fixed in the link before it: yaw about z of the base, roll about x of link 1, …
    axes = [ez, r1[..., :, 0], r2[..., :, 1], r3[..., :, 1], r4[..., :, 1], r5[..., :, 0]]
    return axes, points, r6


def leg_fk(q: np.ndarray, thigh: float, shank: float) -> tuple[np.ndarray, np.ndarray]:
    """Ankle position (…, 3) and foot rotation (…, 3, 3) relative to the hip joint, in the base frame."""
    _, points, rot = leg_chain(q, thigh, shank)
    return points[4], rot


def leg_jacobian(q: np.ndarray, thigh: float, shank: float) -> np.ndarray:
    """Geometric Jacobian (…, 6, 6): rows [ankle linear velocity; foot angular velocity], base frame."""
    axes, points, _ = leg_chain(q, thigh, shank)
    p = points[4]
    cols = [np.concatenate([np.cross(ax, p - pt), ax], axis=-1) for ax, pt in zip(axes, points, strict=True)]
    return np.stack(cols, axis=-1)
