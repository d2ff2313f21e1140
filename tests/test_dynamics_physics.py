"""Physical checks of the dynamics that need no reference library: statics, sagittal motion, friction models,
support polygons, masking, the double-support split and the flight residual."""

from __future__ import annotations

import types

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from rungait.dynamics import (
    analyse_motion,
    cwc_yaw_bounds,
    double_support_share,
    friction_moment_limit,
    pivot_radius,
    signed_distance,
    support_polygon,
)
from rungait.robot import default_robot

ROBOT = default_robot()
M = ROBOT.total_mass
G = ROBOT.gravity


def motion(n=1, t=1, contact=(True, True)):
    z3 = np.zeros((n, t, 3))
    return types.SimpleNamespace(
        base_pos=z3 + [0.1, -0.02, 0.3], base_rot=np.broadcast_to(np.eye(3), (n, t, 3, 3)).copy(),
        base_lin_vel=z3.copy(), base_ang_vel=z3.copy(), base_lin_acc=z3.copy(), base_ang_acc=z3.copy(),
        q=np.zeros((n, t, 12)), qd=np.zeros((n, t, 12)), qdd=np.zeros((n, t, 12)),
        contact=np.broadcast_to(np.array(contact, dtype=bool), (n, t, 2)).copy(),
    )


def crouch(q, side, hip=-0.3, knee=0.6):
    o = 0 if side == "l" else 6
    q[..., o + 2], q[..., o + 3], q[..., o + 4] = hip, knee, -(hip + knee)


@pytest.mark.parametrize("contact", [(True, True), (True, False), (False, True)])
def test_standing_still_is_static(contact):
    mot = motion(1, 3, contact)
    crouch(mot.q, "l")
    crouch(mot.q, "r", hip=-0.1, knee=0.3)
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    w = dyn.ground_wrench
    assert np.all(w[..., 2] == pytest.approx(M * G, rel=1e-15, abs=0))
    assert np.all(w[..., :2] == 0.0)
    np.testing.assert_allclose(dyn.zmp, dyn.inverse.com[..., :2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(dyn.yaw_moment, 0.0, atol=1e-15)
    np.testing.assert_allclose(dyn.zmp_pointmass, dyn.zmp, atol=0)
    assert np.all(dyn.power == 0.0)
    assert np.all(dyn.flight.force == 0.0)


def test_standing_symmetric_double_support_splits_evenly():
    mot = motion()
    mot.base_pos[:] = [0.0, 0.0, 0.3]
    crouch(mot.q, "l")
    crouch(mot.q, "r")
    inv = analyse_motion(mot, ROBOT, dt=0.01).inverse
    cw = inv.contact_wrench[0, 0]
    np.testing.assert_allclose(cw[0, 2], 0.5 * M * G, rtol=1e-14)
    np.testing.assert_allclose(cw[1, 2], 0.5 * M * G, rtol=1e-14)
    # mirrored legs: pitch torques equal, roll/yaw torques opposite
    tl, tr = inv.tau[0, 0, :6], inv.tau[0, 0, 6:]
    np.testing.assert_allclose(tl[[2, 3, 4]], tr[[2, 3, 4]], atol=1e-13)
    np.testing.assert_allclose(tl[[0, 1, 5]], -tr[[0, 1, 5]], atol=1e-13)
    assert tl[3] < -0.1  # the bent knee carries weight: an extension (negative) torque against flexion


def sagittal_motion(t):
    """Base pitching and moving in x-z, legs swinging in opposite phase; every angular velocity is along y."""
    n = t.size
    mot = motion(1, n, (True, False))
    th, thd, thdd = 0.2 * np.sin(3 * t), 0.6 * np.cos(3 * t), -1.8 * np.sin(3 * t)
    mot.base_rot[0] = Rotation.from_rotvec(np.outer(th, [0, 1, 0])).as_matrix()
    mot.base_ang_vel[0, :, 1], mot.base_ang_acc[0, :, 1] = thd, thdd
    mot.base_pos[0, :, 0] = 0.5 * t
    mot.base_pos[0, :, 2] = 0.3 + 0.02 * np.cos(5 * t)
    mot.base_lin_vel[0, :, 0] = 0.5
    mot.base_lin_acc[0, :, 2] = -0.5 * np.cos(5 * t)
    for j, (amp, ph) in {2: (0.5, 0.0), 3: (0.4, 1.0), 4: (0.3, 2.0), 8: (-0.5, 0.3), 9: (0.6, 0.1)}.items():
        w = 6.0
        mot.q[0, :, j] = 0.3 + amp * np.sin(w * t + ph)
        mot.qd[0, :, j] = amp * w * np.cos(w * t + ph)
        mot.qdd[0, :, j] = -amp * w * w * np.sin(w * t + ph)
    return mot


def test_sagittal_motion_pointmass_yaw_equals_full_yaw():
    dyn = analyse_motion(sagittal_motion(np.linspace(0, 1, 50)), ROBOT, dt=0.02)
    assert dyn.zmp_valid.all()
    assert np.max(np.abs(dyn.yaw_moment)) > 0.05  # asymmetric leg swing makes a real yaw moment
    np.testing.assert_allclose(dyn.yaw_moment_pointmass, dyn.yaw_moment, rtol=0, atol=1e-13)
    np.testing.assert_allclose(dyn.zmp_pointmass[..., 1], dyn.zmp[..., 1], rtol=0, atol=1e-14)
    # the sagittal rotational inertia does move the x-ZMP
    assert np.max(np.abs(dyn.zmp_pointmass[..., 0] - dyn.zmp[..., 0])) > 1e-4


def test_pivot_radius_is_the_mean_distance_of_the_sole():
    X, Y = 0.05, 0.03
    k = pivot_radius(X, Y)
    assert k == pytest.approx(0.0312, abs=5e-5)
    n = 2000  # midpoint rule over the rectangle
    x = (np.arange(n) + 0.5) / n * 2 * X - X
    y = (np.arange(n) + 0.5) / n * 2 * Y - Y
    numeric = np.hypot(x[:, None], y[None, :]).mean()
    assert k == pytest.approx(numeric, rel=1e-6)


def test_cwc_reduces_to_mu_x_plus_y_fz_without_tangential_force():
    mu, X, Y, fz = 0.6, 0.05, 0.03, 37.0
    tmin, tmax = cwc_yaw_bounds(np.array([0.0, 0.0, fz]), np.zeros(3), mu, X, Y)
    assert tmax == pytest.approx(mu * (X + Y) * fz, rel=1e-15)
    assert tmin == pytest.approx(-mu * (X + Y) * fz, rel=1e-15)
    # tangential force uses up friction: the bound shrinks
    tmin2, tmax2 = cwc_yaw_bounds(np.array([5.0, 0.0, fz]), np.zeros(3), mu, X, Y)
    assert tmax2 == pytest.approx(mu * (X + Y) * fz - Y * 5.0) and tmin2 == pytest.approx(-tmax2)


def test_friction_limit_of_a_centred_vertical_load():
    fz = M * G
    c = np.array([0.2, 0.05, 0.0])
    cw = np.zeros((1, 1, 2, 6))
    cw[0, 0, 0, 2] = fz
    cw[0, 0, 0, 3:] = np.cross(c, [0, 0, fz])
    centres = np.array([[[c, c + [0, -0.08, 0]]]])
    rot = np.broadcast_to(np.eye(3), (1, 1, 2, 3, 3))
    zmp = c[None, None, :2]
    piv = friction_moment_limit(cw, centres, rot, zmp, ROBOT.mu, ROBOT.sole_half_sizes, "pivot")
    cwc = friction_moment_limit(cw, centres, rot, zmp, ROBOT.mu, ROBOT.sole_half_sizes, "cwc")
    X, Y = ROBOT.sole_half_sizes
    assert piv.limit[0, 0] == pytest.approx(ROBOT.mu * pivot_radius(X, Y) * fz, rel=1e-14)
    assert cwc.limit[0, 0] == pytest.approx(ROBOT.mu * (X + Y) * fz, rel=1e-14)
    assert cwc.upper[0, 0] == pytest.approx(-cwc.lower[0, 0], rel=1e-14)
    with pytest.raises(ValueError, match="friction model"):
        friction_moment_limit(cw, centres, rot, zmp, ROBOT.mu, ROBOT.sole_half_sizes, "coulomb")


def test_yaw_slip_is_reported_against_the_limit():
    dyn = analyse_motion(sagittal_motion(np.linspace(0, 1, 50)), ROBOT, dt=0.02, friction_model="pivot")
    margin = dyn.friction.margin(dyn.yaw_moment)
    np.testing.assert_allclose(margin, dyn.friction.limit - np.abs(dyn.yaw_moment), atol=1e-15)
    rigid = analyse_motion(sagittal_motion(np.linspace(0, 1, 50)), ROBOT, dt=0.02)  # the default
    assert rigid.friction.model == "rigid"
    fr = rigid.friction
    np.testing.assert_allclose(fr.margin(rigid.yaw_moment),
                               np.minimum(fr.upper - rigid.yaw_moment, rigid.yaw_moment - fr.lower), atol=1e-15)
    ok = np.isfinite(fr.limit)
    assert ok.any() and (fr.limit[ok] <= dyn.friction.limit[ok] * (1 + 1e-12)).all()  # never above the pivot one


def _polygon(sole_xy, contact):
    n = 1
    sole_pos = np.zeros((n, 1, 2, 3))
    sole_pos[0, 0, :, :2] = sole_xy
    rot = np.broadcast_to(np.eye(3), (n, 1, 2, 3, 3))
    return support_polygon(sole_pos, rot, np.array([[contact]]), ROBOT.sole_rectangle)


def test_single_support_polygon_is_the_sole_rectangle():
    poly = _polygon([[0.0, 0.04], [0.3, -0.04]], (True, False))
    assert poly.count[0, 0] == 4
    x0, x1, y0, y1 = ROBOT.sole_rectangle
    np.testing.assert_allclose(np.sort(poly.vertices[0, 0, :4, 0]), [x0, x0, x1, x1])
    np.testing.assert_allclose(poly.center[0, 0], [0.5 * (x0 + x1), 0.04])
    d = signed_distance(poly, np.array([[[0.5 * (x0 + x1), 0.04]]]))  # sole centre: half the width to the edge
    assert d[0, 0] == pytest.approx(ROBOT.sole_half_sizes[1], abs=1e-15)
    d = signed_distance(poly, np.array([[[x1 + 0.03, 0.04 + y1 + 0.04]]]))  # outside, off a corner
    assert d[0, 0] == pytest.approx(-0.05, abs=1e-15)


def test_double_support_polygon_is_the_convex_hull():
    soles = np.array([[0.0, 0.04], [0.12, -0.04]])
    poly = _polygon(soles, (True, True))
    x0, x1, y0, y1 = ROBOT.sole_rectangle
    corners = np.array([[s[0] + x, s[1] + y] for s in soles for x in (x0, x1) for y in (y0, y1)])
    hull = ConvexHull(corners)
    assert poly.count[0, 0] == len(hull.vertices) == 6
    rng = np.random.default_rng(0)
    pts = rng.uniform(corners.min(0), corners.max(0), size=(200, 2))
    expected = -np.max(pts @ hull.equations[:, :2].T + hull.equations[:, 2], axis=1)  # inside distance
    inside = expected > 0
    pp = np.broadcast_to(poly.vertices, (200, 1, 8, 2)), np.broadcast_to(poly.count, (200, 1))
    polys = type(poly)(pp[0], pp[1], np.zeros((200, 1, 2)))
    d = signed_distance(polys, pts[:, None, :])[:, 0]
    assert inside.sum() > 50
    np.testing.assert_allclose(d[inside], expected[inside], atol=1e-14)
    assert np.all(d[~inside] <= 0)
    # the point between the two feet, outside both soles, is inside the double-support polygon
    assert signed_distance(poly, np.array([[[0.06, 0.0]]]))[0, 0] > 0


def test_flight_has_no_polygon_no_zmp_and_a_residual():
    mot = motion(1, 4, (False, False))
    mot.base_lin_acc[..., 2] = -G  # ballistic: every body falls freely, nothing needed from the ground
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    assert np.all(np.isnan(dyn.zmp)) and np.all(np.isnan(dyn.yaw_moment)) and np.all(np.isnan(dyn.zmp_margin))
    assert np.all(dyn.support.count == 0)
    np.testing.assert_allclose(dyn.flight.force, 0.0, atol=1e-12)
    np.testing.assert_allclose(dyn.flight.moment, 0.0, atol=1e-12)
    mot.base_lin_acc[..., 2] = 0.0  # hovering: the plan needs the full weight from nowhere
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    np.testing.assert_allclose(dyn.flight.force, M * G, rtol=1e-14)
    np.testing.assert_allclose(dyn.flight.force_integral, 4 * 0.01 * M * G, rtol=1e-14)
    np.testing.assert_allclose(dyn.flight.relative, 1.0, rtol=1e-14)


def test_zmp_is_masked_when_the_ground_would_have_to_pull():
    mot = motion(1, 2, (True, False))
    mot.base_lin_acc[0, 0, 2] = -2 * G  # accelerating down faster than gravity: f_z < 0
    dyn = analyse_motion(mot, ROBOT, dt=0.01)
    assert dyn.inverse.ground_wrench[0, 0, 2] < 0
    assert not dyn.zmp_valid[0, 0] and dyn.zmp_valid[0, 1]
    assert np.isnan(dyn.zmp[0, 0]).all() and np.isnan(dyn.friction.limit[0, 0])


def test_double_support_share_projects_the_zmp():
    assert double_support_share(0.05, 0.0, 0.0, 0.04, 0.1, -0.04) == pytest.approx(0.5)
    assert double_support_share(0.1, -0.04, 0.0, 0.04, 0.1, -0.04) == pytest.approx(1.0)
    assert double_support_share(-1.0, 0.0, 0.0, 0.04, 0.1, -0.04) == 0.0
    assert double_support_share(0.0, 0.0, 0.0, 0.0, 0.0, 0.0) == 0.5


def test_parallel_and_serial_kernels_agree(monkeypatch):
    """The threaded path (large batches) and the serial one give bit-identical results, sample by sample."""
    import rungait.dynamics.newton_euler as ne
    from rungait.dynamics import inverse_dynamics

    rng = np.random.default_rng(4)
    mot = sagittal_motion(np.linspace(0, 1, 300))
    mot.q = mot.q + rng.normal(scale=0.3, size=mot.q.shape)
    mot.base_ang_vel = rng.normal(size=mot.base_ang_vel.shape)
    mot.contact = rng.random(mot.contact.shape) < 0.5
    serial = inverse_dynamics(mot, ROBOT)
    monkeypatch.setattr(ne, "PARALLEL_MIN_SAMPLES", 16)
    threaded = inverse_dynamics(mot, ROBOT)
    for name in ("tau", "ground_wrench", "contact_wrench", "rotational_moment", "com", "sole_pos"):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(serial, name), err_msg=name)


@settings(max_examples=25, deadline=None)
@given(
    psi=st.floats(-np.pi, np.pi),
    dx=st.floats(-3.0, 3.0),
    dy=st.floats(-3.0, 3.0),
)
def test_moving_the_whole_motion_on_the_floor_changes_nothing_physical(psi, dx, dy):
    """Yawing and sliding the whole motion over the floor leaves torques and M_z unchanged and carries the ZMP."""
    mot = sagittal_motion(np.linspace(0, 1, 20))
    mot.base_ang_vel[..., 2] = 0.3  # make it 3D
    base = analyse_motion(mot, ROBOT, dt=0.05)
    rz = Rotation.from_euler("z", psi).as_matrix()
    moved = types.SimpleNamespace(**vars(mot))
    moved.base_pos = mot.base_pos @ rz.T + [dx, dy, 0.0]
    moved.base_rot = rz @ mot.base_rot
    for k in ("base_lin_vel", "base_ang_vel", "base_lin_acc", "base_ang_acc"):
        setattr(moved, k, getattr(mot, k) @ rz.T)
    dyn = analyse_motion(moved, ROBOT, dt=0.05)
    scale = np.max(np.abs(base.tau))
    np.testing.assert_allclose(dyn.tau, base.tau, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(dyn.ground_wrench[..., :3], base.ground_wrench[..., :3] @ rz.T, atol=1e-11)
    np.testing.assert_allclose(dyn.zmp, base.zmp @ rz[:2, :2].T + [dx, dy], atol=1e-12)
    np.testing.assert_allclose(dyn.yaw_moment, base.yaw_moment, atol=1e-11)
    np.testing.assert_allclose(dyn.friction.limit, base.friction.limit, atol=1e-11)
    np.testing.assert_allclose(dyn.zmp_margin, base.zmp_margin, atol=1e-11)


def test_cwc_bounds_equal_the_four_corner_linear_program():
    """Caron et al.'s closed form is exact for four corner contacts with friction pyramids: the extreme yaw
    moments of that LP, for random admissible (f, τ_x, τ_y), equal τ_min and τ_max."""
    from scipy.optimize import linprog

    mu, fz = ROBOT.mu, 30.0
    X, Y = ROBOT.sole_half_sizes
    corners = np.array([[X, Y], [X, -Y], [-X, -Y], [-X, Y]])
    a_eq = np.zeros((5, 12))  # 4 corners x (f_x, f_y, f_z): total force and the x, y moments about the centre
    a_ub, yaw = [], np.zeros(12)
    for i, (x, y) in enumerate(corners):
        a_eq[0, 3 * i], a_eq[1, 3 * i + 1], a_eq[2, 3 * i + 2] = 1, 1, 1
        a_eq[3, 3 * i + 2], a_eq[4, 3 * i + 2] = y, -x
        yaw[3 * i], yaw[3 * i + 1] = -y, x
        for j in (0, 1):
            for sgn in (1, -1):
                row = np.zeros(12)
                row[3 * i + j], row[3 * i + 2] = sgn, -mu
                a_ub.append(row)
    bounds = [(None, None), (None, None), (0, None)] * 4
    rng = np.random.default_rng(5)
    for _ in range(20):
        f = np.array([*(rng.uniform(-0.5, 0.5, 2) * mu * fz), fz])
        tau = np.array([rng.uniform(-0.5, 0.5) * Y * fz, rng.uniform(-0.5, 0.5) * X * fz, 0.0])
        b_eq = np.array([*f, tau[0], tau[1]])
        lo = linprog(yaw, a_ub, np.zeros(len(a_ub)), a_eq, b_eq, bounds=bounds)
        hi = linprog(-yaw, a_ub, np.zeros(len(a_ub)), a_eq, b_eq, bounds=bounds)
        assert lo.success and hi.success
        tmin, tmax = cwc_yaw_bounds(f, tau, mu, X, Y)
        assert tmin == pytest.approx(lo.fun, abs=1e-9)
        assert tmax == pytest.approx(-hi.fun, abs=1e-9)
