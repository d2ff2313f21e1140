"""All per-sample dynamics of a batched motion in one call: torques, wrenches, ZMPs, yaw moments, friction
bounds, support polygons and the flight residual. :mod:`rungait.objectives` reduces these to scores."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot import Robot
from .contact import FlightResidual, flight_residual
from .friction import DEFAULT_FRICTION_MODEL, FrictionBounds, friction_moment_limit
from .kinematics import TreeArrays
from .newton_euler import InverseDynamics, MotionLike, inverse_dynamics
from .support import SupportPolygon, signed_distance, support_polygon
from .yaw import yaw_moment
from .zmp import FZ_MIN_FRACTION, zmp_from_wrench, zmp_mask

__all__ = ["GaitDynamics", "analyse_motion"]


@dataclass(frozen=True, eq=False)
class GaitDynamics:
    """Per-sample dynamics, shapes (N, T, …). NaN marks "undefined here" (see the masking rule in
    :mod:`rungait.dynamics.zmp`).

    Attributes:
        inverse: the raw :class:`~rungait.dynamics.newton_euler.InverseDynamics` result.
        zmp_valid: (N, T) bool, the ZMP is defined.
        zmp, zmp_pointmass: (N, T, 2) full and point-mass (eq. 2) ZMP [m].
        yaw_moment, yaw_moment_pointmass: (N, T) full M_z about the full ZMP and eq. 1 about the point-mass ZMP
            [N·m].
        friction: bounds on the full M_z [N·m]. support: the support polygons.
        zmp_margin: (N, T) signed distance of the full ZMP to the support-polygon edge, > 0 inside [m].
        qd: (N, T, 12) the motion's joint velocities [rad/s] (a reference, not a copy).
        flight: the flight residual. dt: sample period [s].
    """

    inverse: InverseDynamics
    zmp_valid: np.ndarray
    zmp: np.ndarray
    zmp_pointmass: np.ndarray
    yaw_moment: np.ndarray
    yaw_moment_pointmass: np.ndarray
    friction: FrictionBounds
    support: SupportPolygon
    zmp_margin: np.ndarray
    qd: np.ndarray
    flight: FlightResidual
    dt: float

    @property
    def tau(self) -> np.ndarray:
        return self.inverse.tau

    @property
    def ground_wrench(self) -> np.ndarray:
        return self.inverse.ground_wrench

    @property
    def power(self) -> np.ndarray:
        """(N, T, 12) joint power τ θ̇ [W] (computed on demand)."""
        return self.inverse.tau * self.qd

    @property
    def abs_power(self) -> np.ndarray:
        """(N, T) Σ_j |τ_j θ̇_j| [W]."""
        return self.inverse.abs_power


def analyse_motion(
    motion: MotionLike,
    robot: Robot,
    dt: float,
    *,
    friction_model: str = DEFAULT_FRICTION_MODEL,
    mu: float | None = None,
    fz_min_fraction: float = FZ_MIN_FRACTION,
    tree: TreeArrays | None = None,
) -> GaitDynamics:
    """Compute every per-sample dynamics quantity of a batched motion.

    Args:
        motion: a GaitTrajectory (or any object with its fields), shapes (N, T, …).
        robot: the robot. dt: sample period [s].
        friction_model: ``"pivot"`` (default) or ``"cwc"``. mu: friction coefficient (default ``robot.mu``).
        fz_min_fraction: ZMP masking threshold as a fraction of m·g.
    """
    inv = inverse_dynamics(motion, robot, tree)
    contact = np.asarray(motion.contact, dtype=bool)
    weight = inv.total_mass * inv.gravity
    valid = zmp_mask(inv.ground_wrench, contact, fz_min_fraction * weight)
    zmp = zmp_from_wrench(inv.ground_wrench, valid)
    pm = inv.pointmass_wrench
    zmp_pm = zmp_from_wrench(pm, valid)
    yaw = yaw_moment(inv.ground_wrench, zmp)
    yaw_pm = yaw_moment(pm, zmp_pm)
    fric = friction_moment_limit(
        inv.contact_wrench, inv.sole_center, inv.sole_rot, zmp, robot.mu if mu is None else mu,
        robot.sole_half_sizes, friction_model,
    )
    poly = support_polygon(inv.sole_pos, inv.sole_rot, contact, robot.sole_rectangle, inv.sole_center)
    margin = signed_distance(poly, zmp)
    in_flight = np.logical_not(contact.any(axis=-1))
    fl = flight_residual(inv.ground_wrench, inv.com, in_flight, dt, weight)
    return GaitDynamics(inv, valid, zmp, zmp_pm, yaw, yaw_pm, fric, poly, margin, np.asarray(motion.qd), fl, float(dt))
