import types

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from _pinocchio import pin_state
from rungait.dynamics import inverse_dynamics
from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot

mujoco = pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def model():
    r = default_robot()
    m = mujoco.MjModel.from_xml_string(r.to_mjcf())
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return r, m


def _qpos(traj, k):
    x, y, z, w = traj.base_quat[0, k]
    return np.concatenate([traj.base_pos[0, k], [w, x, y, z], traj.q[0, k]])


@pytest.fixture(scope="module")
def pin_model(model):
    pin = pytest.importorskip("pinocchio")
    r, _ = model
    pm = pin.buildModelFromXML(r.to_urdf(), pin.JointModelFreeFlyer())
    pm.gravity.linear[:] = [0.0, 0.0, -r.gravity]
    return pin, pm, pm.createData()


def _random_motion(robot, n, seed):
    """n random flight states, shaped (1, n, ...) as rungait's dynamics read them: any base pose and base motion,
    joint angles inside the limits (2 % clear of them, so MuJoCo activates no limit constraint)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.joint_limits()
    margin = 0.02 * (hi - lo)
    return types.SimpleNamespace(
        base_pos=rng.normal(size=(1, n, 3)), base_rot=Rotation.random(n, random_state=rng).as_matrix()[None],
        base_lin_vel=rng.normal(size=(1, n, 3)), base_ang_vel=2 * rng.normal(size=(1, n, 3)),
        base_lin_acc=3 * rng.normal(size=(1, n, 3)), base_ang_acc=5 * rng.normal(size=(1, n, 3)),
        q=rng.uniform(lo + margin, hi - margin, size=(1, n, 12)), qd=3 * rng.normal(size=(1, n, 12)),
        qdd=20 * rng.normal(size=(1, n, 12)), contact=np.zeros((1, n, 2), dtype=bool),
    )


def _mj_state(mot, k):
    """MuJoCo (qpos, qvel, qacc) of sample k and Pinocchio's q. MuJoCo's free joint: qpos = [p, quat w x y z],
    qvel = [ṗ world, Rᵀω], qacc = [p̈ world, Rᵀω̇]; Pinocchio's q = [p, quat x y z w] and its v, a angular parts are
    the same body-frame Rᵀω, Rᵀω̇."""
    q, v, a = pin_state(mot, 0, k)
    qpos = np.concatenate([q[:3], q[6:7], q[3:6], q[7:]])
    qvel = np.concatenate([mot.base_lin_vel[0, k], v[3:]])
    qacc = np.concatenate([mot.base_lin_acc[0, k], a[3:]])
    return qpos, qvel, qacc, q


def _world_wrench(pos, rot, qfrc):
    """MuJoCo's free-joint generalized force (world force, body-frame torque about the body origin) as a world
    wrench [f, n] about the world origin."""
    f = qfrc[:3]
    return np.concatenate([f, np.cross(pos, f) + rot @ qfrc[3:6]])


def test_structure_mass_and_com(model):
    r, m = model
    assert [m.joint(i).name for i in range(1, m.njnt)] == list(r.joint_names)
    assert m.body_subtreemass[1] == pytest.approx(r.total_mass, abs=1e-12)
    np.testing.assert_allclose(m.body_mass[1:], r.tree.mass, atol=1e-15)
    np.testing.assert_allclose(m.body_ipos[1:], r.tree.com, atol=1e-15)


def test_sole_sites_and_inverse_dynamics_match(model):
    """MuJoCo, an engine we did not write, reproduces the planned soles and the ground wrench and, in flight,
    the joint torques."""
    r, m = model
    d = mujoco.MjData(m)
    ev = evaluate_gaits(nominal_params())
    tr = ev.trajectory
    flight = np.flatnonzero(tr.flight[0])
    for k in list(range(0, tr.t.shape[0], 40)) + list(flight[::4]):
        d.qpos[:] = _qpos(tr, k)
        rot = tr.base_rot[0, k]
        d.qvel[:] = np.concatenate([tr.base_lin_vel[0, k], rot.T @ tr.base_ang_vel[0, k], tr.qd[0, k]])
        d.qacc[:] = np.concatenate([tr.base_lin_acc[0, k], rot.T @ tr.base_ang_acc[0, k], tr.qdd[0, k]])
        mujoco.mj_inverse(m, d)
        for s, side in enumerate(("l", "r")):
            np.testing.assert_allclose(d.site(f"{side}_sole").xpos, tr.sole_pos[0, k, s], atol=1e-12)
        wrench = _world_wrench(tr.base_pos[0, k], rot, d.qfrc_inverse)
        np.testing.assert_allclose(wrench, ev.ground_wrench[0, k], rtol=1e-8, atol=1e-9)
        if tr.flight[0, k]:
            np.testing.assert_allclose(d.qfrc_inverse[6:], ev.tau[0, k], rtol=1e-8, atol=1e-9)


def test_link_inertias_match_pinocchio(model, pin_model):
    """Every MuJoCo body has the mass, CoM and full rotational inertia (about its CoM, body axes) of the URDF link
    as Pinocchio loads it; the fixed ``*_sole`` link is merged into the foot in both."""
    r, m = model
    pin, pm, _ = pin_model
    assert pm.njoints - 1 == m.nbody - 1 == r.tree.n_bodies
    for b in range(1, m.nbody):
        frame = pm.frames[pm.getFrameId(m.body(b).name, pin.FrameType.BODY)]
        np.testing.assert_array_equal(frame.placement.homogeneous, np.eye(4))  # link frame = joint frame
        inert = pm.inertias[frame.parentJoint]
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, m.body_iquat[b])
        rot = rot.reshape(3, 3)
        full = rot @ np.diag(m.body_inertia[b]) @ rot.T
        assert m.body_mass[b] == pytest.approx(inert.mass, abs=1e-12), m.body(b).name
        np.testing.assert_allclose(m.body_ipos[b], inert.lever, rtol=0, atol=1e-12)
        np.testing.assert_allclose(full, inert.inertia, rtol=0, atol=1e-12)
    shapes = r.body_shapes()
    for side in ("l", "r"):
        foot = r.body_names.index(f"{side}_foot")
        sole = pm.frames[pm.getFrameId(f"{side}_sole", pin.FrameType.BODY)]
        assert pm.names[sole.parentJoint] == f"{side}_ankle_roll"
        merged = shapes[foot]["mass"] + shapes[foot]["pad"]["mass"]
        assert m.body(f"{side}_foot").mass[0] == pytest.approx(merged, abs=1e-15)
    # the foot inertia is not diagonal (pad below the ankle, box CoM ahead of it): body_iquat is exercised
    assert np.max(np.abs(m.body_iquat[r.body_names.index("l_foot") + 1] - [1, 0, 0, 0])) > 1e-3


def test_total_mass_com_and_mass_matrix_match_pinocchio(model, pin_model):
    """Whole-body CoM and the full 18 x 18 joint-space mass matrix at random states. MuJoCo's base velocity is
    [ṗ world, Rᵀω] and Pinocchio's [Rᵀṗ, Rᵀω]: v_mj = T v_pin with T = diag(R, I, I), so M_pin = Tᵀ M_mj T."""
    r, m = model
    pin, pm, pd = pin_model
    assert m.body_subtreemass[1] == pytest.approx(pin.computeTotalMass(pm), abs=1e-12)
    d = mujoco.MjData(m)
    mot = _random_motion(r, 8, seed=11)
    mass = np.zeros((m.nv, m.nv))
    for k in range(8):
        d.qpos[:], _, _, q = _mj_state(mot, k)
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.subtree_com[1], pin.centerOfMass(pm, pd, q), rtol=0, atol=1e-12)
        mujoco.mj_fullM(m, d, mass)
        m_pin = pin.crba(pm, pd, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T  # crba fills the upper triangle
        t = np.eye(m.nv)
        t[:3, :3] = mot.base_rot[0, k]
        np.testing.assert_allclose(mass[:3, :3], r.total_mass * np.eye(3), rtol=0, atol=1e-12)
        np.testing.assert_allclose(mass[6:, 6:], m_pin[6:, 6:], rtol=0, atol=1e-12)
        np.testing.assert_allclose(t.T @ mass @ t, m_pin, rtol=0, atol=1e-12)


def test_inverse_dynamics_matches_rungait_on_random_states(model):
    """Contacts off, MuJoCo's mj_inverse on random states gives rungait's joint torques and, on the free joint,
    the total external wrench rungait's Newton–Euler needs (its ground wrench; with no contact flags rungait
    applies no contact wrench, so its τ is the plain floating-base RNEA torque)."""
    r, m = model
    d = mujoco.MjData(m)
    n = 24
    mot = _random_motion(r, n, seed=2024)
    res = inverse_dynamics(mot, r)
    assert np.all(res.contact_wrench == 0.0)
    for k in range(n):
        d.qpos[:], d.qvel[:], d.qacc[:], _ = _mj_state(mot, k)
        mujoco.mj_inverse(m, d)
        assert d.nefc == 0  # no joint-limit (or contact) constraint force in qfrc_inverse
        np.testing.assert_allclose(d.qfrc_inverse[6:], res.tau[0, k], rtol=0, atol=1e-9)
        wrench = _world_wrench(mot.base_pos[0, k], mot.base_rot[0, k], d.qfrc_inverse)
        np.testing.assert_allclose(wrench, res.ground_wrench[0, k], rtol=0, atol=1e-9)
    # the states are far from static: velocity terms and accelerations carry a large part of the torques
    still = types.SimpleNamespace(**vars(mot))
    still.base_ang_vel, still.qd = np.zeros_like(mot.base_ang_vel), np.zeros_like(mot.qd)
    assert np.max(np.abs(inverse_dynamics(still, r).tau - res.tau)) > 0.1 * np.max(np.abs(res.tau))
    assert np.max(np.abs(res.ground_wrench[..., :3] - [0.0, 0.0, r.total_mass * r.gravity])) > 10.0


def test_base_linear_velocity_does_not_enter_the_inverse_dynamics(model):
    """rungait reads no base linear velocity; MuJoCo, given p̈ directly, must not depend on it either."""
    r, m = model
    d = mujoco.MjData(m)
    mot = _random_motion(r, 3, seed=5)
    for k in range(3):
        d.qpos[:], d.qvel[:], d.qacc[:], _ = _mj_state(mot, k)
        mujoco.mj_inverse(m, d)
        ref = d.qfrc_inverse.copy()
        d.qvel[:3] += [3.0, -2.0, 1.0]
        mujoco.mj_inverse(m, d)
        np.testing.assert_allclose(d.qfrc_inverse, ref, rtol=0, atol=1e-11)


def test_every_contact_carries_the_robot_files_contact_stiffness(tmp_path):
    """The floor and every sole point get solref = (foot.contact_time_constant, 1); MuJoCo then uses exactly it for
    each sole-floor contact (measured on a model standing on its soles); another robot file's value carries over."""
    from rungait.robot import load_robot
    from rungait.robot.model import default_robot_path

    for tc in (0.002, 0.004):
        p = tmp_path / f"r{tc}.toml"
        p.write_text(default_robot_path().read_text().replace("contact_time_constant = 0.002",
                                                               f"contact_time_constant = {tc}", 1))
        robot = load_robot(p)
        assert robot.contact_time_constant == tc
        m = mujoco.MjModel.from_xml_string(robot.to_mjcf(timestep=5e-4))
        colliding = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
        assert len(colliding) == 1 + 2 * 40  # the floor and 8 x 5 points per sole
        np.testing.assert_array_equal(m.geom_solref[colliding], [[tc, 1.0]] * len(colliding))
        d = mujoco.MjData(m)
        tr = evaluate_gaits(nominal_params(), robot, sample_rate=1000).trajectory
        d.qpos[:] = _qpos(tr, 0)
        d.qpos[2] -= 1e-4  # the plan's first sample puts the soles exactly on the floor: press them 0.1 mm in
        mujoco.mj_forward(m, d)
        assert d.ncon == 80
        np.testing.assert_array_equal(d.contact.solref[:d.ncon], [[tc, 1.0]] * d.ncon)
