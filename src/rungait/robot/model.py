"""The robot: one frozen dataclass, loaded from TOML and validated.

The body tree (13 bodies, 12 revolute joints) is fixed by design; only its sizes, masses and limits come from
the file. All frames are parallel to the world at q = 0, so a joint origin is a pure translation in its parent.

Body order (also the URDF order and Pinocchio's joint order)::

    0 trunk (root, floating base; frame at the centre of the two hip joints, CTHJ)
    1..6   l_hip_yaw_link, l_hip_roll_link, l_thigh, l_shank, l_ankle_pitch_link, l_foot
    7..12  r_hip_yaw_link, r_hip_roll_link, r_thigh, r_shank, r_ankle_pitch_link, r_foot

Joint ``j`` (0..11) moves body ``j + 1``. Per leg: hip yaw (z), hip roll (x), hip pitch (y), knee (y),
ankle pitch (y), ankle roll (x). Every angle follows the right-hand rule about its axis: hip pitch < 0 swings
the thigh forward, knee > 0 flexes the knee, ankle pitch > 0 points the toes down; roll > 0 tilts about +x.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..config import load_toml, validate_model
from ..errors import ConfigError
from .geometry import rectangle_mean_distance

__all__ = [
    "JOINT_TYPES",
    "SIDES",
    "KinematicTree",
    "Robot",
    "RobotSpec",
    "default_robot",
    "check_robot",
    "default_robot_path",
    "load_robot",
    "rectangle_mean_distance",
]

SIDES = ("l", "r")
JOINT_TYPES = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
_AXIS = {"hip_yaw": 2, "hip_roll": 0, "hip_pitch": 1, "knee": 1, "ankle_pitch": 1, "ankle_roll": 0}
_MIRRORED = ("hip_yaw", "hip_roll", "ankle_roll")

# Physical ranges of the robot file (documented in docs/model.md, "Robot file"). Numbers are strict: a TOML
# integer is accepted, a bool or a string is not. The ranges keep every derived quantity (inertias, leg IK, the
# spline of the planner) well conditioned; outside them a value is rejected with its key named.
#: gravity [m/s²]: from a small moon to twice Jupiter
GRAVITY_RANGE = (0.5, 50.0)
#: friction coefficient of the sole [-]
FRICTION_RANGE = (0.01, 5.0)
CONTACT_TIME_CONSTANT_RANGE = (1e-4, 0.1)  # [s] MuJoCo solref time constant of the sole on the floor
#: every length and size [m]
LENGTH_RANGE = (0.001, 2.0)
#: every mass [kg]
MASS_RANGE = (1e-5, 1000.0)
#: every joint limit [rad]
ANGLE_RANGE = (-2.0 * math.pi, 2.0 * math.pi)



def _ranged(lo: float, hi: float) -> Any:
    return Field(ge=lo, le=hi, strict=True, allow_inf_nan=False)


NonNeg = Annotated[float, Field(ge=0, le=LENGTH_RANGE[1], strict=True, allow_inf_nan=False)]
Length = Annotated[float, _ranged(*LENGTH_RANGE)]
Mass = Annotated[float, _ranged(*MASS_RANGE)]
Angle = Annotated[float, _ranged(*ANGLE_RANGE)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TrunkSpec(_Strict):
    length: Length
    mass: Mass
    depth: Length
    width: Length


class SegmentSpec(_Strict):
    length: Length
    mass: Mass
    radius: Length


class FootSpec(_Strict):
    ankle_height: Length
    mass: Mass
    sole_length: Length
    sole_width: Length
    ankle_to_heel: NonNeg
    sole_pad_mass: Mass
    contact_time_constant: Annotated[float, _ranged(*CONTACT_TIME_CONSTANT_RANGE)] = 0.002

    @model_validator(mode="after")
    def _consistent(self) -> FootSpec:
        problems = []
        if self.ankle_to_heel >= self.sole_length:
            problems.append(
                f"foot.ankle_to_heel = {self.ankle_to_heel} must be < foot.sole_length = {self.sole_length} "
                "(the ankle must lie above the sole)"
            )
        if self.sole_pad_mass >= self.mass:
            problems.append(f"foot.sole_pad_mass = {self.sole_pad_mass} must be < foot.mass = {self.mass}")
        if problems:
            raise ValueError("; ".join(problems))
        return self


class BracketSpec(_Strict):
    mass: Mass
    radius: Length


class RobotSpec(_Strict):
    """The TOML schema of a robot file (``extra="forbid"``: unknown keys are errors)."""

    name: Annotated[str, Field(strict=True, min_length=1, max_length=200)] = "robot"
    gravity: Annotated[float, _ranged(*GRAVITY_RANGE)] = 9.81
    friction_coefficient: Annotated[float, _ranged(*FRICTION_RANGE)]
    hip_width: Length
    trunk: TrunkSpec
    thigh: SegmentSpec
    shank: SegmentSpec
    foot: FootSpec
    bracket: BracketSpec
    joint_limits: dict[str, tuple[Angle, ...]]
    assumptions: dict[str, Annotated[str, Field(strict=True)]] = {}

    @model_validator(mode="after")
    def _brackets_fit(self) -> RobotSpec:
        problems = []
        if not 2.0 * self.bracket.mass < self.thigh.mass:
            problems.append(f"bracket.mass = {self.bracket.mass}: the thigh carries two brackets and must weigh more "
                            f"than 2 x bracket.mass (thigh.mass = {self.thigh.mass})")
        if not self.bracket.mass < self.shank.mass:
            problems.append(f"bracket.mass = {self.bracket.mass}: the shank carries one bracket and must weigh more "
                            f"(shank.mass = {self.shank.mass})")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @field_validator("joint_limits")
    @classmethod
    def _limits(cls, v: dict[str, tuple[float, ...]]) -> dict[str, tuple[float, ...]]:
        problems = []
        for name in v:
            if name not in JOINT_TYPES:
                problems.append(f"unknown joint {name!r} (use one of {', '.join(JOINT_TYPES)})")
        for name in JOINT_TYPES:
            if name not in v:
                problems.append(f"{name}: missing (add {name} = [lower, upper])")
                continue
            lim = v[name]
            if len(lim) != 2:
                problems.append(f"{name} = {list(lim)}: needs exactly two values [lower, upper]")
            elif not lim[0] < lim[1]:
                problems.append(f"{name} = {list(lim)}: lower bound must be < upper bound (swap or widen them)")
        if problems:
            raise ValueError("; ".join(problems))
        return v

    @model_validator(mode="after")
    def _flight_fits(self) -> RobotSpec:
        # the gait bounds scale with the leg (rungait.gait.param_bounds): the highest flight they allow must fit
        # in the default 0.4 s step (0.8 s cycle) with a stance left (the planner's domain, rungait.gait.params)
        leg = self.thigh.length + self.shank.length + self.foot.ankle_height
        h_max = 0.03 * leg / 0.32
        flight = 2.0 * math.sqrt(2.0 * h_max / self.gravity)
        if not flight < 0.9 * 0.4:
            raise ValueError(
                f"gravity = {self.gravity} m/s² with a leg of {leg:.4g} m (thigh + shank + ankle height): the highest "
                f"flight of the gait bounds (H_f = {h_max:.4g} m) lasts {flight:.3g} s, longer than 0.9 x the "
                "0.4 s step; use a larger gravity or shorter legs")
        return self


@dataclass(frozen=True, eq=False)
class KinematicTree:
    """Array view of the body tree, as the dynamics kernels want it.

    Attributes:
        parent: (B,) parent body index, -1 for the root.
        joint_axis: (B,) axis index 0/1/2 (x/y/z) of the joint moving body b, -1 for the root.
        joint_origin: (B, 3) joint position in the parent frame [m].
        mass: (B,) [kg].
        com: (B, 3) centre of mass in the body frame [m].
        inertia: (B, 3, 3) rotational inertia about the CoM, body axes [kg·m²].
    """

    parent: np.ndarray
    joint_axis: np.ndarray
    joint_origin: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray

    @property
    def n_bodies(self) -> int:
        return int(self.parent.shape[0])


def _box_inertia(m: float, sx: float, sy: float, sz: float) -> np.ndarray:
    return m / 12.0 * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])


def _cylinder_z_inertia(m: float, r: float, h: float) -> np.ndarray:
    ixx = m * (3 * r**2 + h**2) / 12.0
    return np.diag([ixx, ixx, 0.5 * m * r**2])


def _sphere_inertia(m: float, r: float) -> np.ndarray:
    return 0.4 * m * r**2 * np.eye(3)


@dataclass(frozen=True, eq=False)
class Robot:
    """A small humanoid with 6-DoF legs. Built by :func:`load_robot`; immutable.

    Lengths in [m], masses in [kg], angles in [rad]. See ``robots/paper_table1.toml`` for the meaning and source
    of every value.
    """

    spec: RobotSpec
    source: str = "<memory>"
    tree: KinematicTree = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "tree", self._build_tree())

    # --- names -----------------------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def body_names(self) -> tuple[str, ...]:
        legs = ("hip_yaw_link", "hip_roll_link", "thigh", "shank", "ankle_pitch_link", "foot")
        return ("trunk",) + tuple(f"{s}_{b}" for s in SIDES for b in legs)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The 12 joint names in URDF / Pinocchio order, e.g. ``l_hip_yaw`` … ``r_ankle_roll``."""
        return tuple(f"{s}_{j}" for s in SIDES for j in JOINT_TYPES)

    # --- geometry --------------------------------------------------------------------------------------------
    @property
    def gravity(self) -> float:
        return self.spec.gravity

    @property
    def mu(self) -> float:
        """Friction coefficient μ of the sole on the floor [-]."""
        return self.spec.friction_coefficient

    @property
    def contact_time_constant(self) -> float:
        """Time constant of the sole–floor contact in the MuJoCo model [s] (``solref``, critically damped): how
        stiff the floor and the sole pad are (docs/simulation.md, "Contact stiffness")."""
        return self.spec.foot.contact_time_constant

    @property
    def thigh_length(self) -> float:
        return self.spec.thigh.length

    @property
    def shank_length(self) -> float:
        return self.spec.shank.length

    @property
    def ankle_height(self) -> float:
        return self.spec.foot.ankle_height

    @property
    def leg_length(self) -> float:
        """Hip joint to sole with the knee straight [m]."""
        return self.thigh_length + self.shank_length + self.ankle_height

    @property
    def trunk_length(self) -> float:
        """Trunk length from the hip centre up [m]."""
        return self.spec.trunk.length

    @property
    def hip_width(self) -> float:
        """Distance between the two hip joints [m]."""
        return self.spec.hip_width

    @property
    def sole_length(self) -> float:
        """Sole length, heel to toe [m]."""
        return self.spec.foot.sole_length

    def hip_offset(self, side: str) -> np.ndarray:
        """Hip-joint position in the trunk frame [m]; left is +y."""
        return np.array([0.0, (0.5 if side == "l" else -0.5) * self.spec.hip_width, 0.0])

    @property
    def sole_rectangle(self) -> tuple[float, float, float, float]:
        """Sole extent in its ``*_sole`` frame (under the ankle): ``(x_min, x_max, y_min, y_max)`` [m]."""
        f = self.spec.foot
        return (-f.ankle_to_heel, f.sole_length - f.ankle_to_heel, -0.5 * f.sole_width, 0.5 * f.sole_width)

    @property
    def sole_center(self) -> np.ndarray:
        """Sole centre in the sole frame [m]."""
        x0, x1, y0, y1 = self.sole_rectangle
        return np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0])

    @property
    def sole_half_sizes(self) -> tuple[float, float]:
        """Half length X and half width Y of the sole [m]."""
        return 0.5 * self.spec.foot.sole_length, 0.5 * self.spec.foot.sole_width

    @property
    def total_mass(self) -> float:
        return float(self.tree.mass.sum())

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint limits (12,) [rad] in joint order; yaw and roll mirrored on the right leg."""
        lo, hi = [], []
        for side in SIDES:
            for j in JOINT_TYPES:
                a, b = self.spec.joint_limits[j]
                if side == "r" and j in _MIRRORED:
                    a, b = -b, -a
                lo.append(a)
                hi.append(b)
        return np.array(lo), np.array(hi)

    # --- body-level description, shared by the URDF writer and the dynamics ----------------------------------
    def body_shapes(self) -> list[dict[str, Any]]:
        """Per body: mass, com, inertia and the solid shape they come from (``box``/``cylinder``/``sphere``).

        The foot entry describes the foot *without* its sole pad; the pad is listed under ``pad``.
        """
        s = self.spec
        t, th, sh, ft, br = s.trunk, s.thigh, s.shank, s.foot, s.bracket
        bodies: list[dict[str, Any]] = [
            dict(
                shape="box", size=(t.depth, t.width, t.length), com=(0.0, 0.0, 0.5 * t.length),
                mass=t.mass, inertia=_box_inertia(t.mass, t.depth, t.width, t.length),
            )
        ]
        m_box = ft.mass - ft.sole_pad_mass
        # Table 1's link masses include the servo brackets that ride on them (docs/model.md §2): the hip-yaw and
        # hip-roll brackets come out of the thigh, the ankle-pitch bracket out of the shank, so the total is
        # Table 1's 3.692 kg exactly.
        m_thigh = th.mass - 2.0 * br.mass
        m_shank = sh.mass - br.mass
        cx = float(self.sole_center[0])
        for _side in SIDES:
            bracket = dict(shape="sphere", size=(br.radius,), com=(0.0, 0.0, 0.0), mass=br.mass,
                           inertia=_sphere_inertia(br.mass, br.radius))
            bodies += [
                bracket,
                dict(bracket),
                dict(shape="cylinder", size=(th.radius, th.length), com=(0.0, 0.0, -0.5 * th.length),
                     mass=m_thigh, inertia=_cylinder_z_inertia(m_thigh, th.radius, th.length)),
                dict(shape="cylinder", size=(sh.radius, sh.length), com=(0.0, 0.0, -0.5 * sh.length),
                     mass=m_shank, inertia=_cylinder_z_inertia(m_shank, sh.radius, sh.length)),
                dict(bracket),
                dict(shape="box", size=(ft.sole_length, ft.sole_width, ft.ankle_height),
                     com=(cx, 0.0, -0.5 * ft.ankle_height), mass=m_box,
                     inertia=_box_inertia(m_box, ft.sole_length, ft.sole_width, ft.ankle_height),
                     pad=dict(mass=ft.sole_pad_mass, com=(0.0, 0.0, -ft.ankle_height),
                              inertia=_sphere_inertia(ft.sole_pad_mass, 0.005))),
            ]
        return bodies

    def _build_tree(self) -> KinematicTree:
        s = self.spec
        shapes = self.body_shapes()
        nb = len(shapes)
        parent = np.full(nb, -1, dtype=np.int64)
        axis = np.full(nb, -1, dtype=np.int64)
        origin = np.zeros((nb, 3))
        mass = np.zeros(nb)
        com = np.zeros((nb, 3))
        inertia = np.zeros((nb, 3, 3))
        for b, sh in enumerate(shapes):
            m, c, inert = sh["mass"], np.array(sh["com"]), sh["inertia"]
            if "pad" in sh:  # composite of foot box and sole pad, as Pinocchio merges the fixed sole link
                pm, pc, pi = sh["pad"]["mass"], np.array(sh["pad"]["com"]), sh["pad"]["inertia"]
                mt = m + pm
                ct = (m * c + pm * pc) / mt
                inert = _shift(inert, m, c - ct) + _shift(pi, pm, pc - ct)
                m, c = mt, ct
            mass[b], com[b], inertia[b] = m, c, inert
        for k, side in enumerate(SIDES):
            base = 1 + 6 * k
            for j, jt in enumerate(JOINT_TYPES):
                b = base + j
                parent[b] = 0 if j == 0 else b - 1
                axis[b] = _AXIS[jt]
            origin[base] = self.hip_offset(side)
            origin[base + 3] = (0.0, 0.0, -s.thigh.length)
            origin[base + 4] = (0.0, 0.0, -s.shank.length)
        return KinematicTree(parent, axis, origin, mass, com, inertia)

    # --- export --------------------------------------------------------------------------------------------------
    def to_urdf(self) -> str:
        from .urdf import robot_to_urdf

        return robot_to_urdf(self)

    def to_mjcf(self, **options: Any) -> str:
        """MJCF text; ``options`` go to :func:`rungait.robot.mjcf.robot_to_mjcf` (sole contact, gains, limits)."""
        from .mjcf import robot_to_mjcf

        return robot_to_mjcf(self, **options)


def _shift(inertia_c: np.ndarray, m: float, d: np.ndarray) -> np.ndarray:
    """Parallel-axis theorem: inertia about a point at ``-d`` from the CoM."""
    return inertia_c + m * (float(d @ d) * np.eye(3) - np.outer(d, d))


def default_robot_path() -> Path:
    """The packaged copy of ``robots/paper_table1.toml``."""
    return Path(__file__).resolve().parent.parent / "data" / "paper_table1.toml"


def load_robot(path: str | Path | None = None) -> Robot:
    """Load and validate a robot TOML file; ``None`` gives the paper's Table 1 robot.

    Raises:
        ConfigError: listing every invalid field, its value and the fix.
    """
    p = default_robot_path() if path is None else Path(path)
    data = load_toml(p)
    spec = validate_model(RobotSpec, data, source=str(p))
    problems = [
        f"assumptions.{k}: names no field of the robot (use a dotted field name such as 'shank.length')"
        for k in spec.assumptions
        if not _field_exists(data, k)
    ]
    if problems:
        raise ConfigError(problems, source=str(p))
    return Robot(spec=spec, source=str(p))


_CHECKED: weakref.WeakSet[Robot] = weakref.WeakSet()


def check_robot(robot: Any) -> None:
    """Raise :class:`ConfigError` unless ``robot`` is a :class:`Robot` whose spec passes the robot-file validation
    (ranges, types, cross-checks) and whose mass tree is finite. A robot built around the validation (e.g. with
    ``RobotSpec.model_construct``) is caught here, before the compiled kernels see it. Each robot is checked once.
    """
    if not isinstance(robot, Robot):
        raise ConfigError([f"robot = {type(robot).__name__}: need a rungait Robot (rungait.robot.load_robot)"],
                          source="robot")
    if robot in _CHECKED:
        return
    try:
        data = robot.spec.model_dump()
    except Exception as exc:  # noqa: BLE001 - a spec built around validation may not even dump
        raise ConfigError([f"spec cannot be read ({type(exc).__name__}: {exc})"], source=robot.source) from None
    validate_model(RobotSpec, data, source=robot.source)
    t = robot.tree
    if not all(np.isfinite(a).all() for a in (t.mass, t.com, t.inertia, t.joint_origin)) or not (t.mass > 0).all():
        raise ConfigError(["the body tree has non-finite or non-positive masses or inertias"], source=robot.source)
    _CHECKED.add(robot)


def _field_exists(data: dict[str, Any], dotted: str) -> bool:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


_DEFAULT: Robot | None = None


def default_robot() -> Robot:
    """The paper's robot, loaded once and cached (it is immutable)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load_robot(None)
    return _DEFAULT
