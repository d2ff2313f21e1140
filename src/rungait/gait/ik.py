"""Analytic, batched inverse kinematics of a 6-DoF leg and its joint rates.

The leg is hip yaw (z), hip roll (x), hip pitch (y), knee (y), ankle pitch (y), ankle roll (x); the three hip axes
meet at the hip joint and the two ankle axes at the ankle, so the closed form of Kajita et al. (*Introduction to
Humanoid Robotics*, 2014, §2.5) applies. Everything is expressed in the base (trunk) frame, which makes the leg a
fixed-base chain; the base motion enters only through the relative target.

Joint rates come from the geometric Jacobian J(q) of the ankle point and foot orientation relative to the base:
q̇ = J⁻¹ ξ and q̈ = J⁻¹ (ξ̇ − J̇ q̇), with ξ the relative twist from the analytic spline derivatives. No finite
differences anywhere. Leading dimensions ``...`` are arbitrary, typically (N, T).

The leg's forward kinematics is not repeated here: the whole tree's (legs and trunk) is the one compiled recursion
of :mod:`rungait.dynamics.kinematics`, and the IK and its rates are tested against Pinocchio's forward kinematics,
frame velocities and classical accelerations (tests/test_gait_ik.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._kernels import leg_ik_rates

__all__ = ["LegIK", "leg_ik"]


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
