"""Replay a planned gait in MuJoCo: PD servos (or computed torque) plus the planned torques, on a flat floor.

A physics engine steps one state at a time, so this module's loop over time steps is the one place in rungait
that iterates over time; each step is MuJoCo's (C) work plus a few array copies.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..robot import Robot, default_robot
from .options import Controller, SimOptions, plant_problems

__all__ = [
    "Reference",
    "SimRecord",
    "build_model",
    "load_mujoco",
    "reference_from_plan",
    "replay",
    "standing_reference",
    "wrench_about_origin",
]

SIM_INSTALL = "pip install 'rungait[sim]'"


def load_mujoco() -> Any:
    """Import MuJoCo, or raise a :class:`ConfigError` that names the install command.

    Unless ``MUJOCO_GL`` is set, it is set first to the headless OpenGL backend that renders here, EGL or else
    OSMesa (:func:`rungait.sim.gl.select_gl_backend`; it only matters if this is the process's first import of
    MuJoCo, and child processes inherit the choice).
    """
    import os

    if "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = _offscreen_gl_backend()
    try:
        import mujoco
    except ImportError:
        raise ConfigError([f"MuJoCo is not installed: the simulator needs the [sim] extra ({SIM_INSTALL})"],
                          source="simulate") from None
    except Exception as exc:  # a MUJOCO_GL whose OpenGL library is missing breaks the import itself
        backend = os.environ.get("MUJOCO_GL")
        raise ConfigError([f"MuJoCo failed to import with MUJOCO_GL={backend} ({type(exc).__name__}: {exc}): "
                           "set MUJOCO_GL=egl, or unset it"], source="simulate") from None
    return mujoco


def _offscreen_gl_backend() -> str:
    """EGL, else OSMesa, whichever renders here; ``egl`` (the old default) when neither does."""
    from .gl import select_gl_backend

    return select_gl_backend() or "egl"


@dataclass(frozen=True, eq=False)
class Reference:
    """What the controller follows, sampled once per simulation step (S + 1 samples for S steps).

    Attributes:
        t: (S+1,) [s]. q, qd, qdd: (S+1, 12) joint references [rad, rad/s, rad/s²].
        tau: (S+1, 12) feedforward torques [N·m].
        base_lin_acc, base_ang_acc: (S+1, 3) planned base accelerations, world [m/s², rad/s²] (computed torque).
        contact_wrench: (S+1, 2, 6) planned ground wrench on each foot ``[f, n_O]``, world about the origin.
        qpos0: (19,) and qvel0: (18,) MuJoCo initial state.
        zmp: (S+1, 2) planned ZMP, NaN where undefined. yaw_moment: (S+1,) planned M_z about it [N·m].
        contact: (S+1, 2) planned foot contact.
        base_pos: (S+1, 3) planned trunk origin [m]. base_quat: (S+1, 4) its orientation ``x y z w``.
        base_lin_vel, base_ang_vel: (S+1, 3) its planned velocities, world [m/s, rad/s] (whole-body controller).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    base_lin_acc: np.ndarray
    base_ang_acc: np.ndarray
    contact_wrench: np.ndarray
    qpos0: np.ndarray
    qvel0: np.ndarray
    zmp: np.ndarray
    yaw_moment: np.ndarray
    contact: np.ndarray
    base_pos: np.ndarray
    base_quat: np.ndarray
    base_lin_vel: np.ndarray
    base_ang_vel: np.ndarray

    @property
    def n_steps(self) -> int:
        return int(self.t.shape[0] - 1)


def _initial_state(base_pos: np.ndarray, base_quat_xyzw: np.ndarray, q: np.ndarray, base_lin_vel: np.ndarray,
                   base_ang_vel_body: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, y, z, w = base_quat_xyzw
    qpos = np.concatenate([base_pos, [w, x, y, z], q])
    qvel = np.concatenate([base_lin_vel, base_ang_vel_body, qd])
    return qpos, qvel


def reference_from_plan(evaluation: Any, index: int = 0) -> Reference:
    """The :class:`Reference` of gait ``index`` of a :class:`~rungait.objectives.GaitEvaluation`."""
    tr = evaluation.trajectory
    i = index
    rot0 = tr.base_rot[i, 0]
    qpos0, qvel0 = _initial_state(tr.base_pos[i, 0], tr.base_quat[i, 0], tr.q[i, 0], tr.base_lin_vel[i, 0],
                                  rot0.T @ tr.base_ang_vel[i, 0], tr.qd[i, 0])
    return Reference(
        t=tr.t, q=tr.q[i], qd=tr.qd[i], qdd=tr.qdd[i], tau=evaluation.tau[i],
        base_lin_acc=tr.base_lin_acc[i], base_ang_acc=tr.base_ang_acc[i],
        contact_wrench=evaluation.dynamics.inverse.contact_wrench[i], qpos0=qpos0, qvel0=qvel0,
        zmp=evaluation.zmp[i], yaw_moment=evaluation.yaw_moment[i], contact=tr.contact[i], base_pos=tr.base_pos[i],
        base_quat=tr.base_quat[i], base_lin_vel=tr.base_lin_vel[i], base_ang_vel=tr.base_ang_vel[i],
    )


def standing_reference(evaluation: Any, duration: float, index: int = 0) -> Reference:
    """Hold the first sample of a plan (a static double-support pose) for ``duration`` [s]."""
    ref = reference_from_plan(evaluation, index)
    dt = float(ref.t[1] - ref.t[0])
    n = int(round(duration / dt)) + 1

    def hold(a: np.ndarray, zero: bool = False) -> np.ndarray:
        out = np.repeat(a[:1], n, axis=0)
        return np.zeros_like(out) if zero else out

    qvel0 = np.zeros_like(ref.qvel0)
    return Reference(
        t=np.arange(n) * dt, q=hold(ref.q), qd=hold(ref.qd, True), qdd=hold(ref.qdd, True), tau=hold(ref.tau),
        base_lin_acc=hold(ref.base_lin_acc, True), base_ang_acc=hold(ref.base_ang_acc, True),
        contact_wrench=hold(ref.contact_wrench), qpos0=ref.qpos0, qvel0=qvel0, zmp=hold(ref.zmp),
        yaw_moment=hold(ref.yaw_moment), contact=hold(ref.contact), base_pos=hold(ref.base_pos),
        base_quat=hold(ref.base_quat), base_lin_vel=hold(ref.base_lin_vel, True),
        base_ang_vel=hold(ref.base_ang_vel, True),
    )


@dataclass(frozen=True, eq=False)
class SimRecord:
    """The simulated run: row s is the state at ``t[s] = s·timestep`` and the forces acting then (S + 1 rows for
    S steps; fewer after a fall, whose row is the last).

    Attributes:
        t: (S+1,) [s]. qpos: (S+1, 19) ``[pos, quat wxyz, q]``. qvel: (S+1, 18) ``[v world, ω body, q̇]``.
        tau: (S+1, 12) joint torques applied (after the torque limit) [N·m].
        foot_wrench: (S+1, 2, 6) ground wrench on each foot ``[f, n_O]``, world about the origin [N, N·m].
        sole_pos: (S+1, 2, 3) ``*_sole`` frame origins [m]. sole_rot: (S+1, 2, 3, 3) their rotations.
        trunk_rot: (S+1, 3, 3). fell: whether the run fell. fall_time: when [s], NaN if it did not.
        wall_time: seconds of computer time the stepping took. timestep: [s].
    """

    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    tau: np.ndarray
    foot_wrench: np.ndarray
    sole_pos: np.ndarray
    sole_rot: np.ndarray
    trunk_rot: np.ndarray
    fell: bool
    fall_time: float
    wall_time: float
    timestep: float
    qp_solve_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qp_failures: int = 0
    qp_relaxed: int = 0

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per second of computer time."""
        return float(self.t[-1] / self.wall_time) if self.wall_time > 0 else float("inf")


def wrench_about_origin(cfrc_ext: np.ndarray, subtree_com: np.ndarray) -> np.ndarray:
    """MuJoCo's ``cfrc_ext`` rows ``[torque, force]`` about the tree's ``subtree_com`` as ``[f, n_O]`` about the
    world origin (…, 6) [N, N·m]."""
    force = cfrc_ext[..., 3:]
    return np.concatenate([force, cfrc_ext[..., :3] + np.cross(subtree_com, force)], axis=-1)


def build_model(robot: Robot, options: SimOptions) -> Any:
    """The MuJoCo model of ``robot`` for these options (the PD servo lives in the actuators).

    Raises:
        ConfigError: the plant step is too coarse for the robot's sole contact (:func:`plant_problems`)."""
    problems = plant_problems(options, robot)
    if problems:
        raise ConfigError(problems, source="simulation options")
    mujoco = load_mujoco()
    wbc = options.controller is Controller.WBC
    pert = options.perturbation
    mu = robot.mu if options.friction is None else float(options.friction)
    xml = robot.to_mjcf(
        sole_grid=options.sole_grid, friction=mu * pert.floor_friction_scale, torque_limit=options.torque_limit,
        kp=0.0 if wbc else options.kp, kv=0.0 if wbc else options.kv,
        timestep=options.plant_step,
    )
    m = mujoco.MjModel.from_xml_string(xml)
    if pert.trunk_mass_scale != 1.0:
        trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        m.body_mass[trunk] *= pert.trunk_mass_scale
        m.body_inertia[trunk] *= pert.trunk_mass_scale
    if any(pert.com_offset):
        m.body_ipos[1:] += np.asarray(pert.com_offset, float)
    return m


def replay(reference: Reference, robot: Robot | None = None, options: SimOptions | None = None) -> SimRecord:
    """Step MuJoCo through ``reference``; stop at the end or at the first fall (see :class:`SimOptions`)."""
    mujoco = load_mujoco()
    rb = default_robot() if robot is None else robot
    opts = options or SimOptions()
    dt_ref = float(reference.t[1] - reference.t[0])
    if abs(dt_ref - opts.timestep) > 1e-12:
        raise ConfigError([f"reference sampled every {dt_ref} s but timestep = {opts.timestep} s: sample the plan "
                           "at 1/timestep"], source="simulation")
    m = build_model(rb, opts)
    d = mujoco.MjData(m)
    d.qpos[:] = reference.qpos0
    d.qvel[:] = reference.qvel0
    feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{s}_foot") for s in ("l", "r")]
    sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{s}_sole") for s in ("l", "r")]
    trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    n = reference.n_steps
    qpos = np.empty((n + 1, m.nq))
    qvel = np.empty((n + 1, m.nv))
    tau = np.empty((n + 1, m.nu))
    cfrc = np.zeros((n + 1, 2, 6))
    com = np.zeros((n + 1, 3))
    sole_pos = np.empty((n + 1, 2, 3))
    sole_rot = np.empty((n + 1, 2, 9))
    trunk_rot = np.empty((n + 1, 9))

    def record(k: int, state_q: np.ndarray, state_v: np.ndarray) -> None:
        qpos[k] = state_q
        qvel[k] = state_v
        tau[k] = d.actuator_force
        cfrc[k] = d.cfrc_ext[feet]
        com[k] = d.subtree_com[trunk]
        sole_pos[k] = d.site_xpos[sites]
        sole_rot[k] = d.site_xmat[sites]
        trunk_rot[k] = d.xmat[trunk]

    pd = opts.controller is Controller.PD
    wbc = opts.controller is Controller.WBC
    servo = opts.kp * reference.q + opts.kv * reference.qd
    if pd:
        ctrl = reference.tau + servo
    elif wbc:
        from .wbc import WholeBodyController

        ctl = WholeBodyController(rb, reference, opts)
    else:
        ct = _ComputedTorque(mujoco, m, rb, reference, opts, feet)
    pert = opts.perturbation
    rng = np.random.default_rng(pert.seed)
    delay = int(round(pert.latency / opts.timestep))
    queue: list[np.ndarray] = []
    push = np.asarray(pert.push_force, float)
    push_on = (int(round(pert.push_time / opts.timestep)), int(round((pert.push_time + pert.push_duration)
                                                                     / opts.timestep)))
    fz_contact = opts.contact_threshold * rb.total_mass * rb.gravity

    def command(s: int) -> np.ndarray:
        if pd:
            return np.asarray(ctrl[s])
        if not wbc:
            return np.asarray(ct.torque(d, s) + servo[s])
        qpos_m, qvel_m = d.qpos.copy(), d.qvel.copy()
        if pert.encoder_noise > 0:
            qpos_m[7:] += rng.normal(0.0, pert.encoder_noise, 12)
            qvel_m[6:] += rng.normal(0.0, pert.encoder_noise / 0.01, 12)
        measured = cfrc[s - 1, :, 5] > fz_contact if s > 0 else None
        tau = ctl.torque(qpos_m, qvel_m, s, measured)
        if delay == 0:
            return tau
        queue.append(tau)
        return queue.pop(0) if len(queue) > delay else queue[0]
    z_fall = opts.fall_height * float(reference.qpos0[2])
    cos_tilt = float(np.cos(opts.fall_tilt))
    fall_time = float("nan")
    last = n
    start = time.perf_counter()
    # mj_step1 computes the kinematics and contacts of the state at t_s, mj_step2 the forces at t_s and then
    # integrates: row s pairs the state at t_s with the forces acting at t_s.
    # With physics substeps the command is held over the control period and the feet's contact wrenches are
    # averaged over it (each substep's moved to the period's first CoM point, so that they add as impulses).
    sub = opts.physics_substeps
    for s in range(n):
        mujoco.mj_step1(m, d)
        d.ctrl[:] = command(s)
        if push.any():
            d.xfrc_applied[trunk, :3] = push if push_on[0] <= s < push_on[1] else 0.0
        q_s, v_s = d.qpos.copy(), d.qvel.copy()
        mujoco.mj_step2(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        record(s, q_s, v_s)
        for _ in range(sub - 1):
            mujoco.mj_step1(m, d)
            c_j = d.subtree_com[trunk].copy()
            mujoco.mj_step2(m, d)
            mujoco.mj_rnePostConstraint(m, d)
            w = d.cfrc_ext[feet]
            cfrc[s, :, 3:] += w[:, 3:]
            cfrc[s, :, :3] += w[:, :3] + np.cross(c_j - com[s], w[:, 3:])
        if sub > 1:
            cfrc[s] /= sub
        if q_s[2] < z_fall or d.xmat[trunk][8] < cos_tilt:
            fall_time = float(reference.t[s])
            last = s
            break
    else:
        d.ctrl[:] = command(n)
        mujoco.mj_forward(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        record(n, d.qpos, d.qvel)
    wall = time.perf_counter() - start
    k = last + 1
    return SimRecord(
        t=reference.t[:k].copy(), qpos=qpos[:k], qvel=qvel[:k], tau=tau[:k],
        foot_wrench=wrench_about_origin(cfrc[:k], com[:k, None, :]), sole_pos=sole_pos[:k],
        sole_rot=sole_rot[:k].reshape(k, 2, 3, 3), trunk_rot=trunk_rot[:k].reshape(k, 3, 3),
        fell=bool(np.isfinite(fall_time)), fall_time=fall_time, wall_time=wall, timestep=opts.timestep,
        qp_solve_times=np.asarray(ctl.solve_times) if wbc else np.zeros(0),
        qp_failures=int(ctl.failures) if wbc else 0, qp_relaxed=int(ctl.relaxed) if wbc else 0,
    )


class _ComputedTorque:
    """Inverse dynamics at the measured state; see :class:`~rungait.sim.options.Controller`."""

    def __init__(self, mujoco: Any, model: Any, robot: Robot, ref: Reference, opts: SimOptions,
                 feet: list[int]) -> None:
        self.mj = mujoco
        self.m = mujoco.MjModel.from_xml_string(robot.to_mjcf(sole_grid=opts.sole_grid, timestep=opts.timestep))
        self.m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self.d = mujoco.MjData(self.m)
        self.ref = ref
        self.kp = opts.ct_frequency**2
        self.kd = 2.0 * opts.ct_damping * opts.ct_frequency
        self.feet = feet
        self.centre = robot.sole_center
        self.site = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, f"{s}_sole") for s in ("l", "r")]
        self.jacp = np.zeros((3, model.nv))
        self.jacr = np.zeros((3, model.nv))

    def torque(self, d: Any, s: int) -> np.ndarray:
        r, mj, di = self.ref, self.mj, self.d
        di.qpos[:] = d.qpos
        di.qvel[:] = d.qvel
        rot = d.xmat[1].reshape(3, 3)
        q, qd = d.qpos[7:], d.qvel[6:]
        acc = r.qdd[s] + self.kp * (r.q[s] - q) + self.kd * (r.qd[s] - qd)
        di.qacc[:] = np.concatenate([r.base_lin_acc[s], rot.T @ r.base_ang_acc[s], acc])
        mj.mj_inverse(self.m, di)
        gen = np.zeros(self.m.nv)
        for foot, w in enumerate(r.contact_wrench[s]):
            if not w.any():
                continue
            site = self.site[foot]
            c = di.site_xpos[site] + di.site_xmat[site].reshape(3, 3) @ self.centre
            mj.mj_jac(self.m, di, self.jacp, self.jacr, c, self.feet[foot])
            gen += self.jacp.T @ w[:3] + self.jacr.T @ (w[3:] - np.cross(c, w[:3]))
        return np.asarray(di.qfrc_inverse[6:] - gen[6:])
