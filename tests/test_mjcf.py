import numpy as np
import pytest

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
        f = d.qfrc_inverse[:3]
        n_origin = np.cross(tr.base_pos[0, k], f) + rot @ d.qfrc_inverse[3:6]
        wrench = np.concatenate([f, n_origin])
        np.testing.assert_allclose(wrench, ev.ground_wrench[0, k], rtol=1e-8, atol=1e-9)
        if tr.flight[0, k]:
            np.testing.assert_allclose(d.qfrc_inverse[6:], ev.tau[0, k], rtol=1e-8, atol=1e-9)
