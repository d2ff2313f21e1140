"""Options of the MuJoCo replay: time step, controller and gains, torque limit, floor contact, fall rule."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from ..errors import ConfigError, FieldProblem
from ..robot.mjcf import DEFAULT_SOLE_GRID

__all__ = ["Controller", "Perturbation", "SimOptions", "WbcSettings"]

#: the MuJoCo step accepted [s]: 10 µs (320,000 steps for the default run) to 5 ms
MIN_TIMESTEP, MAX_TIMESTEP = 1e-5, 5e-3
MAX_SUBSTEPS = 16  # MuJoCo steps per control period
#: contact points per sole accepted: at most 50 along a side and 400 in all (the default 8 x 5 is 40; MuJoCo's
#: model, its contacts and every step grow with the count, a 1000 x 1000 grid took 4.5 GB before it was refused)
MAX_SOLE_GRID_SIDE, MAX_SOLE_GRID_POINTS = 50, 400


class Controller(StrEnum):
    """How the joints follow the plan.

    * ``PD``: servo ``τ = τ_ff + k_p (q_ref − q) + k_v (q̇_ref − q̇)``, with τ_ff the planned torques; the servo
      lives in the MuJoCo actuator so that its damping is integrated implicitly.
    * ``COMPUTED_TORQUE``: the same servo, but the feedforward is recomputed at every step: inverse dynamics
      (MuJoCo's ``mj_inverse``, contacts off) at the *measured* state for the acceleration
      ``q̈_ref + ω²(q_ref − q) + 2ζω(q̇_ref − q̇)`` and the planned base acceleration, minus the planned contact
      wrenches mapped through the feet's Jacobians. Without the servo it cannot stand: its stiffness at a joint
      is ω² times that joint's small effective inertia, far too weak against the difference between the planned
      and the actual contact forces.
    * ``WBC``: a whole-body controller, a task-space inverse-dynamics QP at every step (:mod:`rungait.sim.wbc`):
      centroidal momentum, trunk orientation, swing soles and posture of the plan with feedback, under the
      floating-base dynamics, held stance feet, the contact wrench cone and the torque limits. The actuators are
      plain motors (no servo).
    """

    PD = "pd"
    COMPUTED_TORQUE = "computed-torque"
    WBC = "wbc"


def _finite(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating)) and math.isfinite(v)


WBC_SOLVERS = ("daqp", "proxsuite")


@dataclass(frozen=True)
class WbcSettings:
    """Settings of the whole-body controller (``--controller wbc``); see ``docs/simulation.md``.

    Attributes:
        com_frequency: CoM feedback ω [rad/s] (K_p = ω², K_d = 2ω). angular_momentum_gain: K_L [1/s].
        trunk_frequency, foot_frequency, posture_frequency: ω of the trunk-orientation, swing-sole and joint PD
            [rad/s]. com_weight, angular_momentum_weight, trunk_weight, foot_weight, posture_weight,
            force_weight: task weights [-]. wrench_weight: weight of tracking each stance foot's planned
            contact wrench (pulls the CoP towards the planned ZMP) [-]. contact_damping: stance-foot velocity
            damper k_c [1/s]. contact_stiffness: spring K_c pulling a held foot back to flat, to its sole height 0
            and to the x, y and yaw it touched down with [1/s²].
        early_touchdown: a measured contact this long before a planned touchdown is taken as the touchdown [s].
        touchdown_lead, touchdown_speed: over the last ``touchdown_lead`` [s] before a planned touchdown the swing
            sole's height target blends into a descent at ``touchdown_speed`` [m/s] that is at the floor at the
            planned instant (the plan's sole lands with zero speed).
        late_touchdown_depth: a late swing foot keeps descending at ``touchdown_speed`` down to this far into the
            floor [m].
        unload_lead, unload_margin: over the last ``unload_lead`` [s] before a planned lift-off a held foot's
            normal force is at most the plan's plus ``unload_margin`` of the weight [-] (it unloads as planned
            instead of rocking on its toe).
        cop_margin: the feedback keeps each held foot's CoP this far inside the support (the contact points'
            hull) [m], except where the plan's own CoP of that foot lies closer to the edge: there the bound is
            the plan's CoP (or the hull, if the plan's CoP is outside it). 0 lets the CoP reach the hull's edge.
            Must be less than half the support's shorter side.
        friction_faces: faces of the friction pyramid inscribed in each corner's friction cone (4 or more).
        friction_margin: the controller's μ (cone and yaw limit) is the plan's μ times this (0, 1] [-].
        solver: ``daqp`` (default, in the ``[sim]`` extra) or ``proxsuite`` (``pip install proxsuite``).
    """

    com_frequency: float = 10.0
    angular_momentum_gain: float = 5.0
    trunk_frequency: float = 10.0
    foot_frequency: float = 30.0
    posture_frequency: float = 10.0
    com_weight: float = 10.0
    angular_momentum_weight: float = 1.0
    trunk_weight: float = 10.0
    foot_weight: float = 1e4
    posture_weight: float = 3.0
    force_weight: float = 1e-4
    wrench_weight: float = 0.0
    contact_damping: float = 10.0
    contact_stiffness: float = 100.0
    early_touchdown: float = 0.05
    late_touchdown_depth: float = 0.005
    touchdown_lead: float = 0.04
    touchdown_speed: float = 0.15
    unload_lead: float = 0.04
    unload_margin: float = 0.05
    cop_margin: float = 0.007
    friction_faces: int = 8
    friction_margin: float = 1.0
    solver: str = "daqp"

    def problems(self) -> list[FieldProblem]:
        out: list[FieldProblem] = []
        for f in dataclasses.fields(self):
            if f.name == "solver":
                continue
            v = getattr(self, f.name)
            if not _finite(v) or v < 0:
                out.append(FieldProblem(f"wbc.{f.name}", v, "must be a finite number >= 0"))
        for name in ("com_weight", "trunk_weight", "foot_weight"):
            v = getattr(self, name)
            if _finite(v) and v <= 0:
                out.append(FieldProblem(f"wbc.{name}", v, "must be > 0"))
        if not (_finite(self.friction_faces) and float(self.friction_faces).is_integer() and self.friction_faces >= 4):
            out.append(FieldProblem("wbc.friction_faces", self.friction_faces, "must be a whole number >= 4"))
        if _finite(self.friction_margin) and not 0 < self.friction_margin <= 1:
            out.append(FieldProblem("wbc.friction_margin", self.friction_margin, "must lie in (0, 1]"))
        if self.solver not in WBC_SOLVERS:
            out.append(FieldProblem("wbc.solver", self.solver, f"use one of {', '.join(WBC_SOLVERS)}"))
        return out


@dataclass(frozen=True)
class Perturbation:
    """Differences between the plan (and the controller's model) and the plant, for the robustness scan.

    Attributes:
        trunk_mass_scale: the plant's trunk mass and inertia are scaled by this [-].
        com_offset: (3,) every plant link's CoM is moved by this, in the link frame [m].
        floor_friction_scale: the plant's floor μ is the plan's μ times this [-].
        encoder_noise: std of the joint angles the controller measures [rad] (velocities: this / 10 ms) (wbc).
        latency: actuation latency: torques are applied this long after they were computed [s] (wbc).
        push_force: (3,) world force on the trunk [N], applied from ``push_time`` for ``push_duration`` [s].
        seed: noise seed.
    """

    trunk_mass_scale: float = 1.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    floor_friction_scale: float = 1.0
    encoder_noise: float = 0.0
    latency: float = 0.0
    push_force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    push_time: float = 0.0
    push_duration: float = 0.1
    seed: int = 0

    @property
    def any(self) -> bool:
        return self != Perturbation()

    def problems(self) -> list[FieldProblem]:
        out: list[FieldProblem] = []
        for name in ("trunk_mass_scale", "floor_friction_scale"):
            v = getattr(self, name)
            if not _finite(v) or v <= 0:
                out.append(FieldProblem(f"perturbation.{name}", v, "must be a finite number > 0"))
        for name in ("encoder_noise", "latency", "push_time", "push_duration"):
            v = getattr(self, name)
            if not _finite(v) or v < 0:
                out.append(FieldProblem(f"perturbation.{name}", v, "must be a finite number >= 0"))
        for name in ("com_offset", "push_force"):
            v = getattr(self, name)
            if len(tuple(v)) != 3 or not all(_finite(c) for c in v):
                out.append(FieldProblem(f"perturbation.{name}", v, "needs three finite numbers"))
        return out


@dataclass(frozen=True)
class SimOptions:
    """Replay settings. Defaults are the ones documented in ``docs/simulation.md``.

    Attributes:
        timestep: control period [s]: the controller runs, and the plan is sampled, at 1/timestep, so it must
            divide the cycle.
        physics_substeps: MuJoCo steps per control period [-]: the plant integrates at timestep / physics_substeps
            with the command held between control updates (zero-order hold), as a robot's joint drivers do; default
            2 (a 0.5 ms plant under the 1 kHz controller: the stiff sole contact, ``foot.contact_time_constant``
            2 ms, is then 4 plant steps, docs/simulation.md).
        controller: :class:`Controller`.
        kp, kv: PD servo gains [N·m/rad], [N·m·s/rad].
        ct_frequency, ct_damping: computed-torque error dynamics ω [rad/s] and ζ [-].
        torque_limit: |τ| bound of every joint [N·m]; None for unlimited.
        friction: floor friction μ [-]; None for the robot's.
        sole_grid: contact points per sole ``(nx, ny)``, or None for MuJoCo's plain box contact; each of nx, ny
            at most ``MAX_SOLE_GRID_SIDE`` (50) and nx·ny at most ``MAX_SOLE_GRID_POINTS`` (400).
        fall_height: fall when the trunk origin drops below this fraction of its initial height [-].
        fall_tilt: fall when the trunk's z axis tilts more than this from vertical [rad].
        contact_threshold: a foot is in contact when its normal force exceeds this fraction of the weight [-].
        min_stance: shorter contact runs (touch-down bounces) are not stance phases [s].
        wbc: :class:`WbcSettings` of ``Controller.WBC``. perturbation: :class:`Perturbation` of the plant.
    """

    timestep: float = 1e-3
    physics_substeps: int = 2
    controller: Controller = Controller.PD
    kp: float = 30.0
    kv: float = 0.75
    ct_frequency: float = 40.0
    ct_damping: float = 1.0
    torque_limit: float | None = 8.0
    friction: float | None = None
    sole_grid: tuple[int, int] | None = DEFAULT_SOLE_GRID
    fall_height: float = 0.5
    fall_tilt: float = math.radians(45.0)
    contact_threshold: float = 0.01
    min_stance: float = 0.02
    wbc: WbcSettings = field(default_factory=WbcSettings)
    perturbation: Perturbation = field(default_factory=Perturbation)

    def __post_init__(self) -> None:
        problems: list[FieldProblem] = []
        try:
            object.__setattr__(self, "controller", Controller(self.controller))
        except ValueError:
            choices = ", ".join(c.value for c in Controller)
            problems.append(FieldProblem("controller", self.controller, f"use one of {choices}"))

        def number(name: str) -> float | None:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                return None
            return float(v)

        for name in ("timestep", "min_stance"):
            v = number(name)
            if v is None or v <= 0:
                problems.append(FieldProblem(name, getattr(self, name), "must be a finite number > 0"))
        v = number("timestep")
        if v is not None and v > 0 and not MIN_TIMESTEP <= v <= MAX_TIMESTEP:
            problems.append(FieldProblem("timestep", v, f"must lie in [{MIN_TIMESTEP:g}, {MAX_TIMESTEP:g}] s (a 3.2 s "
                                         f"run at {MIN_TIMESTEP:g} s is {3.2 / MIN_TIMESTEP:,.0f} steps; above "
                                         f"{MAX_TIMESTEP:g} s the contacts are not resolved)"))
        elif v is not None and v > 0 and abs(1.0 / v - round(1.0 / v)) > 1e-6 * (1.0 / v):
            problems.append(FieldProblem("timestep", v, "1/timestep must be a whole number of steps per second "
                                         "(e.g. 0.001, 0.0005, 0.00025)"))
        k, step = self.physics_substeps, number("timestep")
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= MAX_SUBSTEPS:
            problems.append(FieldProblem("physics_substeps", k, f"must be a whole number in [1, {MAX_SUBSTEPS}]"))
        else:
            object.__setattr__(self, "physics_substeps", int(k))
            if step is not None and step > 0 and step / k < MIN_TIMESTEP:
                problems.append(FieldProblem("physics_substeps", k, f"timestep / physics_substeps = {step / k:g} s "
                                             f"is below {MIN_TIMESTEP:g} s: use fewer substeps"))
        for name in ("kp", "kv", "ct_frequency", "ct_damping"):
            v = number(name)
            if v is None or v < 0:
                problems.append(FieldProblem(name, getattr(self, name), "must be a finite number >= 0"))
        for name in ("torque_limit", "friction"):
            if getattr(self, name) is not None and ((v := number(name)) is None or v <= 0):
                problems.append(FieldProblem(name, getattr(self, name), "must be a finite number > 0, or None"))
        for name in ("fall_height", "contact_threshold"):
            v = number(name)
            if v is None or not 0 < v < 1:
                problems.append(FieldProblem(name, getattr(self, name), "must lie strictly between 0 and 1"))
        v = number("fall_tilt")
        if v is None or not 0 < v <= math.pi:
            problems.append(FieldProblem("fall_tilt", self.fall_tilt, "must lie in (0, pi] [rad]"))
        g = self.sole_grid
        if g is not None:
            ok = isinstance(g, (tuple, list)) and len(g) == 2 and all(
                isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1 for n in g)
            if not ok:
                problems.append(FieldProblem("sole_grid", g, "needs two integers >= 1, e.g. (8, 5), or None for the "
                                             "box"))
            elif max(g) > MAX_SOLE_GRID_SIDE or int(g[0]) * int(g[1]) > MAX_SOLE_GRID_POINTS:
                problems.append(FieldProblem("sole_grid", g, f"at most {MAX_SOLE_GRID_SIDE} points along a side and "
                                             f"{MAX_SOLE_GRID_POINTS} per sole (this is {int(g[0]) * int(g[1])}); "
                                             "use e.g. (8, 5), the default, or (12, 7)"))
            else:
                object.__setattr__(self, "sole_grid", (int(g[0]), int(g[1])))
        problems += (self.wbc.problems() if isinstance(self.wbc, WbcSettings)
                     else [FieldProblem("wbc", self.wbc, "not a WbcSettings")])
        if isinstance(self.perturbation, Perturbation):
            problems += self.perturbation.problems()
        else:
            problems.append(FieldProblem("perturbation", self.perturbation, "not a Perturbation"))
        if problems:
            raise ConfigError(problems, source="simulation options")

    @property
    def sample_rate(self) -> float:
        """Plan samples per second, one per step [Hz]."""
        return 1.0 / self.timestep

    @property
    def plant_step(self) -> float:
        """MuJoCo's integration step, timestep / physics_substeps [s]."""
        return self.timestep / self.physics_substeps


def plant_problems(options: SimOptions, robot: Any) -> list[FieldProblem]:
    """The plant settings that do not fit the robot: a sole contact time constant (``foot.contact_time_constant``,
    MuJoCo's ``solref``) shorter than 2 plant steps, which MuJoCo would silently raise to 2 plant steps (so the
    plant would not be the robot file's)."""
    tc, step = float(robot.contact_time_constant), options.plant_step
    if tc >= 2.0 * step * (1.0 - 1e-12):
        return []
    need = math.ceil(2.0 * options.timestep / tc - 1e-9)
    return [FieldProblem("physics_substeps", options.physics_substeps,
                         f"the plant step timestep / physics_substeps = {step:g} s is more than half the robot's "
                         f"foot.contact_time_constant = {tc:g} s, which MuJoCo would then silently raise to "
                         f"{2.0 * step:g} s: use physics_substeps >= {need} (or a smaller timestep, or a larger "
                         "foot.contact_time_constant in the robot file)")]
