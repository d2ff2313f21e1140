"""The compiled generate_gaits against the numpy pipeline it replaced (generator._reference_generate_gaits)."""

import numpy as np
import pytest

from rungait.gait import _fast, generate_gaits, nominal_params, param_bounds, swing_profile
from rungait.gait.generator import _constants, _contact_arrays, _reference_generate_gaits, _reference_swing_profile
from rungait.gait.spline import ClampedCubicSpline, _reference_evaluate, _reference_fit
from rungait.gait.timeline import GaitOptions, plan_timeline
from rungait.problems import domain_knowledge_params
from rungait.robot import default_robot

FIELDS = ("base_pos", "base_rot", "base_quat", "base_lin_vel", "base_ang_vel", "base_lin_acc", "base_ang_acc", "q",
          "qd", "qdd", "contact", "sole_pos", "sole_vel", "sole_acc", "reach_violation", "knot_times", "flight_time",
          "t", "params")


def _unreachable():
    x = nominal_params().copy()
    x[2] = 2.0  # D_s = 2 m: the legs cannot reach, the IK projects and the rates blow up (|q̈| ~ 1e13)
    return x


def _random():
    lo, hi = param_bounds()
    return lo + (hi - lo) * np.random.default_rng(3).random((25, 6))


CASES = {
    "nominal": nominal_params,
    "domain_knowledge": domain_knowledge_params,
    "random": _random,
    "unreachable": _unreachable,
}
SETTINGS = ({}, {"sample_rate": 50}, {"sample_rate": 250}, {"com_iterations": 0})


@pytest.mark.parametrize("settings", SETTINGS, ids=lambda s: ",".join(f"{k}={v}" for k, v in s.items()) or "default")
@pytest.mark.parametrize("case", CASES)
def test_matches_the_numpy_pipeline(case, settings):
    """Every output to 1e-12 absolute, where q̈ reaches ~1e13 for unreachable targets: only the same bits can pass
    (the kernels reproduce the reference's operation order, so they are bit-identical here)."""
    x = CASES[case]()
    got, ref = generate_gaits(x, **settings), _reference_generate_gaits(x, **settings)
    for f in FIELDS:
        a, b = np.asarray(getattr(got, f)), np.asarray(getattr(ref, f))
        assert a.shape == b.shape and a.dtype == b.dtype, f
        np.testing.assert_allclose(a.astype(float), b.astype(float), rtol=0, atol=1e-12, err_msg=f)
    if case == "unreachable":
        assert got.reach_violation.max() > 0.1 and np.abs(got.qdd).max() > 1e6


def test_thread_count_does_not_change_a_bit():
    rb, opts = default_robot(), GaitOptions()
    x = np.vstack([domain_knowledge_params()[:8], _unreachable()])
    tl = plan_timeline(x, rb, opts)
    t, kt = opts.sample_times(), np.ascontiguousarray(tl.knot_times)
    feet, consts = _contact_arrays(tl), _constants(rb, opts)
    knots, m = _fast.plan_base(kt, np.ascontiguousarray(tl.base_knots), feet, consts, opts.com_iterations)
    serial = _fast.sample_gaits(t, kt, knots, m, feet, consts, threads=1)
    for threads in (2, 3):
        par = _fast.sample_gaits(t, kt, knots, m, feet, consts, threads=threads)
        for k, v in serial.items():
            np.testing.assert_array_equal(v, par[k], err_msg=k)


def test_spline_fit_is_the_reference_and_evaluation_agrees():
    rng = np.random.default_rng(5)
    n, k, d = 5, 9, 3
    t = np.cumsum(rng.uniform(0.05, 1.0, (n, k)), axis=1)
    f = rng.normal(size=(n, k, d))
    m0, mn = rng.normal(size=(n, d)), rng.normal(size=(n, d))
    fast, ref = ClampedCubicSpline.fit(t, f, m0, mn), _reference_fit(t, f, m0, mn)
    np.testing.assert_array_equal(fast.second_derivatives, ref.second_derivatives)
    te = np.linspace(t[:, 0].min() - 0.2, t[:, -1].max() + 0.2, 97)  # extrapolation on both sides too
    for a, b in zip(fast.evaluate(te), _reference_evaluate(ref, te), strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * (1 + np.abs(b).max()))
    iv = np.arange(1, k - 1)
    for a, b in zip(fast.evaluate(t[:, 1:-1], interval=iv - 1), _reference_evaluate(ref, t[:, 1:-1], iv - 1),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * (1 + np.abs(b).max()))
    with pytest.raises(IndexError):  # as numpy indexing: a piece past the last knot
        fast.evaluate(t[:, :2], interval=np.array([0, k - 1]))


def test_swing_profile():
    s = np.linspace(0, 1, 41).reshape(1, 41)
    for a, b in zip(swing_profile(s), _reference_swing_profile(s), strict=True):
        assert a.shape == s.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
