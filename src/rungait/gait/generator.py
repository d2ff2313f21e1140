"""``generate_gaits``: six parameters per particle in, whole-body joint trajectories out, for N particles at once.

Pipeline (vectorised over N particles and T samples; the loops run over phases and iterations only):

1. :func:`~rungait.gait.timeline.plan_timeline`: phases, their times and the contact schedule.
2. :func:`~rungait.gait.com.plan_com`: the whole-body CoM, ballistic in flight, unilateral and friction-bounded in
   stance, C² at every touchdown and take-off.
3. :func:`~rungait.gait.feet.sole_motion`: flat, still stance soles and C² swings.
4. :func:`~rungait.gait.wholebody.resolve_base`: the base solved from the CoM at the planning nodes, the trunk
   rotated so that the angular momentum about the CoM is conserved in flight, splined to the samples.
5. :func:`~rungait.gait.wholebody.joint_motion`: leg IK and the leg Jacobian give q, q̇, q̈ at every sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..robot import Robot, default_robot
from .com import ComPlan, plan_com
from .feet import sole_motion
from .params import as_param_batch
from .timeline import GaitOptions, Timeline, plan_timeline
from .trajectory import GaitTrajectory
from .wholebody import BasePlan, joint_motion, resolve_base

__all__ = ["GaitPlan", "generate_gaits", "plan_gaits"]


@dataclass(frozen=True, eq=False)
class GaitPlan:
    """N planned gaits before sampling: the timeline, the CoM plan and the base solved at the planning nodes.
    :meth:`sample` evaluates the whole body at any instants, without solving again.

    Attributes:
        robot, options: what the gaits were planned with. params: (N, 6) the checked parameters.
        timeline: phases and contacts. com: the whole-body CoM plan. base: the base at the planning nodes.
    """

    robot: Robot
    options: GaitOptions
    params: np.ndarray
    timeline: Timeline
    com: ComPlan
    base: BasePlan

    def sample(self, t: np.ndarray | None = None) -> GaitTrajectory:
        """The whole-body motion at times ``t``: (T,) common to every gait (default: the options' sample times),
        or (N, T) per gait (probe instants, e.g. :func:`~rungait.gait.edges.contact_edge_times`; such a
        trajectory has no sample period and no integrals are taken over it) [s]."""
        rb, tl = self.robot, self.timeline
        t = self.options.sample_times() if t is None else np.asarray(t, dtype=float)
        n = self.params.shape[0]
        if not ((t.ndim == 1 or (t.ndim == 2 and t.shape[0] == n)) and t.shape[-1] >= 1 and np.isfinite(t).all()):
            raise ValueError(f"t: shape {t.shape}; need (T,) or ({n}, T) finite times [s], T >= 1")
        base = self.base.motion(t)
        sole_pos, sole_vel, sole_acc, contact = sole_motion(t, tl, rb.hip_width, self.options.swing_height)
        q, qd, qdd, reach = joint_motion(rb, base, sole_pos, sole_vel, sole_acc)
        c, cd, cdd = self.com.evaluate(t)
        return GaitTrajectory(
            robot=rb, params=self.params, t=t, base_pos=base.pos, base_rot=base.rot, base_quat=base.quat,
            base_lin_vel=base.vel, base_ang_vel=base.ang_vel, base_lin_acc=base.acc, base_ang_acc=base.ang_acc,
            q=q, qd=qd, qdd=qdd, contact=contact, sole_pos=sole_pos, sole_vel=sole_vel, sole_acc=sole_acc,
            reach_violation=reach, knot_times=self.base.nodes, flight_time=tl.flight_time, com_pos=c, com_vel=cd,
            com_acc=cdd, step_mismatch=self.com.step_mismatch, stance_dip=self.com.stance_dip,
        )


def plan_gaits(
    params: np.ndarray | list[float], robot: Robot | None = None, options: GaitOptions | None = None, **kwargs: Any
) -> GaitPlan:
    """Steps 1–4 of the pipeline for N gaits at once (arguments as :func:`generate_gaits`): the plan, solved
    once, that :meth:`GaitPlan.sample` evaluates at any instants."""
    rb, opts = _resolve(robot, options, kwargs)
    x = as_param_batch(params, opts.step_time, rb)
    tl = plan_timeline(x, rb, opts)
    com = plan_com(x, rb, opts, tl)
    return GaitPlan(rb, opts, x, tl, com, resolve_base(rb, opts, tl, com, x[:, 3]))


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
    return plan_gaits(params, robot, options, **kwargs).sample()


def _resolve(robot: Robot | None, options: GaitOptions | None, kwargs: dict[str, Any]) -> tuple[Robot, GaitOptions]:
    problems = []
    if robot is not None and not isinstance(robot, Robot):
        problems.append(f"robot = {robot!r}: must be a rungait Robot (rungait.load_robot(path)), or None for the "
                        "paper's robot")
    if options is not None and not isinstance(options, GaitOptions):
        problems.append(f"options = {options!r}: must be a GaitOptions, or None for the defaults (single fields "
                        "can be given as keyword arguments)")
    fields = set(GaitOptions.__dataclass_fields__)
    problems += [f"{k}: unknown gait option (use one of {', '.join(sorted(fields))})" for k in kwargs
                 if k not in fields]
    if problems:
        raise ConfigError(problems, source="generate_gaits arguments")
    rb = default_robot() if robot is None else robot
    opts = options or GaitOptions()
    if kwargs:
        opts = GaitOptions(**{**opts.__dict__, **kwargs})
    return rb, opts
