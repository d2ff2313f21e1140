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

from typing import Any

import numpy as np

from ..errors import ConfigError
from ..robot import Robot, default_robot
from .com import plan_com
from .feet import sole_motion
from .params import as_param_batch
from .timeline import GaitOptions, plan_timeline
from .trajectory import GaitTrajectory
from .wholebody import joint_motion, resolve_base

__all__ = ["generate_gaits"]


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
    com = plan_com(x, rb, opts, tl)
    t = opts.sample_times()
    base, nodes, _ = resolve_base(rb, opts, tl, com, x[:, 3], t)
    sole_pos, sole_vel, sole_acc, contact = sole_motion(t, tl, rb.hip_width, opts.swing_height)
    q, qd, qdd, reach = joint_motion(rb, base, sole_pos, sole_vel, sole_acc)
    c, cd, cdd = com.evaluate(t)
    return GaitTrajectory(
        robot=rb, params=x, t=t, base_pos=base.pos, base_rot=base.rot, base_quat=base.quat,
        base_lin_vel=base.vel, base_ang_vel=base.ang_vel, base_lin_acc=base.acc, base_ang_acc=base.ang_acc,
        q=q, qd=qd, qdd=qdd, contact=contact, sole_pos=sole_pos, sole_vel=sole_vel, sole_acc=sole_acc,
        reach_violation=reach, knot_times=nodes, flight_time=tl.flight_time, com_pos=c, com_vel=cd, com_acc=cdd,
        step_mismatch=com.step_mismatch, stance_dip=com.stance_dip,
    )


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
