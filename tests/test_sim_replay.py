"""MuJoCo replay: standing still, determinism, the measured wrenches, the computed-torque controller."""

import dataclasses

import numpy as np
import pytest

from rungait.errors import ConfigError
from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.pipelines.simulate import write_simulation
from rungait.robot import default_robot
from rungait.sim import Controller, SimOptions, build_model, reference_from_plan, replay, standing_reference
from rungait.sim.metrics import _cop_and_yaw, stance_phases, touchdown_errors
from rungait.sim.replay import _ComputedTorque, wrench_about_origin
from rungait.sim.run import simulate_gait

mujoco = pytest.importorskip("mujoco")

ROBOT = default_robot()
WEIGHT = ROBOT.total_mass * ROBOT.gravity


@pytest.fixture(scope="module")
def plan():
    return evaluate_gaits(nominal_params(), ROBOT, sample_rate=SimOptions().sample_rate)


@pytest.mark.parametrize("controller", list(Controller))
def test_standing_robot_stays_up_for_two_seconds(plan, controller):
    opts = SimOptions(controller=controller)
    rec = replay(standing_reference(plan, 2.0), ROBOT, opts)
    assert not rec.fell and rec.t[-1] == pytest.approx(2.0, abs=1e-9)
    assert abs(rec.qpos[-1, 2] - rec.qpos[0, 2]) < 2e-3  # trunk height [m]
    assert np.abs(rec.sole_pos[-1] - rec.sole_pos[0]).max() < 1e-3  # the feet stay put [m]
    # static: the floor carries the weight, and nothing else
    total = rec.foot_wrench[-200:].sum(axis=1)
    np.testing.assert_allclose(total[:, 2], WEIGHT, rtol=2e-3)
    assert np.abs(total[:, :2]).max() < 1e-2 * WEIGHT


def test_two_replays_are_identical(plan, tmp_path):
    sims = [simulate_gait(nominal_params(), ROBOT) for _ in range(2)]
    for i, sim in enumerate(sims):
        write_simulation(sim, tmp_path / str(i), figures=False)
    a, b = (np.load(tmp_path / str(i) / "sim.npz", allow_pickle=False) for i in range(2))
    assert set(a.files) == set(b.files) and len(a.files) > 10
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert sims[0].summary["distance_m"] == sims[1].summary["distance_m"]


def test_replay_input_is_the_plan(plan):
    ref = reference_from_plan(plan)
    tr = plan.trajectory
    assert ref.n_steps == tr.t.shape[0] - 1
    np.testing.assert_array_equal(ref.tau, plan.tau[0])
    w, x, y, z = ref.qpos0[3:7]
    np.testing.assert_array_equal([x, y, z, w], tr.base_quat[0, 0])
    np.testing.assert_array_equal(ref.qpos0[7:], tr.q[0, 0])


def test_plan_sampled_off_the_timestep_is_refused(plan):
    with pytest.raises(ConfigError, match="sample the plan"):
        replay(reference_from_plan(plan), ROBOT, SimOptions(timestep=5e-4))


def test_foot_wrench_from_cfrc_ext_equals_the_contact_forces(plan):
    """The recorded per-foot wrench (from cfrc_ext) is the sum of MuJoCo's own contact forces (one plant step per
    control step, so that row k is the state the wrench was taken at; the substeps' averaging is tested below)."""
    one = SimOptions(physics_substeps=1)
    m = build_model(ROBOT, one)
    d = mujoco.MjData(m)
    rec = replay(reference_from_plan(plan), ROBOT, one)
    k = 500  # single support on the left foot, early in the run (the start stance is 0.4 … 0.69 s)
    d.qpos[:] = rec.qpos[k]
    d.qvel[:] = rec.qvel[k]
    mujoco.mj_forward(m, d)
    mujoco.mj_rnePostConstraint(m, d)
    feet = [m.body(f"{s}_foot").id for s in "lr"]
    expect = np.zeros((2, 6))
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        body = m.geom_bodyid[c.geom2] if m.geom_bodyid[c.geom2] in feet else m.geom_bodyid[c.geom1]
        mujoco.mj_contactForce(m, d, i, f6)
        frame = c.frame.reshape(3, 3)
        sign = 1.0 if m.geom_bodyid[c.geom2] == body else -1.0  # the force acts on geom2
        f = sign * frame.T @ f6[:3]
        n = sign * frame.T @ f6[3:]
        expect[feet.index(body)] += np.concatenate([f, np.cross(c.pos, f) + n])
    got = wrench_about_origin(d.cfrc_ext[feet], d.subtree_com[m.body("trunk").id])
    assert np.abs(expect[:, 2]).sum() > 0.5 * WEIGHT
    np.testing.assert_allclose(got, expect, atol=1e-9)
    # and the record's row k is this state: same kinematics exactly; the same forces once the servo command of row
    # k is applied (up to the constraint solver's warm start)
    np.testing.assert_array_equal(rec.sole_pos[k], d.site_xpos[[m.site("l_sole").id, m.site("r_sole").id]])
    opts = one
    ref = reference_from_plan(plan)
    d.ctrl[:] = ref.tau[k] + opts.kp * ref.q[k] + opts.kv * ref.qd[k]
    mujoco.mj_forward(m, d)
    mujoco.mj_rnePostConstraint(m, d)
    np.testing.assert_allclose(d.actuator_force, rec.tau[k], atol=1e-12)
    again = wrench_about_origin(d.cfrc_ext[feet], d.subtree_com[m.body("trunk").id])
    np.testing.assert_allclose(rec.foot_wrench[k], again, atol=1e-2)
    assert np.abs(rec.foot_wrench[k + 1] - again).max() > 10 * np.abs(rec.foot_wrench[k] - again).max()


def test_cop_and_yaw_of_a_point_force_with_torsion():
    p = np.array([0.3, -0.2, 0.0])
    f = np.array([1.5, -2.0, 30.0])
    torsion = 0.07
    w = np.concatenate([f, np.cross(p, f) + [0.0, 0.0, torsion]])
    cop, mz = _cop_and_yaw(w[None], fz_min=1.0)
    np.testing.assert_allclose(cop[0], p[:2], atol=1e-14)
    assert mz[0] == pytest.approx(torsion, abs=1e-14)
    cop, mz = _cop_and_yaw(np.zeros((1, 6)), fz_min=1.0)
    assert np.isnan(cop).all() and np.isnan(mz).all()


def test_stance_phases_merge_flicker_and_drop_bounces():
    c = np.zeros((100, 2), bool)
    c[0:40, 0] = True
    c[41:60, 0] = True  # off for one sample: the same stance
    c[20:22, 1] = True  # a 2-sample bounce, far from any stance
    c[50:90, 1] = True
    assert stance_phases(c, 0.01, 0.05) == [(0, 0, 60), (1, 50, 90)]
    assert stance_phases(c, 0.01, 0.05, max_gap=0.005) == [(0, 0, 40), (0, 41, 60), (1, 50, 90)]


def test_a_planned_touchdown_that_never_happens_is_counted():
    dt = 0.01
    planned = np.zeros((100, 2), bool)
    planned[0:30, 0] = planned[50:80, 0] = True  # left: touchdown planned at sample 50
    planned[20:45, 1] = planned[70:100, 1] = True  # right: touchdowns planned at 20 and 70
    sim = np.zeros((100, 2), bool)
    sim[0:30, 0] = sim[52:80, 0] = True  # left lands 2 samples late; the right foot never touches down
    errors, missed = touchdown_errors(planned, stance_phases(sim, dt, 0.05), dt, 99)
    # the right foot's two touchdowns are not dropped: each counts as late by the time to the end (sample 99)
    assert errors == pytest.approx([0.02, 0.79, 0.29], abs=1e-12) and missed == 2
    errors, missed = touchdown_errors(planned, stance_phases(planned, dt, 0.05), dt, 99)
    assert errors == [0.0, 0.0, 0.0] and missed == 0
    errors, missed = touchdown_errors(planned, stance_phases(sim, dt, 0.05), dt, 60)  # up to sample 60 only
    assert errors == pytest.approx([0.02, 0.40], abs=1e-12) and missed == 1


def test_computed_torque_reproduces_the_planned_torques_on_the_plan(plan):
    """At a planned state with zero tracking error, inverse dynamics minus the planned contact wrenches is the plan's
    own joint torque (MuJoCo against rungait's Newton-Euler)."""
    opts = SimOptions(controller=Controller.COMPUTED_TORQUE)
    ref = reference_from_plan(plan)
    m = build_model(ROBOT, opts)
    d = mujoco.MjData(m)
    ct = _ComputedTorque(mujoco, m, ROBOT, ref, opts, [m.body(f"{s}_foot").id for s in "lr"])
    tr = plan.trajectory
    for s in (0, 700, 1500, 2333):
        x, y, z, w = tr.base_quat[0, s]
        d.qpos[:] = np.concatenate([tr.base_pos[0, s], [w, x, y, z], tr.q[0, s]])
        d.qvel[:] = np.concatenate([tr.base_lin_vel[0, s], tr.base_rot[0, s].T @ tr.base_ang_vel[0, s], tr.qd[0, s]])
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(ct.torque(d, s), plan.tau[0, s], atol=1e-9)


def test_running_replay_reports_every_field(plan):
    sim = simulate_gait(nominal_params(), ROBOT)
    s = sim.summary
    assert s["timestep_s"] == 1e-3 and s["real_time_factor"] > 0
    # the default plant: 2 substeps of 0.5 ms, the robot file's 2 ms contact (4 plant steps: MuJoCo keeps it)
    assert s["physics_substeps"] == 2 and s["contact_time_constant_s"] == 0.002
    assert s["fell"] == (s["fall_time_s"] is not None)
    assert s["simulated_s"] == pytest.approx(sim.record.t[-1])
    assert len(s["stance_phases"]) >= 4  # start double support and at least one step on each foot
    first = s["stance_phases"][0]
    assert first["start_s"] <= 0.002 and first["max_slip_mm"] < 10.0 and abs(first["yaw_change_deg"]) < 2.0
    assert 0 <= s["unplanned_contacts"] < len(s["stance_phases"])
    assert set(s["tracking_rms_deg"]) == set(ROBOT.joint_names)
    assert 0 <= s["torque_saturated_fraction"] <= 1
    assert s["cop_error_rms_mm"] <= s["cop_error_max_mm"]
    k = sim.record.t.shape[0]
    c = np.asarray(sim.reference.contact[:k], bool)
    assert len(s["touchdown_errors_ms"]) == int((c[1:] & ~c[:-1]).sum()) > 0  # one error per planned touchdown
    assert s["missed_touchdowns"] == 0


def test_floor_friction_reaches_the_model_and_the_plan():
    sim = simulate_gait(nominal_params(), ROBOT, SimOptions(friction=0.2))
    assert sim.mu == 0.2 and sim.robot.mu == 0.2 and sim.summary["mu"] == 0.2
    m = build_model(sim.robot, sim.options)
    assert m.geom("floor").friction[0] == pytest.approx(0.2)
    baseline = evaluate_gaits(nominal_params(), dataclasses.replace(ROBOT), sample_rate=1000.0)
    np.testing.assert_allclose(sim.plan.friction_moment_limit, baseline.friction_moment_limit * 0.2 / ROBOT.mu,
                               rtol=1e-12)


def test_options_report_every_problem():
    with pytest.raises(ConfigError) as exc:
        SimOptions(timestep=0, controller="nope", kp=-1, kv=True, friction=0, sole_grid=(0, 2), fall_height=1.5,
                   fall_tilt=4.0)
    text = str(exc.value)
    for field in ("timestep", "controller", "kp", "kv", "friction", "sole_grid", "fall_height", "fall_tilt"):
        assert f"{field} = " in text
    assert len(exc.value.problems) == 8
    with pytest.raises(ConfigError, match="whole number of steps per second"):
        SimOptions(timestep=7e-4)
    with pytest.raises(ConfigError) as exc:  # each problem also carries its field, so no caller parses the text
        SimOptions(timestep=0, kp=-1)
    assert [(f.field, f.value) for f in exc.value.fields] == [("timestep", 0), ("kp", -1)]
    assert exc.value.problems[1] == "kp = -1: must be a finite number >= 0"
    for tiny_or_huge in (1e-9, 0.02):  # 3.2e9 steps would hang; 20 ms steps do not resolve the contacts
        with pytest.raises(ConfigError, match=r"timestep = .*must lie in \[1e-05, 0.005\] s"):
            SimOptions(timestep=tiny_or_huge)
    assert SimOptions(sole_grid=(np.int64(4), 3)).sole_grid == (4, 3)


def test_sole_grid_is_capped():
    """At most 50 contact points along a side and 400 per sole: a 1000 x 1000 grid once grew to 4.5 GB."""
    for bad, count in (((1000, 1000), 1000000), ((51, 1), 51), ((21, 20), 420)):
        with pytest.raises(ConfigError) as exc:
            SimOptions(sole_grid=bad)
        assert [(f.field, f.value) for f in exc.value.fields] == [("sole_grid", bad)]
        assert exc.value.problems[0] == (f"sole_grid = {bad!r}: at most 50 points along a side and 400 per sole "
                                         f"(this is {count}); use e.g. (8, 5), the default, or (12, 7)")
    assert SimOptions(sole_grid=(20, 20)).sole_grid == (20, 20)  # the largest square accepted
    assert SimOptions(sole_grid=(50, 8)).sole_grid == (50, 8)


def test_physics_substeps_are_validated():
    for bad in (0, 17, 1.5, True, "2"):
        with pytest.raises(ConfigError, match=r"physics_substeps = .*whole number in \[1, 16\]"):
            SimOptions(physics_substeps=bad)
    with pytest.raises(ConfigError, match=r"physics_substeps = 2: timestep / physics_substeps = 5e-06 s"):
        SimOptions(timestep=1e-5, physics_substeps=2)
    assert SimOptions(physics_substeps=np.int64(4)).physics_substeps == 4
    assert build_model(ROBOT, SimOptions(physics_substeps=4)).opt.timestep == pytest.approx(2.5e-4, rel=1e-15)
    assert build_model(ROBOT, SimOptions()).opt.timestep == pytest.approx(5e-4, rel=1e-15)  # the default: 2


@pytest.mark.parametrize("sub", [1, 3])
def test_substeps_hold_the_command_and_average_the_contact_wrench(plan, sub):
    """The replay with physics substeps against a plain MuJoCo loop written here: the same states bit for bit, and
    the recorded foot wrench is the mean over the control period of each substep's wrench about the origin."""
    opts = SimOptions(physics_substeps=sub)
    ref = reference_from_plan(plan)
    rec = replay(ref, ROBOT, opts)
    m = build_model(ROBOT, opts)
    d = mujoco.MjData(m)
    d.qpos[:] = ref.qpos0
    d.qvel[:] = ref.qvel0
    feet = [m.body(f"{s}_foot").id for s in "lr"]
    trunk = m.body("trunk").id
    ctrl = ref.tau + (opts.kp * ref.q + opts.kv * ref.qd)  # as the replay adds them
    k_end = 700  # the start's double support, its first stance (0.4 … 0.69 s) and the first flight
    got = np.zeros((k_end, 2, 6))
    for s in range(k_end):
        for j in range(sub):
            mujoco.mj_step1(m, d)
            if j == 0:
                d.ctrl[:] = ctrl[s]
                np.testing.assert_array_equal(d.qpos, rec.qpos[s])
            mujoco.mj_step2(m, d)
            mujoco.mj_rnePostConstraint(m, d)
            got[s] += wrench_about_origin(d.cfrc_ext[feet], d.subtree_com[trunk]) / sub
    np.testing.assert_allclose(rec.foot_wrench[:k_end], got, rtol=1e-12, atol=1e-12)
    assert got[:, :, 2].max() > 0.5 * WEIGHT and rec.timestep == 1e-3 and rec.t.shape == ref.t.shape


def test_a_plant_step_too_coarse_for_the_sole_contact_is_refused(tmp_path):
    """A contact time constant under 2 plant steps would be silently raised by MuJoCo: the library and the command
    refuse it, naming the setting and the smallest number of substeps that fits."""
    from typer.testing import CliRunner

    from rungait.cli import app
    from rungait.robot import load_robot
    from rungait.robot.model import default_robot_path
    from rungait.sim.options import plant_problems

    p = tmp_path / "soft_step.toml"
    p.write_text(default_robot_path().read_text().replace("contact_time_constant = 0.002",
                                                           "contact_time_constant = 0.0015", 1))
    robot = load_robot(p)
    assert plant_problems(SimOptions(), robot) == []  # 0.5 ms plant: 3 steps
    bad = plant_problems(SimOptions(physics_substeps=1), robot)
    assert [b.field for b in bad] == ["physics_substeps"] and "physics_substeps >= 2" in bad[0].why
    with pytest.raises(ConfigError, match="foot.contact_time_constant = 0.0015 s"):
        build_model(robot, SimOptions(physics_substeps=1))
    assert build_model(robot, SimOptions()).opt.timestep == pytest.approx(5e-4, rel=1e-15)
    res = CliRunner().invoke(app, ["simulate", "--out", str(tmp_path / "o"), "--robot", str(p),
                                   "--physics-substeps", "1", "--no-render", "--no-figures"])
    assert res.exit_code == 2, res.output
    assert "--physics-substeps" in res.output and "physics_substeps >= 2" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "o").exists()
