"""The MJCF sole contact: the torsional coefficient's derivation, and what MuJoCo actually does with it."""

import math

import numpy as np
import pytest

from rungait.dynamics.friction import pivot_radius
from rungait.robot import default_robot, rectangle_mean_distance
from rungait.robot.mjcf import sole_contact
from rungait.sim import SimOptions

mujoco = pytest.importorskip("mujoco")

ROBOT = default_robot()
MU = 0.6
# the plant's contact stiffness and step: the robot file's solref time constant, the default 0.5 ms plant step
SOLREF = f'solref="{ROBOT.contact_time_constant!r} 1"'
PLANT_STEP = SimOptions().plant_step


def test_rectangle_mean_distance_is_the_friction_module_pivot_radius():
    X, Y = 0.06, 0.035
    assert rectangle_mean_distance(X, Y) == pivot_radius(X, Y)
    g = (np.arange(4000) + 0.5) / 4000 * 2 - 1
    px, py = np.meshgrid(X * g, Y * g)
    assert rectangle_mean_distance(X, Y) == pytest.approx(np.hypot(px, py).mean(), rel=1e-6)


@pytest.mark.parametrize("grid", [(1, 1), (4, 3), (8, 5), (12, 7)])
def test_grid_torsion_makes_the_uniform_pressure_spin_capacity_exact(grid):
    """Each point resists up to f_n μ √(r² + k_t²) (elliptic cone); their mean is the sole's k."""
    c = sole_contact(ROBOT, grid)
    x0, x1, y0, y1 = ROBOT.sole_rectangle
    k = rectangle_mean_distance(0.5 * (x1 - x0), 0.5 * (y1 - y0))
    r = np.hypot(c.points[:, 0] - 0.5 * (x0 + x1), c.points[:, 1] - 0.5 * (y0 + y1))
    assert c.points.shape == (grid[0] * grid[1], 2)
    assert np.mean(np.sqrt(r**2 + c.torsion_length**2)) == pytest.approx(k, rel=1e-12)
    assert 0 < c.torsion_length <= k
    assert c.torsional_coefficient(MU) == pytest.approx(MU * c.torsion_length, rel=1e-15)
    # cell centres: the contact hull is the sole inset by half a cell
    assert c.points[:, 0].min() == pytest.approx(x0 + 0.5 * (x1 - x0) / grid[0], abs=1e-15)
    assert c.points[:, 1].max() == pytest.approx(y1 - 0.5 * (y1 - y0) / grid[1], abs=1e-15)


def test_a_single_point_needs_all_of_k_as_torsion():
    assert sole_contact(ROBOT, (1, 1)).torsion_length == pytest.approx(
        rectangle_mean_distance(*ROBOT.sole_half_sizes), rel=1e-9)


def test_bad_grid_is_refused():
    with pytest.raises(ValueError, match="at least one point"):
        sole_contact(ROBOT, (0, 3))


def _sole_block(grid):
    """A free 1.8 kg sole on the floor, with the contact geoms the MJCF writer gives the robot's soles."""
    xml = ROBOT.to_mjcf(sole_grid=grid)
    spec = mujoco.MjSpec.from_string(xml)
    m = spec.compile()
    foot = m.body("l_foot")
    geoms = [m.geom(i) for i in range(m.ngeom) if m.geom_bodyid[i] == foot.id and m.geom_contype[i]]
    c = sole_contact(ROBOT, grid)
    x0, x1, y0, y1 = ROBOT.sole_rectangle
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    parts = []
    for g in geoms:
        size = " ".join(repr(float(v)) for v in g.size[: 1 if g.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE else 3])
        pos = [float(v) for v in np.array(g.pos) + [0.0, 0.0, ROBOT.ankle_height]]
        kind = "sphere" if g.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE else "box"
        parts.append(f'<geom type="{kind}" size="{size}" pos="{pos[0]!r} {pos[1]!r} {pos[2]!r}" '
                     f'friction="{MU} {c.torsional_coefficient(MU)!r} 0" condim="4" {SOLREF}/>')
    return f"""<mujoco><option timestep="{PLANT_STEP!r}" cone="elliptic" integrator="implicitfast" impratio="10"/>
    <worldbody><geom type="plane" size="1 1 .1" friction="{MU} {c.torsional_coefficient(MU)!r} 0" condim="4"
    {SOLREF}/>
    <body pos="{-cx!r} {-cy!r} 0"><freejoint/>
    <inertial pos="{cx!r} {cy!r} 0.01" mass="1.8" diaginertia="0.01 0.01 0.01"/>{"".join(parts)}</body>
    </worldbody></mujoco>"""


def _spin_rate(xml, torque):
    """Mean spin rate [rad/s] of the block over 0.3 s under a yaw torque held for 0.6 s, in units of μ F_z k."""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    k = rectangle_mean_distance(*ROBOT.sole_half_sizes)
    settle, hold = round(0.3 / m.opt.timestep), round(0.6 / m.opt.timestep)
    for _ in range(settle):
        mujoco.mj_step(m, d)
    d.xfrc_applied[1, 5] = torque * MU * 1.8 * 9.81 * k
    rates = []
    for i in range(hold):
        mujoco.mj_step(m, d)
        if i >= hold // 2:
            rates.append(d.qvel[5])
    return float(np.mean(rates))


def test_mujoco_spin_limit_of_the_grid_and_of_the_box():
    """Measured, not assumed (the plant's contact: 2 ms solref, 0.5 ms step). The grid holds below the
    uniform-pressure limit μ F_z k (a creep of 5e-5 rad/s at 0.95) and starts to spin just above it (4e-4 rad/s at
    1.05, 8e-4 at 1.1, 3e-3 at 1.2, 8e-3 at 1.4: MuJoCo's regularised friction lets it slide faster as the torque
    grows). The plain box, on its four corners, holds to about μ F_z √(r_c² + k²) = 2.12 μ F_z k for this sole and
    then spins freely."""
    grid = _sole_block((8, 5))
    creep = _spin_rate(grid, 0.95)
    assert creep < 2e-4
    assert _spin_rate(grid, 1.10) > 5 * creep
    assert _spin_rate(grid, 1.40) > 5e-3
    X, Y = ROBOT.sole_half_sizes
    k = rectangle_mean_distance(X, Y)
    corner = math.hypot(math.hypot(X, Y), k) / k
    box = _sole_block(None)
    assert _spin_rate(box, 0.95 * corner) < 5e-3
    assert _spin_rate(box, 1.05 * corner) > 0.5


def test_exported_model_carries_the_derived_friction():
    m = mujoco.MjModel.from_xml_string(ROBOT.to_mjcf(friction=0.3))
    c = sole_contact(ROBOT)
    points = [i for i in range(m.ngeom) if m.geom(i).name.startswith("l_sole_c")]
    assert len(points) == len(c.points) == 40
    for i in points:
        np.testing.assert_allclose(m.geom_friction[i], [0.3, 0.3 * c.torsion_length, 0.0], rtol=1e-15)
        assert m.geom_condim[i] == 4 and m.geom_contype[i] == 1
    np.testing.assert_allclose(m.geom("floor").friction, [0.3, 0.3 * c.torsion_length, 0.0], rtol=1e-15)
    # the points sit on the sole plane, 4 cm under the ankle
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    bottoms = d.geom_xpos[points, 2] - m.geom_size[points, 0]
    np.testing.assert_allclose(bottoms - d.site("l_sole").xpos[2], 0.0, atol=1e-15)
    # visual geoms never collide
    contact_names = ("l_sole_c", "r_sole_c")
    visual = [i for i in range(m.ngeom) if m.geom_bodyid[i] > 0 and not m.geom(i).name.startswith(contact_names)]
    assert visual and all(m.geom_contype[i] == 0 and m.geom_conaffinity[i] == 0 for i in visual)
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.nu == 12
