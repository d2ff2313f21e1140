"""The whole-body controller (``--controller wbc``): its QP's constraints on real states, standing with a push,
deterministic replays, the missing extra and bad settings."""

import dataclasses
import json
import sys
import types

import numpy as np
import pytest
from typer.testing import CliRunner

from rungait.cli import app
from rungait.errors import ConfigError
from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.pipelines.simulate import write_simulation
from rungait.robot import default_robot
from rungait.sim import SimOptions, reference_from_plan, replay, standing_reference
from rungait.sim.options import Perturbation, WbcSettings

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")
pytest.importorskip("daqp")

from rungait.sim.wbc import WholeBodyController  # noqa: E402

ROBOT = default_robot()
WEIGHT = ROBOT.total_mass * ROBOT.gravity
WBC = SimOptions(controller="wbc")
runner = CliRunner()


@pytest.fixture(scope="module")
def plan():
    return evaluate_gaits(nominal_params(), ROBOT, sample_rate=WBC.sample_rate)


def _head(ref, seconds):
    """The first ``seconds`` of a reference."""
    n = int(round(seconds / (ref.t[1] - ref.t[0]))) + 1
    cut = {f.name: getattr(ref, f.name)[:n] for f in dataclasses.fields(ref)
           if f.name not in ("qpos0", "qvel0")}
    return dataclasses.replace(ref, **cut)


@pytest.fixture(scope="module")
def run(plan):
    """The first 0.9 s of the nominal run under the controller (double support, single support, the first flight)."""
    ref = _head(reference_from_plan(plan), 0.9)
    return ref, replay(ref, ROBOT, WBC)


def test_qp_solution_is_inside_the_friction_cone_and_the_torque_limits(run):
    ref, rec = run
    assert not rec.fell and rec.qp_failures == 0
    ctl = WholeBodyController(ROBOT, ref, WBC)
    checked = 0
    for s in (50, 300, 420, 600):  # double support, double support, just after the right foot lifts (0.4 s), single
        measured = rec.foot_wrench[s - 1, :, 2] > 0.01 * WEIGHT
        ctl.active = ref.contact[s - 1].copy()
        tau = ctl.torque(rec.qpos[s], rec.qvel[s], s, measured)
        prob, x = ctl.last, ctl.last_x
        assert x is not None and len(prob.active) == 2  # solved with the torque limits in place
        nv = ctl.nv
        f = x[nv:].reshape(-1, 3)
        assert f.shape[0] == 4 * sum(prob.active) >= 4
        assert (f[:, 2] >= -1e-6).all()
        assert (np.hypot(f[:, 0], f[:, 1]) <= ROBOT.mu * f[:, 2] + 1e-6).all()  # inside the friction cone
        assert f[:, 2].sum() > 0.3 * WEIGHT  # the stance carries the robot
        np.testing.assert_allclose(prob.A @ x, prob.b, atol=1e-6)  # equations of motion, feet held
        assert (prob.C @ x <= prob.upper + 1e-6).all() and (prob.C @ x >= prob.lower - 1e-6).all()
        assert np.abs(tau).max() <= WBC.torque_limit + 1e-9
        # the torque the QP implies is what the floating-base dynamics need with these forces
        full = ctl._M @ x[:nv] + ctl._h - ctl._jc.T @ x[nv:]
        np.testing.assert_allclose(full[:6], 0.0, atol=1e-6)
        np.testing.assert_allclose(full[6:], tau, atol=1e-9)
        checked += 1
    assert checked == 4


def test_a_foot_unloads_as_planned_before_its_lift_off(run):
    """In the last ``unload_lead`` before a planned lift-off a held foot's normal force is bounded by the plan's plus
    ``unload_margin`` of the weight (the right foot lifts off at 0.401 s); earlier it is not bounded."""
    ref, rec = run
    st = WBC.wbc
    ctl = WholeBodyController(ROBOT, ref, WBC)
    assert ref.contact[400, 1] and not ref.contact[401, 1]
    for s, bounded in ((300, False), (361, False), (380, True), (395, True)):
        measured = rec.foot_wrench[s - 1, :, 2] > 0.01 * WEIGHT
        ctl.active = ref.contact[s - 1].copy()
        ctl.torque(rec.qpos[s], rec.qvel[s], s, measured)
        prob, x = ctl.last, ctl.last_x
        assert prob.active == (True, True) and x is not None
        fz_right = x[ctl.nv + 12:].reshape(4, 3)[:, 2].sum()
        row = prob.rows["unload"] + 1  # the right foot's unloading row
        np.testing.assert_array_equal(prob.C[row, ctl.nv + 12:][2::3], 1.0)
        if bounded:
            limit = ref.contact_wrench[s, 1, 2] + st.unload_margin * WEIGHT
            assert prob.upper[row] == pytest.approx(limit) and fz_right <= limit + 1e-6
            assert limit < 0.5 * WEIGHT
        else:
            assert prob.upper[row] == np.inf


def test_the_first_step_lands_on_time_with_the_cop_on_the_plan(run):
    """The first 0.9 s (start, double and single support, the first flight and the right foot's touchdown at 0.8 s)
    against the issue's acceptance figures: touchdown within 5 ms, CoP − planned ZMP within 10 mm RMS (measured
    8.9 mm), the stance yaw moment the planned one in size and shape."""
    from rungait.sim.metrics import measure

    ref, rec = run
    s = measure(rec, ref, ROBOT, WBC).summary
    assert len(s["touchdown_errors_ms"]) == 1 and abs(s["touchdown_errors_ms"][0]) <= 5.0
    assert s["cop_error_rms_mm"] <= 10.0
    assert 0.8 <= s["yaw_moment_ratio_rms"] <= 1.25 and s["yaw_moment_correlation"] >= 0.9
    assert abs(s["distance_m"] / s["planned_distance_m"] - 1.0) <= 0.05


def test_the_qp_support_is_the_plants_contact_hull(run):
    """The corner forces sit on the hull of the MuJoCo sole's contact points (the sole inset by half a cell), so
    the QP never asks for a CoP the plant cannot produce; with the box contact it is the whole sole."""
    from rungait.robot.mjcf import sole_contact

    ref, _ = run
    pts = sole_contact(ROBOT, WBC.sole_grid).points
    ctl = WholeBodyController(ROBOT, ref, WBC)
    np.testing.assert_allclose(ctl.corners[:, 0], [pts[:, 0].min()] * 2 + [pts[:, 0].max()] * 2, atol=1e-15)
    np.testing.assert_allclose(ctl.corners[:, 1], [pts[:, 1].min(), pts[:, 1].max()] * 2, atol=1e-15)
    x0, x1, y0, y1 = ROBOT.sole_rectangle
    assert x0 < ctl.corners[:, 0].min() and ctl.corners[:, 0].max() < x1  # strictly inside the sole
    box = WholeBodyController(ROBOT, ref, dataclasses.replace(WBC, sole_grid=None))
    np.testing.assert_allclose(box.corners[:, :2], [[x0, y0], [x0, y1], [x1, y0], [x1, y1]], atol=1e-15)


def _qp_cops(ctl, s, rec, ref):
    """Solve the QP at the recorded state of step ``s`` (a fresh hold); the CoP [m] of each held foot's corner
    forces, in its sole frame, and the bounds its four CoP rows put on it ``(x_lo, x_hi, y_lo, y_hi)``."""
    measured = rec.foot_wrench[s - 1, :, 2] > 0.01 * WEIGHT
    ctl.active = ref.contact[s - 1].copy()
    ctl.torque(rec.qpos[s], rec.qvel[s], s, measured)
    prob, x = ctl.last, ctl.last_x
    assert x is not None and len(prob.active) == 2
    cx, cy = ctl.corners[:, 0], ctl.corners[:, 1]
    out = {}
    for k, f in enumerate(i for i in range(2) if prob.active[i]):
        fz = x[ctl.nv + 12 * k:ctl.nv + 12 * k + 12][2::3]
        rows = prob.C[prob.rows["cop"] + 4 * k:prob.rows["cop"] + 4 * k + 4, ctl.nv + 12 * k + 2:ctl.nv + 12 * k + 12:3]
        # the rows are sum_i f_z,i (x_i - x_lo) >= 0, sum_i f_z,i (x_hi - x_i) >= 0, and the same in y
        np.testing.assert_allclose(rows[0] - cx, rows[0, 0] - cx[0], atol=1e-15)
        bounds = (cx[0] - rows[0, 0], cx[0] + rows[1, 0], cy[0] - rows[2, 0], cy[0] + rows[3, 0])
        np.testing.assert_allclose(rows, [cx - bounds[0], bounds[1] - cx, cy - bounds[2], bounds[3] - cy], atol=1e-15)
        assert (prob.lower[prob.rows["cop"] + 4 * k:][:4] == 0).all()
        out[f] = (np.array([fz @ cx, fz @ cy]) / fz.sum(), bounds)
    return out


def test_the_cop_stays_a_margin_inside_the_support_unless_the_plan_is_closer_to_the_edge(run):
    """The feedback keeps a held foot's CoP ``cop_margin`` (7 mm) inside the contact points' hull; where the plan's
    own CoP of that foot is closer to the edge, the bound is the plan's CoP. States of the nominal run: at
    0.08 s (double support, the plan's CoP behind the ankle, beyond the inset hull) the QP's CoPs press on the
    plan's (one foot on it, the other within 0.5 mm); at 0.24 s (double support), with the recorded state altered to
    a trunk drifting sideways at 0.2 m/s (a synthetic state: the stiff plant alone no longer drifts that far), the
    feedback pushes a foot's CoP sideways onto the 7 mm margin, and without the margin
    past it, towards the hull's edge, where the compliant contact lets the sole rock onto one row."""
    ref, rec = run
    m = WBC.wbc.cop_margin
    assert m == 0.007
    ctl = WholeBodyController(ROBOT, ref, WBC)
    x0, x1, y0, y1 = ctl.box
    for s in (60, 300, 600):
        for f, (cop, (lo_x, hi_x, lo_y, hi_y)) in _qp_cops(WholeBodyController(ROBOT, ref, WBC), s, rec, ref).items():
            assert lo_x - 1e-9 <= cop[0] <= hi_x + 1e-9 and lo_y - 1e-9 <= cop[1] <= hi_y + 1e-9
            w = ref.contact_wrench[s, f]  # the plan's CoP of this foot, in the measured sole frame
            plan = (rec.sole_rot[s, f].T @ (np.array([-w[4] / w[2], w[3] / w[2], 0.0]) - rec.sole_pos[s, f]))[:2]
            want = (max(x0, min(x0 + m, plan[0])), min(x1, max(x1 - m, plan[0])),
                    max(y0, min(y0 + m, plan[1])), min(y1, max(y1 - m, plan[1])))
            np.testing.assert_allclose((lo_x, hi_x, lo_y, hi_y), want, atol=2e-5)  # MuJoCo's sole vs Pinocchio's
    early = _qp_cops(WholeBodyController(ROBOT, ref, WBC), 80, rec, ref)
    gaps = []
    for cop, bounds in early.values():
        assert x0 < bounds[0] < x0 + m - 2e-3  # the plan's CoP is the bound ...
        gaps.append(cop[0] - bounds[0])
    assert min(gaps) == pytest.approx(0.0, abs=1e-6) and max(gaps) < 5e-4  # ... and the QP's CoP presses on it
    # the trunk measured drifting sideways at 0.2 m/s: the feedback wants the CoP far out to one side
    qvel = rec.qvel.copy()
    qvel[240, 1] += 0.2
    pushed = types.SimpleNamespace(qpos=rec.qpos, qvel=qvel, foot_wrench=rec.foot_wrench, sole_pos=rec.sole_pos,
                                   sole_rot=rec.sole_rot)
    lateral = _qp_cops(WholeBodyController(ROBOT, ref, WBC), 240, pushed, ref)
    assert max(abs(c[1]) for c, _ in lateral.values()) == pytest.approx(y1 - m, abs=1e-6)
    free = dataclasses.replace(WBC, wbc=dataclasses.replace(WBC.wbc, cop_margin=0.0))
    edge = _qp_cops(WholeBodyController(ROBOT, ref, free), 240, pushed, ref)
    assert max(abs(c[1]) for c, _ in edge.values()) > y1 - m + 3e-3  # without the margin it goes past it


def test_a_cop_margin_that_leaves_no_support_is_refused(run, tmp_path):
    """``cop_margin`` must be >= 0 and less than half the support's shorter side (the hull is 105 x 56 mm, so
    28 mm): the settings, the controller and the command line refuse it, naming the setting."""
    from rungait.sim.wbc import settings_problems

    ref, _ = run
    assert [p.field for p in WbcSettings(cop_margin=-0.001).problems()] == ["wbc.cop_margin"]
    assert settings_problems(WbcSettings(cop_margin=0.0279), ROBOT, WBC.sole_grid) == []
    bad = settings_problems(WbcSettings(cop_margin=0.0281), ROBOT, WBC.sole_grid)
    assert [p.field for p in bad] == ["wbc.cop_margin"] and "0.028 m" in bad[0].why and "0.105 x 0.056" in bad[0].why
    box = settings_problems(WbcSettings(cop_margin=0.03), ROBOT, None)  # the box contact: the whole 12 x 7 cm sole
    assert box == [] and settings_problems(WbcSettings(cop_margin=0.035), ROBOT, None) != []
    with pytest.raises(ConfigError, match="wbc.cop_margin"):
        WholeBodyController(ROBOT, ref, dataclasses.replace(WBC, wbc=WbcSettings(cop_margin=0.03)))
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", "wbc", "--wbc", "cop_margin=0.03"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "--wbc cop_margin=0.03" in res.output and "half the support's shorter side" in res.output
    assert not any(tmp_path.iterdir())


def test_swing_height_reaches_the_floor_at_the_planned_touchdown(run):
    """The swing sole's height target is the plan's until ``touchdown_lead`` before a planned touchdown, then
    blends into a descent at ``touchdown_speed`` that is at the floor at the planned instant; its rate and
    acceleration are the derivatives of the height (checked by finite differences), and a late foot keeps going
    down to ``late_touchdown_depth``."""
    ref, _ = run
    st = WBC.wbc
    ctl = WholeBodyController(ROBOT, ref, WBC)
    td = 800  # the right foot's first planned touchdown [sample]
    assert not ref.contact[td - 1, 1] and ref.contact[td, 1]
    lead = int(round(st.touchdown_lead / WBC.timestep))
    h = np.array([ctl._swing_height(s, 1) for s in range(td - lead - 20, td)])
    plan_z = ctl.targets.sole_pos[td - lead - 20:td, 1, 2]
    np.testing.assert_allclose(h[:21, 0], plan_z[:21], atol=1e-15)  # untouched before the blend
    dt = WBC.timestep
    np.testing.assert_allclose(np.gradient(h[:, 0], dt)[2:-2], h[2:-2, 1], atol=1e-3)
    np.testing.assert_allclose(np.gradient(h[:, 1], dt)[2:-2], h[2:-2, 2], atol=0.2)
    z, vz, _ = ctl._swing_height(td - 1, 1)
    assert z == pytest.approx(st.touchdown_speed * dt, rel=0.05) and vz == pytest.approx(-st.touchdown_speed, rel=0.05)
    late = [ctl._swing_height(td + k, 1) for k in (0, 10, 100)]
    assert late[0][0] == 0.0 and late[1][0] == pytest.approx(-st.touchdown_speed * 10 * dt)
    assert late[2] == (-st.late_touchdown_depth, 0.0, 0.0)


def test_standing_two_seconds_with_a_push_recovered(plan):
    ref = standing_reference(plan, 2.0)
    still = replay(ref, ROBOT, WBC)
    assert not still.fell and np.ptp(still.qpos[:, 0]) < 1e-3  # unpushed, the trunk settles within 1 mm
    push = Perturbation(push_force=(6.0, 0.0, 0.0), push_time=0.5, push_duration=0.1)  # 0.6 N·s forward
    rec = replay(ref, ROBOT, dataclasses.replace(WBC, perturbation=push))
    assert not rec.fell and rec.t[-1] == pytest.approx(2.0, abs=1e-9)
    x = rec.qpos[:, 0] - still.qpos[:, 0]  # what the push did (the settling of the first contact taken out)
    assert x[600] > 2e-3  # the push moved the trunk …
    assert abs(x[-1]) < 0.2 * x.max() and abs(x[-1]) < 1e-3  # … and the controller brought it back
    assert np.abs(rec.sole_pos[-1] - rec.sole_pos[0]).max() < 2e-3  # the feet stayed put
    total = rec.foot_wrench[-100:].sum(axis=1)
    np.testing.assert_allclose(total[:, 2], WEIGHT, rtol=5e-3)


def test_two_replays_give_identical_npz(plan, tmp_path):
    from rungait.sim.metrics import measure
    from rungait.sim.run import Simulation

    ref = _head(reference_from_plan(plan), 0.4)
    opts = dataclasses.replace(WBC, perturbation=Perturbation(encoder_noise=1e-3, seed=3))
    for i in range(2):
        rec = replay(ref, ROBOT, opts)
        sim = Simulation(plan=plan, reference=ref, record=rec, measurements=measure(rec, ref, ROBOT, opts),
                         options=opts, robot=ROBOT)
        write_simulation(sim, tmp_path / str(i), figures=False)
    a, b = (np.load(tmp_path / str(i) / "sim.npz", allow_pickle=False) for i in range(2))
    doc = json.loads((tmp_path / "0" / "sim.json").read_text())  # the perturbation the plant had
    assert doc["perturbation"]["encoder_noise"] == 1e-3 and doc["perturbation"]["seed"] == 3
    assert doc["perturbation"]["latency"] == 0.0 and doc["perturbation"]["com_offset"] == [0.0, 0.0, 0.0]
    assert len(a.files) > 10
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert np.abs(a["q_error"]).max() > 0


def test_cli_wbc_run_writes_every_metric(tmp_path):
    # early_touchdown 0.06 (default 0.05) and the servo gains (unused by wbc, whose actuators are plain motors)
    # leave this run bit-identical to the default one (measured), so the acceptance below is the defaults'; they
    # show that sim.json records the settings the run used
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", "wbc", "--no-figures",
                              "--wbc", "early_touchdown=0.06", "--kp", "25", "--kv", "0.5"])
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "sim.json").read_text())
    assert doc["controller"] == "wbc"
    assert doc["wbc"] == dataclasses.asdict(WbcSettings(early_touchdown=0.06)) and len(doc["wbc"]) == 24
    assert doc["wbc"]["early_touchdown"] == 0.06 and doc["wbc"]["com_frequency"] == 10.0
    assert doc["wbc"]["solver"] == "daqp"
    assert doc["kp"] == 25.0 and doc["kv"] == 0.5
    assert doc["perturbation"] == {"trunk_mass_scale": 1.0, "com_offset": [0.0, 0.0, 0.0],
                                   "floor_friction_scale": 1.0, "encoder_noise": 0.0, "latency": 0.0,
                                   "push_force": [0.0, 0.0, 0.0], "push_time": 0.0, "push_duration": 0.1, "seed": 0}
    for key in ("fell", "cop_error_rms_mm", "max_abs_foot_yaw_deg", "distance_m", "planned_distance_m",
                "yaw_moment_ratio_rms", "yaw_moment_correlation", "touchdown_error_ms_max"):
        assert key in doc, key
    assert doc["qp_solves"] == round(doc["simulated_s"] / doc["timestep_s"]) + 1 and doc["qp_failures"] == 0
    assert doc["qp_torque_limits_relaxed"] == 0 and doc["qp_solve_time_us_median"] > 0
    # the whole nominal run against the acceptance (measured: 8.9 mm, 1 ms, +0.0 %, 1.02 / 0.97; without
    # the CoP margin 10.3 mm)
    assert not doc["fell"] and doc["planned_distance_m"] > 0.4
    assert doc["cop_error_rms_mm"] <= 10.0 and doc["touchdown_error_ms_max"] <= 5.0
    assert abs(doc["distance_m"] / doc["planned_distance_m"] - 1.0) <= 0.05
    assert 0.8 <= doc["yaw_moment_ratio_rms"] <= 1.25 and doc["yaw_moment_correlation"] >= 0.9


def test_the_nominal_gait_on_its_slippery_floor(plan):
    """The whole nominal run on a floor of 1.1x its planned critical friction (0.5685): the CoP criterion is met
    (measured 9.2 mm) and the 1 deg foot-turn criterion (measured 0.70 deg; the turn is the soft contact's creep
    more than slip, ±0.3 deg from floor to floor; 0.85-0.96 deg on floors 0.003 and 0.006 either side)."""
    from rungait.objectives import critical_friction_coefficient
    from rungait.sim.run import simulate_gait

    mu = 1.1 * float(critical_friction_coefficient(plan))
    assert mu == pytest.approx(0.5685, abs=1e-3)
    s = simulate_gait(nominal_params(), ROBOT, dataclasses.replace(WBC, friction=mu)).summary
    assert not s["fell"] and s["touchdown_error_ms_max"] <= 5.0
    assert s["cop_error_rms_mm"] <= 10.0
    assert s["max_abs_foot_yaw_deg"] <= 1.0
    assert 0.8 <= s["yaw_moment_ratio_rms"] <= 1.25 and s["yaw_moment_correlation"] >= 0.9


@pytest.mark.parametrize("module", ["daqp", "pinocchio"])
def test_without_the_extra_exit_2_with_the_install_command(tmp_path, monkeypatch, module):
    monkeypatch.setitem(sys.modules, module, None)  # makes `import <module>` raise ImportError
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", "wbc"])
    assert res.exit_code == 2
    assert "pip install 'rungait[sim]'" in res.output and "Traceback" not in res.output
    assert not any(tmp_path.iterdir())


def test_bad_controller_settings_exit_2_naming_each(tmp_path):
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", "wbc",
                              "--wbc", "com_frequency=-1", "--wbc", "solver=cplex", "--wbc", "gain=3",
                              "--wbc", "foot_weight=abc"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    for word in ("gain", "foot_weight=abc"):
        assert word in res.output, word
    assert not any(tmp_path.iterdir())
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", "wbc",
                              "--wbc", "com_frequency=-1", "--wbc", "solver=cplex"])
    assert res.exit_code == 2
    assert "--wbc com_frequency=-1" in res.output and "--wbc solver='cplex'" in res.output
    assert "2 problem(s)" in res.output


def test_repeated_or_unused_controller_settings_exit_2(tmp_path):
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", "wbc",
                              "--wbc", "solver=proxsuite", "--wbc", "solver=daqp"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert ("--wbc 'solver=daqp': solver is already set by --wbc 'solver=proxsuite'; give each setting once"
            in res.output)
    assert "1 problem(s)" in res.output
    for ctrl in ("pd", "computed-torque"):  # the setting would be ignored: refuse it
        res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--controller", ctrl,
                                  "--wbc", "com_frequency=12"])
        assert res.exit_code == 2 and "Traceback" not in res.output
        assert (f"--wbc com_frequency=12 with --controller {ctrl}: --wbc settings apply to --controller wbc (or "
                "--compare)") in res.output
        assert "1 problem(s)" in res.output
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--wbc", "com_frequency=12"])  # pd by default
    assert res.exit_code == 2 and "--wbc com_frequency=12 with --controller pd" in res.output
    assert not any(tmp_path.iterdir())


def test_settings_and_perturbations_are_validated():
    with pytest.raises(ConfigError) as exc:
        SimOptions(wbc=WbcSettings(trunk_weight=0.0, early_touchdown=float("nan")),
                   perturbation=Perturbation(trunk_mass_scale=-1, com_offset=(0.0, 1.0), latency=-0.002))
    text = " ".join(exc.value.problems)
    for word in ("wbc.trunk_weight", "wbc.early_touchdown", "perturbation.trunk_mass_scale",
                 "perturbation.com_offset", "perturbation.latency"):
        assert word in text, word


def test_contacts_switch_by_plan_and_by_measured_contact(run):
    """update_contacts: without measurement the plan; a touchdown measured within early_touchdown before the planned
    one is taken (and not released before the plan's lift-off); a late foot keeps its swing task until the floor
    pushes on it; a foot is released at the planned lift-off."""
    ref, _ = run
    plan = WholeBodyController(ROBOT, ref, WBC).planned
    f = next(k for k in range(2) if np.flatnonzero(plan[1:, k] & ~plan[:-1, k]).size)
    td = int(np.flatnonzero(plan[1:, f] & ~plan[:-1, f])[0]) + 1  # the first planned touchdown of foot f
    early = int(round(WBC.wbc.early_touchdown / WBC.timestep))
    lift = int(np.flatnonzero(plan[:-1, f] & ~plan[1:, f])[0]) + 1  # its first planned lift-off (before td)
    assert lift < td - early and early > 2
    down = np.ones(2, bool)

    ctl = WholeBodyController(ROBOT, ref, WBC)
    np.testing.assert_array_equal(ctl.update_contacts(td, None), plan[td])  # no measurement: the plan
    # early touchdown: the floor pushes 0.8 early_touchdown before the planned touchdown, and is believed
    ctl = WholeBodyController(ROBOT, ref, WBC)
    s = td - int(0.8 * early)
    ctl.active[f] = False
    assert not plan[s, f] and ctl.update_contacts(s, down)[f]
    assert ctl.update_contacts(s + 1, np.array([False, False]))[f]  # a bounce does not release it
    # ... but a contact measured earlier than early_touchdown is a scuff, not a touchdown
    ctl = WholeBodyController(ROBOT, ref, WBC)
    ctl.active[f] = False
    assert not ctl.update_contacts(td - early - 2, down)[f]
    # late touchdown: planned down, but the floor does not push yet: the swing task stays until it does
    ctl = WholeBodyController(ROBOT, ref, WBC)
    ctl.active[f] = False
    up = np.zeros(2, bool)
    assert plan[td, f] and not ctl.update_contacts(td, up)[f] and not ctl.update_contacts(td + 3, up)[f]
    assert ctl.update_contacts(td + 4, down)[f]
    # release at the planned lift-off, whatever the floor measures
    ctl = WholeBodyController(ROBOT, ref, WBC)
    ctl.active[f] = True
    assert ctl.update_contacts(lift - 1, down)[f] and not ctl.update_contacts(lift, down)[f]
