"""MJCF writer: the same tree as the URDF, with a free joint on the trunk, hinge joints with their ranges, a box
sole under each foot, the sole's floor contacts, a ``*_sole`` site under each ankle and one torque actuator per
joint.

**Why the floor contact is a grid of points, not the sole box.** MuJoCo collides a box with a plane at its four
corners. A flat sole on four corner contacts resists spinning with the corners' sliding friction at the corner
lever, μ F_z r_c (r_c = half diagonal, 69 mm for the 12 × 7 cm sole), about twice the uniform-pressure
friction-moment limit μ F_z k (k = mean distance of the sole's points from its centre, 37 mm) that the dynamics
use. The sole is therefore given ``nx × ny`` small contact spheres at the centres of equal cells, which is the
uniform-pressure model discretised: with the load shared evenly the spin resistance is μ F_z·mean(r_i). The
points' own torsional friction (MuJoCo's second friction coefficient, a length) makes up the rest exactly:
with MuJoCo's elliptic cone each point resists up to f_n μ √(r_i² + k_t²) when the sole spins about its centre,
so ``k_t`` solves mean √(r_i² + k_t²) = k and the torsional coefficient is μ k_t. The cost of cell centres is
that the contact points' hull — the support polygon MuJoCo sees — is the sole inset by half a cell.
``sole_grid=None`` writes the plain box contact (condim 4, torsional coefficient μ k) for comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import numpy as np
from scipy.optimize import brentq

from .geometry import rectangle_mean_distance

if TYPE_CHECKING:
    from .model import Robot

__all__ = ["DEFAULT_SOLE_GRID", "SoleContact", "robot_to_mjcf", "sole_contact"]

_AXES = ("1 0 0", "0 1 0", "0 0 1")
DEFAULT_SOLE_GRID = (8, 5)
_POINT_RADIUS = 1e-3  # [m] contact sphere radius: small against the sole, large against MuJoCo's mjMINVAL
_SOLE_THICKNESS = 4e-3  # [m] the visual sole box
_RGBA = {"trunk": "0.45 0.45 0.45 1", "l_": "0.12 0.47 0.71 1", "r_": "0.84 0.15 0.16 1"}  # house style colours


@dataclass(frozen=True)
class SoleContact:
    """The floor contact of one sole.

    Attributes:
        points: (P, 2) contact points ``[x, y]`` in the ``*_sole`` frame [m]; one point, the sole centre, for
            the box contact.
        torsion_length: k_t [m]; MuJoCo's torsional friction coefficient is μ·k_t.
        grid: ``(nx, ny)``, or None for the box contact.
    """

    points: np.ndarray
    torsion_length: float
    grid: tuple[int, int] | None

    def torsional_coefficient(self, mu: float) -> float:
        """MuJoCo's second friction coefficient μ·k_t [m]."""
        return float(mu * self.torsion_length)


def sole_contact(robot: Robot, grid: tuple[int, int] | None = DEFAULT_SOLE_GRID) -> SoleContact:
    """The contact points and torsional length that give the uniform-pressure limit μ F_z k (see the module doc).

    Raises:
        ValueError: a grid with fewer than one point per side.
    """
    x0, x1, y0, y1 = robot.sole_rectangle
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    k = rectangle_mean_distance(*robot.sole_half_sizes)
    if grid is None:
        return SoleContact(points=np.array([[cx, cy]]), torsion_length=k, grid=None)
    nx, ny = (int(v) for v in grid)
    if nx < 1 or ny < 1:
        raise ValueError(f"sole grid {grid!r}: needs at least one point per side")
    gx = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
    gy = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    px, py = np.meshgrid(gx, gy, indexing="ij")
    points = np.stack([px.ravel(), py.ravel()], axis=1)
    r2 = (px.ravel() - cx) ** 2 + (py.ravel() - cy) ** 2
    # mean(r_i) <= k for cell centres (|r| is convex), so the root exists in [0, k].
    gap = float(np.mean(np.sqrt(r2))) - k
    if gap >= 0.0:
        return SoleContact(points=points, torsion_length=0.0, grid=(nx, ny))
    k_t = brentq(lambda s: float(np.mean(np.sqrt(r2 + s * s))) - k, 0.0, k, xtol=1e-15, rtol=1e-15)
    return SoleContact(points=points, torsion_length=float(k_t), grid=(nx, ny))


def _v(values: object) -> str:
    return " ".join(repr(float(x)) for x in values)  # type: ignore[attr-defined]


def robot_to_mjcf(
    robot: Robot,
    *,
    sole_grid: tuple[int, int] | None = DEFAULT_SOLE_GRID,
    friction: float | None = None,
    torque_limit: float | None = None,
    kp: float = 0.0,
    kv: float = 0.0,
    timestep: float = 5e-4,
) -> str:
    """The robot as an MJCF string (MuJoCo ≥ 3).

    Body inertials are the internal model's (the sole pad merged into the foot), so masses and CoMs match the
    URDF as Pinocchio loads it. Visual geoms do not collide; only the sole contacts touch the floor, so the legs
    may pass through each other.

    Args:
        robot: the robot.
        sole_grid: ``(nx, ny)`` contact points per sole, or None for the plain box contact (module doc).
        friction: floor friction μ (default: the robot's); the sole and the floor both get it, so MuJoCo's
            max-combination of geom frictions yields μ.
        torque_limit: |τ| bound of every actuator [N·m]; None for unlimited.
        kp, kv: the actuators' position and velocity gains [N·m/rad], [N·m·s/rad]. Each actuator applies
            ``ctrl − kp q − kv q̇`` (clipped to the torque limit), so ``ctrl = τ_ff + kp q_ref + kv q̇_ref`` is a
            PD servo with feedforward whose damping the ``implicitfast`` integrator treats implicitly. With
            kp = kv = 0 the actuator is a plain motor and ``ctrl`` is the torque.
        timestep: the simulation time step [s]; the default, 0.5 ms, is the replay's plant step (1 kHz control, 2
            plant steps each), at which the sole contact's time constant (``foot.contact_time_constant``, 2 ms for
            the built-in robot) is 4 steps; MuJoCo raises a time constant below 2 steps to 2 steps.
    """
    mu = robot.mu if friction is None else float(friction)
    if not (math.isfinite(mu) and mu > 0):
        raise ValueError(f"friction = {friction!r}: must be a finite number > 0")
    contact = sole_contact(robot, sole_grid)
    mu_t = contact.torsional_coefficient(mu)
    tree = robot.tree
    names = robot.body_names
    lo, hi = robot.joint_limits()
    shapes = robot.body_shapes()
    x0, x1, y0, y1 = robot.sole_rectangle
    children: dict[int, list[int]] = {b: [] for b in range(tree.n_bodies)}
    for b in range(1, tree.n_bodies):
        children[int(tree.parent[b])].append(b)
    # the sole-floor contact's stiffness: the same solref on both geoms, so MuJoCo's mix of the two is exactly it
    # (MuJoCo raises a time constant below 2 timesteps to 2 timesteps)
    friction_attr = (f'friction="{mu!r} {mu_t!r} 0" condim="4" '
                     f'solref="{robot.contact_time_constant!r} 1"')

    def inertial(b: int) -> str:
        i = tree.inertia[b]
        full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
        return f'<inertial pos="{_v(tree.com[b])}" mass="{float(tree.mass[b])!r}" fullinertia="{_v(full)}"/>'

    def geom(b: int) -> str:
        sh = shapes[b]
        pos = _v(sh["com"])
        look = f'contype="0" conaffinity="0" group="1" rgba="{_RGBA[names[b][:2]] if b else _RGBA["trunk"]}"'
        if sh["shape"] == "box":
            half = _v([0.5 * s for s in sh["size"]])
            return f'<geom type="box" size="{half}" pos="{pos}" {look}/>'
        if sh["shape"] == "cylinder":
            r, h = sh["size"]
            return f'<geom type="cylinder" size="{r!r} {0.5 * h!r}" pos="{pos}" {look}/>'
        return f'<geom type="sphere" size="{sh["size"][0]!r}" pos="{pos}" {look}/>'

    def sole(side: str, indent: str) -> list[str]:
        z = -robot.ankle_height
        centre = _v([0.5 * (x0 + x1), 0.5 * (y0 + y1), z + 0.5 * _SOLE_THICKNESS])
        half = _v([0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * _SOLE_THICKNESS])
        if contact.grid is None:
            box = (f'<geom name="{side}_sole_geom" type="box" size="{half}" pos="{centre}" mass="0" '
                   f'{friction_attr} contype="1" conaffinity="0"/>')
            out = [box]
        else:
            out = [f'<geom name="{side}_sole_geom" type="box" size="{half}" pos="{centre}" mass="0" contype="0" '
                   f'conaffinity="0" group="1" rgba="{_RGBA[side + "_"]}"/>']
            for i, (px, py) in enumerate(contact.points):
                out.append(f'<geom name="{side}_sole_c{i}" type="sphere" size="{_POINT_RADIUS!r}" '
                           f'pos="{_v([px, py, z + _POINT_RADIUS])}" mass="0" {friction_attr} contype="1" '
                           'conaffinity="0" group="3"/>')
        out.append(f'<site name="{side}_sole" pos="0 0 {z!r}"/>')
        return [indent + line for line in out]

    def body(b: int, indent: str) -> str:
        out = [f"{indent}<body name={quoteattr(names[b])} pos=\"{_v(tree.joint_origin[b])}\">"]
        out.append(f"{indent}  {inertial(b)}")
        if b == 0:
            out.append(f'{indent}  <freejoint name="root"/>')
        else:
            j = b - 1
            out.append(f'{indent}  <joint name={quoteattr(robot.joint_names[j])} type="hinge" '
                       f'axis="{_AXES[tree.joint_axis[b]]}" range="{_v([lo[j], hi[j]])}" limited="true"/>')
        out.append(f"{indent}  {geom(b)}")
        if names[b].endswith("_foot"):
            out.extend(sole(names[b].split("_")[0], indent + "  "))
        for c in children[b]:
            out.append(body(c, indent + "  "))
        out.append(f"{indent}</body>")
        return "\n".join(out)

    limit = "" if torque_limit is None else f' forcelimited="true" forcerange="{-torque_limit!r} {torque_limit!r}"'
    bias = 'biastype="none"' if kp == 0 and kv == 0 else f'biastype="affine" biasprm="0 {-kp!r} {-kv!r}"'
    actuators = "\n".join(
        f'    <general name={quoteattr(j)} joint={quoteattr(j)} gainprm="1" {bias}{limit}/>' for j in robot.joint_names
    )
    return (
        f"<mujoco model={quoteattr(robot.name)}>\n"
        '  <compiler angle="radian" inertiafromgeom="false"/>\n'
        f'  <option timestep="{timestep!r}" gravity="0 0 {-robot.gravity!r}" integrator="implicitfast" '
        'cone="elliptic" impratio="10"/>\n'
        "  <asset>\n"
        '    <texture name="checker" type="2d" builtin="checker" rgb1="0.85 0.85 0.85" rgb2="0.65 0.65 0.65" '
        'width="64" height="64"/>\n'
        '    <material name="floor" texture="checker" texrepeat="100 100"/>\n'
        "  </asset>\n"
        "  <worldbody>\n"
        '    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>\n'
        f'    <geom name="floor" type="plane" size="5 5 0.1" material="floor" {friction_attr} contype="0" '
        'conaffinity="1"/>\n'
        f"{body(0, '    ')}\n"
        "  </worldbody>\n"
        "  <actuator>\n"
        f"{actuators}\n"
        "  </actuator>\n"
        "</mujoco>\n"
    )
