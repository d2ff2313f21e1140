"""The batched Newton–Euler kernel against Pinocchio on the exported URDF (random states)."""

from __future__ import annotations

import types

import numpy as np
import pytest

from _pinocchio import pin_state

pin = pytest.importorskip("pinocchio")

from scipy.spatial.transform import Rotation  # noqa: E402

from rungait.dynamics import analyse_motion, forward_kinematics, inverse_dynamics  # noqa: E402
from rungait.robot import default_robot  # noqa: E402

ROBOT = default_robot()
RTOL = 1e-8


@pytest.fixture(scope="module")
def pin_model():
    model = pin.buildModelFromXML(ROBOT.to_urdf(), pin.JointModelFreeFlyer())
    model.gravity.linear[:] = [0.0, 0.0, -ROBOT.gravity]
    return model, model.createData()


def random_motion(n: int, t: int, seed: int, contact: str = "mixed") -> types.SimpleNamespace:
    rng = np.random.default_rng(seed)
    rot = Rotation.random(n * t, random_state=seed).as_matrix().reshape(n, t, 3, 3)
    c = np.zeros((n, t, 2), dtype=bool)
    if contact == "mixed":  # cycle flight / left / right / double over the samples
        k = np.arange(n * t).reshape(n, t) % 4
        c[..., 0] = (k == 1) | (k == 3)
        c[..., 1] = (k == 2) | (k == 3)
    elif contact == "double":
        c[:] = True
    return types.SimpleNamespace(
        base_pos=rng.normal(size=(n, t, 3)), base_rot=rot, base_lin_vel=rng.normal(size=(n, t, 3)),
        base_ang_vel=rng.normal(size=(n, t, 3)), base_lin_acc=rng.normal(size=(n, t, 3)) * 3,
        base_ang_acc=rng.normal(size=(n, t, 3)) * 3, q=rng.uniform(-1.5, 1.5, size=(n, t, 12)),
        qd=rng.normal(size=(n, t, 12)) * 2, qdd=rng.normal(size=(n, t, 12)) * 10, contact=c,
    )


def pin_reference(model, data, mot):
    """Per sample: joint torques with the kernel's contact wrenches mapped through the foot Jacobians, world-origin
    ground wrench, centroidal wrench and CoM."""
    n, t = mot.q.shape[:2]
    res = inverse_dynamics(mot, ROBOT)
    out = {k: np.empty(s) for k, s in [("tau", (n, t, 12)), ("base", (n, t, 6)), ("wrench", (n, t, 6)),
                                        ("centroidal", (n, t, 6)), ("com", (n, t, 3))]}
    feet = [model.getJointId("l_ankle_roll"), model.getJointId("r_ankle_roll")]
    for i in range(n):
        for k in range(t):
            q, v, a = pin_state(mot, i, k)
            tau = pin.rnea(model, data, q, v, a).copy()
            w = pin.XYZQUATToSE3(q[:7]).act(pin.Force(tau[:6]))
            out["wrench"][i, k] = np.concatenate([w.linear, w.angular])
            pin.computeJointJacobians(model, data, q)
            for s in range(2):
                if mot.contact[i, k, s]:
                    jac = pin.getJointJacobian(model, data, feet[s], pin.WORLD)
                    tau = tau - jac.T @ res.contact_wrench[i, k, s]
            out["tau"][i, k] = tau[6:]
            out["base"][i, k] = tau[:6]
            pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
            m = ROBOT.total_mass
            out["centroidal"][i, k, :3] = data.dhg.linear - m * model.gravity.linear
            out["centroidal"][i, k, 3:] = data.dhg.angular
            out["com"][i, k] = data.com[0]
    return res, out


def rel_err(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


@pytest.fixture(scope="module")
def mixed(pin_model):
    mot = random_motion(3, 8, seed=3)
    return mot, *pin_reference(*pin_model, mot)


def test_joint_torques_match_rnea_plus_contact_mapping(mixed):
    mot, res, ref = mixed
    single_or_flight = ~mot.contact.all(axis=-1)
    assert single_or_flight.sum() >= 16
    for i, k in zip(*np.nonzero(single_or_flight), strict=True):
        assert rel_err(res.tau[i, k], ref["tau"][i, k]) < RTOL, (i, k)
    # in contact, the contact wrench balances the base exactly: no residual force on the floating base
    contact = mot.contact.any(axis=-1)
    assert np.max(np.abs(ref["base"][contact])) < 1e-9 * np.max(np.abs(res.ground_wrench))


def test_double_support_torques_use_the_split_wrenches(mixed):
    mot, res, ref = mixed
    ds = mot.contact.all(axis=-1)
    assert ds.any()
    assert rel_err(res.tau[ds], ref["tau"][ds]) < RTOL
    np.testing.assert_allclose(res.contact_wrench.sum(axis=2)[ds], res.ground_wrench[ds], rtol=0, atol=1e-10)


def test_ground_wrench_matches_rnea_base_wrench_and_centroidal(mixed):
    mot, res, ref = mixed
    assert rel_err(res.ground_wrench, ref["wrench"]) < RTOL
    n_g = res.ground_wrench[..., 3:] - np.cross(res.com, res.ground_wrench[..., :3])
    assert rel_err(res.ground_wrench[..., :3], ref["centroidal"][..., :3]) < RTOL
    assert rel_err(n_g, ref["centroidal"][..., 3:]) < RTOL
    assert rel_err(res.com, ref["com"]) < 1e-12


def test_flight_samples_carry_no_contact_wrench(mixed):
    mot, res, _ = mixed
    flight = ~mot.contact.any(axis=-1)
    assert np.all(res.contact_wrench[flight] == 0.0)


def test_flight_residual_is_pinocchios_centroidal_momentum_rate(mixed):
    """In flight the post-processing's residual force m(c̈ − g) and moment L̇_G (vector and norms) are Pinocchio's
    centroidal momentum rate (less gravity); on contact samples they are zero."""
    mot, _, ref = mixed
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    flight = ~mot.contact.any(axis=-1)
    assert flight.sum() >= 6
    cen = ref["centroidal"]
    assert rel_err(dyn.flight.moment_rate[flight], cen[flight][:, 3:]) < RTOL
    assert rel_err(dyn.flight.moment[flight], np.linalg.norm(cen[flight][:, 3:], axis=-1)) < RTOL
    assert rel_err(dyn.flight.force[flight], np.linalg.norm(cen[flight][:, :3], axis=-1)) < RTOL
    assert np.all(dyn.flight.moment_rate[~flight] == 0.0) and np.all(dyn.flight.moment[~flight] == 0.0)


def test_full_zmp_and_yaw_moment_match_pinocchio(pin_model):
    model, data = pin_model
    mot = random_motion(2, 6, seed=5, contact="double")
    # keep f_z positive so the ZMP exists on every sample
    mot.base_lin_acc[..., 2] = np.abs(mot.base_lin_acc[..., 2])
    mot.qdd *= 0.1
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    _, ref = pin_reference(model, data, mot)
    f, n = ref["wrench"][..., :3], ref["wrench"][..., 3:]
    assert np.all(f[..., 2] > 0)
    px, py = -n[..., 1] / f[..., 2], n[..., 0] / f[..., 2]
    mz = n[..., 2] - px * f[..., 1] + py * f[..., 0]
    assert dyn.zmp_valid.all()
    assert rel_err(dyn.zmp, np.stack([px, py], axis=-1)) < RTOL
    assert rel_err(dyn.yaw_moment, mz) < RTOL


def test_sole_frames_match_pinocchio_frames(pin_model):
    model, data = pin_model
    mot = random_motion(2, 4, seed=7)
    fk = forward_kinematics(ROBOT, mot.base_pos, mot.base_rot, mot.q)
    res = inverse_dynamics(mot, ROBOT)
    frames = [model.getFrameId("l_sole"), model.getFrameId("r_sole")]
    for i in range(2):
        for k in range(4):
            q, _, _ = pin_state(mot, i, k)
            pin.framesForwardKinematics(model, data, q)
            for s in range(2):
                o = data.oMf[frames[s]]
                np.testing.assert_allclose(fk.sole_pos[i, k, s], o.translation, atol=1e-12)
                np.testing.assert_allclose(res.sole_pos[i, k, s], o.translation, atol=1e-12)
                np.testing.assert_allclose(fk.sole_rot[i, k, s], o.rotation, atol=1e-12)
            np.testing.assert_allclose(fk.total_com[i, k], pin.centerOfMass(model, data, q), atol=1e-12)


def test_pointmass_zmp_and_eq1_match_the_literal_link_sums(pin_model):
    """Eq. 2 (y-term corrected) and eq. 1 written as sums over link CoMs, with Pinocchio's link accelerations,
    equal the kernel's point-mass wrench route."""
    model, data = pin_model
    mot = random_motion(2, 5, seed=11, contact="double")
    mot.base_lin_acc[..., 2] = np.abs(mot.base_lin_acc[..., 2])
    mot.qdd *= 0.1
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    nb = model.njoints - 1
    com = np.empty((2, 5, nb, 3))
    acc = np.empty((2, 5, nb, 3))
    for i in range(2):
        for k in range(5):
            q, v, a = pin_state(mot, i, k)
            pin.forwardKinematics(model, data, q, v, a)
            for b in range(nb):
                j = b + 1
                c = model.inertias[j].lever
                vj, aj, o = data.v[j], data.a[j], data.oMi[j]
                vc = vj.linear + np.cross(vj.angular, c)
                ac = aj.linear + np.cross(aj.angular, c) + np.cross(vj.angular, vc)
                com[i, k, b] = o.act(c)
                acc[i, k, b] = o.rotation @ ac
    mass = np.array([model.inertias[j].mass for j in range(1, model.njoints)])
    # the paper's eq. 2 (y-term corrected) and eq. 1, literally, over the links
    x, y, z = com[..., 0], com[..., 1], com[..., 2]
    ax, ay, az = acc[..., 0], acc[..., 1], acc[..., 2]
    den = np.sum(mass * (az + ROBOT.gravity), axis=-1)
    assert den.min() > 0
    zmp_lit = np.stack([np.sum(mass * ((az + ROBOT.gravity) * x - ax * z), axis=-1) / den,
                        np.sum(mass * ((az + ROBOT.gravity) * y - ay * z), axis=-1) / den], axis=-1)
    assert rel_err(dyn.zmp_pointmass, zmp_lit) < RTOL
    yaw_lit = np.sum(mass * (ay * (x - zmp_lit[..., None, 0]) - ax * (y - zmp_lit[..., None, 1])), axis=-1)
    assert rel_err(dyn.yaw_moment_pointmass, yaw_lit) < RTOL
    # on random 3D motion the links' rotational inertia matters: the models differ
    assert np.max(np.abs(dyn.yaw_moment - dyn.yaw_moment_pointmass)) > 1e-3


def test_generated_gaits_match_pinocchio(pin_model):
    """Torques, ground wrench, full ZMP and M_z of generated gaits (nominal and a random one) against Pinocchio."""
    from rungait.gait import generate_gaits, nominal_params, param_bounds

    model, data = pin_model
    lo, hi = param_bounds(ROBOT)
    x = np.vstack([nominal_params(ROBOT), lo + (hi - lo) * np.random.default_rng(2).random(6)])
    traj = generate_gaits(x, ROBOT)
    dyn = analyse_motion(traj, ROBOT, traj.dt)
    idx = np.arange(0, traj.t.size, 6)  # every 6th sample keeps the test fast and covers every phase
    sub = types.SimpleNamespace(**{k: getattr(traj, k)[:, idx] for k in (
        "base_pos", "base_rot", "base_lin_vel", "base_ang_vel", "base_lin_acc", "base_ang_acc", "q", "qd", "qdd",
        "contact")})
    res, ref = pin_reference(model, data, sub)
    single_or_flight = ~sub.contact.all(axis=-1)
    assert (~sub.contact.any(axis=-1)).any() and (sub.contact.sum(axis=-1) == 1).any()
    for i, k in zip(*np.nonzero(single_or_flight), strict=True):
        assert rel_err(res.tau[i, k], ref["tau"][i, k]) < RTOL, (i, k)
    assert rel_err(dyn.ground_wrench[:, idx], ref["wrench"]) < RTOL
    f, n = ref["wrench"][..., :3], ref["wrench"][..., 3:]
    ok = dyn.zmp_valid[:, idx]
    assert ok.sum() > 50
    px, py = -n[..., 1] / f[..., 2], n[..., 0] / f[..., 2]
    mz = n[..., 2] - px * f[..., 1] + py * f[..., 0]
    assert rel_err(dyn.zmp[:, idx][ok], np.stack([px, py], axis=-1)[ok]) < RTOL
    assert rel_err(dyn.yaw_moment[:, idx][ok], mz[ok]) < RTOL


@pytest.mark.parametrize("t", [1, 15, 16, 17, 40])
def test_blocks_of_samples_give_each_sample_its_own_result(t):
    """The kernel works on blocks of NE_BLOCK samples: every sample's result is the same, bit for bit, wherever it
    sits in a block (the last block partly filled), as computed alone, on the angle path and the cosine-sine path,
    for flight, left, right and double support and a double-support sample in free fall (f_z = 0: the 50/50 split);
    the blocks hold no state between samples."""
    from rungait.dynamics.newton_euler import NE_BLOCK

    assert NE_BLOCK == 16
    mot = random_motion(1, t, seed=11 + t)
    free = max(t // 3, 1) % t  # free fall in double support: no joint or base rotation, the base falling at g
    for f in ("base_ang_vel", "base_ang_acc", "qd", "qdd"):
        getattr(mot, f)[0, free] = 0.0
    mot.base_lin_acc[0, free] = [0.0, 0.0, -ROBOT.gravity]
    mot.contact[0, free] = True
    fields = ("tau", "ground_wrench", "contact_wrench", "rotational_moment", "com", "com_acc", "sole_pos",
              "sole_rot", "sole_center", "abs_power")
    for cos_sin in (None, (np.cos(mot.q), np.sin(mot.q))):
        res = inverse_dynamics(mot, ROBOT, cos_sin=cos_sin)
        for k in range(t):
            one = types.SimpleNamespace(**{f: v[:, k:k + 1] for f, v in vars(mot).items()})
            alone = inverse_dynamics(one, ROBOT, cos_sin=None if cos_sin is None else
                                     tuple(c[:, k:k + 1] for c in cos_sin))
            for f in fields:
                np.testing.assert_array_equal(getattr(res, f)[:, k:k + 1], getattr(alone, f), err_msg=f"{f} {k}")
        assert np.all(np.isfinite(res.tau)) and (t == 1 or np.abs(res.tau).max() > 1.0)
        assert res.ground_wrench[0, free, 2] == 0.0
        np.testing.assert_array_equal(res.contact_wrench[0, free, 0], res.contact_wrench[0, free, 1])


def test_forward_kinematics_refuses_arrays_of_the_wrong_shape():
    """The kernel indexes every array sample by sample: a q with too few joints, or base arrays of other samples,
    is a ConfigError naming each bad array, before any compiled code reads past an array's end."""
    from rungait.errors import ConfigError

    mot = random_motion(2, 3, seed=5)
    ok = forward_kinematics(ROBOT, mot.base_pos, mot.base_rot, mot.q)
    assert ok.total_com.shape == (2, 3, 3) and np.isfinite(ok.total_com).all()
    with pytest.raises(ConfigError) as err:
        forward_kinematics(ROBOT, mot.base_pos, mot.base_rot, mot.q[..., :11])
    assert "q: shape (2, 3, 11)" in str(err.value) and "12 joints" in str(err.value)
    with pytest.raises(ConfigError) as err:
        forward_kinematics(ROBOT, mot.base_pos[:1], mot.base_rot[:, :2], mot.q)
    msg = str(err.value)
    assert "base_pos: shape (1, 3, 3)" in msg and "base_rot: shape (2, 2, 3, 3)" in msg and "q:" not in msg
    with pytest.raises(ConfigError) as err:
        forward_kinematics(ROBOT, np.zeros(3), np.eye(3), np.float64(0.0))
    assert "q: shape ()" in str(err.value) and "base_pos" not in str(err.value)
    empty = forward_kinematics(ROBOT, np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 12)))
    assert empty.total_com.shape == (0, 3) and empty.rot.shape == (0, 13, 3, 3)
