"""The compiled leg_ik_rates against the numpy reference leg_ik + leg_rates."""

import numpy as np
import pytest

from rungait.gait import _kernels
from rungait.gait._kernels import leg_ik_rates
from rungait.gait.ik import leg_fk, leg_ik, leg_jacobian, leg_rates

A = B = 0.14


def _random_q(rng, m):  # the sampling of tests/test_gait_ik.py
    return np.column_stack([
        rng.uniform(-0.5, 0.5, m), rng.uniform(-0.4, 0.4, m), rng.uniform(-1.2, 0.5, m),
        rng.uniform(0.1, 2.0, m), rng.uniform(-0.8, 0.8, m), rng.uniform(-0.4, 0.4, m),
    ])


def _reference(ankle, foot_rot, twist, twist_rate):
    ik = leg_ik(ankle, foot_rot, A, B)
    qd, qdd = leg_rates(ik.q, twist, twist_rate, A, B)
    return ik.q, qd, qdd, ik.reach_violation


def _assert_rates_close(got, ref, cond):
    """|Δ| ≤ max(1e-12, 1e-15·cond(J)) · max(1, |x|∞) per sample.

    Two LU solves of the same system differ by about cond(J)·ε relative to |x|; the random configurations include
    a few near-singular ones (cond up to ~1e5, |q̈| up to ~1e9), where 1e-12 is out of reach for any pair of
    implementations. For cond ≤ 1e3 (over 99 % of the samples) this is the plain 1e-12 bound.
    """
    scale = np.maximum(1.0, np.abs(ref).max(-1, keepdims=True))
    tol = np.maximum(1e-12, 1e-15 * cond)[..., None] * scale
    err = np.abs(got - ref)
    assert np.all(err <= tol), f"worst excess {np.max(err / tol):.3g}"
    return float(np.max(err / scale))


def test_matches_numpy_on_random_configurations():
    rng = np.random.default_rng(11)
    m = 4000
    q = _random_q(rng, m)
    ankle, foot_rot = leg_fk(q, A, B)
    twist, twist_rate = rng.normal(size=(m, 6)), rng.normal(size=(m, 6))
    ref = _reference(ankle, foot_rot, twist, twist_rate)
    got = leg_ik_rates(ankle, foot_rot, twist, twist_rate, A, B)
    for g, r in zip(got, ref, strict=True):
        assert g.shape == r.shape and g.dtype == np.float64
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[0], q, rtol=0, atol=1e-10)  # and it is the IK: the round trip closes
    np.testing.assert_array_equal(got[3], ref[3])
    assert got[3].max() == 0.0
    cond = np.linalg.cond(leg_jacobian(ref[0], A, B))
    assert np.mean(cond <= 1e3) > 0.99  # the bound below is mostly the plain 1e-12 one
    _assert_rates_close(got[1], ref[1], cond)
    _assert_rates_close(got[2], ref[2], cond)


def test_unreachable_targets_match_numpy():
    rng = np.random.default_rng(12)
    m = 600
    d = rng.normal(size=(m, 3))
    d[:, 2] = -np.abs(d[:, 2]) - 0.3
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    far = rng.uniform(A + B, 2.0, m // 2)  # beyond the shell (A + B)·_REACH
    near = np.concatenate([rng.uniform(0.0, 2e-10, m // 2 - 1), [0.0]])  # inside |A − B| + 1e-9(A + B), and at the hip
    ankle = d * np.concatenate([far, near])[:, None]
    _, foot_rot = leg_fk(_random_q(rng, m), A, B)
    twist, twist_rate = rng.normal(size=(m, 6)), rng.normal(size=(m, 6))
    with np.errstate(all="ignore"):
        ref = _reference(ankle, foot_rot, twist, twist_rate)
    got = leg_ik_rates(ankle, foot_rot, twist, twist_rate, A, B)
    np.testing.assert_array_equal(got[3], ref[3])
    assert np.all(got[3] > 0)
    assert np.all(np.isfinite(got[0]))
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-12)
    # projected onto the outer shell the knee is 2.8e-3 rad from straight, cond(J) ≈ 1e4: still comparable
    cond = np.linalg.cond(leg_jacobian(ref[0][: m // 2], A, B))
    _assert_rates_close(got[1][: m // 2], ref[1][: m // 2], cond)
    _assert_rates_close(got[2][: m // 2], ref[2][: m // 2], cond)
    # on the inner shell the ankle sits on the hip, cond(J) ≈ 1e17–1e20: the rates are rounding noise in both
    # implementations, only finiteness is a property
    assert np.all(np.isfinite(got[1])) and np.all(np.isfinite(got[2]))


def test_leading_dims_and_broadcast_foot_rotation():
    rng = np.random.default_rng(13)
    n, t = 3, 40
    q = _random_q(rng, n * t * 2).reshape(n, t, 2, 6)
    ankle, _ = leg_fk(q, A, B)
    _, rot = leg_fk(_random_q(rng, n * t).reshape(n, t, 1, 6), A, B)  # one foot rotation per (n, t), as generate_gaits
    foot_rot = np.broadcast_to(rot, (n, t, 2, 3, 3))  # a non-contiguous view
    twist, twist_rate = rng.normal(size=(n, t, 2, 6)), rng.normal(size=(n, t, 2, 6))
    with np.errstate(all="ignore"):
        ref = _reference(ankle, foot_rot, twist, twist_rate)
    got = leg_ik_rates(ankle, foot_rot, twist, twist_rate, A, B)
    assert [g.shape for g in got] == [(n, t, 2, 6)] * 3 + [(n, t, 2)]
    np.testing.assert_array_equal(got[3], ref[3])
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-12)
    cond = np.linalg.cond(leg_jacobian(ref[0], A, B))
    _assert_rates_close(got[1], ref[1], cond)
    _assert_rates_close(got[2], ref[2], cond)
    # the flattened call gives the same bits; the (n, t, 1, 3, 3) rotation also broadcasts inside the wrapper
    flat = leg_ik_rates(ankle.reshape(-1, 3), np.ascontiguousarray(foot_rot).reshape(-1, 3, 3),
                        twist.reshape(-1, 6), twist_rate.reshape(-1, 6), A, B)
    bcast = leg_ik_rates(ankle, rot, twist, twist_rate, A, B)
    for g, f, b in zip(got, flat, bcast, strict=True):
        np.testing.assert_array_equal(g.reshape(f.shape), f)
        np.testing.assert_array_equal(g, b)


def test_chunking_does_not_change_a_bit():
    rng = np.random.default_rng(14)
    m = 3 * _kernels.PARALLEL_MIN_SAMPLES + 17
    q = _random_q(rng, m)
    ankle, foot_rot = leg_fk(q, A, B)
    ankle = ankle * rng.uniform(0.0, 1.3, (m, 1))  # some unreachable ones too
    twist, twist_rate = rng.normal(size=(m, 6)), rng.normal(size=(m, 6))
    # the argument types the wrapper passes, so that no other specialisation is compiled
    ankle, foot_rot = _kernels._flat(ankle, (m,), m, 3), _kernels._flat(foot_rot, (m,), m, 3, 3)
    twist, twist_rate = _kernels._flat(twist, (m,), m, 6), _kernels._flat(twist_rate, (m,), m, 6)
    c_max, c_min = (A + B) * _kernels._REACH, abs(A - B) + 1e-9 * (A + B)

    def run(n_chunks):
        outs = (np.empty((m, 6)), np.empty((m, 6)), np.empty((m, 6)), np.empty(m), np.zeros(m, dtype=np.bool_))
        if n_chunks == 0:
            _kernels._serial(ankle, foot_rot, twist, twist_rate, A, B, c_max, c_min, *outs)
        else:
            _kernels._parallel(ankle, foot_rot, twist, twist_rate, A, B, c_max, c_min, n_chunks, *outs)
        return outs

    serial = run(0)
    for n_chunks in (1, 2, 5):
        for s, p in zip(serial, run(n_chunks), strict=True):
            np.testing.assert_array_equal(s, p)
    for s, w in zip(serial[:4], leg_ik_rates(ankle, foot_rot, twist, twist_rate, A, B), strict=True):
        np.testing.assert_array_equal(s, w)


def test_empty_batch_and_bad_shapes():
    q, qd, qdd, v = leg_ik_rates(np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 6)), np.zeros((0, 6)), A, B)
    assert q.shape == qd.shape == qdd.shape == (0, 6) and v.shape == (0,)
    with pytest.raises(ValueError):
        leg_ik_rates(np.zeros((4, 3)), np.zeros((4, 3, 3)), np.zeros((4, 3)), np.zeros((4, 6)), A, B)
