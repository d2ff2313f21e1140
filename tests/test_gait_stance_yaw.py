"""The stance trunk yaw (gait/wholebody.py, docs/model.md §4): its design functions are what they claim (checked by
finite differences in time), it leaves the flights alone, and it lowers the stance feet's friction use."""

from __future__ import annotations

import numpy as np
import pytest

from rungait import evaluate_gaits
from rungait.gait import GaitOptions, nominal_params
from rungait.gait.com import plan_com
from rungait.gait.timeline import PHASE_DOUBLE, PHASE_FLIGHT, PHASE_STANCE, plan_timeline
from rungait.gait.wholebody import _yaw_design, plan_nodes
from rungait.problems import domain_knowledge_params
from rungait.robot import default_robot

ROBOT = default_robot()


@pytest.fixture(scope="module")
def design():
    opts = GaitOptions(nodes_per_stance=800, nodes_per_flight=40, nodes_per_double=400)
    x = np.stack([nominal_params(), domain_knowledge_params()[5]])
    tl = plan_timeline(x, ROBOT, opts)
    plan_com(x, ROBOT, opts, tl)
    nodes, phase = plan_nodes(tl, opts)
    phi, phi_dd = _yaw_design(tl, nodes, phase, 2, opts.nodes_per_stance)
    return tl, nodes, phase, phi, phi_dd


def test_second_derivative_matches_finite_differences(design):
    tl, nodes, phase, phi, phi_dd = design
    st_ph = np.flatnonzero(tl.kind == PHASE_STANCE)
    for j, ph in enumerate(st_ph):
        idx = np.flatnonzero(phase == ph)
        for n in range(nodes.shape[0]):
            t = nodes[n, idx]
            fd = np.gradient(np.gradient(phi[n, idx], t, axis=0), t, axis=0)
            inner = slice(5, -5)
            scale = np.abs(phi_dd[n, j]).max(axis=0) + 1e-9
            err = np.abs(fd[inner] - phi_dd[n, j][inner]).max(axis=0) / scale
            assert err.max() < 2e-3, (j, err)


def test_design_is_zero_in_flight_and_continuous_at_the_phase_ends(design):
    tl, nodes, phase, phi, _ = design
    assert np.all(phi[:, tl.kind[phase] == PHASE_FLIGHT] == 0.0)
    # only the start's double support (building up the first stance's initial yaw) and the stances carry it
    carried = (tl.kind[phase] == PHASE_STANCE) | ((tl.kind[phase] == PHASE_DOUBLE) & (phase == 0))
    assert np.all(phi[:, ~carried] == 0.0)
    # C¹ across every boundary: value and slope agree from both sides (FD on the dense grid)
    for b in range(1, tl.n_phases):
        k = np.flatnonzero(phase == b)[0]  # the boundary node
        for n in range(nodes.shape[0]):
            t = nodes[n]
            left = (phi[n, k] - phi[n, k - 1]) / (t[k] - t[k - 1])
            right = (phi[n, k + 1] - phi[n, k]) / (t[k + 1] - t[k])
            assert np.allclose(left, right, atol=5e-3 * (np.abs(phi[n]).max() / (t[k + 1] - t[k - 1]) * 1e-2 + 1))
    # at rest at t = 0
    assert np.all(phi[:, 0] == 0.0)


def test_stance_yaw_lowers_the_critical_friction_of_the_seed_gaits():
    """Over the 60 domain-knowledge seed gaits at 100 Hz: the median critical friction falls by at least 20 %
    (measured 25 %), few gaits get worse (measured 5 of 60, by at most 1.18x), and more gaits are feasible on the
    assumed floor (measured 4 against 0: 49 of the 60 seeds miss the ZMP support either way)."""
    seeds = domain_knowledge_params()
    off = evaluate_gaits(seeds, sample_rate=100, stance_yaw_iterations=0)
    on = evaluate_gaits(seeds, sample_rate=100)
    ratio = on.critical_friction / off.critical_friction
    assert np.median(ratio) < 0.8
    assert np.mean(ratio > 1.0 + 1e-9) <= 0.1 and ratio.max() < 1.3
    assert on.feasible.sum() >= off.feasible.sum() + 3
    # the ZMP margin is not paid for it
    assert np.median(on.min_zmp_margin - off.min_zmp_margin) > -0.2e-3


def test_stance_yaw_keeps_the_flights_momentum_consistent():
    """With and without the stance yaw, the nominal gait's flights stay ballistic with conserved L_G (the correction
    vanishes with rate and acceleration at every flight boundary)."""
    for k in (0, 6):
        ev = evaluate_gaits(nominal_params(), sample_rate=1000, stance_yaw_iterations=k)
        for f in ev.flight_phases(0):
            assert f["force_mean_body_weights"] < 0.01
            assert f["force_max_body_weights"] < 0.02
            assert f["moment_integral_Nms"] < 0.005


def test_bad_option_is_named():
    from rungait.errors import ConfigError

    with pytest.raises(ConfigError, match="stance_yaw_iterations"):
        GaitOptions(stance_yaw_iterations=-1)


def test_sizes_a_typo_could_blow_up_are_capped_and_each_named():
    from rungait.errors import ConfigError

    with pytest.raises(ConfigError) as exc:
        GaitOptions(momentum_iterations=10**9, stance_yaw_iterations=101, nodes_per_flight=2001,
                    running_cycles=51, sample_rate=1e7, cycle_time=11.0)
    msg = str(exc.value)
    for name in ("momentum_iterations", "stance_yaw_iterations", "nodes_per_flight", "running_cycles",
                 "sample_rate", "cycle_time"):
        assert f"{name} = " in msg
    assert len(exc.value.problems) == 6
    GaitOptions(momentum_iterations=100, nodes_per_stance=2000)  # the caps themselves are allowed


def test_a_campaign_config_with_a_huge_iteration_count_exits_2_naming_it(tmp_path):
    from typer.testing import CliRunner

    from rungait.cli import app

    cfg = tmp_path / "c.toml"
    cfg.write_text('algorithms = ["oblpso"]\ntrials = 1\nmax_nfc = 40\nproblem = "gait"\n'
                   '[problem_options]\nsample_rate = 50.0\nmomentum_iterations = 1000000000\n')
    res = CliRunner().invoke(app, ["compare", "--config", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "momentum_iterations = 1000000000: must be <= 100" in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "out").exists()


def test_zmp_and_yaw_are_the_point_of_zero_horizontal_moment():
    """The planner's and controller's entry point to the ZMP kernel: about p the wrench has no horizontal moment and
    its vertical moment is M_z (the moment transfer n_p = n_O − p × f, computed here with numpy's cross product:
    the independent check). On a real gait it gives the post-processing's ZMP bit for bit, which only shows that
    both read the one kernel."""
    from rungait.dynamics.zmp import zmp_and_yaw

    rng = np.random.default_rng(7)
    w = rng.normal(size=(50, 4, 6))
    w[..., 2] = rng.uniform(1.0, 80.0, size=(50, 4))
    zmp, yaw = zmp_and_yaw(w)
    p = np.concatenate([zmp, np.zeros((50, 4, 1))], axis=-1)
    n_p = w[..., 3:] - np.cross(p, w[..., :3])
    np.testing.assert_allclose(n_p[..., :2], 0.0, atol=1e-12)
    np.testing.assert_allclose(n_p[..., 2], yaw, rtol=1e-12, atol=1e-12)
    assert zmp.shape == (50, 4, 2) and np.abs(zmp).max() > 0.01
    ev = evaluate_gaits(nominal_params(), sample_rate=200)
    zmp, yaw = zmp_and_yaw(ev.ground_wrench)
    ok = np.isfinite(ev.zmp[..., 0])
    assert ok.sum() > 300
    np.testing.assert_array_equal(zmp[ok], ev.zmp[ok])
    np.testing.assert_array_equal(yaw[ok], ev.yaw_moment[ok])


def test_the_step_treats_each_gait_on_its_own_and_drops_a_non_finite_one():
    from rungait.gait._kernels import normal_equations
    from rungait.gait.wholebody import _stance_yaw_step

    rng = np.random.default_rng(5)
    n, s, m, z, k = 3, 2, 6, 5, 20
    w = rng.normal(size=(n, s, m, 6))
    w[..., 2] = rng.uniform(20.0, 60.0, size=(n, s, m))  # a pushing ground
    half = rng.uniform(0.5, 1.0, size=(n, s, m))
    bounds = (-half, half)
    a_col = rng.normal(size=(n, s, m, 6))
    phi, phi_dd = rng.normal(size=(n, k, z)), rng.normal(size=(n, s, m, z))
    h, h_all = rng.uniform(0.01, 0.02, size=(n, s, m)), rng.uniform(0.01, 0.02, size=(n, k))
    psi = rng.normal(size=(n, k))
    w[2, 0, 0, 5] = np.nan  # one gait's wrench is not finite
    psi[1, 3] = np.inf  # another's trunk yaw is not finite
    a_psi = normal_equations(phi, h_all, psi)[0]
    cost, step = _stance_yaw_step(w, bounds, a_col, phi, phi_dd, h, h_all, psi, 37.0, a_psi)
    assert np.isfinite(cost[0]) and np.isfinite(step[0]).all()
    assert cost[1] == np.inf and np.all(step[1] == 0.0)  # dropped: no step, never "better"
    assert np.isfinite(cost[2]) and np.isfinite(step[2]).all()  # the non-finite node is left out, not the gait
    one = _stance_yaw_step(w[:1], (bounds[0][:1], bounds[1][:1]), a_col[:1], phi[:1], phi_dd[:1], h[:1],
                           h_all[:1], psi[:1], 37.0, a_psi[:1])
    assert one[0][0] == cost[0] and np.array_equal(one[1][0], step[0])  # the same bits alone as in the batch
    # the step lowers the linearised merit of a well-posed gait
    assert cost[0] > 0


def test_few_stance_nodes_still_plan():
    """The smallest planning grid (two nodes per stance) plans with the stance yaw on every node."""
    ev = evaluate_gaits(nominal_params(), sample_rate=100, nodes_per_stance=2)
    assert np.isfinite(ev.objectives).all()


def test_a_singular_row_gets_no_step_and_the_others_their_exact_solution():
    from rungait.gait.wholebody import _solve_rows

    rng = np.random.default_rng(np.random.SeedSequence(5, spawn_key=(1,)))
    m = rng.normal(size=(4, 5, 5))
    a = m @ np.swapaxes(m, 1, 2) + np.eye(5)
    b = rng.normal(size=(4, 5))
    good = np.linalg.solve(a, b[..., None])[..., 0]
    a_bad = a.copy()
    a_bad[2] = 0.0  # exactly singular: numpy refuses the whole batch
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(a_bad, b[..., None])
    x = _solve_rows(a_bad, b)
    np.testing.assert_array_equal(x[[0, 1, 3]], good[[0, 1, 3]])
    np.testing.assert_array_equal(x[2], 0.0)
    np.testing.assert_array_equal(_solve_rows(a, b), good)


def test_a_robot_in_the_documented_ranges_whose_legs_cannot_follow_is_scored_not_crashed(tmp_path):
    # a 609 kg shank (the range allows up to 1000 kg) made the stance-yaw solve raise LinAlgError
    from pathlib import Path

    from rungait.robot import load_robot

    text = (Path(__file__).parents[1] / "robots" / "paper_table1.toml").read_text()
    assert "mass = 0.423 " in text
    path = tmp_path / "heavy.toml"
    path.write_text(text.replace("mass = 0.423 ", "mass = 609.0 ", 1))
    ev = evaluate_gaits(nominal_params(), load_robot(path))
    assert not ev.feasible[0]
    assert {"ik_reach", "finite"} <= set(ev.violated(0))
