"""Contact-edge probes: where they are (on the 1 kHz check's grid, from the first defined instant of each masked
gap), the threshold crossing against scipy's root finder, and what they change in the constraints."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from rungait.dynamics.zmp import FZ_MIN_FRACTION
from rungait.gait import GaitOptions, nominal_params, param_bounds
from rungait.gait.edges import EDGE_GUARD, EDGE_SPACING, EDGE_STENCIL, contact_edge_times, force_crossing
from rungait.gait.generator import plan_gaits
from rungait.gait.timeline import PHASE_FLIGHT, PHASE_STANCE
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot

ROBOT = default_robot()
G = ROBOT.gravity

# two uniform draws (seed 11 of 600) that pass every constraint at 250 Hz without the probes and fail zmp_support
# and yaw_friction at 1 kHz: the minimum lies 1-4 ms after a touchdown, just above the 0.1 m g mask
MISSED = np.array([
    [0.018996718653917933, 0.05893388581668288, 0.06675158026558996, 0.25424779427890704, 0.0038931142161882475,
     0.13133116031035208],
    [0.04187298596683926, 0.048194907821410886, 0.06685860201049176, 0.027480765116621, 0.009840482104514454,
     0.1633501831297119],
])


def _params(n: int, seed: int) -> np.ndarray:
    lo, hi = param_bounds(ROBOT)
    rng = np.random.default_rng(seed)
    return np.vstack([nominal_params(ROBOT), MISSED, lo + (hi - lo) * rng.random((n, 6))])


def _fz(plan, t: np.ndarray) -> np.ndarray:
    """The planned normal force over m g at times t (N, M)."""
    return plan.com.evaluate(t)[2][..., 2] / G + 1.0


def test_force_crossing_matches_brentq_on_every_touchdown_and_takeoff():
    plan = plan_gaits(_params(5, 3), ROBOT)
    tl = plan.timeline
    checked = 0
    for ph in np.nonzero(tl.kind == PHASE_STANCE)[0]:
        t0, t1 = tl.bounds[:, ph], tl.bounds[:, ph + 1]
        mid = 0.5 * (t0 + t1)
        for rising, other, (lo, hi) in ((True, ph - 1, (t0, mid)), (False, ph + 1, (mid, t1))):
            if tl.kind[other] != PHASE_FLIGHT:
                continue
            got = force_crossing(plan.com, lo[:, None], hi[:, None], FZ_MIN_FRACTION, G, rising)[:, 0]
            for i in range(plan.params.shape[0]):
                def f(t, i=i):
                    return float(_fz(plan, np.full((plan.params.shape[0], 1), t))[i, 0] - FZ_MIN_FRACTION)
                if f(lo[i]) * f(hi[i]) > 0:
                    continue  # no crossing on this half
                ref = brentq(f, lo[i], hi[i], xtol=1e-13)
                assert got[i] == pytest.approx(ref, abs=1e-9)
                checked += 1
    assert checked >= 40


def test_probes_sit_on_the_1khz_grid_and_start_at_the_first_defined_instant():
    plan = plan_gaits(_params(5, 4), ROBOT)
    tl = plan.timeline
    h = 1.0 / 250.0
    times = contact_edge_times(tl, plan.com, G, (FZ_MIN_FRACTION,), h)
    grid = GaitOptions(sample_rate=1000.0).sample_times()
    assert np.all(np.diff(times, axis=1) >= 0)
    # every probe is one of the 1 kHz check's instants (to rounding)
    near = np.abs(times[..., None] - grid).min(axis=-1)
    assert near.max() < 1e-12
    assert np.isclose(grid[1] - grid[0], EDGE_SPACING)
    # at every touchdown: EDGE_GUARD probes below the planned threshold, then the first instant at or above it,
    # then the rest of the cluster, spanning at least one 250 Hz period from there
    fz = _fz(plan, times)
    n_td = 0
    for ph in np.nonzero(tl.kind == PHASE_STANCE)[0]:
        if tl.kind[ph - 1] != PHASE_FLIGHT:
            continue
        t0, t1 = tl.bounds[:, ph], tl.bounds[:, ph + 1]
        for i in range(times.shape[0]):
            inside = (times[i] >= t0[i]) & (times[i] <= 0.5 * (t0[i] + t1[i]))
            ti, fi = times[i, inside], fz[i, inside]
            above = np.nonzero(fi >= FZ_MIN_FRACTION)[0]
            j = above[0]
            assert j <= EDGE_GUARD + EDGE_STENCIL and np.all(fi[:j] < FZ_MIN_FRACTION)
            # the EDGE_GUARD grid instants before the first defined one are probed too (in flight, if need be), and
            # EDGE_STENCIL more for the estimate between samples, on both sides
            for g in range(1, EDGE_GUARD + EDGE_STENCIL + 1):
                assert np.min(np.abs(times[i] - (ti[j] - g * EDGE_SPACING))) < 1e-9
            assert ti.max() - ti[j] >= h - EDGE_SPACING + EDGE_STENCIL * EDGE_SPACING - 1e-12
            n_td += 1
    assert n_td >= 18
    # each instant once per gait (a row with fewer ends by repeating its last)
    for i in range(times.shape[0]):
        u = np.unique(times[i])
        assert np.array_equal(times[i, :u.size], u) and np.all(times[i, u.size:] == u[-1])


def test_probes_catch_what_250hz_missed_and_change_nothing_at_1khz():
    x = np.vstack([nominal_params(ROBOT), MISSED])
    plain = evaluate_gaits(x, ROBOT, sample_rate=250.0, edge_probes=False)
    probed = evaluate_gaits(x, ROBOT, sample_rate=250.0)
    dense = evaluate_gaits(x, ROBOT, sample_rate=1000.0, edge_probes=False)
    assert plain.feasible[1:].all()  # the regular 250 Hz check passes them ...
    assert not dense.feasible[1:].any()  # ... the 1 kHz check does not ...
    assert not probed.feasible[1:].any()  # ... and neither does 250 Hz with the probes
    for i in (1, 2):
        assert {"zmp_support", "yaw_friction"} <= set(probed.violated(i))
        # the probes' checked margin is the 1 kHz check's near the edge (samples and estimate between them), never
        # above the regular samples' one
        assert probed.checked_zmp_margin[i] <= plain.checked_zmp_margin[i]
        assert abs(probed.checked_zmp_margin[i] - dense.checked_zmp_margin[i]) < 5e-4
    assert probed.feasible[0]  # the nominal gait stays feasible
    # at 1 kHz every probe is a regular sample: the constraints move by rounding only (the rigid sole's pressure
    # solve starts from the previous sample's solution, so a probe's yaw excess can differ in the last bits)
    np.testing.assert_allclose(evaluate_gaits(x, ROBOT, sample_rate=1000.0).constraints, dense.constraints,
                               rtol=1e-13, atol=1e-16)


def test_probed_verdicts_at_250hz_are_never_kinder_than_1khz():
    x = _params(150, 11)
    coarse = evaluate_gaits(x, ROBOT, sample_rate=250.0)
    dense = evaluate_gaits(x[coarse.feasible], ROBOT, sample_rate=1000.0)
    assert coarse.feasible.sum() >= 3
    assert dense.feasible.all()
    assert np.all(coarse.checked_zmp_margin[coarse.feasible] <= dense.min_zmp_margin + 2e-4)


def test_plan_sample_refuses_bad_times_and_matches_generate_gaits():
    x = np.vstack([nominal_params(ROBOT), MISSED[0]])
    plan = plan_gaits(x, ROBOT, sample_rate=250.0)
    for bad in (np.array([0.1, np.nan]), np.zeros((3, 4)), np.zeros((2, 0)), np.zeros((2, 2, 2))):
        with pytest.raises(ValueError, match="finite times"):
            plan.sample(bad)
    from rungait.gait import generate_gaits
    ref = generate_gaits(x, ROBOT, sample_rate=250.0)
    got = plan.sample()
    np.testing.assert_array_equal(got.q, ref.q)
    np.testing.assert_array_equal(got.base_pos, ref.base_pos)
    # per-gait instants give each gait's own samples: gait 1 at gait 0's times is the common-time trajectory
    t2 = np.stack([ref.t[:50], ref.t[:50]])
    np.testing.assert_array_equal(plan.sample(t2).qdd[1], ref.qdd[1, :50])
    with pytest.raises(ValueError, match="probe instants"):
        _ = plan.sample(t2).dt


# a gait whose largest friction ratio at 1 kHz lies at an instant where the planned f_z is still below the cone's
# 0.05 m g and the motion's own f_z above it (0.0492 against 0.0566 m g, 1 ms before a take-off): the guard instants
CONE_EDGE = [0.044239246299755654, 0.03594097045919282, 0.09295500013302253, 0.15176141352675954,
             0.014693391968130763, 0.23743169381001478]


def test_guard_instants_catch_the_cone_where_plan_and_motion_disagree_on_the_threshold():
    dense = evaluate_gaits(CONE_EDGE, ROBOT, sample_rate=1000.0, edge_probes=False)
    plain = evaluate_gaits(CONE_EDGE, ROBOT, sample_rate=250.0, edge_probes=False)
    probed = evaluate_gaits(CONE_EDGE, ROBOT, sample_rate=250.0)
    assert plain.max_friction_ratio[0] < dense.max_friction_ratio[0] - 0.05  # the regular samples miss it
    assert probed.max_friction_ratio[0] == pytest.approx(dense.max_friction_ratio[0], rel=1e-12)
    k = probed.constraint_names.index("friction_cone")
    assert probed.constraints[0, k] == pytest.approx(dense.constraints[0, k], rel=1e-12)


@pytest.mark.parametrize("model", ["full", "pointmass"])
def test_each_probe_quantity_is_folded_into_its_constraint(model):
    from rungait.dynamics.friction import pivot_radius
    x = np.vstack([nominal_params(ROBOT), MISSED, CONE_EDGE])
    plain = evaluate_gaits(x, ROBOT, sample_rate=250.0, edge_probes=False, model=model)
    probed = evaluate_gaits(x, ROBOT, sample_rate=250.0, model=model)
    e = probed.edge
    X, Y = ROBOT.sole_half_sizes
    weight = ROBOT.total_mass * ROBOT.gravity
    mu = ROBOT.mu
    col = {n: probed.constraint_names.index(n) for n in ("zmp_support", "yaw_friction", "normal_force",
                                                          "friction_cone")}
    g0, g1 = plain.constraints, probed.constraints
    np.testing.assert_allclose(g1[:, col["zmp_support"]],
                               np.fmax(np.fmax(g0[:, col["zmp_support"]], -e.zmp_margin / Y), -e.zmp_between / Y),
                               rtol=0, atol=1e-14)
    limit = mu * pivot_radius(X, Y) * weight
    np.testing.assert_allclose(g1[:, col["yaw_friction"]],
                               np.fmax(np.fmax(g0[:, col["yaw_friction"]], e.yaw_excess / limit),
                                       e.yaw_between / limit),
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose(g1[:, col["normal_force"]], np.fmax(g0[:, col["normal_force"]], e.normal_force / weight),
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose(g1[:, col["friction_cone"]],
                               np.fmax(g0[:, col["friction_cone"]], (e.friction_ratio - 0.8 * mu) / mu),
                               rtol=0, atol=1e-14)
    # the probes moved something on these gaits, and the summaries agree with the verdict
    assert np.any(g1[:, col["zmp_support"]] > g0[:, col["zmp_support"]])
    assert np.any(g1[:, col["friction_cone"]] > g0[:, col["friction_cone"]])
    np.testing.assert_array_equal(probed.zmp_inside_support, probed.min_zmp_margin >= 0)
    assert np.all(probed.min_zmp_margin <= plain.min_zmp_margin)
    assert np.all(probed.min_friction_margin <= plain.min_friction_margin)
    np.testing.assert_allclose(probed.critical_friction,
                               np.fmax(plain.critical_friction, np.fmax(mu * e.spin, e.friction_ratio)), rtol=1e-12)


def _numpy_between(f: np.ndarray) -> np.ndarray:
    """The estimate between regular samples written with numpy, as the check was before it was compiled: on each
    interval min(ends) − max(h²|f″| at the ends)/8, the ends' second differences copied from their neighbours."""
    d2 = np.abs(f[:, 2:] - 2.0 * f[:, 1:-1] + f[:, :-2])
    d2 = np.concatenate([d2[:, :1], d2, d2[:, -1:]], axis=1)
    seg = np.fmin(f[:, :-1], f[:, 1:]) - np.fmax(d2[:, :-1], d2[:, 1:]) / 8.0
    seg = np.where(np.isfinite(f[:, :-1]) & np.isfinite(f[:, 1:]) & np.isfinite(seg), seg, np.inf)
    return np.where(np.isfinite(seg).any(axis=1), seg.min(axis=1), np.nan), seg, d2


def _masked(rng: np.random.Generator, n: int, t: int) -> np.ndarray:
    """Smooth rows with masked (NaN) runs, as a margin that is undefined in flight."""
    s = np.linspace(0.0, 1.0, t)
    f = np.sin(2 * np.pi * (s[None, :] * rng.uniform(1, 4, (n, 1)) + rng.random((n, 1)))) * 1e-2
    f += rng.normal(0.0, 1e-4, (n, t))
    for i in range(n):
        a = int(rng.integers(0, t - 8))
        f[i, a:a + int(rng.integers(1, 8))] = np.nan
    return f


def test_estimate_between_samples_matches_numpy_on_the_regular_grid():
    from rungait.objectives import _lower_between_samples
    f = _masked(np.random.default_rng(5), 12, 80)
    ref, _, _ = _numpy_between(f)
    np.testing.assert_array_equal(_lower_between_samples(f), ref)
    # fewer than three samples: the sampled minimum
    np.testing.assert_array_equal(_lower_between_samples(f[:, :2]), np.fmin(f[:, 0], f[:, 1]))
    assert np.isnan(_lower_between_samples(np.full((1, 5), np.nan))[0])


def test_estimate_on_grid_subsets_is_the_whole_grid_estimate_where_both_ends_have_both_neighbours():
    from rungait.objectives import _lower_between_samples
    rng = np.random.default_rng(6)
    f = _masked(rng, 10, 90)
    _, seg, _ = _numpy_between(f)
    checked = 0
    for _ in range(20):
        # sorted grid indices with repeats (probe clusters overlap), the values at them
        idx = np.sort(rng.choice(90, size=(10, 40), replace=True), axis=1)
        got = _lower_between_samples(np.take_along_axis(f, idx, axis=1), idx)
        for i in range(10):
            have = set(idx[i].tolist())
            ok = [j for j in range(1, 88) if {j - 1, j, j + 1, j + 2} <= have and np.isfinite(seg[i, j])]
            want = min(seg[i, j] for j in ok) if ok else np.nan
            np.testing.assert_array_equal(got[i], want)
            checked += len(ok)
    assert checked > 100
    with pytest.raises(ValueError, match="grid"):
        _lower_between_samples(f, np.zeros((2, 3), dtype=int))


def test_probes_repeat_the_1khz_estimate_between_samples():
    x = _params(30, 12)
    dense = evaluate_gaits(x, ROBOT, sample_rate=1000.0, edge_probes=False)
    probed_1k = evaluate_gaits(x, ROBOT, sample_rate=1000.0)
    coarse = evaluate_gaits(x, ROBOT, sample_rate=250.0)
    # at 1 kHz the probes' intervals are the check's own: never below its estimate, and equal to it where the
    # check's worst interval lies in a cluster
    e1 = probed_1k.edge.zmp_between
    ok = np.isfinite(e1)
    assert ok.sum() >= 25
    assert np.all(e1[ok] >= dense.checked_zmp_margin[ok])
    assert np.any(e1 == dense.checked_zmp_margin)
    # at 250 Hz the clusters hold the 1 kHz ones and more of the 1 kHz check's intervals, with the same values:
    # between the check's estimate and the 1 kHz probes' (the crossings come from the plan, not the sample rate)
    e4 = coarse.edge.zmp_between
    assert np.all(e4[ok] >= dense.checked_zmp_margin[ok]) and np.all(e4[ok] <= e1[ok])
    y1, y4 = probed_1k.edge.yaw_between, coarse.edge.yaw_between
    fin = np.isfinite(y1)
    # to rounding: the rigid sole's pressure solve starts from the previous sample's solution (docs/model.md §11)
    assert np.all(y4[fin] >= y1[fin] - 1e-15)
    k = coarse.constraint_names.index("zmp_support")
    Y = ROBOT.sole_half_sizes[1]
    fin4 = np.isfinite(e4)
    assert np.all(coarse.constraints[fin4, k] >= -e4[fin4] / Y)
    # so where the 1 kHz check's worst estimate between samples lies at an edge (below every sample), the 250 Hz
    # checked margin is at most that estimate: any ZMP safety the 1 kHz check refuses there, 250 Hz refuses too
    at_edge = (dense.checked_zmp_margin == e1) & (dense.checked_zmp_margin < dense.min_zmp_margin - 1e-5)
    assert at_edge.sum() >= 1
    assert np.all(coarse.checked_zmp_margin[at_edge] <= dense.checked_zmp_margin[at_edge])


def test_probe_grid_is_the_1khz_samples_also_for_durations_ending_on_half_a_millisecond():
    # 0.800375 s cycles: duration 3.2015 s; duration / 1e-3 and duration * 1000 round to different sample counts
    opts = GaitOptions(cycle_time=0.800375, sample_rate=250.0)
    x = np.vstack([nominal_params(ROBOT), MISSED])
    plan = plan_gaits(x, ROBOT, opts)
    times = contact_edge_times(plan.timeline, plan.com, G, (FZ_MIN_FRACTION, 0.05), 1.0 / 250.0)
    grid = GaitOptions(cycle_time=0.800375, sample_rate=1000.0).sample_times()
    assert np.isin(times, grid).all()  # every probe is exactly one of the 1 kHz check's instants
    dense = evaluate_gaits(x, ROBOT, cycle_time=0.800375, sample_rate=1000.0, edge_probes=False)
    probed = evaluate_gaits(x, ROBOT, cycle_time=0.800375, sample_rate=1000.0)
    k = dense.constraint_names.index("zmp_support")
    np.testing.assert_array_equal(probed.constraints[:, k], dense.constraints[:, k])


def test_estimate_refuses_a_grid_it_cannot_read():
    from rungait.objectives import _lower_between_samples
    f = np.zeros((2, 5))
    for bad, why in ((np.array([[0, 2, 1, 3, 4]] * 2), "sorted"), (np.zeros((2, 5)), "integers"),
                     (np.zeros((0, 5), dtype=int), "shape"), (np.full((2, 5), 2**62), "2\\*\\*62")):
        with pytest.raises(ValueError, match=why):
            _lower_between_samples(f, bad)


def test_the_summary_counts_each_gaits_own_probes():
    from rungait.objectives import evaluation_summary
    x = np.vstack([nominal_params(ROBOT), MISSED, CONE_EDGE])
    ev = evaluate_gaits(x, ROBOT, sample_rate=250.0)
    counts = [evaluation_summary(ev, i, detailed=True)["contact_edge_probes"]["count"] for i in range(4)]
    assert counts == [np.unique(ev.edge.times[i]).size for i in range(4)]
    assert counts[0] == 132 and max(counts) == ev.edge.times.shape[1]


#: gaits a review found feasible at the optimiser's rate but not at 1 kHz (with the zmp_safety it used [m]) while the
#: base was a cubic spline: each one's margin had a V-shaped dip at the last stance node before a take-off, where a
#: cubic's jerk jumps and the estimate between samples (smooth f) does not see the kink
KINKED = (
    ([0.014700910442504291, 0.034808760597204016, 0.06974134885176998, 0.1568621991375696, 0.0061006827986141285,
      0.1942550287062147], 0.005),
    ([0.05526480529576191, 0.06361568733300345, 0.06892718360181285, 0.008527453229957438, 0.0047650744474671955,
      0.18606530845199826], 0.002),
    ([0.0187255332892624, 0.03950545548942008, 0.066414565238232, 0.2989245519519019, 0.0062557015566290656,
      0.1975064347842055], 0.0),
)


@pytest.mark.parametrize("x, safety", KINKED)
def test_the_reviews_kinked_gaits_get_the_1khz_verdict_at_every_rate(x, safety):
    dense = evaluate_gaits(x, ROBOT, sample_rate=1000.0, zmp_safety=safety)
    for rate in (100.0, 200.0, 250.0):
        coarse = evaluate_gaits(x, ROBOT, sample_rate=rate, zmp_safety=safety)
        assert bool(coarse.feasible[0]) == bool(dense.feasible[0])
        assert coarse.checked_zmp_margin[0] <= dense.checked_zmp_margin[0] + 1e-6


def test_the_base_motion_has_no_jerk_jump_inside_a_phase():
    """The base spline is C⁴ inside every phase, so the motion's acceleration has no kink at a planning node (the
    ZMP of a cubic-splined base had one at every node); at a phase start the jerk may jump. Jerk from central
    differences of the sampled acceleration, 0.02 ms on either side of every node."""
    plan = plan_gaits(np.vstack([nominal_params(ROBOT), KINKED[0][0]]), ROBOT)
    nodes, breaks = plan.base.nodes, plan.base.breaks
    eps = 1e-5
    inner = nodes[:, 1:-1]

    def jerk(t):
        m0, m1 = plan.base.motion(t - 0.5 * eps), plan.base.motion(t + 0.5 * eps)
        return (m1.acc - m0.acc) / eps

    left, right = jerk(inner - 2 * eps), jerk(inner + 2 * eps)
    # over 4·eps a smooth jerk moves by about 4 eps · snap; a jump at a phase start is of the order of the jerk itself
    jump = np.linalg.norm(right - left, axis=-1)
    size = np.linalg.norm(jerk(np.linspace(0.0, plan.options.duration, 400)), axis=-1).max(axis=1, keepdims=True)
    smooth = ~breaks[1:-1]
    assert np.all(jump[:, smooth] < 0.005 * size)
    assert np.all(jump[:, ~smooth].max(axis=1) > 0.1 * size[:, 0])
    assert breaks.sum() == plan.timeline.n_phases - 1  # every phase start but the first
