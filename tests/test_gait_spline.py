import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from rungait.gait.spline import ClampedCubicSpline


@pytest.fixture
def random_splines():
    rng = np.random.default_rng(0)
    n, k, d = 6, 11, 3
    t = np.cumsum(rng.uniform(0.05, 1.0, (n, k)), axis=1)  # knot times differ per particle
    f = rng.normal(size=(n, k, d))
    m0, mn = rng.normal(size=(n, d)), rng.normal(size=(n, d))
    return t, f, m0, mn


def test_matches_scipy_clamped_spline(random_splines):
    t, f, m0, mn = random_splines
    s = ClampedCubicSpline.fit(t, f, m0, mn)
    te = np.linspace(t[:, 0].max(), t[:, -1].min(), 301)
    y, dy, ddy = s.evaluate(te)
    worst = 0.0
    for n in range(t.shape[0]):
        for d in range(f.shape[2]):
            ref = CubicSpline(t[n], f[n, :, d], bc_type=((1, m0[n, d]), (1, mn[n, d])))
            for nu, ours in enumerate((y, dy, ddy)):
                worst = max(worst, np.abs(ref(te, nu) - ours[n, :, d]).max() / (1 + np.abs(ref(te, nu)).max()))
    assert worst < 1e-12


def test_per_particle_sample_times(random_splines):
    t, f, m0, mn = random_splines
    s = ClampedCubicSpline.fit(t, f, m0, mn)
    te = t[:, :1] + np.linspace(0, 1, 50)[None, :] * (t[:, -1:] - t[:, :1])
    y, _, _ = s.evaluate(te)
    for n in range(t.shape[0]):
        ref = CubicSpline(t[n], f[n, :, 0], bc_type=((1, m0[n, 0]), (1, mn[n, 0])))
        np.testing.assert_allclose(y[n, :, 0], ref(te[n]), rtol=0, atol=1e-12)


def test_interpolates_and_clamps(random_splines):
    t, f, m0, mn = random_splines
    s = ClampedCubicSpline.fit(t, f, m0, mn)
    y, dy, _ = s.evaluate(t[0])
    np.testing.assert_allclose(y[0], f[0], atol=1e-13)
    np.testing.assert_allclose(dy[0, 0], m0[0], atol=1e-12)
    np.testing.assert_allclose(dy[0, -1], mn[0], atol=1e-12)


def test_c2_at_every_knot(random_splines):
    t, f, m0, mn = random_splines
    s = ClampedCubicSpline.fit(t, f, m0, mn)
    inner = t[:, 1:-1]
    k = np.arange(1, t.shape[1] - 1)
    left = s.evaluate(inner, interval=k - 1)  # the piece ending at the knot
    right = s.evaluate(inner, interval=k)  # the piece starting there
    for a, b in zip(left, right, strict=True):
        assert np.abs(a - b).max() < 1e-10 * (1 + np.abs(a).max())


def test_two_knots_is_the_hermite_cubic():
    t = np.array([[0.0, 2.0]])
    f = np.array([[[1.0], [3.0]]])
    s = ClampedCubicSpline.fit(t, f, 0.5, -1.0)
    ref = CubicSpline(t[0], f[0, :, 0], bc_type=((1, 0.5), (1, -1.0)))
    te = np.linspace(0, 2, 9)
    np.testing.assert_allclose(s.evaluate(te)[0][0, :, 0], ref(te), atol=1e-14)


def test_rejects_non_increasing_knots():
    with pytest.raises(ValueError, match="particle 0, knots 1 and 2"):
        ClampedCubicSpline.fit(np.array([[0.0, 1.0, 1.0]]), np.zeros((1, 3, 1)))


def test_phase_polynomials_match_numpy_polynomial():
    """The compiled piecewise-polynomial evaluator (the CoM plan's) against numpy.polynomial, derivatives in t."""
    from numpy.polynomial import polynomial as P

    from rungait.gait._kernels import phase_polynomials

    rng = np.random.default_rng(3)
    n, n_ph, deg = 4, 5, 14
    bounds = np.cumsum(rng.uniform(0.05, 0.4, (n, n_ph + 1)), axis=1) - 0.05
    coef = rng.normal(size=(n, n_ph, 3, deg))
    t = np.sort(rng.uniform(bounds[:, :1], bounds[:, -1:], (n, 50)), axis=1)
    t[:, 0] = bounds[:, 2]  # a boundary takes the later phase
    pos, vel, acc = phase_polynomials(bounds, coef, t)
    for p in range(n):
        for k in range(t.shape[1]):
            ph = min(int(np.searchsorted(bounds[p, 1:-1], t[p, k], side="right")), n_ph - 1)
            t0, dur = bounds[p, ph], bounds[p, ph + 1] - bounds[p, ph]
            s = (t[p, k] - t0) / dur
            for ax in range(3):
                c = coef[p, ph, ax]
                np.testing.assert_allclose(pos[p, k, ax], P.polyval(s, c), rtol=1e-12, atol=1e-12)
                np.testing.assert_allclose(vel[p, k, ax], P.polyval(s, P.polyder(c)) / dur, rtol=1e-11, atol=1e-10)
                np.testing.assert_allclose(acc[p, k, ax], P.polyval(s, P.polyder(c, 2)) / dur**2, rtol=1e-10,
                                           atol=1e-8)
    assert pos[0, 0, 0] == pytest.approx(P.polyval(0.0, coef[0, 2, 0]))  # t on bounds[2]: phase 2 at s = 0
