"""The batched trajectory object produced by :func:`rungait.gait.generate_gaits`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot import Robot

__all__ = ["GaitTrajectory"]


@dataclass(frozen=True, eq=False)
class GaitTrajectory:
    """Planned whole-body motion of N gaits sampled at T common instants. World frame: x forward, z up.

    Base = the URDF root link (trunk frame, origin at the centre of the two hip joints).

    Attributes:
        robot: the robot the gait was planned for.
        params: (N, 6) gait parameters ``[d_xs, d_xe, D_s, theta_trunk, H_f, S_f]``.
        t: (T,) sample times [s], or (N, T) per-gait probe instants (:meth:`GaitPlan.sample
            <rungait.gait.generator.GaitPlan.sample>`; such a trajectory has no sample period).
        base_pos: (N, T, 3) base origin [m].
        base_rot: (N, T, 3, 3) base orientation (world from base).
        base_quat: (N, T, 4) the same as a unit quaternion, ``x y z w``.
        base_lin_vel, base_lin_acc: (N, T, 3) ṗ, p̈ of the base origin, world [m/s], [m/s²].
        base_ang_vel, base_ang_acc: (N, T, 3) ω and dω/dt, world [rad/s], [rad/s²].
        q, qd, qdd: (N, T, 12) joint angles, velocities, accelerations in URDF order [rad, rad/s, rad/s²].
        contact: (N, T, 2) bool, ``[left, right]`` foot on the ground.
        sole_pos, sole_vel, sole_acc: (N, T, 2, 3) planned ``*_sole`` frame motion (soles stay flat) [m, m/s, m/s²].
        reach_violation: (N, T, 2) how far each ankle target lies outside the reachable shell [m]; 0 if reachable.
        knot_times: (N, K) the planning nodes: the base spline's knots [s].
        flight_time: (N,) duration of each flight phase, 2·√(2 H_f / g) [s].
        com_pos, com_vel, com_acc: (N, T, 3) the planned whole-body CoM [m, m/s, m/s²] (the motion's own CoM
            agrees with it to the spline's interpolation error between nodes).
        step_mismatch: (N,) D_s − d_xs − d_xe − S_f·T_f, absorbed by the stance [m].
        stance_dip: (N,) depth of a periodic stance's CoM below its touchdown height [m].
    """

    robot: Robot
    params: np.ndarray
    t: np.ndarray
    base_pos: np.ndarray
    base_rot: np.ndarray
    base_quat: np.ndarray
    base_lin_vel: np.ndarray
    base_ang_vel: np.ndarray
    base_lin_acc: np.ndarray
    base_ang_acc: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    contact: np.ndarray
    sole_pos: np.ndarray
    sole_vel: np.ndarray
    sole_acc: np.ndarray
    reach_violation: np.ndarray
    knot_times: np.ndarray
    flight_time: np.ndarray
    com_pos: np.ndarray | None = None
    com_vel: np.ndarray | None = None
    com_acc: np.ndarray | None = None
    step_mismatch: np.ndarray | None = None
    stance_dip: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of gaits N."""
        return int(self.params.shape[0])

    @property
    def dt(self) -> float:
        """Sample period [s] (ValueError for per-gait probe instants, which have none)."""
        if np.ndim(self.t) != 1:
            raise ValueError("this trajectory holds per-gait probe instants (t is (N, T)): it has no sample period")
        return float(self.t[1] - self.t[0])

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.robot.joint_names

    @property
    def flight(self) -> np.ndarray:
        """(N, T) bool: both feet off the ground."""
        return np.asarray(~self.contact.any(axis=-1))

    @property
    def double_support(self) -> np.ndarray:
        """(N, T) bool: both feet on the ground."""
        return np.asarray(self.contact.all(axis=-1))
