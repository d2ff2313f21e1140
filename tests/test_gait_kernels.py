"""The compiled planning kernels (gait/_kernels.py) against independent references: Pinocchio's centre of mass of
the configuration the leg IK gives, and central differences of it."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rungait.dynamics import tree_arrays
from rungait.gait import generate_gaits, leg_ik, nominal_params
from rungait.gait._kernels import leg_arrays, solve_base_nodes, whole_body_com
from rungait.robot import default_robot

pin = pytest.importorskip("pinocchio")
ROBOT = default_robot()


@pytest.fixture(scope="module")
def model():
    m = pin.buildModelFromXML(ROBOT.to_urdf(), pin.JointModelFreeFlyer())
    return m, m.createData()


@pytest.fixture(scope="module")
def nodes():
    """Base poses and soles of the nominal gait at 20 of its samples (a real, reachable plan), and its CoM."""
    tr = generate_gaits(nominal_params(), ROBOT)
    k = np.linspace(0, tr.t.size - 1, 20).astype(int)
    return tr.base_pos[0, k], tr.base_rot[0, k], tr.sole_pos[0, k], tr.com_pos[0, k]


def pin_com(model, pos, rot, sole):
    """Pinocchio's whole-body CoM, the legs from the IK (gait.ik.leg_ik, tested against FK in test_gait_ik)."""
    m, d = model
    q = np.empty(12)
    for f, side in enumerate("lr"):
        ankle = rot.T @ (sole[f] + [0.0, 0.0, ROBOT.ankle_height] - pos) - ROBOT.hip_offset(side)
        q[6 * f:6 * f + 6] = leg_ik(ankle, rot.T, ROBOT.thigh_length, ROBOT.shank_length).q
    cfg = np.concatenate([pos, Rotation.from_matrix(rot).as_quat(), q])
    return pin.centerOfMass(m, d, cfg).copy()


def test_whole_body_com_matches_pinocchio(model, nodes):
    pos, rot, sole, _ = nodes
    com, reach = whole_body_com(pos, rot, sole, leg_arrays(ROBOT), tree_arrays(ROBOT))
    ref = np.array([pin_com(model, pos[i], rot[i], sole[i]) for i in range(pos.shape[0])])
    np.testing.assert_allclose(com, ref, rtol=0, atol=1e-12)
    assert np.all(reach == 0.0)


def test_solve_base_puts_the_com_on_target_and_its_jacobian_is_the_com_sensitivity(model, nodes):
    pos, rot, sole, target = nodes
    rng = np.random.default_rng(3)
    guess = pos + rng.normal(scale=0.01, size=pos.shape)  # 1 cm off
    leg, tree = leg_arrays(ROBOT), tree_arrays(ROBOT)
    p, inv = solve_base_nodes(target, rot, sole, guess, 40, leg, tree)
    got = np.array([pin_com(model, p[i], rot[i], sole[i]) for i in range(p.shape[0])])
    np.testing.assert_allclose(got, target, rtol=0, atol=1e-11)
    # the inverse Jacobian used is that of ∂c/∂p at the guess (forward differences of 10 µm), against central
    # differences of 1 µm of Pinocchio's CoM
    h = 1e-6
    for i in (0, 7, 13):
        jac = np.empty((3, 3))
        for a in range(3):
            dp = np.zeros(3)
            dp[a] = h
            jac[:, a] = (pin_com(model, guess[i] + dp, rot[i], sole[i])
                         - pin_com(model, guess[i] - dp, rot[i], sole[i])) / (2 * h)
        np.testing.assert_allclose(inv[i] @ jac, np.eye(3), rtol=0, atol=1e-4)  # forward differences: O(h)
    # a given inverse is used as it is, and one chord step with it is p + K⁻¹(c* − c(p))
    p1, inv1 = solve_base_nodes(target, rot, sole, guess, 1, leg, tree, inv)
    np.testing.assert_array_equal(inv1, inv)
    c0, _ = whole_body_com(guess, rot, sole, leg, tree)
    np.testing.assert_allclose(p1, guess + np.einsum("nij,nj->ni", inv, target - c0), rtol=0, atol=1e-15)


def test_a_node_without_a_finite_jacobian_gets_the_standing_one(nodes):
    pos, rot, sole, target = nodes
    bad = sole.copy()
    bad[::2, 0, 2] = np.nan  # the left leg of every other node has no target: its Jacobian is not finite
    p, inv = solve_base_nodes(target, rot, bad, pos, 1, leg_arrays(ROBOT), tree_arrays(ROBOT))
    np.testing.assert_array_equal(inv[::2], np.broadcast_to(np.eye(3) / 0.65, inv[::2].shape))
    assert np.isnan(p[::2]).all() and np.isfinite(p[1::2]).all() and np.isfinite(inv[1::2]).all()
    assert np.abs(inv[1::2] - np.eye(3) / 0.65).max() > 0.1


def test_base_solve_is_bit_identical_for_any_thread_count(nodes):
    pos, rot, sole, target = nodes
    reps = 200  # 4000 nodes: above the threaded path's threshold of 1024 per thread
    args = (np.tile(target, (reps, 1)), np.tile(rot, (reps, 1, 1)), np.tile(sole, (reps, 1, 1)),
            np.tile(pos, (reps, 1)) + 1e-3)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        serial = solve_base_nodes(*args, 3, leg_arrays(ROBOT), tree_arrays(ROBOT))
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        threaded = solve_base_nodes(*args, 3, leg_arrays(ROBOT), tree_arrays(ROBOT))
    finally:
        numba.set_num_threads(before)
    for a, b in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(a, b)


def test_robot_arrays_are_built_once_and_read_only():
    assert tree_arrays(ROBOT) is tree_arrays(ROBOT)
    assert leg_arrays(ROBOT) is leg_arrays(ROBOT)
    tree, leg = tree_arrays(ROBOT), leg_arrays(ROBOT)
    assert tree.total_mass == pytest.approx(ROBOT.total_mass, abs=1e-12)
    assert leg.hips.tolist() == [[0.0, 0.5 * ROBOT.hip_width, 0.0], [0.0, -0.5 * ROBOT.hip_width, 0.0]]
    for a in (*tree[:10], leg.hips):
        assert not a.flags.writeable


def test_a_second_process_loads_the_kernels_from_the_cache():
    """cache=True holds with the named-tuple arguments: a second process compiles nothing."""
    code = textwrap.dedent("""
        from rungait.gait import generate_gaits, nominal_params
        from rungait.gait import _kernels as k
        generate_gaits(nominal_params())
        fns = [k._solve_range, k._motion_range, k._phase_poly_rows]
        print(sum(len(f.stats.cache_misses) for f in fns), sum(len(f.stats.cache_hits) for f in fns))
    """)
    for _ in range(2):
        env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env)
        assert res.returncode == 0, res.stderr[-2000:]
    misses, hits = map(int, res.stdout.split())
    assert misses == 0 and hits >= 2, res.stdout


def test_matvec_matches_einsum_and_is_shape_independent():
    from rungait.gait._kernels import matvec

    rng = np.random.default_rng(11)
    m, v = rng.normal(size=(3, 7, 6, 6)), rng.normal(size=(3, 7, 6))
    out = matvec(m, v)
    assert out.shape == (3, 7, 6)
    np.testing.assert_allclose(out, np.einsum("...rc,...c->...r", m, v), rtol=1e-13, atol=1e-13)
    # a row gives the same bits alone as in the batch
    assert np.array_equal(matvec(m[1, 2], v[1, 2]), out[1, 2])


def test_normal_equations_match_numpy_and_are_batch_independent():
    from rungait.gait._kernels import normal_equations, normal_rhs

    rng = np.random.default_rng(12)
    g, w, r = rng.normal(size=(4, 50, 7)), rng.uniform(0.1, 2.0, size=(4, 50)), rng.normal(size=(4, 50))
    a, b = normal_equations(g, w, r)
    np.testing.assert_allclose(a, np.einsum("nmi,nm,nmj->nij", g, w, g), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, np.einsum("nmi,nm,nm->ni", g, w, r), rtol=1e-12, atol=1e-12)
    assert np.array_equal(a, np.swapaxes(a, 1, 2))  # exactly symmetric
    a1, b1 = normal_equations(g[2:3], w[2:3], r[2:3])
    assert np.array_equal(a1[0], a[2]) and np.array_equal(b1[0], b[2])
    assert np.array_equal(normal_rhs(g, w, r), b)  # the right-hand side alone: the same bits
    with pytest.raises(ValueError, match="normal_equations"):  # a shape that would read out of bounds
        normal_equations(g, w[:, :10], r)
    a2, b2 = normal_equations(np.full((1, 3, 2), np.nan), np.ones((1, 3)), np.ones((1, 3)))
    assert np.isnan(a2).all() and np.isnan(b2).all()  # non-finite in, non-finite out, no crash


def test_polynomial_kernels_match_numpy_polyval():
    from numpy.polynomial import polynomial as P

    from rungait.gait._kernels import polynomial_grid, polynomial_values

    rng = np.random.default_rng(5)
    c = rng.normal(size=(4, 3, 14))
    s = rng.uniform(-1.0, 1.5, size=9)
    ref = np.stack([[P.polyval(s, c[i, j]) for j in range(3)] for i in range(4)])  # (4, 3, 9)
    np.testing.assert_allclose(polynomial_grid(c, s), ref, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(polynomial_values(c, 0.7), P.polyval(0.7, np.moveaxis(c, -1, 0)), rtol=1e-13,
                               atol=1e-13)
    # broadcast s against the coefficient rows, and a point alone gives the bits of the grid
    got = polynomial_values(c[:, :, None], s[None, None, :])
    np.testing.assert_array_equal(got, polynomial_grid(c, s))


def test_integrate_to_zero_matches_scipy_trapezoids():
    from scipy.integrate import cumulative_trapezoid

    from rungait.gait._kernels import integrate_to_zero

    rng = np.random.default_rng(6)
    t = np.cumsum(rng.uniform(0.01, 0.05, size=(3, 12)), axis=1)
    a = rng.normal(size=(3, 12, 2))
    e, v = integrate_to_zero(t, a)
    for i in range(3):
        for k in range(2):
            v0 = cumulative_trapezoid(a[i, :, k], t[i], initial=0.0)
            e0 = cumulative_trapezoid(v0, t[i], initial=0.0)
            rate = -e0[-1] / (t[i, -1] - t[i, 0])
            np.testing.assert_allclose(v[i, :, k], v0 + rate, rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(e[i, :, k], e0 + rate * (t[i] - t[i, 0]), rtol=1e-12, atol=1e-14)
    assert np.allclose(e[:, -1], 0.0, atol=1e-15) and np.array_equal(e[:, 0], np.zeros((3, 2)))


def test_leg_cosines_and_sines_are_those_of_the_angles_and_newton_euler_takes_them(nodes):
    """The IK's trig-free cosines and sines agree with cos/sin of the angles it returns, and Newton–Euler fed with
    them gives the wrench it computes from the angles (both against the angle path, itself tested against
    Pinocchio in test_dynamics_pinocchio)."""
    from rungait.dynamics import inverse_dynamics
    from rungait.gait._kernels import leg_motion

    tr = generate_gaits(nominal_params(), ROBOT)
    base = (tr.base_pos, tr.base_rot, tr.base_lin_vel, tr.base_lin_acc, tr.base_ang_vel, tr.base_ang_acc)
    soles = (tr.sole_pos, tr.sole_vel, tr.sole_acc)
    q, qd, qdd, reach = leg_motion(base, soles, leg_arrays(ROBOT))
    (cq, sq), qd2, qdd2, reach2 = leg_motion(base, soles, leg_arrays(ROBOT), cos_sin=True)
    np.testing.assert_allclose(cq, np.cos(q), rtol=0, atol=2e-15)
    np.testing.assert_allclose(sq, np.sin(q), rtol=0, atol=2e-15)
    for x, y in ((qd, qd2), (qdd, qdd2), (reach, reach2)):
        np.testing.assert_array_equal(x, y)
    w = inverse_dynamics(tr, ROBOT).ground_wrench
    w2 = inverse_dynamics(tr, ROBOT, cos_sin=(np.cos(tr.q), np.sin(tr.q))).ground_wrench
    np.testing.assert_allclose(w2, w, rtol=1e-12, atol=1e-9)


def test_a_leg_folded_onto_its_hip_gets_nan_rates_in_the_planner_and_raises_in_leg_ik_rates():
    """With thigh = shank an ankle target at the hip folds the knee completely: the Jacobian is exactly singular.
    leg_ik_rates raises like numpy.linalg.solve; the planner's leg_motion gives that leg NaN rates (the gait is then
    scored infeasible), the other leg and the other samples their exact values, and never raises."""
    from rungait.gait import leg_ik_rates
    from rungait.gait._kernels import leg_motion

    leg = leg_arrays(ROBOT)
    assert leg.thigh == leg.shank
    with pytest.raises(np.linalg.LinAlgError):
        leg_ik_rates(np.array([0.0, 0.0, -1e-12]), np.eye(3), np.ones(6), np.ones(6), leg.thigh, leg.shank)
    tr = generate_gaits(nominal_params(), ROBOT)
    k = 40  # one sample whose left ankle is put at the left hip
    pos, rot = tr.base_pos.copy(), tr.base_rot.copy()
    base = (pos, rot, tr.base_lin_vel, tr.base_lin_acc, tr.base_ang_vel, tr.base_ang_acc)
    soles = tr.sole_pos.copy()
    soles[0, k, 0] = pos[0, k] + rot[0, k] @ leg.hips[0] - np.array([0.0, 0.0, leg.ankle_height])
    q, qd, qdd, reach = leg_motion(base, (soles, tr.sole_vel, tr.sole_acc), leg)
    bad = ~np.isfinite(qd).all(axis=-1)
    assert bad[0, k] and bad.sum() == 1  # that sample only
    assert np.isnan(qd[0, k, :6]).all() and np.isnan(qdd[0, k, :6]).all()  # the left leg
    np.testing.assert_array_equal(qd[0, k, 6:], tr.qd[0, k, 6:])  # the right leg untouched
    # the target is projected onto the inner shell (the knee folded) and the distance reported
    assert np.isfinite(q[0, k]).all() and q[0, k, 3] == pytest.approx(np.pi) and 0 < reach[0, k, 0] < 1e-9
    np.testing.assert_array_equal(np.delete(qd[0], k, axis=0), np.delete(tr.qd[0], k, axis=0))


@pytest.mark.parametrize("t", [1, 15, 16, 17, 40])
def test_leg_motion_blocks_give_each_sample_its_own_result(t):
    """leg_motion works on blocks of LEG_BLOCK samples, one leg at a time: every sample's angles (or their cosines
    and sines), rates, accelerations and reach are the same, bit for bit, wherever it sits in a block (the last one
    partly filled) as computed alone, including a left sole out of reach (reach > 0) and a left ankle at the hip
    (a singular leg: NaN rates) next to ordinary samples."""
    from rungait.gait._kernels import LEG_BLOCK, leg_motion

    assert LEG_BLOCK == 16
    tr = generate_gaits(nominal_params(), ROBOT)
    k = np.linspace(0, tr.t.size - 1, t).astype(int)
    fields = (tr.base_pos, tr.base_rot, tr.base_lin_vel, tr.base_lin_acc, tr.base_ang_vel, tr.base_ang_acc,
              tr.sole_pos, tr.sole_vel, tr.sole_acc)
    sub = [np.ascontiguousarray(x[0, k]) for x in fields]
    leg = leg_arrays(ROBOT)
    # one sample with the left sole 30 cm too low, one with the left ankle at the hip, each with samples after it
    far, fold = t // 2, (t // 4 if t > 3 else t - 1)
    if t > 1:
        sub[6][far, 0, 2] -= 0.3
    sub[6][fold, 0] = sub[0][fold] + sub[1][fold] @ leg.hips[0] - np.array([0.0, 0.0, leg.ankle_height])
    for cos_sin in (False, True):
        whole = leg_motion(tuple(sub[:6]), tuple(sub[6:]), leg, cos_sin=cos_sin)
        for j in range(t):
            one = leg_motion(tuple(x[j:j + 1] for x in sub[:6]), tuple(x[j:j + 1] for x in sub[6:]), leg,
                             cos_sin=cos_sin)
            for a, b in zip(flat_outputs(whole), flat_outputs(one), strict=True):
                np.testing.assert_array_equal(a[j:j + 1], b)
        reach, qd = whole[3], whole[1]
        assert np.isnan(qd[fold, :6]).all() and np.isfinite(np.delete(qd, fold, axis=0)).all()
        if t > 1:
            assert reach[far, 0] > 0.05 and (np.delete(reach, [far, fold], axis=0) == 0.0).all()
        # and the block path gives the gait's own joint motion (computed in one call over all its samples)
        if not cos_sin:
            ok = np.setdiff1d(np.arange(t), [far, fold])
            np.testing.assert_array_equal(whole[0][ok], tr.q[0, k[ok]])
            np.testing.assert_array_equal(whole[1][ok], tr.qd[0, k[ok]])


def flat_outputs(out):
    """leg_motion's outputs as a flat list of arrays (the angles may be a (cos, sin) pair)."""
    angles, *rest = out
    return [*(angles if isinstance(angles, tuple) else (angles,)), *rest]


def test_node_blocks_give_each_node_its_own_result(nodes):
    """The whole-body CoM and the base solve work on blocks of NODE_BLOCK nodes: a node's CoM, reach, base and
    inverse Jacobian are the same, bit for bit, wherever it sits in a block (20 nodes: the second block partly
    filled; and the nodes shifted by one) as computed alone. A node with no finite target (NaN) spoils only itself."""
    from rungait.gait._kernels import NODE_BLOCK

    assert NODE_BLOCK == 16
    pos, rot, sole, target = nodes
    leg, tree = leg_arrays(ROBOT), tree_arrays(ROBOT)
    bad = sole.copy()
    bad[5, 1, 0] = np.nan
    bad[9, 0, 2] -= 0.3  # the left sole out of reach: its reach is reported, its neighbours' stay 0
    guess = pos + 2e-3
    for sl in (slice(None), slice(1, None)):
        com, reach = whole_body_com(pos[sl], rot[sl], bad[sl], leg, tree)
        p, inv = solve_base_nodes(target[sl], rot[sl], bad[sl], guess[sl], 3, leg, tree)
        for j in range(com.shape[0]):
            one = slice(j, j + 1)
            c1, r1 = whole_body_com(pos[sl][one], rot[sl][one], bad[sl][one], leg, tree)
            p1, inv1 = solve_base_nodes(target[sl][one], rot[sl][one], bad[sl][one], guess[sl][one], 3, leg, tree)
            for a, b in ((com[one], c1), (reach[one], r1), (p[one], p1), (inv[one], inv1)):
                np.testing.assert_array_equal(a, b)
        assert np.isfinite(p).all(axis=1).sum() == p.shape[0] - 1
        far = 9 - (sl.start or 0)
        assert reach[far] > 0.05 and (np.delete(reach, [far, 5 - (sl.start or 0)]) == 0.0).all()


def test_leg_ik_rates_compiles_and_is_bit_identical_on_its_parallel_path():
    """leg_ik_rates above its parallel threshold (two chunks of 4096 samples or more) compiles (numba's parallel pass
    once refused the inlined leg-sample) and gives the serial path's bits."""
    from rungait.config import PARALLEL_MIN_SAMPLES
    from rungait.gait import leg_ik_rates

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread: no parallel path")
    n = 2 * PARALLEL_MIN_SAMPLES + 17
    rng = np.random.default_rng(4)
    ankle = np.array([0.01, 0.0, -0.2]) + rng.normal(scale=0.02, size=(n, 3))
    rot = Rotation.from_rotvec(rng.normal(scale=0.2, size=(n, 3))).as_matrix()
    tw, tr = rng.normal(size=(n, 6)), rng.normal(size=(n, 6))
    a, b = ROBOT.thigh_length, ROBOT.shank_length
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        serial = leg_ik_rates(ankle, rot, tw, tr, a, b)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        threaded = leg_ik_rates(ankle, rot, tw, tr, a, b)
    finally:
        numba.set_num_threads(before)
    for x, y in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(x, y)
    assert np.isfinite(serial[1]).all() and np.abs(serial[1]).max() > 1.0
    np.testing.assert_array_equal(leg_ik_rates(ankle[-5:], rot[-5:], tw[-5:], tr[-5:], a, b)[2], serial[2][-5:])
