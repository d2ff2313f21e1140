"""The rigid-sole friction model (``friction_model="rigid"``, the default): the pressure shares against scipy's
constrained least squares and against MuJoCo's contact forces, the yaw capacity against the torque at which MuJoCo's
sole starts to spin, and the model in the evaluation (docs/model.md §9)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from rungait.dynamics.friction import (
    friction_moment_limit,
    pivot_radius,
    rigid_sole_pressure,
    rigid_sole_yaw_radius,
    rigid_yaw_bounds,
)
from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot
from rungait.robot.mjcf import sole_contact

ROBOT = default_robot()
SC = sole_contact(ROBOT)
K = pivot_radius(*ROBOT.sole_half_sizes)
CENTRE = SC.points.mean(axis=0)
LO, HI = SC.points.min(axis=0), SC.points.max(axis=0)


def _scipy_shares(points: np.ndarray, cop: np.ndarray) -> np.ndarray:
    """min ½‖p‖² s.t. Σ p = 1, Σ p r = cop, p ≥ 0, by scipy's SLSQP (an independent solver)."""
    a = np.c_[np.ones(len(points)), points]
    b = np.r_[1.0, cop]
    res = minimize(lambda p: 0.5 * p @ p, np.full(len(points), 1.0 / len(points)), jac=lambda p: p,
                   constraints=[{"type": "eq", "fun": lambda p: a.T @ p - b, "jac": lambda p: a.T}],
                   bounds=[(0.0, None)] * len(points), method="SLSQP", options={"ftol": 1e-15, "maxiter": 500})
    assert res.success
    return res.x


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.02, 0.004), (0.045, -0.01), (-0.04, 0.02), (0.05, 0.02)])
def test_shares_are_scipys_constrained_least_squares(offset):
    cop = CENTRE + np.asarray(offset)
    p = rigid_sole_pressure(SC.points, cop)
    np.testing.assert_allclose(p, _scipy_shares(SC.points, cop), atol=1e-6)
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(p @ SC.points, cop, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_shares_meet_the_optimality_conditions_anywhere_in_the_hull(u, v):
    """p ≥ 0, Σ p = 1, centroid at the CoP, and p_i = max(0, λ·(1, x_i, y_i)) for one λ (the KKT conditions of
    the least-squares problem, which determine it uniquely)."""
    cop = LO + np.array([u, v]) * (HI - LO)
    p = rigid_sole_pressure(SC.points, cop)
    assert (p >= 0).all() and p.sum() == pytest.approx(1.0, abs=1e-10)
    np.testing.assert_allclose(p @ SC.points, np.clip(cop, LO + 1e-7, HI - 1e-7), atol=1e-9)
    on = p > 1e-9
    a = np.c_[np.ones(len(SC.points)), SC.points]
    lam, *_ = np.linalg.lstsq(a[on], p[on], rcond=None)
    np.testing.assert_allclose(np.maximum(a @ lam, 0.0), p, atol=1e-9)


def test_yaw_radius_is_the_uniform_limit_at_the_centre_and_falls_towards_the_toe():
    assert rigid_sole_yaw_radius(SC.points, SC.torsion_length, CENTRE) == pytest.approx(K, rel=1e-12)
    np.testing.assert_allclose(rigid_sole_pressure(SC.points, CENTRE), 1.0 / len(SC.points), atol=1e-12)
    kap = [rigid_sole_yaw_radius(SC.points, SC.torsion_length, CENTRE + [dx, 0.004]) / K
           for dx in (0.01, 0.03, 0.045, 0.05)]
    assert 1.0 > kap[0] > kap[1] > kap[2] > kap[3] > 0.3 and kap[3] < 0.6
    assert (rigid_sole_pressure(SC.points, CENTRE + [0.05, 0.004]) == 0).sum() > 10  # the heel has lifted off
    assert rigid_sole_pressure(SC.points, CENTRE + [0.06, 0.0]) is None  # outside the points' hull: it tips
    assert rigid_sole_yaw_radius(SC.points, SC.torsion_length, CENTRE + [0.06, 0.0]) == 0.0
    # between the points' hull and the sole's edge the edge row carries the load; outside the sole the sole tips
    rect = (LO[0] - 0.0075, HI[0] + 0.0075, LO[1] - 0.007, HI[1] + 0.007)
    edge = rigid_sole_yaw_radius(SC.points, SC.torsion_length, [HI[0], CENTRE[1]], rect)
    assert 0.3 * K < edge < 0.6 * K  # the front row alone: its spread across the sole and k_t
    assert rigid_sole_yaw_radius(SC.points, SC.torsion_length, [HI[0] + 0.005, CENTRE[1]], rect) == edge
    assert rigid_sole_yaw_radius(SC.points, SC.torsion_length, [HI[0] + 0.008, CENTRE[1]], rect) == 0.0
    with pytest.raises(ValueError, match="points"):
        rigid_sole_yaw_radius(np.zeros((3, 3)), 0.01, CENTRE)


def _mujoco_foot(mu: float, cop: np.ndarray, mass: float = 3.692):
    """A rigid foot on the robot's sole contact points (the MJCF writer's contact settings: friction, torsion, the
    robot file's contact stiffness, the default plant step), loaded through a CoM above ``cop``."""
    mujoco = pytest.importorskip("mujoco")
    from rungait.sim import SimOptions

    fr = (f'friction="{mu} {mu * SC.torsion_length} 0" condim="4" '
          f'solref="{ROBOT.contact_time_constant!r} 1"')
    pts = "\n".join(f'<geom type="sphere" size="0.001" pos="{x} {y} 0.001" {fr}/>' for x, y in SC.points)
    xml = f"""<mujoco><option timestep="{SimOptions().plant_step!r}" cone="elliptic" impratio="10"
integrator="implicitfast"/>
<worldbody><geom type="plane" size="1 1 0.1" {fr}/>
<body name="foot"><freejoint/><inertial pos="{cop[0]} {cop[1]} 0.3" mass="{mass}" diaginertia="0.01 0.01 0.01"/>
{pts}</body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    return mujoco, model


@pytest.mark.parametrize("offset", [(0.02, 0.0), (0.04, 0.01), (0.035, -0.015)])
def test_mujoco_contact_forces_and_spin_onset_match_the_model(offset):
    """MuJoCo's contact (the plant's: 2 ms solref, 0.5 ms step) settles on the same shares (to 0.5 % of the load),
    and the sole holds 0.9 and 1.0 of μ F_z κ(c) (turning < 0.05° in 0.5 s) but spins at 1.5 of it (> 45°).
    In between the stiff contact alternates stick and slip (at 1.1 and 1.2: 0.3–240° in 0.5 s, not monotonic in
    the torque), so the onset is located to within 1.0–1.5 κ here; the running replays are the finer test."""
    mu, cop = 0.6, CENTRE + np.asarray(offset)
    mujoco, model = _mujoco_foot(mu, cop)
    data = mujoco.MjData(model)
    half_second = round(0.5 / model.opt.timestep)
    for _ in range(3 * half_second):  # settle for 1.5 s
        mujoco.mj_step(model, data)
    w = np.zeros(6)
    measured = np.zeros(len(SC.points))
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, w)
        measured[np.argmin(np.sum((SC.points - data.contact[i].pos[:2]) ** 2, axis=1))] = w[0]
    weight = float(np.sum(model.body_mass)) * 9.81
    assert measured.sum() == pytest.approx(weight, rel=1e-3)
    np.testing.assert_allclose(measured / measured.sum(), rigid_sole_pressure(SC.points, cop), atol=5e-3)
    kappa = rigid_sole_yaw_radius(SC.points, SC.torsion_length, cop)
    turned = {}
    for frac in (0.9, 1.0, 1.5):
        d = mujoco.MjData(model)
        for _ in range(half_second):  # settle
            mujoco.mj_step(model, d)
        d.xfrc_applied[1, 5] = frac * mu * weight * kappa
        for _ in range(half_second):  # 0.5 s under the yaw torque
            mujoco.mj_step(model, d)
        turned[frac] = abs(np.degrees(2.0 * np.arctan2(d.qpos[6], d.qpos[3])))
    assert turned[0.9] < 0.05 and turned[1.0] < 0.05 and turned[1.5] > 45.0


def test_bounds_are_invariant_to_the_soles_heading_and_sum_over_the_feet():
    """A loaded foot turned in yaw keeps its bounds (the CoP turns with it); a second, unloaded foot adds
    nothing; in single support with the ZMP at the foot's CoP the bounds are ±μ F_z κ."""
    mu, fz = 0.6, 30.0
    local = np.array([0.03, 0.01])
    out = []
    for yaw in (0.0, 0.7):
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        origin = np.array([0.3, -0.05, 0.0])
        cop = origin + rot @ np.r_[local, 0.0]
        cw = np.zeros((1, 1, 2, 6))
        cw[0, 0, 0, :3] = [1.0, -2.0, fz]
        cw[0, 0, 0, 3:] = np.cross(cop, cw[0, 0, 0, :3]) + [0.0, 0.0, 0.05]  # force at the CoP + a yaw moment
        so = np.stack([origin, origin + [0.0, 0.1, 0.0]])[None, None]
        sr = np.stack([rot, np.eye(3)])[None, None]
        lo, up = rigid_yaw_bounds(cw, so, sr, cop[None, None, :2], mu, SC.points, SC.torsion_length)
        out.append((lo[0, 0], up[0, 0]))
        fb = friction_moment_limit(cw, so, sr, cop[None, None, :2], mu, ROBOT.sole_half_sizes, "rigid",
                                   sole_origin=so, contact=SC)
        assert fb.upper[0, 0] == up[0, 0] and fb.limit[0, 0] == pytest.approx(up[0, 0], rel=1e-12)
    cap = mu * fz * rigid_sole_yaw_radius(SC.points, SC.torsion_length, local)
    np.testing.assert_allclose(out, [(-cap, cap)] * 2, rtol=1e-9)
    nan = rigid_yaw_bounds(np.zeros((1, 1, 2, 6)), np.zeros((1, 1, 2, 3)), np.tile(np.eye(3), (1, 1, 2, 1, 1)),
                           np.full((1, 1, 2), np.nan), mu, SC.points, SC.torsion_length)
    assert np.isnan(nan[0]).all() and np.isnan(nan[1]).all()


def test_the_plans_critical_friction_under_the_rigid_and_pivot_models():
    """At 1 kHz the nominal gait needs μ = 0.378 with the uniform-pressure (pivot) limit but 0.513 with the rigid
    sole, because its ZMP runs near the toe when the yaw moment peaks; on a floor of μ = 0.45 it therefore violates
    the yaw-friction constraint under the rigid model and meets it under the pivot model."""
    x = np.asarray(nominal_params())
    rigid = evaluate_gaits(x, ROBOT, sample_rate=1000.0, mu=0.45)
    pivot = evaluate_gaits(x, ROBOT, sample_rate=1000.0, friction_model="pivot", mu=0.45)
    assert rigid.options.friction_model == "rigid"
    assert pivot.critical_friction[0] == pytest.approx(0.378, abs=0.003)
    assert rigid.critical_friction[0] == pytest.approx(0.513, abs=0.005)
    assert rigid.constraint_dict()["yaw_friction"] > 0.02 and pivot.constraint_dict()["yaw_friction"] < 0
    assert "yaw_friction" in rigid.violated() and "yaw_friction" not in pivot.violated()
    # the rigid limit is at most the pivot one wherever the ZMP is defined, and equal with the CoP at the centre
    ok = np.isfinite(rigid.friction_moment_limit[0])
    assert (rigid.friction_moment_limit[0][ok] <= pivot.friction_moment_limit[0][ok] * (1 + 1e-9)).all()
    # on a floor just above its own critical friction no sample exceeds the rigid limit (the constraint's bound
    # between samples adds a little at the kinks of κ, where a contact point lifts off)
    at = evaluate_gaits(x, ROBOT, sample_rate=1000.0, mu=float(rigid.critical_friction[0]) * 1.001)
    fr = at.dynamics.friction
    assert np.nanmax(np.fmax(at._yaw - fr.upper, fr.lower - at._yaw)) <= 0.0
    assert at.constraint_dict()["yaw_friction"] < 0.005
