"""The planned run obeys Newton: checked with Pinocchio (an outside reference) on 1 kHz plans.

* in flight the CoM is ballistic (no ground force) and the angular momentum about it is constant;
* the CoM is continuous in position and velocity at every touchdown and take-off;
* in stance the force is unilateral and inside the friction cone; the stance foot stays still;
* the parameter redundancy d_xs + d_xe + S_f T_f = D_s is resolved in stance, never in flight;
* each new constraint fails on a gait built to violate it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from _pinocchio import pin_state
from rungait import evaluate_gaits
from rungait.dynamics import mask_runs
from rungait.gait import GaitOptions, generate_gaits, nominal_params, param_bounds
from rungait.gait.com import plan_com
from rungait.gait.timeline import PHASE_FLIGHT, plan_timeline
from rungait.objectives import evaluate_trajectory
from rungait.problems import domain_knowledge_params
from rungait.robot import default_robot

pin = pytest.importorskip("pinocchio")

ROBOT = default_robot()
MG = ROBOT.total_mass * ROBOT.gravity


@pytest.fixture(scope="module")
def model():
    m = pin.buildModelFromXML(ROBOT.to_urdf(), pin.JointModelFreeFlyer())
    m.gravity.linear[:] = [0.0, 0.0, -ROBOT.gravity]
    return m, m.createData()


@pytest.fixture(scope="module")
def plans():
    """The nominal gait, two other seed gaits feasible on a floor of μ = 1 (with the rigid sole few seed gaits
    hold their yaw moment on the assumed μ = 0.6), and two gaits drawn uniformly from the parameter bounds (a seeded
    draw of 400, the first two feasible on μ = 1 at the optimiser's 250 Hz) planned at 1 kHz."""
    seeds = domain_knowledge_params()
    ev = evaluate_gaits(seeds, sample_rate=100, mu=1.0)
    picks = [0] + [int(i) for i in np.flatnonzero(ev.feasible)[1:] if i != 0][::4][:2]
    assert len(picks) == 3
    lo, hi = param_bounds(ROBOT)
    rng = np.random.default_rng(np.random.SeedSequence(20261216, spawn_key=(10,)))
    draw = lo + (hi - lo) * rng.random((400, 6))
    ok = np.flatnonzero(evaluate_gaits(draw, sample_rate=250, mu=1.0).feasible)
    assert ok.size >= 2
    return generate_gaits(np.vstack([seeds[picks], draw[ok[:2]]]), sample_rate=1000)


def _centroidal(model, tr, n):
    """Per sample: ground force f = ḣ_lin − m g [N] and L̇_G [N·m] from Pinocchio (world axes, about the CoM)."""
    m, d = model
    mass = pin.computeTotalMass(m)
    f = np.empty((tr.t.size, 3))
    ldot = np.empty((tr.t.size, 3))
    com = np.empty((tr.t.size, 3))
    for j in range(tr.t.size):
        q, v, a = pin_state(tr, n, j)
        pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a)
        f[j] = d.dhg.linear - mass * m.gravity.linear
        ldot[j] = d.dhg.angular
        com[j] = d.com[0]
    return f, ldot, com


def test_flight_is_ballistic_and_conserves_angular_momentum(model, plans):
    for n in range(plans.n):
        f, ldot, com = _centroidal(model, plans, n)
        # the body's CoM is the planned one (to 2e-5 m at the nodes; between them the base spline of a yawing trunk
        # strays by up to 3.4e-5 m on the nominal gait, 8.9e-5 m on these plans' worst, docs/model.md §4)
        np.testing.assert_allclose(com, plans.com_pos[n], atol=1e-4)
        for a, b in mask_runs(plans.flight[n]):
            force = np.linalg.norm(f[a:b], axis=1) / MG
            assert force.mean() <= 0.01 and force.max() <= 0.02, (n, force.mean(), force.max())
            assert np.linalg.norm(ldot[a:b], axis=1).sum() * plans.dt <= 0.005, n


def test_stance_force_is_unilateral_and_inside_the_friction_cone(model, plans):
    mu = ROBOT.mu
    ev = evaluate_trajectory(plans)
    for n in range(plans.n):
        f, _, _ = _centroidal(model, plans, n)
        on = plans.contact[n].any(axis=-1)
        assert f[on, 2].min() >= -1e-3 * MG
        big = on & (f[:, 2] > 0.05 * MG)
        assert np.all(np.hypot(f[big, 0], f[big, 1]) <= 0.8 * mu * f[big, 2])
        # the friction_cone constraint reads exactly these samples: the same worst ratio as Pinocchio's forces
        worst = (np.hypot(f[big, 0], f[big, 1]) / f[big, 2]).max()
        assert ev.constraint_dict(n)["friction_cone"] == pytest.approx((worst - 0.8 * mu) / mu, abs=1e-6)
        # a run: in every single-support stance the force is near zero at touchdown and take-off and largest in
        # the middle third
        single = plans.contact[n].sum(axis=-1) == 1
        stances = [(a, b) for a, b in mask_runs(single) if b - a > 100]
        assert len(stances) >= 5
        for a, b in stances[1:-1]:  # the running stances (not the start's or the stop's)
            fz = f[a:b, 2] / MG
            assert fz[0] < 0.1 and fz[-1] < 0.1 and fz.max() > 1.3  # f_z rises through 10 % m g within 2 ms
            third = (b - a) // 3
            assert np.argmax(fz) in range(third, 2 * third + 1)


def test_com_is_continuous_at_every_touchdown_and_take_off():
    x = domain_knowledge_params()[:8]
    opts = GaitOptions()
    tl = plan_timeline(x, ROBOT, opts)
    com = plan_com(x, ROBOT, opts, tl)
    eps = 1e-9
    for ph in range(1, tl.n_phases):
        b = tl.bounds[:, ph]
        before = com.evaluate(b[:, None] - eps)
        after = com.evaluate(b[:, None] + eps)
        for k, tol in enumerate((1e-8, 1e-6, 1e-4)):  # position, velocity, acceleration
            assert np.abs(before[k] - after[k]).max() < tol, (ph, k)
    # flights are the exact parabola of their take-off state
    for ph in np.flatnonzero(tl.kind == PHASE_FLIGHT):
        t = np.linspace(tl.bounds[:, ph], tl.bounds[:, ph + 1], 7, axis=1)
        _, v, a = com.evaluate(t)
        np.testing.assert_allclose(a[..., 2], -ROBOT.gravity, atol=1e-9)
        np.testing.assert_allclose(a[..., :2], 0.0, atol=1e-9)
        speed = np.broadcast_to(x[:, 5:6], v[..., 0].shape)  # the horizontal speed S_f
        np.testing.assert_allclose(v[..., 0], speed, atol=1e-9)


def test_the_stance_absorbs_the_parameter_redundancy():
    x = nominal_params()
    x = np.vstack([x, x + [0.01, -0.004, 0.0, 0.0, 0.0, 0.05]])  # the second is inconsistent by 1.9 cm
    opts = GaitOptions()
    tl = plan_timeline(x, ROBOT, opts)
    com = plan_com(x, ROBOT, opts, tl)
    d_s, s_f, t_f = x[:, 2], x[:, 5], tl.flight_time
    np.testing.assert_allclose(com.landing_offset + com.takeoff_offset + s_f * t_f, d_s, atol=1e-15)
    np.testing.assert_allclose(com.step_mismatch, d_s - x[:, 0] - x[:, 1] - s_f * t_f, atol=1e-15)
    assert abs(com.step_mismatch[1]) > 0.01
    # the CoM leaves step k at X_k + d_xe' and lands on step k + 1 at X_{k+1} − d_xs', exactly
    for ph in np.flatnonzero(tl.kind == PHASE_FLIGHT)[1:]:
        k = (ph - 1) // 2
        p_off = com.evaluate(tl.bounds[:, ph:ph + 1])[0][:, 0, 0]
        p_land = com.evaluate(tl.bounds[:, ph + 1:ph + 2])[0][:, 0, 0]
        np.testing.assert_allclose(p_off, k * d_s + com.takeoff_offset, atol=1e-12)
        np.testing.assert_allclose(p_land, (k + 1) * d_s - com.landing_offset, atol=1e-12)
        np.testing.assert_allclose(p_land - p_off, s_f * t_f, atol=1e-12)  # the flight covers S_f T_f


def test_nominal_gait_is_feasible_at_1khz_within_joint_limits():
    """On the assumed floor (μ = 0.6) the nominal gait meets every constraint at 1 kHz, the yaw friction included:
    the stance trunk yaw brings its critical friction from 0.84 (trunk yaw only from the flights) to 0.51."""
    ev = evaluate_gaits(nominal_params(), sample_rate=1000)
    assert ev.feasible[0], ev.violated(0)
    lo, hi = ROBOT.joint_limits()
    q = ev.trajectory.q[0]
    assert np.all((q >= lo) & (q <= hi))
    assert 0.47 < ev.critical_friction[0] < 0.53
    off = evaluate_gaits(nominal_params(), sample_rate=1000, stance_yaw_iterations=0)
    assert off.violated(0) == ["yaw_friction"]
    assert 0.8 < off.critical_friction[0] < 0.9


def test_stance_foot_stays_still_and_flat():
    tr = generate_gaits(nominal_params(), sample_rate=1000)
    c = tr.contact
    assert np.abs(tr.sole_vel[c]).max() < 1e-12 and np.abs(tr.sole_acc[c]).max() < 1e-12
    assert np.abs(tr.sole_pos[..., 2][c]).max() == 0.0


def test_each_new_constraint_fails_on_a_gait_built_to_violate_it():
    x = nominal_params()
    ok = evaluate_gaits(x)  # the nominal gait is feasible on the assumed floor (μ* = 0.513 with the rigid sole)
    names = ok.constraint_names
    assert ok.feasible[0] and ok.violated() == []
    # the friction cone: a floor of μ = 0.1 cannot carry the stance's horizontal force (up to 0.13 f_z) at 0.8 μ
    slick = evaluate_gaits(x, mu=0.1)
    assert slick.constraint_dict()["friction_cone"] > 0 and ok.constraint_dict()["friction_cone"] < 0
    # the unilateral normal force: pull the body down at 2 g during stance (the ground would have to pull)
    tr = ok.trajectory
    acc = tr.base_lin_acc.copy()
    on = tr.contact.any(axis=-1)
    acc[on, 2] -= 2 * ROBOT.gravity
    pulled = evaluate_trajectory(dataclasses.replace(tr, base_lin_acc=acc))
    assert pulled.constraint_dict()["normal_force"] > 0.5 and ok.constraint_dict()["normal_force"] <= 0
    assert names[-2:] == ("flight_residual", "flight_momentum")
    # flight force and angular momentum: without the momentum solve the flight is the first version's, which needs
    # ~0.2 body weights and ~0.19 N·m·s per flight that nothing can supply
    raw = evaluate_gaits(x, momentum_iterations=0, stance_yaw_iterations=0)
    g = raw.constraint_dict()
    assert g["flight_momentum"] > 10 and ok.constraint_dict()["flight_momentum"] < -0.3
    assert raw.dynamics.flight.moment_integral_max[0] > 0.1
    # a long flight (H_f = 23 mm) that the fixed 12 nodes per flight cannot make consistent: ∫‖L̇_G‖ 0.012 N·m·s
    long = evaluate_gaits([0.0277, 0.0631, 0.0415, 0.0908, 0.0233, 0.0807])
    assert long.violated() == ["flight_momentum"]
    assert long.dynamics.flight.moment_integral_max[0] == pytest.approx(0.0117, abs=5e-4)
    # joint limits: the paper's 1.2 s cycle with the nominal parameters needs a deeper crouch than the knee allows
    crouch = evaluate_gaits(x, cycle_time=1.2)
    assert crouch.constraint_dict()["joint_limits"] > 0.1 and ok.constraint_dict()["joint_limits"] < 0
