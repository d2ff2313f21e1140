"""All per-sample dynamics of a batched motion in one call: torques, wrenches, ZMPs, yaw moments, friction
bounds, support polygons and the flight residual. :mod:`rungait.objectives` reduces these to scores."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import ConfigError
from ..robot import Robot
from ..robot.mjcf import SoleContact, sole_contact
from ._post import postprocess
from .contact import FlightResidual
from .friction import DEFAULT_FRICTION_MODEL, FrictionBounds, friction_moment_limit
from .kinematics import TreeArrays
from .newton_euler import InverseDynamics, MotionLike, inverse_dynamics
from .support import SupportPolygon
from .zmp import FZ_MIN_FRACTION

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


@lru_cache(maxsize=8)
def _sole_contact(robot: Robot) -> SoleContact:
    """The robot's floor contact points (a Robot is immutable and hashed by identity)."""
    return sole_contact(robot)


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
        friction_model: ``"rigid"`` (default), ``"pivot"`` or ``"cwc"`` (:mod:`rungait.dynamics.friction`).
        mu: friction coefficient (default ``robot.mu``).
        fz_min_fraction: ZMP masking threshold as a fraction of m·g.
    """
    if not isinstance(robot, Robot):
        raise ConfigError([f"robot = {robot!r}: must be a rungait Robot (rungait.load_robot(path))"],
                          source="analyse_motion")
    if isinstance(dt, bool) or not (isinstance(dt, int | float | np.floating) and math.isfinite(dt) and dt >= 0):
        raise ConfigError([f"dt = {dt!r}: must be the finite sample period >= 0 [s] (0 only for a single sample)"],
                          source="analyse_motion")
    q_shape = np.shape(np.asarray(motion.q))
    if len(q_shape) < 2 or 0 in q_shape[:-1]:
        raise ConfigError([f"q: shape {q_shape}; need at least one gait and one sample, (N >= 1, T >= 1, joints)"],
                          source="analyse_motion")
    inv = inverse_dynamics(motion, robot, tree)
    contact = np.asarray(motion.contact, dtype=bool)
    weight = inv.total_mass * inv.gravity
    mu_ = robot.mu if mu is None else mu
    # one compiled pass (rungait.dynamics._post): ZMPs, yaw moments, support polygons, the signed distance and the
    # flight residual; then the friction bounds of the chosen model (rungait.dynamics.friction)
    o = postprocess(inv.ground_wrench, inv.rotational_moment, inv.com, inv.sole_pos, inv.sole_rot, inv.sole_center,
                    contact, robot.sole_rectangle, fz_min_fraction * weight, dt, weight)
    zmp = o["zmp"]
    fric = friction_moment_limit(inv.contact_wrench, inv.sole_center, inv.sole_rot, zmp, mu_, robot.sole_half_sizes,
                                 friction_model, sole_origin=inv.sole_pos, contact=_sole_contact(robot),
                                 sole_rectangle=robot.sole_rectangle)
    poly = SupportPolygon(o["vertices"], o["vertex_count"], o["center"])
    fl = FlightResidual(o["force"], o["moment"], o["force_integral"], o["moment_integral"], o["flight_duration"],
                        o["relative"], o["moment_integral_max"], o["moment_rate"])
    return GaitDynamics(inv, o["valid"], zmp, o["zmp_pm"], o["yaw"], o["yaw_pm"], fric, poly, o["margin"],
                        np.asarray(motion.qd), fl, float(dt))
