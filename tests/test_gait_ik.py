import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rungait.gait import leg_fk, leg_ik, leg_ik_rates, leg_jacobian

A = B = 0.14


def _random_q(rng, m):
    return np.column_stack([
        rng.uniform(-0.5, 0.5, m), rng.uniform(-0.4, 0.4, m), rng.uniform(-1.2, 0.5, m),
        rng.uniform(0.1, 2.0, m), rng.uniform(-0.8, 0.8, m), rng.uniform(-0.4, 0.4, m),
    ])


def test_fk_ik_round_trip():
    q = _random_q(np.random.default_rng(1), 2000).reshape(40, 50, 6)
    p, r = leg_fk(q, A, B)
    ik = leg_ik(p, r, A, B)
    np.testing.assert_allclose(ik.q, q, atol=1e-10)
    p2, r2 = leg_fk(ik.q, A, B)
    assert np.abs(p2 - p).max() < 1e-9
    assert np.abs(r2 - r).max() < 1e-9
    assert ik.reach_violation.max() == 0.0


@settings(max_examples=50, deadline=None)
@given(st.floats(0.281, 2.0), st.floats(-1, 1), st.floats(-1, 1))
def test_unreachable_target_is_reported_and_finite(dist, ux, uy):
    d = np.array([ux, uy, -1.0])
    target = d / np.linalg.norm(d) * dist
    ik = leg_ik(target[None], np.eye(3)[None], A, B)
    assert np.all(np.isfinite(ik.q))
    assert ik.reach_violation[0] > dist - (A + B) - 1e-9 >= 0


def test_joint_rates_invert_the_jacobian():
    rng = np.random.default_rng(2)
    q = _random_q(rng, 500)
    v, a = rng.normal(size=(500, 6)), rng.normal(size=(500, 6))
    jac = leg_jacobian(q, A, B)
    h = 1e-6
    jac_dot = (leg_jacobian(q + v * h, A, B) - leg_jacobian(q - v * h, A, B)) / (2 * h)
    twist = np.einsum("mij,mj->mi", jac, v)
    twist_rate = np.einsum("mij,mj->mi", jac, a) + np.einsum("mij,mj->mi", jac_dot, v)
    ankle, foot_rot = leg_fk(q, A, B)
    q2, qd, qdd, _ = leg_ik_rates(ankle, foot_rot, twist, twist_rate, A, B)
    np.testing.assert_allclose(q2, q, atol=1e-10)
    np.testing.assert_allclose(qd, v, atol=1e-9)
    np.testing.assert_allclose(qdd, a, atol=1e-5)  # limited by the central difference of J, not by the kernel


def test_jacobian_matches_fk_derivative():
    rng = np.random.default_rng(3)
    q = _random_q(rng, 200)
    v = rng.normal(size=(200, 6))
    h = 1e-6
    pp, _ = leg_fk(q + v * h, A, B)
    pm, _ = leg_fk(q - v * h, A, B)
    jac = leg_jacobian(q, A, B)
    np.testing.assert_allclose(np.einsum("mij,mj->mi", jac[:, :3], v), (pp - pm) / (2 * h), atol=1e-8)
