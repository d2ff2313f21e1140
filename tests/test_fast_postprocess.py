"""The compiled post-processing (rungait.dynamics._post and the reductions of rungait.objectives._score) against
the numpy code it replaces, on generated gaits with flight, double support, masked and non-finite samples."""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
import pytest

from rungait.dynamics import (
    analyse_motion,
    flight_residual,
    friction_moment_limit,
    inverse_dynamics,
    masked_integral,
    signed_distance,
    support_polygon,
    yaw_moment,
    zmp_from_wrench,
    zmp_mask,
)
from rungait.dynamics._post import pairwise_sum
from rungait.dynamics.friction import pivot_radius
from rungait.gait import generate_gaits, nominal_params, param_bounds
from rungait.objectives import _FLOOR_TOL, EvaluationOptions, _nanmax, _nanmin, _score, evaluate_trajectory
from rungait.problems import domain_knowledge_params
from rungait.robot import default_robot

ROBOT = default_robot()
UNREACHABLE = np.array([0.07, 0.07, 0.14, 0.30, 0.03, 0.5])


@pytest.fixture(scope="module")
def traj():
    lo, hi = param_bounds(ROBOT)
    x = np.vstack([nominal_params(ROBOT), UNREACHABLE, np.asarray(domain_knowledge_params())[:12],
                   lo + (hi - lo) * np.random.default_rng(7).random((10, 6))])
    return generate_gaits(x, ROBOT)


@pytest.fixture(scope="module")
def traj_nan(traj):
    """Some samples with a non-finite joint acceleration: NaN torques, wrenches, power and ZMP there."""
    qdd = np.array(traj.qdd)
    qdd[1, 5:40, 3] = np.nan
    qdd[3, 200, 0] = np.inf
    qdd[4, :, 2] = np.nan  # a whole gait
    return dataclasses.replace(traj, qdd=qdd)


def _reference_analysis(motion, robot, dt, friction_model="pivot", mu=None, fz_min_fraction=0.01):
    """analyse_motion as it was, from the public numpy functions."""
    inv = inverse_dynamics(motion, robot)
    contact = np.asarray(motion.contact, dtype=bool)
    weight = inv.total_mass * inv.gravity
    valid = zmp_mask(inv.ground_wrench, contact, fz_min_fraction * weight)
    zmp = zmp_from_wrench(inv.ground_wrench, valid)
    pm = inv.pointmass_wrench
    zmp_pm = zmp_from_wrench(pm, valid)
    fric = friction_moment_limit(inv.contact_wrench, inv.sole_center, inv.sole_rot, zmp,
                                 robot.mu if mu is None else mu, robot.sole_half_sizes, friction_model)
    poly = support_polygon(inv.sole_pos, inv.sole_rot, contact, robot.sole_rectangle, inv.sole_center)
    fl = flight_residual(inv.ground_wrench, inv.com, ~contact.any(axis=-1), dt, weight)
    return {
        "zmp_valid": valid, "zmp": zmp, "zmp_pointmass": zmp_pm, "yaw_moment": yaw_moment(inv.ground_wrench, zmp),
        "yaw_moment_pointmass": yaw_moment(pm, zmp_pm), "lower": fric.lower, "upper": fric.upper,
        "limit": fric.limit, "vertices": poly.vertices, "count": poly.count, "center": poly.center,
        "zmp_margin": signed_distance(poly, zmp), "force": fl.force, "moment": fl.moment,
        "force_integral": fl.force_integral, "moment_integral": fl.moment_integral,
        "flight_duration": fl.flight_duration, "relative": fl.relative,
    }


def _fields(dyn):
    f, p, fl = dyn.friction, dyn.support, dyn.flight
    return {
        "zmp_valid": dyn.zmp_valid, "zmp": dyn.zmp, "zmp_pointmass": dyn.zmp_pointmass,
        "yaw_moment": dyn.yaw_moment, "yaw_moment_pointmass": dyn.yaw_moment_pointmass, "lower": f.lower,
        "upper": f.upper, "limit": f.limit, "vertices": p.vertices, "count": p.count, "center": p.center,
        "zmp_margin": dyn.zmp_margin, "force": fl.force, "moment": fl.moment, "force_integral": fl.force_integral,
        "moment_integral": fl.moment_integral, "flight_duration": fl.flight_duration, "relative": fl.relative,
    }


def _assert_same(new, ref):
    assert new.keys() == ref.keys()
    for k in ref:
        a, b = np.asarray(new[k]), np.asarray(ref[k])
        assert a.shape == b.shape and a.dtype == b.dtype, k
        if a.dtype.kind == "f":
            np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=k)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=0, equal_nan=True, err_msg=k)


def test_the_gaits_have_every_kind_of_sample(traj):
    contact = np.asarray(traj.contact)
    assert (~contact.any(axis=-1)).any() and contact.all(axis=-1).any() and (contact.sum(axis=-1) == 1).any()


@pytest.mark.parametrize("settings", [{}, {"friction_model": "cwc"}, {"fz_min_fraction": 0.6}, {"mu": 0.3}],
                         ids=lambda s: ",".join(f"{k}={v}" for k, v in s.items()) or "default")
@pytest.mark.parametrize("which", ["finite", "nan"])
def test_analysis_matches_the_numpy_functions(traj, traj_nan, settings, which):
    tr = traj if which == "finite" else traj_nan
    ref = _reference_analysis(tr, ROBOT, tr.dt, **settings)
    new = _fields(analyse_motion(tr, ROBOT, tr.dt, **settings))
    _assert_same(new, ref)
    if settings.get("fz_min_fraction"):  # the threshold masks some contact samples
        assert (np.asarray(tr.contact).any(axis=-1) & ~new["zmp_valid"]).any()


def _reference_score(traj, dyn, margin, rb, opts):
    """objectives._score as it was, in numpy."""
    X, Y = rb.sole_half_sizes
    mu = rb.mu if opts.mu is None else opts.mu
    weight = dyn.inverse.total_mass * dyn.inverse.gravity
    a, b = opts.zmp_weights if opts.zmp_weights is not None else (Y / (X + Y), X / (X + Y))
    duration = float(traj.t[-1] - traj.t[0])
    dt, valid = dyn.dt, dyn.zmp_valid
    full = opts.model == "full"
    zmp = dyn.zmp if full else dyn.zmp_pointmass
    yaw = dyn.yaw_moment if full else dyn.yaw_moment_pointmass
    p = dyn.abs_power
    j_e = dt * (p.sum(axis=-1) - 0.5 * (p[:, 0] + p[:, -1])) / duration if duration > 0 else p.mean(axis=-1)
    r = np.abs(zmp - dyn.support.center)
    n_valid = valid.sum(axis=-1)
    denom = np.where(n_valid > 0, n_valid, np.nan)
    j_h = (a * np.where(valid, r[..., 0], 0.0).sum(axis=-1) + b * np.where(valid, r[..., 1], 0.0).sum(axis=-1)) / denom
    j_v = masked_integral(np.where(valid, yaw, 0.0) ** 2, valid, dt)
    fr = dyn.friction
    g_zmp = -_nanmin(margin) / Y
    g_yaw = _nanmax(np.maximum(yaw - fr.upper, fr.lower - yaw)) / (mu * pivot_radius(X, Y) * weight)
    in_contact = np.asarray(traj.contact).any(axis=-1)
    fz = dyn.ground_wrench[..., 2]
    g_fz = np.where(in_contact, opts.fz_min_fraction * weight - fz, -np.inf).max(axis=-1) / weight
    lo, hi = rb.joint_limits()
    mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    g_joint = ((np.abs(traj.q - mid).max(axis=1) - half) / (hi - lo)).max(axis=-1)
    g_reach = np.asarray(traj.reach_violation).reshape(traj.n, -1).max(axis=-1) / Y
    z = np.asarray(traj.sole_pos)[..., 2]
    g_clear = np.where(~np.asarray(traj.contact), opts.min_clearance - _FLOOR_TOL - z,
                       -np.inf).reshape(traj.n, -1).max(axis=-1) / Y
    g_zmp = np.where(n_valid > 0, g_zmp, np.nan)
    g_yaw = np.where(n_valid > 0, g_yaw, np.nan)
    cols = [g_zmp, g_yaw, g_fz, g_joint, g_reach, g_clear, np.zeros(traj.n)]
    if opts.flight_tolerance is not None:
        cols.append(dyn.flight.relative - opts.flight_tolerance)
    constraints = np.stack(cols, axis=-1)
    return np.stack([j_e, j_h, j_v], axis=-1), np.where(np.isneginf(constraints), -1.0, constraints)


@pytest.mark.parametrize("settings", [{}, {"model": "pointmass"}, {"friction_model": "cwc"}, {"flight_tolerance": 0.1},
                                      {"fz_min_fraction": 0.6, "min_clearance": 0.02}],
                         ids=lambda s: ",".join(f"{k}={v}" for k, v in s.items()) or "default")
@pytest.mark.parametrize("which", ["finite", "nan"])
def test_score_matches_the_numpy_code(traj, traj_nan, settings, which):
    tr = traj if which == "finite" else traj_nan
    opts = EvaluationOptions(**settings)
    dyn = analyse_motion(tr, ROBOT, tr.dt, friction_model=opts.friction_model, mu=opts.mu,
                         fz_min_fraction=opts.fz_min_fraction)
    margin = dyn.zmp_margin if opts.model == "full" else signed_distance(dyn.support, dyn.zmp_pointmass)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        obj, con = _score(tr, dyn, margin, ROBOT, opts)
        ref_obj, ref_con = _reference_score(tr, dyn, margin, ROBOT, opts)
    np.testing.assert_array_equal(np.isnan(obj), np.isnan(ref_obj))
    np.testing.assert_array_equal(np.isnan(con), np.isnan(ref_con))
    np.testing.assert_allclose(obj, ref_obj, rtol=1e-12, atol=0, equal_nan=True)
    np.testing.assert_allclose(con, ref_con, rtol=1e-12, atol=0, equal_nan=True)
    if which == "nan":
        assert not np.isfinite(obj).all()


def test_single_sample_procedure(traj):
    one = dataclasses.replace(traj, **{k: np.asarray(getattr(traj, k))[:, :1] for k in (
        "base_pos", "base_rot", "base_quat", "base_lin_vel", "base_ang_vel", "base_lin_acc", "base_ang_acc", "q",
        "qd", "qdd", "contact", "sole_pos", "sole_vel", "sole_acc", "reach_violation")}, t=traj.t[:1])
    _assert_same(_fields(analyse_motion(one, ROBOT, 0.0)), _reference_analysis(one, ROBOT, 0.0))
    ev = evaluate_trajectory(one)
    assert ev.objectives.shape == (traj.n, 3)


def test_thread_count_does_not_change_a_bit(traj):
    big = generate_gaits(np.repeat(np.asarray(domain_knowledge_params())[:10], 2, axis=0), ROBOT)
    n0 = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _fields(analyse_motion(big, ROBOT, big.dt))
        numba.set_num_threads(n0)
        many = _fields(analyse_motion(big, ROBOT, big.dt))
    finally:
        numba.set_num_threads(n0)
    for k in one:
        np.testing.assert_array_equal(one[k], many[k], err_msg=k)


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 127, 128, 129, 136, 481, 961, 4801, 20011])
def test_pairwise_sum_is_numpys(n):
    rng = np.random.default_rng(n)
    x = rng.standard_normal(n + 5) * np.exp(4 * rng.standard_normal(n + 5))
    assert pairwise_sum(x, 3, n) == x[3:3 + n].sum()
