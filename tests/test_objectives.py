"""evaluate_gaits: shapes, names, statics, infeasibility reporting and non-finite handling."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rungait.dynamics import forward_kinematics, mask_runs
from rungait.dynamics.zmp import FZ_MIN_FRACTION
from rungait.errors import ConfigError
from rungait.gait import GaitTrajectory, generate_gaits, nominal_params, param_bounds
from rungait.objectives import (
    OBJECTIVE_NAMES,
    OBJECTIVE_PENALTY,
    VIOLATION_PENALTY,
    EvaluationOptions,
    constraint_names,
    evaluate_gaits,
    evaluate_trajectory,
)
from rungait.robot import default_robot

ROBOT = default_robot()
UNREACHABLE = np.array([0.07, 0.07, 0.14, 0.30, 0.03, 0.5])  # longest step, fastest, highest: beyond the legs


@pytest.fixture(scope="module")
def batch():
    lo, hi = param_bounds(ROBOT)
    x = np.vstack([nominal_params(ROBOT), UNREACHABLE, lo + (hi - lo) * np.random.default_rng(1).random((3, 6))])
    return x, evaluate_gaits(x, ROBOT)


def test_shapes_and_names(batch):
    x, ev = batch
    assert OBJECTIVE_NAMES == ("energy_W", "zmp_margin", "yaw_sq") == ev.objective_names
    assert ev.objectives.shape == (5, 3) and ev.feasible.shape == (5,)
    assert ev.constraints.shape == (5, len(ev.constraint_names))
    assert ev.constraint_names == constraint_names() and ev.constraint_names[-2:] == ("flight_residual",
                                                                                      "flight_momentum")
    assert "flight_residual" not in constraint_names(EvaluationOptions(flight_tolerance=None))
    assert constraint_names(EvaluationOptions(momentum_tolerance=None))[-1] == "flight_residual"
    t = ev.trajectory.t.size
    assert ev.zmp.shape == ev.zmp_pointmass.shape == (5, t, 2)
    assert ev.yaw_moment.shape == ev.friction_moment_limit.shape == (5, t)
    assert ev.tau.shape == (5, t, 12) and ev.ground_wrench.shape == (5, t, 6)
    assert np.all(np.isfinite(ev.objectives)) and np.all(np.isfinite(ev.constraints))
    np.testing.assert_array_equal(ev.feasible, np.all(ev.constraints <= 0, axis=1))
    fields = ev.export_fields(0)
    assert fields["zmp"].shape == (t, 2) and fields["ground_wrench"].shape == (t, 6)


def test_single_param_set_and_batch_agree(batch):
    x, ev = batch
    one = evaluate_gaits(x[2], ROBOT)
    assert one.objectives.shape == (1, 3)
    # the same gait alone or in a batch: bit for bit
    np.testing.assert_array_equal(one.objectives[0], ev.objectives[2])
    np.testing.assert_array_equal(one.constraints[0], ev.constraints[2])


def test_a_gaits_evaluation_does_not_depend_on_its_batch():
    """Every gait's objectives and constraints are the same bits whether it is evaluated in a batch of 60, in
    chunks of 15 or alone, unreachable and wild gaits included (until 2026-12-17 the trunk correction took one
    row's node fractions for the whole batch and numpy summed an F-ordered view in a batch-dependent order: 74 of
    100 uniform draws moved, by up to 2e-3 relative)."""
    lo, hi = param_bounds(ROBOT)
    rng = np.random.default_rng(np.random.SeedSequence(20261217, spawn_key=(3,)))
    x = np.vstack([nominal_params(ROBOT), lo + (hi - lo) * rng.random((59, 6))])
    whole = evaluate_gaits(x, ROBOT, sample_rate=100.0)
    parts = [evaluate_gaits(x[i:i + 15], ROBOT, sample_rate=100.0) for i in range(0, 60, 15)]
    np.testing.assert_array_equal(np.concatenate([p.objectives for p in parts]), whole.objectives)
    np.testing.assert_array_equal(np.concatenate([p.constraints for p in parts]), whole.constraints)
    for i in (0, 17, 44):
        one = evaluate_gaits(x[i], ROBOT, sample_rate=100.0)
        np.testing.assert_array_equal(one.objectives[0], whole.objectives[i])
        np.testing.assert_array_equal(one.constraints[0], whole.constraints[i])
    assert (~whole.feasible).sum() >= 40  # mostly infeasible draws: the wild gaits are what amplified rounding


def test_nominal_gait_values_are_physical(batch):
    _, ev = batch
    j_e, j_h, j_v = ev.objectives[0]
    assert j_e > 0.5 and 0 < j_v < 10.0
    assert 0 < j_h < 2 * max(ROBOT.sole_half_sizes)  # the ZMP stays within a sole size of the support centre
    if ev.constraint_dict(0)["ik_reach"] <= 0:
        assert j_e < 50  # a 3.7 kg robot running: watts, not kilowatts (an IK-projected gait can spike)
    traj = ev.trajectory
    contact = traj.contact[0].any(axis=-1)
    loaded = contact & (ev.ground_wrench[0, :, 2] > FZ_MIN_FRACTION * ROBOT.total_mass * ROBOT.gravity)
    assert loaded.sum() > 0.9 * contact.sum()  # the force ramps through the threshold within ~2 ms of each switch
    assert np.all(np.isfinite(ev.zmp[0][loaded])) and np.all(np.isnan(ev.zmp[0][~loaded]))
    assert np.all(np.isnan(ev.yaw_moment[0][~contact]))
    # J_v is ∫ M_z² dt, J_e the trapezoid mean of Σ|τ θ̇|
    np.testing.assert_allclose(j_v, np.nansum(ev.yaw_moment[0] ** 2) * traj.dt, rtol=1e-12)
    p = np.abs(ev.tau[0] * traj.qd[0]).sum(axis=-1)
    np.testing.assert_allclose(j_e, np.trapezoid(p, traj.t) / (traj.t[-1] - traj.t[0]), rtol=1e-12)
    assert ev.max_abs_yaw_moment[0] == pytest.approx(np.nanmax(np.abs(ev.yaw_moment[0])))
    assert ev.flight_residual_integral.shape == (5, 2)


def test_unreachable_gait_is_infeasible_and_named(batch):
    _, ev = batch
    assert not ev.feasible[1]
    assert "ik_reach" in ev.violated(1)
    assert ev.constraint_dict(1)["ik_reach"] > 0
    assert np.all(np.isfinite(ev.objectives[1]))


def standing_trajectory(t=21) -> GaitTrajectory:
    q = np.zeros((1, t, 12))
    for o, (hip, knee) in zip((0, 6), ((-0.3, 0.6), (-0.2, 0.5)), strict=True):
        q[..., o + 2], q[..., o + 3], q[..., o + 4] = hip, knee, -(hip + knee)
    base_rot = np.broadcast_to(np.eye(3), (1, t, 3, 3)).copy()
    base_pos = np.zeros((1, t, 3))
    fk = forward_kinematics(ROBOT, base_pos, base_rot, q)
    base_pos[..., 2] = -fk.sole_pos[..., 0, 2]  # left sole on the floor
    fk = forward_kinematics(ROBOT, base_pos, base_rot, q)
    z3 = np.zeros((1, t, 3))
    z23 = np.zeros((1, t, 2, 3))
    return GaitTrajectory(
        robot=ROBOT, params=nominal_params(ROBOT)[None], t=np.linspace(0, 1, t), base_pos=base_pos,
        base_rot=base_rot, base_quat=np.tile([0.0, 0.0, 0.0, 1.0], (1, t, 1)), base_lin_vel=z3, base_ang_vel=z3,
        base_lin_acc=z3, base_ang_acc=z3, q=q, qd=np.zeros_like(q), qdd=np.zeros_like(q),
        contact=np.ones((1, t, 2), dtype=bool), sole_pos=fk.sole_pos, sole_vel=z23, sole_acc=z23,
        reach_violation=np.zeros((1, t, 2)), knot_times=np.zeros((1, 2)), flight_time=np.zeros(1),
    )


def test_standing_still_costs_no_energy_and_no_yaw():
    traj = standing_trajectory()
    ev = evaluate_trajectory(traj)
    m, g = ROBOT.total_mass, ROBOT.gravity
    assert np.all(ev.ground_wrench[..., 2] == pytest.approx(m * g, rel=1e-15, abs=0))
    com = forward_kinematics(ROBOT, traj.base_pos, traj.base_rot, traj.q).total_com
    np.testing.assert_allclose(ev.zmp, com[..., :2], atol=1e-15)
    np.testing.assert_allclose(ev.yaw_moment, 0.0, atol=1e-15)
    assert ev.objectives[0, 0] == 0.0  # J_e
    assert ev.objectives[0, 2] == pytest.approx(0.0, abs=1e-28)  # J_v
    assert ev.feasible[0], ev.constraint_dict()


def test_non_finite_motion_is_infeasible_never_nan():
    traj = standing_trajectory()
    q = traj.q.copy()
    q[0, 5, 3] = np.nan
    ev = evaluate_trajectory(dataclasses.replace(traj, q=q))
    assert np.all(np.isfinite(ev.objectives)) and np.all(np.isfinite(ev.constraints))
    assert not ev.feasible[0]
    assert ev.constraint_dict()["finite"] == VIOLATION_PENALTY
    assert OBJECTIVE_PENALTY in ev.objectives[0]


def test_options_change_models_and_columns():
    x = nominal_params(ROBOT)
    full = evaluate_gaits(x, ROBOT)
    pm = evaluate_gaits(x, ROBOT, model="pointmass", friction_model="cwc", flight_tolerance=0.1, sample_rate=50.0,
                        momentum_tolerance=0.004)
    assert pm.constraint_names[-2:] == ("flight_residual", "flight_momentum")
    assert pm.trajectory.t.size == 161  # 3.2 s at 50 Hz
    assert pm.objectives[0, 1] != full.objectives[0, 1]
    res = pm.dynamics.flight.relative[0]
    assert pm.constraint_dict()["flight_residual"] == pytest.approx(res - 0.1)
    worst = pm.dynamics.flight.moment_integral_max[0]
    assert pm.constraint_dict()["flight_momentum"] == pytest.approx((worst - 0.004) / 0.004)
    # the largest one-flight integral is the largest of the per-flight sums (independently from the mask here)
    runs = [pm.dynamics.flight.moment[0, a:b].sum() * pm.dynamics.dt for a, b in mask_runs(pm.trajectory.flight[0])]
    assert len(runs) >= 5 and worst == pytest.approx(max(runs), rel=1e-12)
    assert max(f["moment_integral_Nms"] for f in pm.flight_phases(0)) == pytest.approx(worst, rel=1e-12)
    w = evaluate_gaits(x, ROBOT, zmp_weights=(1.0, 0.0))
    r = np.abs(w.zmp[0] - w.dynamics.support.center[0])[:, 0]
    assert w.objectives[0, 1] == pytest.approx(np.nanmean(r))


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [({"frobnicate": 1}, "frobnicate"), ({"friction_model": "coulomb"}, "friction_model"),
     ({"zmp_weights": (0.7, 0.7)}, "zmp_weights"), ({"model": "3d"}, "model")],
)
def test_bad_options_raise_config_error(kwargs, needle):
    with pytest.raises(ConfigError, match=needle):
        evaluate_gaits(nominal_params(ROBOT), ROBOT, **kwargs)


def test_generated_gait_is_deterministic():
    a = evaluate_gaits(nominal_params(ROBOT), ROBOT)
    b = evaluate_trajectory(generate_gaits(nominal_params(ROBOT), ROBOT))
    np.testing.assert_array_equal(a.objectives, b.objectives)


def test_single_sample_trajectory_is_scored():
    traj = standing_trajectory(t=1)
    ev = evaluate_trajectory(traj)
    assert np.all(np.isfinite(ev.objectives)) and ev.feasible[0]


def test_the_objectives_table_names_every_column():
    from rungait.objectives import OBJECTIVE_NAMES, OBJECTIVES
    from rungait.problems import gait_problem

    assert OBJECTIVE_NAMES == ("energy_W", "zmp_margin", "yaw_sq")
    assert [o.axis_label for o in OBJECTIVES] == ["energy J_e [W]", "ZMP offset J_h [m]", "yaw J_v [N²·m²·s]"]
    assert all(o.direction == "min" for o in OBJECTIVES)
    assert gait_problem(sample_rate=25.0).n_obj == len(OBJECTIVES)


def test_checked_zmp_margin_is_what_the_zmp_constraint_uses():
    # the nominal gait at 250 Hz: sampled minimum 6.00 mm, at the contact-edge probes 1.66 mm, between two of them
    # 1.40 mm (the 1 kHz check's estimate), so a 5 mm safety rejects it
    for safety in (0.0, 0.005):
        ev = evaluate_gaits(nominal_params(), sample_rate=250, zmp_safety=safety)
        g = ev.constraints[0, ev.constraint_names.index("zmp_support")]
        y = default_robot().sole_half_sizes[1]
        assert ev.checked_zmp_margin[0] == pytest.approx(safety - g * y, abs=1e-12)
        assert ev.checked_zmp_margin[0] <= ev.min_zmp_margin[0]
    assert 0.0013 < ev.checked_zmp_margin[0] < 0.0015 < 0.005
    # the contact-edge probes set it (the estimate between two of them), and the smallest margin (a probe, 1.66 mm);
    # the regular samples alone give 6.00 mm at the samples and between them: without the probes a 5 mm safety
    # would let it through
    assert ev.checked_zmp_margin[0] == pytest.approx(ev.edge.zmp_between[0], abs=1e-15)
    assert 0.0016 < ev.edge.zmp_margin[0] == ev.min_zmp_margin[0] < 0.0017
    # and it is the 1 kHz check's, bit for bit
    assert ev.checked_zmp_margin[0] == evaluate_gaits(nominal_params(), sample_rate=1000).checked_zmp_margin[0]
    plain = evaluate_gaits(nominal_params(), sample_rate=250, zmp_safety=0.005, edge_probes=False)
    assert 0.005 < plain.checked_zmp_margin[0] <= plain.min_zmp_margin[0] < 0.0065
    assert "zmp_support" not in plain.violated(0)
    assert "zmp_support" in ev.violated(0)


def test_feasible_at_a_safety_matches_an_evaluation_with_it():
    x = np.vstack([nominal_params(), nominal_params()])
    x[1, 3] += 0.03
    strict = evaluate_gaits(x, sample_rate=250, zmp_safety=0.005)
    plain = evaluate_gaits(x, sample_rate=250)
    np.testing.assert_array_equal(strict.feasible_at(0.0), plain.feasible)
    np.testing.assert_array_equal(plain.feasible_at(0.005), strict.feasible)
    assert plain.feasible[0] and not strict.feasible[0]
    with pytest.raises(ValueError, match="zmp_safety"):
        plain.feasible_at(float("nan"))
