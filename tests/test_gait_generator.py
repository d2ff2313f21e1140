import numpy as np
import pytest

import rungait
from _pinocchio import pin_state
from rungait.gait import GaitOptions, generate_gaits, nominal_params, param_bounds
from rungait.robot import default_robot

pin = pytest.importorskip("pinocchio")


@pytest.fixture(scope="module")
def batch():
    lo, hi = param_bounds()
    rng = np.random.default_rng(7)
    x = np.vstack([nominal_params(), lo + (hi - lo) * rng.uniform(0.2, 0.6, (12, 6))])
    tr = generate_gaits(x)
    reachable = tr.reach_violation.max(axis=(1, 2)) == 0
    assert reachable.sum() >= 6
    return generate_gaits(x[reachable][:6])


@pytest.fixture(scope="module")
def pin_model():
    r = default_robot()
    m = pin.buildModelFromXML(r.to_urdf(), pin.JointModelFreeFlyer())
    return m, m.createData(), [m.getFrameId("l_sole"), m.getFrameId("r_sole")]


def test_shapes_and_api(batch):
    n, t = batch.q.shape[:2]
    assert (n, batch.q.shape[2]) == (6, 12)
    assert t == 321 and batch.t[-1] == pytest.approx(3.2, abs=1e-12) and batch.dt == pytest.approx(0.01, abs=1e-12)
    for a in (batch.base_pos, batch.base_lin_vel, batch.base_ang_acc):
        assert a.shape == (6, t, 3)
    assert batch.base_quat.shape == (6, t, 4) and batch.contact.shape == (6, t, 2)
    np.testing.assert_allclose(np.linalg.norm(batch.base_quat, axis=-1), 1.0, atol=1e-15)
    assert rungait.generate_gaits(nominal_params()).q.shape == (1, t, 12)


def test_planned_soles_match_pinocchio_fk(batch, pin_model):
    """Joint angles, rates and accelerations reproduce the planned soles through an independent model."""
    m, d, fids = pin_model
    worst = np.zeros(3)
    for i in range(batch.n):
        for k in range(0, batch.t.shape[0], 7):
            q, v, a = pin_state(batch, i, k)
            pin.forwardKinematics(m, d, q, v, a)
            pin.updateFramePlacements(m, d)
            for s, fid in enumerate(fids):
                p = d.oMf[fid].translation
                vel = pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear
                acc = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear
                worst = np.maximum(worst, [np.abs(p - batch.sole_pos[i, k, s]).max(),
                                           np.abs(vel - batch.sole_vel[i, k, s]).max(),
                                           np.abs(acc - batch.sole_acc[i, k, s]).max()])
                np.testing.assert_allclose(d.oMf[fid].rotation, np.eye(3), atol=1e-12)  # soles stay flat
    assert worst[0] < 1e-12 and worst[1] < 1e-10 and worst[2] < 1e-7, worst


def test_stance_foot_is_flat_and_still(batch):
    c = batch.contact
    assert np.abs(batch.sole_vel[c]).max() < 1e-9
    assert np.abs(batch.sole_acc[c]).max() < 1e-9
    assert np.abs(batch.sole_pos[..., 2][c]).max() == 0.0


def test_flight_phases_exist_and_both_soles_are_airborne(batch):
    flight = batch.flight
    assert flight.any(axis=1).all()
    heights = batch.sole_pos[..., 2]
    assert heights[flight].min() > 0.0
    # five flights of T_f = 2 sqrt(2 H_f / g) each
    t_f = 2 * np.sqrt(2 * batch.params[:, 4] / 9.81)
    np.testing.assert_allclose(batch.flight_time, t_f, rtol=1e-15)
    np.testing.assert_allclose(flight.sum(axis=1) * batch.dt, 5 * t_f, atol=5 * batch.dt)


def test_swing_foot_clears_the_ground(batch):
    swing = ~batch.contact
    z = batch.sole_pos[..., 2]
    assert z[swing].min() > 0.0
    np.testing.assert_allclose(z.max(axis=(1, 2)), GaitOptions().swing_height, rtol=2e-3)


def test_step_length_and_cycle_time(batch):
    for i in range(batch.n):
        d_s = batch.params[i, 2]
        landings = []
        for s in range(2):
            c = batch.contact[i, :, s]
            on = np.flatnonzero(c[1:] & ~c[:-1]) + 1
            landings += [(batch.t[k], s, batch.sole_pos[i, k, s, 0]) for k in on]
        landings.sort()
        xs = np.array([x for _, _, x in landings])
        # every step advances by D_s; the final step closes the feet together
        np.testing.assert_allclose(np.diff(xs), [d_s] * (len(xs) - 2) + [0.0], atol=1e-12)
        times = np.array([t for t, _, _ in landings])
        np.testing.assert_allclose(np.diff(times), 0.4, atol=batch.dt + 1e-12)
        left = times[[s == 0 for _, s, _ in landings]]
        np.testing.assert_allclose(np.diff(left), 0.8, atol=batch.dt + 1e-12)


def test_step_length_exact_at_other_settings():
    x = nominal_params()
    x[2] = 0.07
    tr = generate_gaits(x, cycle_time=1.0, sample_rate=250)
    assert tr.t[-1] == pytest.approx(4.0)  # 8 steps of 0.5 s
    right = tr.sole_pos[0, :, 1, 0]
    np.testing.assert_allclose(np.unique(np.round(right[tr.contact[0, :, 1]], 12)), [0, 0.07, 0.21, 0.35], atol=1e-12)


def test_base_motion_is_c2_and_its_derivatives_are_consistent():
    """Base velocity and acceleration are the derivatives of the base position (central differences agree), and
    the acceleration has no jump: its largest step between neighbouring samples halves when the rate doubles."""
    steps = []
    for rate in (2000.0, 4000.0):
        tr = generate_gaits(nominal_params(), sample_rate=rate)
        dt = tr.dt
        # C² but not C³: at a node the jerk steps, so the central difference of the velocity is off by about
        # dt·Δjerk/4 there; the position's difference is O(dt²)
        for pos, vel, tol in ((tr.base_pos, tr.base_lin_vel, 1e-4), (tr.base_lin_vel, tr.base_lin_acc, 1e-2),
                              (tr.com_pos, tr.com_vel, 1e-4), (tr.com_vel, tr.com_acc, 1e-2)):
            fd = (pos[0, 2:] - pos[0, :-2]) / (2 * dt)
            assert np.abs(fd - vel[0, 1:-1]).max() < tol * max(np.abs(vel).max(), 1.0)
        steps.append(np.abs(np.diff(tr.base_lin_acc[0], axis=0)).max())
    assert steps[1] < 0.6 * steps[0]


def test_joint_derivatives_match_dense_finite_differences():
    """q̇ and q̈ are analytic and continuous: central differences converge to them as dt shrinks.

    A jump in q̈ would leave a finite-difference error that does not shrink with dt; the jerk steps at the
    spline knots (C² but not C³) give an error that halves when dt halves.
    """
    errors = []
    for rate in (2000.0, 4000.0):
        tr = generate_gaits(nominal_params(), sample_rate=rate)
        dt = tr.dt
        fd_v = (tr.q[0, 2:] - tr.q[0, :-2]) / (2 * dt)
        fd_a = (tr.qd[0, 2:] - tr.qd[0, :-2]) / (2 * dt)
        assert np.abs(fd_v - tr.qd[0, 1:-1]).max() < 1e-3 * np.abs(tr.qd).max()
        errors.append(np.abs(fd_a - tr.qdd[0, 1:-1]).max())
    assert errors[1] < 0.6 * errors[0]
    assert errors[1] < 0.01 * np.abs(tr.qdd).max()


def test_nominal_gait_is_reachable_and_within_limits():
    tr = generate_gaits(nominal_params())
    lo, hi = tr.robot.joint_limits()
    assert tr.reach_violation.max() == 0.0
    assert np.all((tr.q >= lo) & (tr.q <= hi))


def test_unreachable_params_do_not_raise():
    x = nominal_params()
    x[2] = 2.0  # a 2 m step
    tr = generate_gaits(x)
    assert np.isfinite(tr.q).all() and tr.reach_violation.max() > 0.5


