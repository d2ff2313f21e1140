"""Whole-body controller: a task-space inverse-dynamics QP at every simulation step (``--controller wbc``).

Model: the exported URDF in Pinocchio (floating base). Plant: the same robot's MJCF in MuJoCo. Decision variables
``x = [v̇ (18), f (12 per active foot)]``, f the world forces at the four corners of each active foot's support:
the hull of the MuJoCo sole's contact points (the sole inset by half a cell), the whole sole for the box contact.

* **Equalities:** the floating-base rows of the equations of motion ``M_u v̇ + h_u = Σ J_cuᵀ f``; each active foot
  held (its 6D acceleration = −k_c · its velocity + K_c · its pose error to flat where it touched down, i.e. zero
  contact acceleration up to a drift damper and a weak spring).
* **Inequalities:** every corner force inside a friction pyramid inscribed in the cone (``friction_faces`` faces,
  default 8: ``n_j · f_xy ≤ μ cos(π/8) f_z``) with ``f_z ≥ 0`` (so the CoP stays in the sole); the foot's yaw
  moment about the sole centre inside the plan's uniform-pressure limit ``|τ_z| ≤ μ k F_z`` (together: a contact
  wrench cone); the foot's CoP ``cop_margin`` inside the support, or as close to its edge as the plan's own CoP of
  that foot (:meth:`WholeBodyController._cop_box`); in the last ``unload_lead`` before a planned lift-off the
  foot's normal force at most the plan's plus ``unload_margin`` of the weight (unloading); and ``|τ| ≤ τ_max`` on
  every joint.
* **Tasks** (weighted least squares): the centroidal momentum rate ``A_g v̇ + Ȧ_g v`` against
  ``[m(c̈* + K_p(c* − c) + K_d(ċ* − ċ)), L̇* + K_L(L* − L)]`` (the linear rows divided by m); the trunk
  orientation (PD in SO(3)); each swing sole's 6D pose, its height shaped to land on time
  (:meth:`WholeBodyController._swing_height`); the joint posture; a small force regulariser. Starred quantities
  are computed by Pinocchio from the planned q, v, v̇, so they follow whatever base motion the plan has (3D
  rotations included).
* **Contacts** switch by the plan *and* by measured contact: a foot is held once the plan has it down and the
  floor pushes on it (a late touchdown keeps the swing task, descending to ``late_touchdown_depth`` into the
  floor), or as soon as the floor pushes on it within ``early_touchdown`` before a planned touchdown (an early
  touchdown); it is released at the planned lift-off.

Pinocchio and the QP solver are imported here, lazily, by :func:`load_wbc`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dynamics.zmp import zmp_and_yaw
from ..errors import ConfigError, FieldProblem
from ..robot import Robot, rectangle_mean_distance
from ..robot.mjcf import sole_contact
from .options import SimOptions, WbcSettings

__all__ = ["WBC_INSTALL", "PlanTargets", "WholeBodyController", "load_wbc", "plan_targets", "settings_problems",
           "support_box"]

WBC_INSTALL = "pip install 'rungait[sim]'"


def load_wbc(solver: str = "daqp") -> tuple[Any, Any]:
    """Import Pinocchio and the QP solver, or raise a :class:`ConfigError` naming the install command."""
    import importlib

    missing = []
    pin: Any = None
    qp: Any = None
    try:
        pin = importlib.import_module("pinocchio")
    except ImportError:
        missing.append("pinocchio (PyPI 'pin')")
    try:
        qp = importlib.import_module("proxsuite" if solver == "proxsuite" else "daqp")
    except ImportError:
        missing.append(solver)
    if missing:
        how = "pip install proxsuite" if missing == ["proxsuite"] else f"install the [sim] extra ({WBC_INSTALL})"
        raise ConfigError([f"--controller wbc needs {', '.join(missing)}: {how}"], source="simulate")
    return pin, qp


def support_box(robot: Robot, sole_grid: tuple[int, int] | None) -> tuple[float, float, float, float]:
    """The controller's support per foot, ``(x_min, x_max, y_min, y_max)`` in the sole frame [m]: the hull of the
    MuJoCo sole's contact points (the sole inset by half a cell), the whole sole for the box contact (None)."""
    if sole_grid is None:
        return robot.sole_rectangle
    points = sole_contact(robot, sole_grid).points
    return (float(points[:, 0].min()), float(points[:, 0].max()), float(points[:, 1].min()),
            float(points[:, 1].max()))


def settings_problems(settings: WbcSettings, robot: Robot, sole_grid: tuple[int, int] | None) -> list[FieldProblem]:
    """Problems of the settings that depend on the robot: ``cop_margin`` must leave a support to stand on."""
    x0, x1, y0, y1 = support_box(robot, sole_grid)
    half = 0.5 * min(x1 - x0, y1 - y0)
    m = settings.cop_margin
    if isinstance(m, (int, float)) and np.isfinite(m) and m >= half:
        return [FieldProblem("wbc.cop_margin", m, f"must be less than half the support's shorter side "
                             f"({half:.4g} m: the contact points' hull is {x1 - x0:.4g} x {y1 - y0:.4g} m)")]
    return []


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def pin_configuration(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo ``qpos`` (pos, quat wxyz, joints) and ``qvel`` (world linear, body angular, joints) as Pinocchio's
    ``q`` (pos, quat xyzw, joints) and ``v`` (base-frame twist, joints)."""
    w, x, y, z = qpos[3:7]
    q = np.concatenate([qpos[:3], [x, y, z, w], qpos[7:]])
    rot = _quat_matrix(np.array([x, y, z, w]))
    v = np.concatenate([rot.T @ qvel[:3], qvel[3:6], qvel[6:]])
    return q, v


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@dataclass(frozen=True, eq=False)
class PlanTargets:
    """Planned task quantities per sample (S+1 samples), computed by Pinocchio from the planned q, v, v̇.

    Attributes:
        com, com_vel, com_acc: (S+1, 3) [m, m/s, m/s²]. ang_mom, ang_mom_rate: (S+1, 3) L_G and L̇_G, world axes
        at the CoM [N·m·s, N·m]. base_rot: (S+1, 3, 3). base_ang_vel, base_ang_acc: (S+1, 3) world.
        sole_pos: (S+1, 2, 3), sole_rot: (S+1, 2, 3, 3), sole_vel, sole_acc: (S+1, 2, 6) ``[linear, angular]`` in
        world axes (classical acceleration). q, qd, qdd: (S+1, 12).
    """

    com: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    ang_mom: np.ndarray
    ang_mom_rate: np.ndarray
    base_rot: np.ndarray
    base_ang_vel: np.ndarray
    base_ang_acc: np.ndarray
    sole_pos: np.ndarray
    sole_rot: np.ndarray
    sole_vel: np.ndarray
    sole_acc: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def _pin_model(pin: Any, robot: Robot) -> tuple[Any, Any, list[int]]:
    model = pin.buildModelFromXML(robot.to_urdf(), pin.JointModelFreeFlyer())
    model.gravity.linear = np.array([0.0, 0.0, -robot.gravity])
    frames = [model.getFrameId(f"{s}_sole") for s in "lr"]
    return model, model.createData(), frames


def plan_targets(pin: Any, robot: Robot, ref: Any) -> PlanTargets:
    """The :class:`PlanTargets` of a :class:`~rungait.sim.replay.Reference`."""
    model, data, frames = _pin_model(pin, robot)
    n = ref.t.shape[0]
    out = {k: np.zeros((n, 3)) for k in ("com", "com_vel", "com_acc", "ang_mom", "ang_mom_rate")}
    base_rot = np.zeros((n, 3, 3))
    sole_pos = np.zeros((n, 2, 3))
    sole_rot = np.zeros((n, 2, 3, 3))
    sole_vel = np.zeros((n, 2, 6))
    sole_acc = np.zeros((n, 2, 6))
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    mass = robot.total_mass
    for s in range(n):
        quat = ref.base_quat[s]
        rot = _quat_matrix(quat)
        wl = rot.T @ ref.base_ang_vel[s]
        vl = rot.T @ ref.base_lin_vel[s]
        q = np.concatenate([ref.base_pos[s], quat / np.linalg.norm(quat), ref.q[s]])
        v = np.concatenate([vl, wl, ref.qd[s]])
        a = np.concatenate([rot.T @ ref.base_lin_acc[s] - np.cross(wl, vl), rot.T @ ref.base_ang_acc[s], ref.qdd[s]])
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        out["com"][s] = data.com[0]
        out["com_vel"][s] = data.hg.linear / mass
        out["com_acc"][s] = data.dhg.linear / mass
        out["ang_mom"][s] = data.hg.angular
        out["ang_mom_rate"][s] = data.dhg.angular
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        base_rot[s] = rot
        for f, fid in enumerate(frames):
            sole_pos[s, f] = data.oMf[fid].translation
            sole_rot[s, f] = data.oMf[fid].rotation
            sole_vel[s, f] = pin.getFrameVelocity(model, data, fid, lwa).vector
            sole_acc[s, f] = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
    return PlanTargets(base_rot=base_rot, base_ang_vel=np.asarray(ref.base_ang_vel),
                       base_ang_acc=np.asarray(ref.base_ang_acc), sole_pos=sole_pos, sole_rot=sole_rot,
                       sole_vel=sole_vel, sole_acc=sole_acc, q=np.asarray(ref.q), qd=np.asarray(ref.qd),
                       qdd=np.asarray(ref.qdd), **out)


@dataclass
class QPProblem:
    """One step's QP: min ½xᵀHx + gᵀx s.t. A x = b, l ≤ C x ≤ u (kept for tests and the solver benchmark)."""

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    active: tuple[bool, ...]
    #: where the row blocks of C start, per held foot in order: "unload" (1 row each) and "cop" (4 rows each:
    #: x ≥ x_lo, x ≤ x_hi, y ≥ y_lo, y ≤ y_hi)
    rows: dict[str, int] = field(default_factory=dict)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _log3(rot: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix."""
    c = np.clip(0.5 * (np.trace(rot) - 1.0), -1.0, 1.0)
    angle = float(np.arccos(c))
    w = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    if angle < 1e-6:
        return 0.5 * w
    return angle / (2.0 * np.sin(angle)) * w


class WholeBodyController:
    """The QP controller; :meth:`torque` gives the joint torques for the measured MuJoCo state at step ``s``."""

    def __init__(self, robot: Robot, ref: Any, options: SimOptions) -> None:
        self.settings: WbcSettings = options.wbc
        pin, qp = load_wbc(self.settings.solver)
        self.pin, self.qp = pin, qp
        self.model, self.data, self.frames = _pin_model(pin, robot)
        self.targets = plan_targets(pin, robot, ref)
        self.ref = ref
        self.mass = robot.total_mass
        self.nv = self.model.nv
        self.mu = float(robot.mu if options.friction is None else options.friction) * self.settings.friction_margin
        self.k_pivot = rectangle_mean_distance(*robot.sole_half_sizes)
        bad = settings_problems(self.settings, robot, options.sole_grid)
        if bad:
            raise ConfigError(bad, source="simulation options")
        # the QP's support is the plant's: the hull of the sole's contact points (the sole inset by half a cell)
        x0, x1, y0, y1 = support_box(robot, options.sole_grid)
        self.box = (x0, x1, y0, y1)
        self.corners = np.array([[x0, y0, 0.0], [x0, y1, 0.0], [x1, y0, 0.0], [x1, y1, 0.0]])
        self.centre = np.asarray(robot.sole_center, float)
        self.tau_max = options.torque_limit if options.torque_limit is not None else 1e6
        self.dt = options.timestep
        self.t = np.asarray(ref.t)
        contact = np.asarray(ref.contact, bool)
        self.planned = contact
        # index of the next planned touchdown (rising edge) at or after each sample, per foot
        nxt = np.full(contact.shape, np.iinfo(np.int64).max // 2, dtype=np.int64)
        for f in range(2):
            up = np.flatnonzero(contact[1:, f] & ~contact[:-1, f]) + 1
            idx = np.searchsorted(up, np.arange(contact.shape[0]))
            ok = idx < up.size
            nxt[ok, f] = up[idx[ok]]
        self.next_touchdown = nxt
        nxl = np.full(contact.shape, np.iinfo(np.int64).max // 2, dtype=np.int64)
        for f in range(2):
            down = np.flatnonzero(contact[:-1, f] & ~contact[1:, f]) + 1
            idx = np.searchsorted(down, np.arange(contact.shape[0]))
            ok = idx < down.size
            nxl[ok, f] = down[idx[ok]]
        self.next_liftoff = nxl
        self.weight = robot.total_mass * robot.gravity
        # index of the latest planned touchdown at or before each sample (for a late touchdown)
        last = np.zeros(contact.shape, dtype=np.int64)
        for f in range(2):
            up = np.concatenate([[0], np.flatnonzero(contact[1:, f] & ~contact[:-1, f]) + 1])
            last[:, f] = up[np.searchsorted(up, np.arange(contact.shape[0]), side="right") - 1]
        self.last_touchdown = last
        self.active = contact[0].copy()
        self._held = (False, False)
        self.hold: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
        self.solve_times: list[float] = []
        self.last: QPProblem | None = None
        self.last_x: np.ndarray | None = None
        self._solvers: dict[Any, Any] = {}
        self.failures = 0
        self.relaxed = 0
        self._tau_prev = np.asarray(ref.tau[0], float).copy()

    # ---- contact switching --------------------------------------------------------------------------------
    def update_contacts(self, s: int, measured: np.ndarray | None) -> np.ndarray:
        plan = self.planned[s]
        if measured is None:
            self.active = plan.copy()
            return self.active
        early = int(round(self.settings.early_touchdown / self.dt))
        for f in range(2):
            soon = self.next_touchdown[s, f] - s <= early
            if self.active[f]:
                # released at the planned lift-off, not before (an early touchdown is not released)
                if not plan[f] and not soon:
                    self.active[f] = False
            elif measured[f] and (plan[f] or soon):
                self.active[f] = True
        return self.active

    def _swing_height(self, s: int, f: int) -> tuple[float, float, float]:
        """A swing sole's height target, its rate and acceleration, shaped to land on time.

        The plan's sole reaches the floor with zero speed, so a tenth of a millimetre of tracking error would move
        the touchdown by tens of milliseconds. Over the last ``touchdown_lead`` before a planned touchdown the
        target blends (quintic smoothstep b) from the plan's height z_p into a descent at ``touchdown_speed`` that
        reaches the floor exactly at the planned touchdown, z = (1 − b) z_p + b v_td (t_td − t); a foot still in
        the air after it (a late touchdown) keeps descending at that speed, down to ``late_touchdown_depth`` into
        the floor.
        """
        st, tg = self.settings, self.targets
        z, vz, az = (float(tg.sole_pos[s, f, 2]), float(tg.sole_vel[s, f, 2]), float(tg.sole_acc[s, f, 2]))
        v_td = st.touchdown_speed
        if self.planned[s, f]:
            late = (s - self.last_touchdown[s, f]) * self.dt
            if v_td * late >= st.late_touchdown_depth or v_td <= 0:
                return -st.late_touchdown_depth, 0.0, 0.0
            return -v_td * late, -v_td, 0.0
        lead = st.touchdown_lead
        left = (self.next_touchdown[s, f] - s) * self.dt
        if lead <= 0 or left >= lead:
            return z, vz, az
        u = 1.0 - left / lead
        # quintic smoothstep: b, b', b'' continuous at both ends, so the reference acceleration does not jump
        b = u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
        db = 30.0 * u * u * (1.0 - u) ** 2 / lead
        ddb = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / lead**2
        line = v_td * left
        return (z + b * (line - z), vz + db * (line - z) + b * (-v_td - vz),
                az + ddb * (line - z) + 2.0 * db * (-v_td - vz) - b * az)

    def _cop_box(self, s: int, f: int, p: np.ndarray, rot: np.ndarray) -> tuple[float, float, float, float]:
        """The bounds ``(x_lo, x_hi, y_lo, y_hi)`` [m] of held foot ``f``'s CoP at step ``s``, in its sole frame.

        The support (the contact points' hull) inset by ``cop_margin``; on a side where the plan's own CoP of this
        foot (its planned wrench, in the measured sole frame) lies closer to the edge than that, the bound is the
        plan's CoP, and at most the hull. So the controller can always do what the plan does, but its feedback
        does not push the CoP onto the edge, where the compliant contact lets the sole rock onto one row of points.
        """
        x0, x1, y0, y1 = self.box
        m = self.settings.cop_margin
        lo_x, hi_x, lo_y, hi_y = x0 + m, x1 - m, y0 + m, y1 - m
        w = self.ref.contact_wrench[s, f]
        if self.planned[s, f] and w[2] > 0.005 * self.weight:
            c = rot.T @ (np.append(zmp_and_yaw(w)[0], 0.0) - p)
            lo_x, hi_x = max(x0, min(lo_x, float(c[0]))), min(x1, max(hi_x, float(c[0])))
            lo_y, hi_y = max(y0, min(lo_y, float(c[1]))), min(y1, max(hi_y, float(c[1])))
        return lo_x, hi_x, lo_y, hi_y

    # ---- the QP --------------------------------------------------------------------------------------------
    def build(self, q: np.ndarray, v: np.ndarray, s: int, active: np.ndarray) -> QPProblem:
        pin, model, data, st, tg = self.pin, self.model, self.data, self.settings, self.targets
        nv = self.nv
        act = (bool(active[0]), bool(active[1]))
        nf = 12 * sum(act)
        n = nv + nf
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        M = np.triu(data.M) + np.triu(data.M, 1).T
        h = data.nle.copy()
        Ag = pin.computeCentroidalMap(model, data, q).copy()
        hg = Ag @ v
        com = data.com[0].copy()
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jac = [pin.getFrameJacobian(model, data, fid, lwa).copy() for fid in self.frames]
        poses = [(data.oMf[fid].translation.copy(), data.oMf[fid].rotation.copy()) for fid in self.frames]
        # drift terms (v̇ = 0)
        zero = np.zeros(nv)
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, zero)
        dhg_drift = np.concatenate([data.dhg.linear, data.dhg.angular])
        pin.forwardKinematics(model, data, q, v, zero)
        drift = [pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector.copy() for fid in self.frames]
        vel = [jac[f] @ v for f in range(2)]
        rot_b = _quat_matrix(q[3:7])
        for f in range(2):  # where a newly held foot is held: its x, y and yaw as it touched down
            if act[f] and not self._held[f]:
                p, rot = poses[f]
                self.hold[f] = (float(p[0]), float(p[1]), float(np.arctan2(rot[1, 0], rot[0, 0])))
        self._held = act

        rows_a: list[np.ndarray] = []
        rows_b: list[np.ndarray] = []
        weights: list[float] = []

        def task(a: np.ndarray, b: np.ndarray, w: float) -> None:
            rows_a.append(a)
            rows_b.append(b)
            weights.append(w)

        # centroidal momentum
        kp_c, kd_c = st.com_frequency**2, 2.0 * st.com_frequency
        cdot = hg[:3] / self.mass
        acc_c = tg.com_acc[s] + kp_c * (tg.com[s] - com) + kd_c * (tg.com_vel[s] - cdot)
        lin = self.mass * acc_c - dhg_drift[:3]
        ang = tg.ang_mom_rate[s] + st.angular_momentum_gain * (tg.ang_mom[s] - hg[3:]) - dhg_drift[3:]
        task(Ag[:3] / self.mass, lin / self.mass, st.com_weight)
        task(Ag[3:], ang, st.angular_momentum_weight)
        # trunk orientation: world angular acceleration of the base = R ω̇_local
        kp_t, kd_t = st.trunk_frequency**2, 2.0 * st.trunk_frequency
        e_rot = _log3(tg.base_rot[s] @ rot_b.T)
        omega = rot_b @ v[3:6]
        wdot = tg.base_ang_acc[s] + kp_t * e_rot + kd_t * (tg.base_ang_vel[s] - omega)
        a_t = np.zeros((3, nv))
        a_t[:, 3:6] = rot_b
        task(a_t, wdot, st.trunk_weight)
        # swing soles
        kp_f, kd_f = st.foot_frequency**2, 2.0 * st.foot_frequency
        for f in range(2):
            if act[f]:
                continue
            p, rot = poses[f]
            target = tg.sole_pos[s, f].copy()
            v_ref = tg.sole_vel[s, f].copy()
            a_ref = tg.sole_acc[s, f].copy()
            target[2], v_ref[2], a_ref[2] = self._swing_height(s, f)
            e = np.concatenate([target - p, _log3(tg.sole_rot[s, f] @ rot.T)])
            a_des = a_ref + kp_f * e + kd_f * (v_ref - vel[f]) - drift[f]
            task(jac[f], a_des, st.foot_weight)
        # posture
        kp_q, kd_q = st.posture_frequency**2, 2.0 * st.posture_frequency
        qdd = tg.qdd[s] + kp_q * (tg.q[s] - q[7:]) + kd_q * (tg.qd[s] - v[6:])
        a_q = np.zeros((12, nv))
        a_q[:, 6:] = np.eye(12)
        task(a_q, qdd, st.posture_weight)

        sw = np.sqrt(np.asarray(weights))
        a_all = np.vstack([w * a for w, a in zip(sw, rows_a, strict=True)])
        b_all = np.concatenate([w * b for w, b in zip(sw, rows_b, strict=True)])
        H = np.zeros((n, n))
        g = np.zeros(n)
        H[:nv, :nv] = a_all.T @ a_all + 1e-6 * np.eye(nv)
        g[:nv] = -a_all.T @ b_all
        H[nv:, nv:] = st.force_weight * np.eye(nf)

        # constraints: [base dynamics (6); held feet (6 each)] = b; [torques (12); per foot: 4 corners x
        # (faces + f_z >= 0) rows; per foot 2 yaw rows; per foot 1 unloading row; per foot 4 CoP rows] within
        # [lower, upper]
        nfeet = sum(act)
        fixed = self._constant_rows(nfeet, nv)
        jc = np.zeros((nf, nv))
        A = np.zeros((6 + 6 * nfeet, n))
        b = np.zeros(6 + 6 * nfeet)
        nfr = fixed[0].shape[0]
        unload_rows, cop_rows = 12 + nfr + 2 * nfeet, 12 + nfr + 3 * nfeet  # 1 and 4 rows per held foot
        C = np.zeros((12 + nfr + 7 * nfeet, n))
        lower = np.full(C.shape[0], -np.inf)
        upper = np.zeros(C.shape[0])
        C[12:12 + nfr, nv:] = fixed[0]
        lower[12:12 + nfr] = fixed[1]
        upper[12:12 + nfr] = fixed[2]
        lim = self.mu * self.k_pivot
        k = 0
        for f in range(2):
            if not act[f]:
                continue
            p, rot = poses[f]
            jl, ja = jac[f][:3], jac[f][3:]
            r = self.corners @ rot.T  # (4, 3) corner offsets from the sole frame, world
            cross = np.stack([r[:, 1, None] * ja[2] - r[:, 2, None] * ja[1],  # r x (columns of J_ang)
                              r[:, 2, None] * ja[0] - r[:, 0, None] * ja[2],
                              r[:, 0, None] * ja[1] - r[:, 1, None] * ja[0]], axis=1)
            jc[12 * k:12 * k + 12] = (jl[None] - cross).reshape(12, nv)
            d = (self.corners - self.centre) @ rot.T  # lever about the sole centre: τ_z = d_x f_y − d_y f_x
            if st.wrench_weight > 0 and self.planned[s, f]:
                # track the planned wrench of this foot, about its sole centre: G f = [Σ f_i, Σ d_i × f_i]
                gmat = np.zeros((6, 12))
                for i in range(4):
                    gmat[:3, 3 * i:3 * i + 3] = np.eye(3)
                    gmat[3:, 3 * i:3 * i + 3] = _skew(d[i])
                w_plan = self.ref.contact_wrench[s, f]
                c = p + rot @ self.centre
                target = np.concatenate([w_plan[:3], w_plan[3:] - np.cross(c, w_plan[:3])])
                cols_w = slice(nv + 12 * k, nv + 12 * k + 12)
                H[cols_w, cols_w] += st.wrench_weight * gmat.T @ gmat
                g[cols_w] -= st.wrench_weight * gmat.T @ target
            yaw = np.zeros(12)
            yaw[0::3], yaw[1::3] = -d[:, 1], d[:, 0]
            fz = np.zeros(12)
            fz[2::3] = lim
            row = 12 + nfr + 2 * k
            cols = slice(nv + 12 * k, nv + 12 * k + 12)
            C[row, cols] = yaw - fz
            C[row + 1, cols] = -yaw - fz
            # unloading before a planned lift-off: the foot's normal force at most the plan's + a margin
            unload = np.zeros(12)
            unload[2::3] = 1.0
            C[unload_rows + k, cols] = unload
            left = (self.next_liftoff[s, f] - s) * self.dt
            upper[unload_rows + k] = (float(self.ref.contact_wrench[s, f, 2]) + st.unload_margin * self.weight
                                      if left < st.unload_lead else np.inf)
            # the CoP inside its bounds: sum_i f_z,i (x_i - x_lo) >= 0, sum_i f_z,i (x_hi - x_i) >= 0, same in y
            lo_x, hi_x, lo_y, hi_y = self._cop_box(s, f, p, rot)
            cx, cy = self.corners[:, 0], self.corners[:, 1]
            row = cop_rows + 4 * k
            for j, coef in enumerate((cx - lo_x, hi_x - cx, cy - lo_y, hi_y - cy)):
                C[row + j, nv + 12 * k + 2:nv + 12 * k + 12:3] = coef
                lower[row + j], upper[row + j] = 0.0, np.inf
            A[6 + 6 * k:12 + 6 * k, :nv] = jac[f]
            b[6 + 6 * k:12 + 6 * k] = -drift[f] - st.contact_damping * vel[f]
            if st.contact_stiffness > 0:  # back to flat on the floor, where it touched down
                hold = self.hold[f]
                e_p = np.array([hold[0] - p[0], hold[1] - p[1], -p[2]])
                flat = _rot_z(hold[2])
                b[6 + 6 * k:12 + 6 * k] += st.contact_stiffness * np.concatenate([e_p, _log3(flat @ rot.T)])
            k += 1
        A[:6, :nv] = M[:6]
        A[:6, nv:] = -jc[:, :6].T
        b[:6] = -h[:6]
        # torque limits: τ = M_a v̇ + h_a − J_caᵀ f
        C[:12, :nv] = M[6:]
        C[:12, nv:] = -jc[:, 6:].T
        lower[:12] = -self.tau_max - h[6:]
        upper[:12] = self.tau_max - h[6:]
        prob = QPProblem(H=H, g=g, A=A, b=b, C=C, lower=lower, upper=upper, active=act,
                         rows={"unload": unload_rows, "cop": cop_rows})
        self._jc, self._M, self._h = jc, M, h
        return prob

    def _constant_rows(self, nfeet: int, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Friction-pyramid and unilateral rows on the forces of ``nfeet`` feet (they depend on μ only): per corner,
        the ``friction_faces`` faces of the polygon inscribed in the friction circle, n_j · f_xy ≤ μ cos(π/F) f_z,
        and f_z ≥ 0."""
        key = ("rows", nfeet)
        if key not in self._solvers:
            faces = int(self.settings.friction_faces)
            theta = 2.0 * np.pi * np.arange(faces) / faces
            mu_in = self.mu * np.cos(np.pi / faces)
            nc = 4 * nfeet
            per = faces + 1
            rows = np.zeros((per * nc, 3 * nc))
            lo = np.full(per * nc, -np.inf)
            hi = np.zeros(per * nc)
            for c in range(nc):
                rows[per * c:per * c + faces, 3 * c] = np.round(np.cos(theta), 15)
                rows[per * c:per * c + faces, 3 * c + 1] = np.round(np.sin(theta), 15)
                rows[per * c:per * c + faces, 3 * c + 2] = -mu_in
                rows[per * c + faces, 3 * c + 2] = 1.0
                lo[per * c + faces], hi[per * c + faces] = 0.0, np.inf
            self._solvers[key] = (rows, lo, hi)
        return self._solvers[key]  # type: ignore[no-any-return]

    def solve(self, prob: QPProblem) -> np.ndarray | None:
        """The QP's minimiser, or None if the solver fails."""
        if self.settings.solver == "proxsuite":
            return _solve_proxsuite(self, prob)
        return _solve_daqp(self.qp, prob)

    def torque(self, qpos: np.ndarray, qvel: np.ndarray, s: int, measured: np.ndarray | None) -> np.ndarray:
        q, v = pin_configuration(qpos, qvel)
        active = self.update_contacts(s, measured)
        prob = self.build(q, v, s, active)
        t0 = time.perf_counter()
        x = self.solve(prob)
        if x is None:  # infeasible under the torque limits (e.g. an impact): solve without them, then clip
            self.relaxed += 1
            prob = QPProblem(H=prob.H, g=prob.g, A=prob.A, b=prob.b, C=prob.C[12:], lower=prob.lower[12:],
                             upper=prob.upper[12:], active=prob.active + (False,))
            x = self.solve(prob)
        self.solve_times.append(time.perf_counter() - t0)
        self.last = prob
        if x is None:
            self.failures += 1
            return self._tau_prev
        self.last_x = x
        nv = self.nv
        tau = self._M[6:] @ x[:nv] + self._h[6:] - self._jc[:, 6:].T @ x[nv:]
        tau = np.clip(tau, -self.tau_max, self.tau_max)
        self._tau_prev = tau
        return np.asarray(tau)


def _solve_proxsuite(ctrl: WholeBodyController, prob: QPProblem) -> np.ndarray | None:
    dense = ctrl.qp.proxqp.dense
    n, ne, ni = prob.H.shape[0], prob.A.shape[0], prob.C.shape[0]
    key = prob.active
    qp = ctrl._solvers.get(key)
    if qp is None or qp.model.dim != n:
        qp = dense.QP(n, ne, ni)
        qp.settings.eps_abs = 1e-7
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        qp.settings.initial_guess = ctrl.qp.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.init(prob.H, prob.g, prob.A, prob.b, prob.C, prob.lower, prob.upper)
        ctrl._solvers[key] = qp
    else:
        qp.update(prob.H, prob.g, prob.A, prob.b, prob.C, prob.lower, prob.upper)
    qp.solve()
    if qp.results.info.status != ctrl.qp.proxqp.QPSolverOutput.PROXQP_SOLVED:
        return None
    return np.array(qp.results.x)


def _solve_daqp(daqp: Any, prob: QPProblem) -> np.ndarray | None:
    big = 1e30
    a = np.vstack([prob.A, prob.C])
    upper = np.concatenate([prob.b, np.minimum(prob.upper, big)])
    lower = np.concatenate([prob.b, np.maximum(prob.lower, -big)])
    sense = np.concatenate([np.full(prob.A.shape[0], 5), np.zeros(prob.C.shape[0])]).astype(np.int32)
    x, _, flag, _ = daqp.solve(prob.H, prob.g, a, upper, lower, sense)
    return np.asarray(x) if flag > 0 else None

