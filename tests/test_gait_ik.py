"""The compiled leg IK and its rates against Pinocchio on the exported URDF (fixed base): joint angles back from
Pinocchio's ankle placement, joint rates and accelerations back from its frame velocity and classical
acceleration."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rungait.gait import leg_ik, leg_ik_rates
from rungait.robot import default_robot

pin = pytest.importorskip("pinocchio")

ROBOT = default_robot()
A, B = ROBOT.thigh_length, ROBOT.shank_length


def _random_q(rng, m):
    return np.column_stack([
        rng.uniform(-0.5, 0.5, m), rng.uniform(-0.4, 0.4, m), rng.uniform(-1.2, 0.5, m),
        rng.uniform(0.1, 2.0, m), rng.uniform(-0.8, 0.8, m), rng.uniform(-0.4, 0.4, m),
    ])


def _pinocchio_leg(side: str, q: np.ndarray, v: np.ndarray, a: np.ndarray):
    """Per sample, Pinocchio's (fixed base at the identity): the ankle relative to the hip and the foot rotation
    (base frame), their twist [v; ω] and its rate (classical acceleration), for leg joint angles, rates and
    accelerations (M, 6) of ``side``."""
    model = pin.buildModelFromXML(ROBOT.to_urdf())
    data = model.createData()
    hip, ankle = model.getJointId(f"{side}_hip_yaw"), model.getJointId(f"{side}_ankle_roll")
    first = model.joints[hip].idx_q
    m = q.shape[0]
    out = {"p": np.empty((m, 3)), "r": np.empty((m, 3, 3)), "xi": np.empty((m, 6)), "xid": np.empty((m, 6))}
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for k in range(m):
        qq, vv, aa = (np.zeros(model.nq) for _ in range(3))
        qq[first:first + 6], vv[first:first + 6], aa[first:first + 6] = q[k], v[k], a[k]
        pin.forwardKinematics(model, data, qq, vv, aa)
        out["p"][k] = data.oMi[ankle].translation - data.oMi[hip].translation
        out["r"][k] = data.oMi[ankle].rotation
        out["xi"][k] = pin.getVelocity(model, data, ankle, lwa).vector
        out["xid"][k] = pin.getClassicalAcceleration(model, data, ankle, lwa).vector
    return out


@pytest.mark.parametrize("side", ["l", "r"])
def test_ik_inverts_pinocchio_forward_kinematics(side):
    rng = np.random.default_rng(1 if side == "l" else 4)
    q = _random_q(rng, 400)
    ref = _pinocchio_leg(side, q, np.zeros_like(q), np.zeros_like(q))
    ik = leg_ik(ref["p"].reshape(20, 20, 3), ref["r"].reshape(20, 20, 3, 3), A, B)  # batched (N, T) shapes
    np.testing.assert_allclose(ik.q.reshape(400, 6), q, atol=1e-10)
    assert ik.reach_violation.max() == 0.0
    assert np.abs(ref["p"]).max() > 0.1  # real targets, not the hip itself


@pytest.mark.parametrize("side", ["l", "r"])
def test_joint_rates_match_pinocchio_velocity_and_classical_acceleration(side):
    rng = np.random.default_rng(2)
    q = _random_q(rng, 300)
    v, a = rng.normal(size=(300, 6)), rng.normal(size=(300, 6)) * 5
    ref = _pinocchio_leg(side, q, v, a)
    q2, qd, qdd, viol = leg_ik_rates(ref["p"], ref["r"], ref["xi"], ref["xid"], A, B)
    np.testing.assert_allclose(q2, q, atol=1e-10)
    np.testing.assert_allclose(qd, v, atol=1e-9)
    np.testing.assert_allclose(qdd, a, atol=1e-8)
    assert viol.max() == 0.0
    assert np.abs(ref["xid"]).max() > 1.0  # the test has accelerations to get right


@settings(max_examples=50, deadline=None)
@given(st.floats(0.281, 2.0), st.floats(-1, 1), st.floats(-1, 1))
def test_unreachable_target_is_reported_and_finite(dist, ux, uy):
    d = np.array([ux, uy, -1.0])
    target = d / np.linalg.norm(d) * dist
    ik = leg_ik(target[None], np.eye(3)[None], A, B)
    assert np.all(np.isfinite(ik.q))
    assert ik.reach_violation[0] > dist - (A + B) - 1e-9 >= 0
