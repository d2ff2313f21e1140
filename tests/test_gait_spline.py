import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st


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


# ------------------------------------------------------------------------------------------------------------------
# the base motion's clamped quintic spline, against scipy's make_interp_spline(k=5)

def _quintic_case(k: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    n, d = 4, 3
    t = np.cumsum(rng.uniform(0.05, 1.0, (n, k)), axis=1)
    f = rng.normal(size=(n, k, d))
    ends = tuple(rng.normal(size=(n, d)) for _ in range(4))  # v_0, v_n, a_0, a_n
    return t, f, ends


@pytest.mark.parametrize("k", [2, 3, 4, 7, 40])
def test_quintic_matches_scipy_make_interp_spline(k):
    from scipy.interpolate import make_interp_spline

    from rungait.gait.spline import ClampedQuinticSpline

    t, f, (v0, vn, a0, an) = _quintic_case(k)
    s = ClampedQuinticSpline.fit(t, f, v0, vn, a0, an)
    worst = 0.0
    for p in range(t.shape[0]):
        te = np.linspace(t[p, 0], t[p, -1], 301)
        ours = s.evaluate(np.broadcast_to(te, (t.shape[0], te.size)))
        for j in range(f.shape[2]):
            ref = make_interp_spline(t[p], f[p, :, j], k=5,
                                     bc_type=([(1, v0[p, j]), (2, a0[p, j])], [(1, vn[p, j]), (2, an[p, j])]))
            for nu in range(3):
                r = ref(te, nu)
                worst = max(worst, np.abs(r - ours[nu][p, :, j]).max() / (1 + np.abs(r).max()))
    assert worst < 1e-11


def _one_sided(s, knots_inner, k_idx):
    return s.evaluate(knots_inner, interval=k_idx - 1), s.evaluate(knots_inner, interval=k_idx)


def test_quintic_is_c4_inside_and_c2_at_breaks():
    """C⁴ at every knot but the breaks; at a break value, rate and acceleration still match, the jerk may jump,
    and the snap vanishes on both sides (the end condition that replaces continuity there). The derivatives beyond
    the second by finite differences of the compiled evaluation (scipy's k=5 spline has no breaks)."""
    from rungait.gait.spline import ClampedQuinticSpline

    t, f, _ = _quintic_case(9, seed=3)
    brk = np.zeros(9, dtype=bool)
    brk[4] = True
    s = ClampedQuinticSpline.fit(t, f, breaks=brk)
    inner = t[:, 1:-1]
    k_idx = np.arange(1, 8)
    left, right = _one_sided(s, inner, k_idx)
    for a, b in zip(left, right, strict=True):  # value, rate, acceleration: continuous everywhere
        assert np.abs(a - b).max() < 1e-9 * (1 + np.abs(a).max())
    eps = 1e-4

    def acc(tt, iv):
        return s.evaluate(tt, interval=iv)[2]

    # jerk and snap from one-sided differences of the acceleration on each piece
    jl = (acc(inner, k_idx - 1) - acc(inner - eps, k_idx - 1)) / eps
    jr = (acc(inner + eps, k_idx) - acc(inner, k_idx)) / eps
    jump = np.abs(jl - jr)[:, :, 0]
    scale = np.abs(jl).max()
    smooth = np.delete(jump, 3, axis=1)  # knot index 4 is column 3 of the interior knots
    assert smooth.max() < 1e-2 * scale  # continuous to the difference's O(eps) error
    assert jump[:, 3].max() > 10 * smooth.max()  # the break lets the jerk jump
    snap_l = (acc(inner[:, 3:4], 3) - 2 * acc(inner[:, 3:4] - eps, 3) + acc(inner[:, 3:4] - 2 * eps, 3)) / eps**2
    snap_r = (acc(inner[:, 3:4] + 2 * eps, 4) - 2 * acc(inner[:, 3:4] + eps, 4) + acc(inner[:, 3:4], 4)) / eps**2
    snap_scale = np.abs(s.evaluate(inner, interval=k_idx)[2]).max() / np.diff(t, axis=1).min() ** 2
    assert np.abs(snap_l).max() < 1e-3 * snap_scale and np.abs(snap_r).max() < 1e-3 * snap_scale


def test_quintic_reproduces_a_quintic_polynomial():
    """A single quintic polynomial is its own spline (any knots, exact end rates and accelerations, no breaks)."""
    from rungait.gait.spline import ClampedQuinticSpline

    c = np.array([0.3, -1.0, 0.5, 2.0, -0.7, 0.25])
    poly = np.polynomial.Polynomial(c)
    t = np.array([[0.0, 0.3, 0.5, 1.1, 1.4, 2.0]])
    f = poly(t)[..., None]
    d1, d2 = poly.deriv(1), poly.deriv(2)
    s = ClampedQuinticSpline.fit(t, f, d1(0.0), d1(2.0), d2(0.0), d2(2.0))
    te = np.linspace(0, 2, 41)
    y, dy, ddy = s.evaluate(te)
    for ours, ref in ((y, poly), (dy, d1), (ddy, d2)):
        np.testing.assert_allclose(ours[0, :, 0], ref(te), rtol=0, atol=1e-11)


def test_quintic_owns_its_knots_and_values():
    """Changing the caller's arrays after the fit changes nothing (the rates and coefficients were solved for the
    knots and values the spline holds)."""
    from rungait.gait.spline import ClampedQuinticSpline

    t = np.array([[0.0, 0.4, 1.0, 1.5]])
    f = np.array([[[0.0], [1.0], [0.5], [2.0]]])
    s = ClampedQuinticSpline.fit(t, f)
    before = s.evaluate(np.linspace(0.0, 1.5, 7))
    t[0, 1], f[0, 2, 0] = 0.9, -3.0
    after = s.evaluate(np.linspace(0.0, 1.5, 7))
    for b, a in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)
    assert s.knots[0, 1] == 0.4 and s.values[0, 2, 0] == 0.5


def test_quintic_rejects_bad_input():
    from rungait.gait.spline import ClampedQuinticSpline

    with pytest.raises(ValueError, match="particle 0, knots 1 and 2"):
        ClampedQuinticSpline.fit(np.array([[0.0, 1.0, 1.0]]), np.zeros((1, 3, 1)))
    with pytest.raises(ValueError, match="breaks"):
        ClampedQuinticSpline.fit(np.array([[0.0, 1.0, 2.0]]), np.zeros((1, 3, 1)), breaks=np.zeros(2, dtype=bool))
    s = ClampedQuinticSpline.fit(np.array([[0.0, 1.0, 2.0]]), np.zeros((1, 3, 1)))
    with pytest.raises(ValueError, match="interval indices"):
        s.evaluate(np.array([0.5]), interval=np.array([2]))


def _term_scale(s, piece, m):
    """(N, D) the size of the terms whose sum is the m-th derivative on piece ``piece``: its end data over powers of
    its length (a continuity or p⁗ = 0 condition holds to the rounding of those, which can be far larger than the
    derivative itself)."""
    h = (s.knots[:, piece + 1] - s.knots[:, piece])[:, None]
    f0, f1 = s.values[:, piece], s.values[:, piece + 1]
    v0, v1 = s.rates[:, piece], s.rates[:, piece + 1]
    a0, a1 = s.accelerations[:, piece], s.accelerations[:, piece + 1]
    terms = np.abs(f1) + np.abs(f0) + (np.abs(v0) + np.abs(v1)) * h + (np.abs(a0) + np.abs(a1)) * h**2
    return 2000.0 * terms / h**m


def _jerk_snap(s, piece, tau):
    """p‴ and p⁗ of piece ``piece`` at local time τ, from its stored coefficients (c₃, c₄, c₅)."""
    c = s.coefficients[:, piece]
    return (6 * c[..., 0] + 24 * c[..., 1] * tau + 60 * c[..., 2] * tau**2, 24 * c[..., 1] + 120 * c[..., 2] * tau)


@given(k=st.integers(3, 12), seed=st.integers(0, 2**31 - 1), spread=st.floats(0.0, 3.0))
@settings(max_examples=60, deadline=None, derandomize=True)
def test_quintic_meets_its_conditions_for_any_breaks(k, seed, spread):
    """For random knots (spacings over up to 3 decades), values, end states and break patterns, the fit meets the
    conditions it solves: interpolation, the end rates and accelerations, p‴ and p⁗ continuous at every ordinary
    interior knot, p⁗ = 0 on both sides of every break; value, rate and acceleration continuous everywhere."""
    from rungait.gait.spline import ClampedQuinticSpline

    rng = np.random.default_rng(seed)
    n, d = 2, 2
    t = np.cumsum(10.0 ** rng.uniform(-spread, 0.0, (n, k)), axis=1)
    f = rng.normal(size=(n, k, d))
    v0, vn, a0, an = (rng.normal(size=(n, d)) for _ in range(4))
    brk = np.zeros(k, dtype=bool)
    brk[1:-1] = rng.random(k - 2) < 0.4
    s = ClampedQuinticSpline.fit(t, f, v0, vn, a0, an, breaks=brk)
    h = np.diff(t, axis=1)
    size = 1.0 + np.abs(f).max() + np.abs(np.stack([v0, vn, a0, an])).max()

    def tol(m, i):  # the natural size of the m-th derivative near knot i, with the finer of its two pieces
        hh = h[:, max(i - 1, 0):i + 1].min(axis=1, keepdims=True)
        return 1e-9 * size / np.minimum(hh, 1.0) ** m

    y0, dy0, ddy0 = s.evaluate(t[:, :1], interval=np.zeros((n, 1), dtype=np.int64))
    y1, dy1, ddy1 = s.evaluate(t[:, -1:], interval=np.full((n, 1), k - 2))
    np.testing.assert_allclose(dy0[:, 0], v0, rtol=0, atol=1e-12 * size)
    np.testing.assert_allclose(ddy0[:, 0], a0, rtol=0, atol=1e-12 * size)
    assert np.all(np.abs(dy1[:, 0] - vn) <= tol(1, k - 1) + 1e-12 * _term_scale(s, k - 2, 1))
    assert np.all(np.abs(ddy1[:, 0] - an) <= tol(2, k - 1) + 1e-12 * _term_scale(s, k - 2, 2))
    def close(a, b, m, i):  # to the derivative's natural size, or to the rounding of the terms on either side
        return np.all(np.abs(a - b) <= tol(m, i) + 1e-12 * np.maximum(_term_scale(s, i - 1, m), _term_scale(s, i, m)))

    for i in range(1, k - 1):
        left = s.evaluate(t[:, i:i + 1], interval=np.full((n, 1), i - 1))
        right = s.evaluate(t[:, i:i + 1], interval=np.full((n, 1), i))
        for m, (a, b) in enumerate(zip(left, right, strict=True)):
            assert close(a[:, 0], b[:, 0], m, i)
        np.testing.assert_allclose(right[0][:, 0], f[:, i], rtol=0, atol=1e-12 * size)
        jl, sl = _jerk_snap(s, i - 1, h[:, i - 1, None])
        jr, sr = _jerk_snap(s, i, 0.0)
        if brk[i]:
            # p⁗ = 0 to the rounding of the terms it cancels: p⁗ of a piece is a sum of its end data over powers of
            # its length, (24·15 |ΔY| + …)/h⁴, which can be far larger than any derivative's natural size
            assert np.all(np.abs(sl) <= tol(4, i) + 1e-12 * _term_scale(s, i - 1, 4))
            assert np.all(np.abs(sr) <= tol(4, i) + 1e-12 * _term_scale(s, i, 4))
        else:
            assert close(jl, jr, 3, i) and close(sl, sr, 4, i)


def test_quintic_next_to_a_short_interval_is_accurate_up_to_a_spacing_ratio_of_1e4():
    """An isolated interval 1e4 times shorter than its neighbours (the documented range: the (v, a) system is badly
    conditioned beyond it), against scipy's B-spline solve, on the piece values and the knot accelerations."""
    from scipy.interpolate import make_interp_spline

    from rungait.gait.spline import ClampedQuinticSpline

    rng = np.random.default_rng(7)
    h = np.array([0.62, 0.62e-4, 1.27, 0.9])
    t = np.concatenate([[0.0], np.cumsum(h)])[None, :]
    f = rng.normal(size=(1, t.shape[1], 1))
    s = ClampedQuinticSpline.fit(t, f, 0.3, -0.2, 0.1, 0.4)
    ref = make_interp_spline(t[0], f[0, :, 0], k=5, bc_type=([(1, 0.3), (2, 0.1)], [(1, -0.2), (2, 0.4)]))
    acc = ref(t[0], 2)
    np.testing.assert_allclose(s.accelerations[0, :, 0], acc, rtol=1e-7, atol=1e-7 * np.abs(acc).max())  # 2.3e-8 here
    te = np.linspace(0.0, t[0, -1], 201)
    y = s.evaluate(te)[0][0, :, 0]
    np.testing.assert_allclose(y, ref(te), rtol=0, atol=1e-8 * (1 + np.abs(ref(te)).max()))
