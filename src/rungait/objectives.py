"""Objectives and constraints of a batch of gaits: ``(N, 6)`` parameters → ``(N, 3)`` objectives and
``(N, m)`` constraints, in one vectorised pass (gait generation, then :mod:`rungait.dynamics`).

Objectives (all minimised), in the order of :data:`OBJECTIVES` (the table of their names, units and labels that
reports, plots and commands read; :data:`OBJECTIVE_NAMES` are its names):

0. ``energy_W`` — J_e, eq. 10: the mean absolute joint power (1/T) Σ_j ∫ |τ_j θ̇_j| dt over the whole
   procedure (trapezoid rule), T its duration [W].
1. ``zmp_margin`` — J_h, eq. 8: a·mean|r_x| + b·mean|r_y| [m], r the offset of the ZMP from the support centre
   (the stance sole centre; the midpoint of both sole centres in double support), averaged over the samples
   where the ZMP is defined (a mean, not the paper's sum, so the value does not depend on the sample rate).
   Default weights a = Y/(X+Y), b = X/(X+Y) (X, Y the sole half length and width, a + b = 1): an offset of a
   given fraction of the sole's half size then costs the same in x and in y.
2. ``yaw_sq`` — J_v, eq. 9: ‖M_z‖² = ∫ M_z² dt over the contact samples [N²·m²·s], with the full multibody M_z
   about the full ZMP by default (``model="pointmass"`` gives the paper's eq. 1 and eq. 2).

Constraints g ≤ 0 (satisfied), in the order of :func:`constraint_names`, each the worst sample of the gait and
normalised so that 1 is a violation of the size of the sole: lengths by the sole half width Y, moments by the
standing friction limit μ k m g (pivot model), forces by m g, joint angles by the joint's range.

* ``zmp_support`` — (``zmp_safety`` − min signed distance of the ZMP to the support-polygon edge) / Y.
* ``yaw_friction`` — max(M_z − upper, lower − M_z) / (μ k m g), the yaw moment beyond the friction bounds.
* ``normal_force`` — max over contact samples of −f_z / (m g) − 10⁻³: the ground can only push (f_z ≥ 0; the plan
  has f_z = 0 exactly at touchdown and take-off, the tolerance absorbs rounding and spline error).
* ``friction_cone`` — max over contact samples with f_z > ``cone_fz_min_fraction`` m g (default 0.05, below the
  ZMP masking threshold: where the ground pushes at all, the foot must not slide) of (|f_xy| / f_z − c μ) / μ: the
  translational friction cone |f_xy| ≤ c μ f_z, with the safety fraction c = ``cone_fraction`` (default 0.8).
* ``joint_limits`` — max over samples and joints of max(q − q_max, q_min − q) / (q_max − q_min).
* ``ik_reach`` — max ``traj.reach_violation`` / Y: how far the IK had to project an ankle target.
* ``swing_clearance`` — max over swing samples of (c_min − z_sole) / Y, from the planned ``traj.sole_pos``
  (c_min = ``min_clearance``, default 0: the swing sole must not go below the floor).
* ``finite`` — 0, or :data:`VIOLATION_PENALTY` if any objective or constraint came out non-finite.
* ``flight_residual`` (on by default, tolerance 0.05; ``flight_tolerance=None`` drops it) — mean flight residual
  ∫‖m(c̈ − g)‖dt / (m g T_flight)
  minus the tolerance: how far the planned flight is from ballistic, in body weights.
* ``flight_momentum`` (on by default, tolerance 0.005 N·m·s; ``momentum_tolerance=None`` drops it) — (the largest
  ∫‖L̇_G‖dt of one flight − the tolerance) / the tolerance: the angular momentum about the CoM must be conserved in
  every flight. The planning grid has a fixed number of nodes per flight, so a long flight (a high H_f) is
  interpolated more coarsely; this is what rejects a flight the momentum solve could not make consistent.

Non-finite values never leak out: a non-finite constraint becomes :data:`VIOLATION_PENALTY` and a non-finite
objective :data:`OBJECTIVE_PENALTY`, and the gait is infeasible.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np
from numba import njit, prange

from .dynamics import (
    DEFAULT_FRICTION_MODEL,
    FRICTION_MODELS,
    PARALLEL_MIN_SAMPLES,
    GaitDynamics,
    analyse_motion,
    mask_runs,
    series_sum,
    signed_distance,
)
from .dynamics.friction import pivot_radius
from .dynamics.zmp import FZ_MIN_FRACTION
from .errors import ConfigError
from .gait import PARAM_NAMES, GaitOptions, GaitTrajectory
from .gait.edges import contact_edge_indices, edge_times
from .gait.generator import GaitPlan, plan_gaits
from .gait.params import check_trajectory
from .robot import Robot, default_robot

__all__ = [
    "BASE_CONSTRAINT_NAMES",
    "NORMAL_FORCE_TOL",
    "friction_ratio",
    "OBJECTIVES",
    "OBJECTIVE_NAMES",
    "Objective",
    "critical_friction_coefficient",
    "evaluation_summary",
    "floor_mu",
    "friction_exceedances",
    "OBJECTIVE_PENALTY",
    "VIOLATION_PENALTY",
    "EvaluationOptions",
    "GaitEvaluation",
    "constraint_names",
    "evaluate_gaits",
    "evaluate_trajectory",
]



@dataclass(frozen=True)
class Objective:
    """One objective of the gait problem, in the way pink lists its tasks: one row of :data:`OBJECTIVES`.

    Attributes:
        name: key in result files and JSON (``energy_W``). symbol: the paper's symbol (``J_e``).
        label: what it measures, for tables and axes (``energy``). unit: its unit (``W``).
        direction: ``"min"``: every objective is minimised.
    """

    name: str
    symbol: str
    label: str
    unit: str
    direction: str = "min"

    @property
    def title(self) -> str:
        """``energy J_e``: label and symbol, for tables."""
        return f"{self.label} {self.symbol}"

    @property
    def axis_label(self) -> str:
        """``energy J_e [W]``: label, symbol and unit, for figure axes."""
        return f"{self.title} [{self.unit}]"


#: The objectives, in the column order of the compiled reduction (:func:`_score_range`). Adding an objective is a
#: row here and its column in the reduction.
OBJECTIVES: tuple[Objective, ...] = (
    Objective("energy_W", "J_e", "energy", "W"),
    Objective("zmp_margin", "J_h", "ZMP offset", "m"),
    Objective("yaw_sq", "J_v", "yaw", "N²·m²·s"),
)
OBJECTIVE_NAMES = tuple(o.name for o in OBJECTIVES)
BASE_CONSTRAINT_NAMES = (
    "zmp_support", "yaw_friction", "normal_force", "friction_cone", "joint_limits", "ik_reach", "swing_clearance",
    "finite",
)
#: value given to a non-finite objective [same unit as the objective]
OBJECTIVE_PENALTY = 1e6
#: value given to a non-finite (or otherwise unevaluable) constraint [-]
VIOLATION_PENALTY = 1e3
#: tolerance of the unilateral normal force, f_z ≥ −NORMAL_FORCE_TOL·m g (rounding and spline error at touchdown) [-]
NORMAL_FORCE_TOL = 1e-3
# the swing sole leaves and reaches the floor at z = 0 up to rounding; do not call 1e-17 m a collision
_FLOOR_TOL = 1e-9


@dataclass(frozen=True)
class EvaluationOptions:
    """Options of :func:`evaluate_gaits` (gait-generation options are passed on to :class:`GaitOptions`).

    Attributes:
        model: ``"full"`` (default; multibody ZMP and M_z) or ``"pointmass"`` (the paper's eq. 1, 2) for J_h, J_v
            and the ZMP / yaw constraints.
        friction_model: ``"rigid"`` (default), ``"pivot"`` or ``"cwc"``, see :mod:`rungait.dynamics.friction`.
        mu: friction coefficient [-] (default ``robot.mu``).
        zmp_weights: (a, b) of eq. 8, a + b = 1 (default Y/(X+Y), X/(X+Y)).
        fz_min_fraction: ZMP masking threshold, fraction of m g [-].
        min_clearance: lowest allowed swing-sole height [m].
        flight_tolerance: tolerance of the ``flight_residual`` constraint [body weights]; None = off. The plan keeps
            the mean residual near 0.003 body weights; 0.05 rejects a gait whose momentum solve failed in force.
        momentum_tolerance: tolerance of the ``flight_momentum`` constraint, the largest ∫‖L̇_G‖dt of one flight
            [N·m·s]; None = off. Without the momentum solve a flight needs about 0.19 N·m·s; the plan keeps the
            nominal gait's near 0.003.
        cone_fraction: the ``friction_cone`` constraint allows |f_xy| ≤ cone_fraction·μ·f_z [-].
        cone_fz_min_fraction: the ``friction_cone`` constraint and the sliding part of the critical friction read
            every contact sample with f_z above this fraction of m g [-] (the ratio of two vanishing forces at
            touchdown and take-off is not a friction demand).
        zmp_safety: the ``zmp_support`` constraint asks the ZMP to stay this far inside the support [m] (0: on
            the edge is enough; ``rungait run`` and ``optimize`` ask for 5 mm).
        edge_probes: also evaluate the plan at dense probe instants around every contact edge
            (:func:`rungait.gait.edges.contact_edge_times`) and fold them, and the 1 kHz check's estimate between
            samples on them, into the ZMP, yaw, normal-force and cone constraints and the critical friction: what
            the regular samples miss where f_z crosses the masking thresholds (docs/model.md §11). Only
            :func:`evaluate_gaits` has a plan to probe.
    """

    model: str = "full"
    friction_model: str = DEFAULT_FRICTION_MODEL
    mu: float | None = None
    zmp_weights: tuple[float, float] | None = None
    fz_min_fraction: float = FZ_MIN_FRACTION
    min_clearance: float = 0.0
    flight_tolerance: float | None = 0.05
    momentum_tolerance: float | None = 0.005
    cone_fraction: float = 0.8
    cone_fz_min_fraction: float = 0.05
    zmp_safety: float = 0.0
    edge_probes: bool = True

    def __post_init__(self) -> None:
        problems = []
        if not (isinstance(self.zmp_safety, (int, float)) and np.isfinite(self.zmp_safety)
                and 0 <= self.zmp_safety < 0.05):
            problems.append(f"zmp_safety = {self.zmp_safety!r}: must be in [0, 0.05) m")
        if not (isinstance(self.cone_fraction, (int, float)) and np.isfinite(self.cone_fraction)
                and 0 < self.cone_fraction <= 1):
            problems.append(f"cone_fraction = {self.cone_fraction!r}: must be in (0, 1]")
        if self.model not in ("full", "pointmass"):
            problems.append(f"model = {self.model!r}: use 'full' or 'pointmass'")
        if self.friction_model not in FRICTION_MODELS:
            problems.append(f"friction_model = {self.friction_model!r}: use one of {', '.join(FRICTION_MODELS)}")
        if self.mu is not None and not (np.isfinite(self.mu) and self.mu > 0):
            problems.append(f"mu = {self.mu!r}: must be a finite number > 0")
        if self.zmp_weights is not None:
            a, b = self.zmp_weights
            if not (a >= 0 and b >= 0 and abs(a + b - 1.0) < 1e-12):
                problems.append(f"zmp_weights = {self.zmp_weights!r}: need a, b >= 0 with a + b = 1 (eq. 8)")
        if not (np.isfinite(self.fz_min_fraction) and 0 <= self.fz_min_fraction < 1):
            problems.append(f"fz_min_fraction = {self.fz_min_fraction!r}: must be in [0, 1)")
        if not np.isfinite(self.min_clearance):
            problems.append(f"min_clearance = {self.min_clearance!r}: must be finite")
        ft = self.flight_tolerance
        if ft is not None and not (np.isfinite(ft) and ft >= 0):
            problems.append(f"flight_tolerance = {self.flight_tolerance!r}: must be a finite number >= 0, or None")
        mt = self.momentum_tolerance
        if mt is not None and not (isinstance(mt, (int, float)) and np.isfinite(mt) and mt > 0):
            problems.append(f"momentum_tolerance = {mt!r}: must be a finite number > 0 [N·m·s], or None")
        cf = self.cone_fz_min_fraction
        if not (isinstance(cf, (int, float)) and np.isfinite(cf) and 0 <= cf < 1):
            problems.append(f"cone_fz_min_fraction = {cf!r}: must be in [0, 1)")
        if not isinstance(self.edge_probes, bool):
            problems.append(f"edge_probes = {self.edge_probes!r}: must be true or false")
        if problems:
            raise ConfigError(problems, source="evaluation options")


def constraint_names(options: EvaluationOptions | None = None) -> tuple[str, ...]:
    """Names of the constraint columns for these options."""
    opts = options or EvaluationOptions()
    return (BASE_CONSTRAINT_NAMES + (("flight_residual",) if opts.flight_tolerance is not None else ())
            + (("flight_momentum",) if opts.momentum_tolerance is not None else ()))


@dataclass(frozen=True, eq=False)
class EdgeCheck:
    """What the probes at the contact edges found (:attr:`EvaluationOptions.edge_probes`), per gait (N,); NaN (or
    −inf for the maxima) where no probe had the quantity defined.

    Attributes:
        times: (N, E) the probe instants [s].
        zmp_margin: the smallest ZMP margin to the support edge [m].
        yaw_excess: the largest max(M_z − upper, lower − M_z) [N·m] (> 0: the foot spins).
        spin: the largest |M_z − m| / h, the share of the friction bounds' half width used (m, h: their centre
            and half width) [-].
        friction_ratio: the largest |f_xy| / f_z where f_z > ``cone_fz_min_fraction`` m g [-].
        normal_force: the largest −tolerance·m g − f_z on a contact probe [N] (> 0: the floor would have to pull).
        zmp_between, yaw_between: the estimates between neighbouring probes (:func:`_lower_between_samples` on
            the 1 kHz grid) of the smallest ZMP margin [m] and the largest yaw excess [N·m]: what the 1 kHz check
            estimates between its samples there (from the same values, to rounding).
    """

    times: np.ndarray
    zmp_margin: np.ndarray
    yaw_excess: np.ndarray
    spin: np.ndarray
    friction_ratio: np.ndarray
    normal_force: np.ndarray
    zmp_between: np.ndarray
    yaw_between: np.ndarray


@dataclass(frozen=True, eq=False)
class GaitEvaluation:
    """Scores of N gaits and the per-sample arrays behind them.

    Attributes:
        objectives: (N, 3) in the order :data:`OBJECTIVE_NAMES` = (J_e [W], J_h [m], J_v [N²·m²·s]).
        constraints: (N, m) g ≤ 0 satisfied, columns :attr:`constraint_names`. feasible: (N,) bool.
        trajectory: the planned gaits. dynamics: every per-sample dynamics quantity.
        zmp, zmp_pointmass: (N, T, 2) full and eq. 2 ZMP, NaN where undefined [m].
        yaw_moment, yaw_moment_pointmass: (N, T) full and eq. 1 M_z, NaN where undefined [N·m].
        zmp_margin: (N, T) signed distance of the evaluated ZMP (full or point-mass) to the support-polygon edge,
            > 0 inside, NaN where undefined [m].
        friction_moment_limit: (N, T) symmetric friction bound on |M_z| of the chosen model, NaN where undefined
            [N·m].
        tau: (N, T, 12) joint torques [N·m]. ground_wrench: (N, T, 6) [f, n] world frame about the origin [N, N·m].
        flight_residual_force, flight_residual_moment: (N, T) ‖m(c̈ − g)‖ [N] and ‖L̇_G‖ [N·m] in flight, else 0.
        options: the evaluation options used.
        edge: what the probes at the contact edges found, folded into the constraints (None: not probed).
    """

    objectives: np.ndarray
    constraints: np.ndarray
    constraint_names: tuple[str, ...]
    feasible: np.ndarray
    trajectory: GaitTrajectory
    dynamics: GaitDynamics
    zmp: np.ndarray
    zmp_pointmass: np.ndarray
    yaw_moment: np.ndarray
    yaw_moment_pointmass: np.ndarray
    zmp_margin: np.ndarray
    friction_moment_limit: np.ndarray
    tau: np.ndarray
    ground_wrench: np.ndarray
    flight_residual_force: np.ndarray
    flight_residual_moment: np.ndarray
    options: EvaluationOptions
    edge: EdgeCheck | None = None

    objective_names: tuple[str, ...] = OBJECTIVE_NAMES

    @property
    def n(self) -> int:
        return int(self.objectives.shape[0])

    @property
    def max_abs_yaw_moment(self) -> np.ndarray:
        """(N,) max |M_z| over the contact samples [N·m] (of the evaluation's model)."""
        return _nanmax(np.abs(self._yaw))

    @property
    def min_friction_margin(self) -> np.ndarray:
        """(N,) min over contact samples (and the contact-edge probes, if taken) of the distance of M_z to the
        nearer friction bound [N·m] (< 0: slips)."""
        m = _nanmin(self.dynamics.friction.margin(self._yaw))
        return m if self.edge is None else np.fmin(m, -self.edge.yaw_excess)

    @property
    def min_zmp_margin(self) -> np.ndarray:
        """(N,) min signed distance of the ZMP to the support-polygon edge over the samples (and the contact-edge
        probes, if taken) [m] (< 0: outside)."""
        m = _nanmin(self.zmp_margin)
        return m if self.edge is None else np.fmin(m, self.edge.zmp_margin)

    @property
    def checked_zmp_margin(self) -> np.ndarray:
        """(N,) the ZMP margin the ``zmp_support`` constraint checks [m]: the smaller of the sampled minimum and
        the estimate between samples (docs/model.md §11) and the contact-edge probes; at most
        :attr:`min_zmp_margin`."""
        m = np.fmin(self.min_zmp_margin, _lower_between_samples(self.zmp_margin))
        return m if self.edge is None else np.fmin(m, self.edge.zmp_between)

    def feasible_at(self, zmp_safety: float) -> np.ndarray:
        """(N,) bool: feasible with the ``zmp_support`` constraint asking ``zmp_safety`` [m] instead of the
        evaluation's own :attr:`EvaluationOptions.zmp_safety` (every other constraint as evaluated)."""
        if not (math.isfinite(zmp_safety) and zmp_safety >= 0):
            raise ValueError(f"zmp_safety = {zmp_safety!r}: must be a finite number >= 0 [m]")
        k = self.constraint_names.index("zmp_support")
        others = np.delete(self.constraints, k, axis=1)
        return np.asarray(np.all(others <= 0, axis=1) & (self.checked_zmp_margin >= zmp_safety))

    @property
    def zmp_inside_support(self) -> np.ndarray:
        """(N,) bool: the ZMP stays in the support polygon on every sample (and probe) where it is defined."""
        return np.asarray(self.min_zmp_margin >= 0)

    @property
    def flight_residual_integral(self) -> np.ndarray:
        """(N, 2) ∫‖m(c̈ − g)‖dt [N·s] and ∫‖L̇_G‖dt [N·m·s] over the flight samples."""
        f = self.dynamics.flight
        return np.stack([f.force_integral, f.moment_integral], axis=-1)

    @property
    def friction_ratio(self) -> np.ndarray:
        """(N, T) |f_xy| / f_z on contact samples with f_z above ``cone_fz_min_fraction`` m g, NaN elsewhere [-]."""
        return friction_ratio(self.dynamics, self.trajectory.contact, self.options.cone_fz_min_fraction)

    @property
    def critical_friction(self) -> np.ndarray:
        """(N,) the smallest floor friction coefficient at which the gait neither slides nor spins [-]: the larger of
        max |f_xy|/f_z and μ·max |M_z − m|/h, with m = (upper + lower)/2 and h = (upper − lower)/2 the centre and
        half width of the friction bounds (for the rigid and pivot models m does not depend on μ and h is
        proportional to it, so this is exact; for the CWC an estimate). With the contact-edge probes, over them
        too."""
        mu = self.options.mu if self.options.mu is not None else self.trajectory.robot.mu
        spin = _nanmax(self.dynamics.friction.usage(self._yaw))
        return np.fmax(mu * self._with_edge(spin, "spin"), self.max_friction_ratio)

    @property
    def max_friction_ratio(self) -> np.ndarray:
        """(N,) the largest |f_xy| / f_z the gait needs [-] (:attr:`friction_ratio`; with the edge probes, over them
        too)."""
        return self._with_edge(_nanmax(self.friction_ratio), "friction_ratio")

    def _with_edge(self, sampled: np.ndarray, field: str) -> np.ndarray:
        return sampled if self.edge is None else np.fmax(sampled, getattr(self.edge, field))

    def flight_phases(self, i: int = 0) -> list[dict[str, Any]]:
        """Per flight of gait ``i``: start and end [s], the force residual ‖m(c̈ − g)‖ mean and max [body weights],
        ∫‖L̇_G‖dt [N·m·s] and the change of the angular momentum about the CoM, ΔL_G = ∫L̇_G dt (3,) [N·m·s]
        (rectangle rule over the flight samples, as the dynamics' flight integrals), all from the compiled
        post-processing's per-sample residuals (:class:`~rungait.dynamics.FlightResidual` ``force``, ``moment`` and
        ``moment_rate``)."""
        inv, res = self.dynamics.inverse, self.dynamics.flight
        weight = inv.total_mass * inv.gravity
        fl = np.asarray(self.trajectory.flight[i])
        t = self.trajectory.t
        dt = self.dynamics.dt
        out = []
        for a, b in mask_runs(fl):
            f = res.force[i, a:b] / weight
            out.append({"start_s": float(t[a]), "end_s": float(t[b - 1]), "force_mean_body_weights": float(f.mean()),
                        "force_max_body_weights": float(f.max()),
                        "moment_integral_Nms": float(res.moment[i, a:b].sum() * dt),
                        "momentum_change_Nms": (res.moment_rate[i, a:b].sum(axis=0) * dt).tolist()})
        return out

    @property
    def _yaw(self) -> np.ndarray:
        return self.yaw_moment if self.options.model == "full" else self.yaw_moment_pointmass

    def constraint_dict(self, i: int = 0) -> dict[str, float]:
        """Constraint name → value of gait ``i``."""
        return {k: float(v) for k, v in zip(self.constraint_names, self.constraints[i], strict=True)}

    def violated(self, i: int = 0) -> list[str]:
        """Names of the constraints gait ``i`` violates (g > 0)."""
        return [k for k, v in self.constraint_dict(i).items() if v > 0]

    def export_fields(self, i: int = 0) -> dict[str, np.ndarray]:
        """Per-sample dynamics of gait ``i`` for the trajectory export (NaN where undefined)."""
        return {
            "zmp": self.zmp[i],
            "zmp_pointmass": self.zmp_pointmass[i],
            "yaw_moment": self.yaw_moment[i],
            "yaw_moment_pointmass": self.yaw_moment_pointmass[i],
            "friction_moment_limit": self.friction_moment_limit[i],
            "tau": self.tau[i],
            "ground_wrench": self.ground_wrench[i],
            "flight_residual_force": self.flight_residual_force[i],
            "flight_residual_moment": self.flight_residual_moment[i],
            **self._flight_arrays(i),
        }

    def _flight_arrays(self, i: int) -> dict[str, np.ndarray]:
        """Per flight of gait ``i`` (F, …): start and end [s], mean force residual [body weights], ∫‖L̇_G‖dt and
        ΔL_G [N·m·s]."""
        fl = self.flight_phases(i)
        return {
            "flight_start": np.array([f["start_s"] for f in fl]),
            "flight_end": np.array([f["end_s"] for f in fl]),
            "flight_force_mean": np.array([f["force_mean_body_weights"] for f in fl]),
            "flight_moment_integral": np.array([f["moment_integral_Nms"] for f in fl]),
            "flight_momentum_change": np.array([f["momentum_change_Nms"] for f in fl]).reshape(-1, 3),
        }


def friction_exceedances(ev: GaitEvaluation, i: int = 0) -> list[float]:
    """Start times [s] of the intervals where the yaw moment of gait ``i`` leaves the friction bounds (the paper's
    list of "t = 1.33 s, 1.82 s, …")."""
    fr = ev.dynamics.friction
    yaw = ev.yaw_moment[i]
    with np.errstate(invalid="ignore"):
        out = (yaw > fr.upper[i]) | (yaw < fr.lower[i])
    out &= np.isfinite(yaw)
    starts = np.flatnonzero(out & ~np.concatenate([[False], out[:-1]]))
    return [round(float(ev.trajectory.t[k]), 4) for k in starts]


def critical_friction_coefficient(ev: GaitEvaluation, i: int = 0) -> float:
    """The smallest floor friction coefficient μ* at which gait ``i`` neither slides nor spins [-]
    (:attr:`GaitEvaluation.critical_friction`)."""
    return float(ev.critical_friction[i])


def floor_mu(ev: GaitEvaluation) -> float:
    """The floor friction coefficient the evaluation assumed [-]."""
    return float(ev.options.mu if ev.options.mu is not None else ev.trajectory.robot.mu)


def _summary_fields(ev: GaitEvaluation, i: int) -> dict[str, Callable[[], Any]]:
    """Every field a summary of gait ``i`` can hold, each computed only when asked for."""
    fl = ev.dynamics.flight
    return {
        "params": lambda: dict(zip(PARAM_NAMES, ev.trajectory.params[i].tolist(), strict=True)),
        "model": lambda: ev.options.model,
        "friction_model": lambda: ev.options.friction_model,
        "objectives": lambda: dict(zip(ev.objective_names, ev.objectives[i].tolist(), strict=True)),
        "constraints": lambda: ev.constraint_dict(i),
        "feasible": lambda: bool(ev.feasible[i]),
        "violated": lambda: ev.violated(i),
        "max_abs_yaw_moment_Nm": lambda: float(ev.max_abs_yaw_moment[i]),
        "min_friction_margin_Nm": lambda: float(ev.min_friction_margin[i]),
        "min_zmp_margin_m": lambda: float(ev.min_zmp_margin[i]),
        "zmp_inside_support": lambda: bool(ev.zmp_inside_support[i]),
        "zmp_safety_m": lambda: float(ev.options.zmp_safety),
        "checked_zmp_margin_m": lambda: float(ev.checked_zmp_margin[i]),
        "sample_rate_Hz": lambda: float(1.0 / ev.trajectory.dt),
        "critical_friction": lambda: critical_friction_coefficient(ev, i),
        "max_friction_ratio": lambda: float(ev.max_friction_ratio[i]),
        "flight_residual": lambda: {
            "force_integral_Ns": float(fl.force_integral[i]),
            "moment_integral_Nms": float(fl.moment_integral[i]),
            "mean_body_weights": float(fl.relative[i]),
            "flight_time_s": float(fl.flight_duration[i]),
        },
        "flights": lambda: ev.flight_phases(i),
        "contact_edge_probes": lambda: None if ev.edge is None else {
            "count": int(np.unique(ev.edge.times[i]).size),
            "min_zmp_margin_m": float(ev.edge.zmp_margin[i]),
            "max_yaw_excess_Nm": float(ev.edge.yaw_excess[i]),
            "max_friction_ratio": float(ev.edge.friction_ratio[i]),
            "zmp_margin_between_m": float(ev.edge.zmp_between[i]),
            "yaw_excess_between_Nm": float(ev.edge.yaw_between[i]),
        },
        "step_mismatch_m": lambda: float(np.asarray(ev.trajectory.step_mismatch)[i]),
        "stance_dip_m": lambda: float(np.asarray(ev.trajectory.stance_dip)[i]),
    }


#: the fields of the short summary (``result.json``'s ``best_compromise`` and ``nominal_gait``), in order
SUMMARY_FIELDS = ("params", "objectives", "constraints", "feasible", "zmp_safety_m", "violated",
                  "max_abs_yaw_moment_Nm", "min_friction_margin_Nm", "min_zmp_margin_m", "checked_zmp_margin_m")
#: the fields of the detailed summary (``rungait evaluate --json``), in order
DETAILED_SUMMARY_FIELDS = (
    "params", "model", "friction_model", "objectives", "max_abs_yaw_moment_Nm", "min_friction_margin_Nm",
    "min_zmp_margin_m", "checked_zmp_margin_m", "zmp_inside_support", "feasible", "zmp_safety_m", "violated",
    "constraints", "sample_rate_Hz",
    "critical_friction", "max_friction_ratio", "flight_residual", "flights", "contact_edge_probes", "step_mismatch_m",
    "stance_dip_m",
)


def evaluation_summary(ev: GaitEvaluation, i: int = 0, detailed: bool = False) -> dict[str, Any]:
    """A JSON-able summary of gait ``i``: :data:`SUMMARY_FIELDS`, or with ``detailed`` the longer
    :data:`DETAILED_SUMMARY_FIELDS` (the stability summary, the flights and the critical friction too)."""
    fields = _summary_fields(ev, i)
    return {k: fields[k]() for k in (DETAILED_SUMMARY_FIELDS if detailed else SUMMARY_FIELDS)}


def _nanmax(x: np.ndarray) -> np.ndarray:
    ok = np.isfinite(x)
    return np.where(ok.any(axis=-1), np.where(ok, x, -np.inf).max(axis=-1), np.nan)


def _nanmin(x: np.ndarray) -> np.ndarray:
    ok = np.isfinite(x)
    return np.where(ok.any(axis=-1), np.where(ok, x, np.inf).min(axis=-1), np.nan)


def _split_options(options: EvaluationOptions | None, kwargs: dict[str, Any]) -> tuple[EvaluationOptions, dict]:
    eval_fields = {f.name for f in dataclasses.fields(EvaluationOptions)}
    gait_fields = {f.name for f in dataclasses.fields(GaitOptions)}
    unknown = sorted(set(kwargs) - eval_fields - gait_fields)
    if unknown:
        raise ConfigError(
            [f"{k}: unknown option (evaluation: {', '.join(sorted(eval_fields))}; "
             f"gait: {', '.join(sorted(gait_fields))})" for k in unknown],
            source="evaluate_gaits options",
        )
    ev = {k: v for k, v in kwargs.items() if k in eval_fields}
    opts = dataclasses.replace(options or EvaluationOptions(), **ev)
    return opts, {k: v for k, v in kwargs.items() if k in gait_fields}


def evaluate_gaits(
    params: np.ndarray | list[float], robot: Robot | None = None, options: EvaluationOptions | None = None,
    **kwargs: Any,
) -> GaitEvaluation:
    """Generate and score N gaits in one batched pass.

    Args:
        params: (N, 6) or (6,) ``[d_xs, d_xe, D_s, theta_trunk, H_f, S_f]`` [m, m, m, rad, m, m/s].
        robot: the robot (default: the paper's Table 1 robot).
        options: evaluation options; keyword arguments override single fields of :class:`EvaluationOptions` or
            are passed to :func:`rungait.gait.generate_gaits` (e.g. ``sample_rate=200``).

    Raises:
        ConfigError: an unknown or invalid option. ParamsError: params of the wrong shape.
    """
    rb = default_robot() if robot is None else robot
    opts, gait_kwargs = _split_options(options, kwargs)
    plan = plan_gaits(params, rb, **gait_kwargs)
    traj = plan.sample()
    edge = edge_check(plan, opts) if opts.edge_probes else None
    return _evaluate(traj, opts, edge)


def evaluate_trajectory(traj: GaitTrajectory, options: EvaluationOptions | None = None) -> GaitEvaluation:
    """Score already generated gaits (see :func:`evaluate_gaits`). A trajectory alone has no plan to probe between
    its samples: the contact-edge probes (:attr:`EvaluationOptions.edge_probes`) are not taken."""
    return _evaluate(traj, options or EvaluationOptions(), None)


def _dynamics(traj: GaitTrajectory, opts: EvaluationOptions, dt: float) -> tuple[GaitDynamics, np.ndarray]:
    """The per-sample dynamics of a checked trajectory and the ZMP margin of the evaluation's model (N, T) [m]."""
    dyn = analyse_motion(traj, traj.robot, dt, friction_model=opts.friction_model, mu=opts.mu,
                         fz_min_fraction=opts.fz_min_fraction)
    margin = dyn.zmp_margin if opts.model == "full" else signed_distance(dyn.support, dyn.zmp_pointmass)
    return dyn, margin


def edge_check(plan: GaitPlan, options: EvaluationOptions | None = None) -> EdgeCheck:
    """Evaluate ``plan`` at the probe instants around its contact edges
    (:func:`~rungait.gait.edges.contact_edge_indices` for the ZMP's and the cone's thresholds, clusters reaching the
    first of the plan's regular samples) and reduce what the constraints read to (N,) worsts."""
    opts = options or EvaluationOptions()
    rb = plan.robot
    t = plan.options.sample_times()
    h = float(t[1] - t[0]) if t.size > 1 else 1.0 / plan.options.sample_rate
    grid = contact_edge_indices(plan.timeline, plan.com, rb.gravity,
                                (opts.fz_min_fraction, opts.cone_fz_min_fraction), h)
    times = edge_times(plan.timeline, grid)
    probe = check_trajectory(plan.sample(times))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        dyn, margin = _dynamics(probe, opts, 0.0)
        yaw = dyn.yaw_moment if opts.model == "full" else dyn.yaw_moment_pointmass
        fr = dyn.friction
        weight = dyn.inverse.total_mass * dyn.inverse.gravity
        on = probe.contact.any(axis=-1)
        fz = dyn.ground_wrench[..., 2]
        normal = _nanmax(np.where(on, -NORMAL_FORCE_TOL * weight - fz, np.nan))
        excess = fr.excess(yaw)
        return EdgeCheck(
            times=times, zmp_margin=_nanmin(margin), yaw_excess=_nanmax(excess), spin=_nanmax(fr.usage(yaw)),
            friction_ratio=_nanmax(friction_ratio(dyn, probe.contact, opts.cone_fz_min_fraction)),
            normal_force=normal, zmp_between=_lower_between_samples(margin, grid),
            yaw_between=-_lower_between_samples(-excess, grid),
        )


def _evaluate(traj: GaitTrajectory, opts: EvaluationOptions, edge: EdgeCheck | None) -> GaitEvaluation:
    traj = check_trajectory(traj)  # shapes, the robot; non-finite poses made harmless (scored infeasible)
    rb = traj.robot
    dt = traj.dt if traj.t.size > 1 else 0.0  # a single sample is an instant: integrals vanish
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        dyn, margin = _dynamics(traj, opts, dt)
        objectives, constraints = _score(traj, dyn, margin, rb, opts, edge)
    bad = ~(np.isfinite(objectives).all(axis=1) & np.isfinite(constraints).all(axis=1))
    objectives = np.where(np.isfinite(objectives), objectives, OBJECTIVE_PENALTY)
    constraints = np.where(np.isfinite(constraints), constraints, VIOLATION_PENALTY)
    names = constraint_names(opts)
    constraints[:, names.index("finite")] = np.where(bad, VIOLATION_PENALTY, 0.0)
    return GaitEvaluation(
        objectives=objectives,
        constraints=constraints,
        constraint_names=names,
        feasible=np.all(constraints <= 0, axis=1),
        trajectory=traj,
        dynamics=dyn,
        zmp=dyn.zmp,
        zmp_pointmass=dyn.zmp_pointmass,
        yaw_moment=dyn.yaw_moment,
        yaw_moment_pointmass=dyn.yaw_moment_pointmass,
        zmp_margin=margin,
        friction_moment_limit=dyn.friction.limit,
        tau=dyn.tau,
        ground_wrench=dyn.ground_wrench,
        flight_residual_force=dyn.flight.force,
        flight_residual_moment=dyn.flight.moment,
        options=opts,
        edge=edge,
    )


@njit(cache=True, nogil=True)
def _nan_max_update(m, v):  # pragma: no cover - numba
    """One step of ndarray.max: NaN is sticky."""
    return v if (v > m or v != v) else m


class ScoreInputs(NamedTuple):
    """What the compiled reduction of :func:`_score` reads, per gait and sample (one argument; numba types a named
    tuple). N gaits, T samples, J joints.

    Attributes:
        power: (N, T) Σ_j |τ_j θ̇_j| [W]. zmp: (N, T, 2) the evaluated ZMP [m]. center: (N, T, 2) the J_h support
            centre [m]. valid: (N, T) bool, the ZMP is defined. yaw: (N, T) the evaluated M_z [N·m].
        margin: (N, T) signed distance of the ZMP to the support edge [m]. upper, lower: (N, T) friction bounds
            on M_z [N·m]. contact: (N, T, 2) bool. fz: (N, T) ground normal force [N].
        q: (N, T, J) joint angles [rad]. q_mid, q_half, q_span: (J,) middle, half range and range of the joint
            limits [rad]. reach: (N, R) IK reach violations [m]. sole_z: (N, T, 2) planned sole heights [m].
        fz_bound: lowest allowed f_z, −tolerance·m g [N]. z_bound: lowest allowed swing-sole height [m].
    """

    power: np.ndarray
    zmp: np.ndarray
    center: np.ndarray
    valid: np.ndarray
    yaw: np.ndarray
    margin: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    contact: np.ndarray
    fz: np.ndarray
    q: np.ndarray
    q_mid: np.ndarray
    q_half: np.ndarray
    q_span: np.ndarray
    reach: np.ndarray
    sole_z: np.ndarray
    fz_bound: float
    z_bound: float


@njit(cache=True, nogil=True)
def _score_sums(ins, out):  # pragma: no cover - numba
    _score_range(0, ins.power.shape[0], ins, np.empty(ins.power.shape[1]), out)


@njit(cache=True, nogil=True, parallel=True)
def _score_sums_parallel(n_chunks, ins, out):  # pragma: no cover - numba
    n = ins.power.shape[0]
    step = (n + n_chunks - 1) // n_chunks
    for ch in prange(n_chunks):  # each gait's reductions are its own: the split cannot change a bit
        _score_range(ch * step, min(n, (ch + 1) * step), ins, np.empty(ins.power.shape[1]), out)


@njit(cache=True, nogil=True)
def _score_range(lo, hi, ins, buf, out):  # pragma: no cover - numba
    """Per gait g in [lo, hi) of :class:`ScoreInputs` ``ins`` (p = ``ins.power``, (N, T)): the time reductions of
    :func:`_score` (sums in sample order, NaN-propagating maxima); ``buf`` (T,) is the caller's scratch.
    out (N, 12): Σp, p_0 + p_{T−1}, Σ_valid |r_x|, Σ_valid |r_y|, n_valid, Σ_valid M_z², nanmin margin,
    nanmax yaw excess, max normal-force term, max joint term, max reach, max clearance term."""
    p, zmp, center, valid, yaw, margin = ins.power, ins.zmp, ins.center, ins.valid, ins.yaw, ins.margin
    upper, lower, contact, fz, q = ins.upper, ins.lower, ins.contact, ins.fz, ins.q
    mid, half, span, reach, sole_z = ins.q_mid, ins.q_half, ins.q_span, ins.reach, ins.sole_z
    fz_c, clear_c = ins.fz_bound, ins.z_bound
    n_t = p.shape[1]
    nj = q.shape[2]
    for g in range(lo, hi):
        out[g, 0] = series_sum(p[g], 0, n_t)
        out[g, 1] = p[g, 0] + p[g, n_t - 1]
        nv = 0
        for j in range(n_t):
            buf[j] = abs(zmp[g, j, 0] - center[g, j, 0]) if valid[g, j] else 0.0
        out[g, 2] = series_sum(buf, 0, n_t)
        for j in range(n_t):
            buf[j] = abs(zmp[g, j, 1] - center[g, j, 1]) if valid[g, j] else 0.0
        out[g, 3] = series_sum(buf, 0, n_t)
        for j in range(n_t):
            if valid[g, j]:
                nv += 1
                y = yaw[g, j]
                buf[j] = y * y
            else:
                buf[j] = 0.0
        out[g, 4] = nv
        out[g, 5] = series_sum(buf, 0, n_t)
        m_min, m_any = np.inf, False
        y_max, y_any = -np.inf, False
        f_max = -np.inf
        c_max = -np.inf
        r_max = -np.inf
        for j in range(n_t):
            v = margin[g, j]
            if np.isfinite(v):
                m_any = True
                if v < m_min:
                    m_min = v
            a = yaw[g, j] - upper[g, j]
            b = lower[g, j] - yaw[g, j]
            e = np.nan if (a != a or b != b) else max(a, b)  # np.maximum
            if np.isfinite(e):
                y_any = True
                if e > y_max:
                    y_max = e
            if contact[g, j, 0] or contact[g, j, 1]:
                f_max = _nan_max_update(f_max, fz_c - fz[g, j])
            for f in range(2):
                if not contact[g, j, f]:
                    c_max = _nan_max_update(c_max, clear_c - sole_z[g, j, f])
        out[g, 6] = m_min if m_any else np.nan
        out[g, 7] = y_max if y_any else np.nan
        out[g, 8] = f_max
        jm = -np.inf
        for k in range(nj):
            qm = -np.inf
            for j in range(n_t):
                qm = _nan_max_update(qm, abs(q[g, j, k] - mid[k]))
            jm = _nan_max_update(jm, (qm - half[k]) / span[k])
        out[g, 9] = jm
        for k in range(reach.shape[1]):
            r_max = _nan_max_update(r_max, reach[g, k])
        out[g, 10] = r_max
        out[g, 11] = c_max


def _lower_between_samples(f: np.ndarray, grid: np.ndarray | None = None) -> np.ndarray:
    """(N,) an estimate of the lowest f (N, T) between its samples, NaN-aware: on each interval the smaller end
    value minus h²/8 · max|f″| with f″ from the second differences at its two ends (the error bound of linear
    interpolation if f″ stays within them: an estimate, not a bound).
    A margin read at the optimiser's rate then stays close to what a 1 kHz check finds (docs/model.md §11).

    ``grid`` None: f holds a gait's regular samples (interval j: samples j, j + 1; at the first and the last sample
    f″ is the neighbour's). ``grid`` (N, T) int: the indices of f's instants on a uniform grid, sorted per gait,
    repeats allowed (the contact-edge probes on the 1 kHz grid; a repeated index keeps its first value): only
    intervals between grid neighbours count, and only where both ends have both their grid neighbours, so that
    each estimate is the one a check on the whole grid makes there from the same values. Compiled
    (:func:`_between_rows`); ValueError for a grid of another shape, not integer, or not sorted."""
    f = np.ascontiguousarray(f, dtype=np.float64)
    if f.ndim != 2:
        raise ValueError(f"f: shape {f.shape}, need (N, T)")
    if grid is None:
        k = np.zeros((0, 0), dtype=np.int64)
    else:
        g = np.asarray(grid)
        problems = []
        if g.shape != f.shape:
            problems.append(f"shape {g.shape}, need the values' {f.shape}")
        elif not np.issubdtype(g.dtype, np.integer):
            problems.append(f"dtype {g.dtype}, need integers")
        elif g.size and not (np.all(np.diff(g, axis=1) >= 0) and np.abs(g).max() < 2**62):
            problems.append("indices must be sorted per row and below 2**62 in magnitude")
        if problems:
            raise ValueError("grid: " + "; ".join(problems))
        k = np.ascontiguousarray(g, dtype=np.int64)
    out = np.empty(f.shape[0])
    _between_rows(f, k, grid is not None, out)
    return out


@njit(cache=True, nogil=True)
def _second_difference(fp, fc, fn):  # pragma: no cover - numba
    """h²·|f″| at the middle of three neighbours, as numpy evaluates f[2:] − 2 f[1:-1] + f[:-2]."""
    return abs(fn - 2.0 * fc + fp)


@njit(cache=True, nogil=True)
def _between_rows(f, k, on_grid, out):  # pragma: no cover - numba
    n, m = f.shape
    kk = np.empty(m, dtype=np.int64)
    ff = np.empty(m)
    d2 = np.empty(m)
    has = np.zeros(m, dtype=np.bool_)
    for g in range(n):
        # the distinct instants in order (repeats of a probe instant carry the same value)
        c = 0
        for j in range(m):
            kj = k[g, j] if on_grid else j
            if c and kk[c - 1] == kj:
                continue
            kk[c] = kj
            ff[c] = f[g, j]
            c += 1
        best = np.inf
        found = False
        if not on_grid and c < 3:  # too few samples for a second difference: the sampled minimum
            for j in range(c):
                if math.isfinite(ff[j]) and ff[j] < best:
                    best = ff[j]
                    found = True
            out[g] = best if found else np.nan
            continue
        # h²|f″| at every instant with both grid neighbours; on the regular grid the two ends copy their neighbour's
        for j in range(c):
            has[j] = 0 < j < c - 1 and kk[j - 1] == kk[j] - 1 and kk[j + 1] == kk[j] + 1
            d2[j] = _second_difference(ff[j - 1], ff[j], ff[j + 1]) if has[j] else np.nan
        if not on_grid:
            d2[0] = d2[1]
            d2[c - 1] = d2[c - 2]
        for j in range(c - 1):
            if kk[j + 1] != kk[j] + 1 or not (math.isfinite(ff[j]) and math.isfinite(ff[j + 1])):
                continue
            if on_grid and not (has[j] and has[j + 1]):
                continue  # an estimate a check on the whole grid would not make the same way
            a, b = d2[j], d2[j + 1]
            top = b if a != a else (a if b != b else max(a, b))  # np.fmax
            seg = min(ff[j], ff[j + 1]) - top / 8.0
            if math.isfinite(seg) and seg < best:
                best = seg
                found = True
        out[g] = best if found else np.nan


def friction_ratio(dyn: GaitDynamics, contact: np.ndarray, fz_min_fraction: float) -> np.ndarray:
    """(N, T) |f_xy| / f_z of the ground force on contact samples where f_z exceeds ``fz_min_fraction`` m g, NaN
    elsewhere [-]: the friction coefficient the step needs (in double support each foot carries the same ratio,
    since the split scales the whole force)."""
    w = dyn.ground_wrench
    weight = dyn.inverse.total_mass * dyn.inverse.gravity
    on = np.asarray(contact).any(axis=-1) & (w[..., 2] > fz_min_fraction * weight)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(on, np.hypot(w[..., 0], w[..., 1]) / w[..., 2], np.nan)


def _friction_cone(dyn: GaitDynamics, traj: GaitTrajectory, opts: EvaluationOptions, mu: float,
                   edge: EdgeCheck | None = None) -> np.ndarray:
    ratio = friction_ratio(dyn, traj.contact, opts.cone_fz_min_fraction)
    worst = _nanmax(ratio) if edge is None else np.fmax(_nanmax(ratio), edge.friction_ratio)
    return np.where(np.isfinite(worst), (worst - opts.cone_fraction * mu) / mu, -1.0)


def _score(
    traj: GaitTrajectory, dyn: GaitDynamics, margin: np.ndarray, rb: Robot, opts: EvaluationOptions,
    edge: EdgeCheck | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    X, Y = rb.sole_half_sizes
    mu = rb.mu if opts.mu is None else opts.mu
    weight = dyn.inverse.total_mass * dyn.inverse.gravity
    a, b = opts.zmp_weights if opts.zmp_weights is not None else (Y / (X + Y), X / (X + Y))
    t = traj.t
    duration = float(t[-1] - t[0])
    dt = dyn.dt
    full = opts.model == "full"
    zmp = dyn.zmp if full else dyn.zmp_pointmass
    yaw = dyn.yaw_moment if full else dyn.yaw_moment_pointmass
    fr = dyn.friction
    lo, hi = rb.joint_limits()
    # max(q − hi, lo − q) = |q − mid| − half: reduce over time first, on the small (N, 12) array after
    mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    n, n_t = dyn.zmp_valid.shape
    nq = np.shape(traj.q)[-1]

    def c(x: np.ndarray, *shape: int, dtype: type = np.float64) -> np.ndarray:
        return np.ascontiguousarray(x, dtype=dtype).reshape(*shape)

    # one compiled pass for every reduction over time
    r = np.empty((n, 12))
    n_chunks = min(numba.get_num_threads(), (n * n_t) // PARALLEL_MIN_SAMPLES, n)
    ins = ScoreInputs(
        power=c(dyn.abs_power, n, n_t), zmp=c(zmp, n, n_t, 2), center=c(dyn.support.center, n, n_t, 2),
        valid=c(dyn.zmp_valid, n, n_t, dtype=np.bool_), yaw=c(yaw, n, n_t), margin=c(margin, n, n_t),
        upper=c(fr.upper, n, n_t), lower=c(fr.lower, n, n_t), contact=c(traj.contact, n, n_t, 2, dtype=np.bool_),
        fz=c(dyn.ground_wrench[..., 2], n, n_t), q=c(traj.q, n, n_t, nq), q_mid=c(mid, nq), q_half=c(half, nq),
        q_span=c(hi - lo, nq), reach=c(traj.reach_violation, n, -1),
        sole_z=c(np.asarray(traj.sole_pos)[..., 2], n, n_t, 2), fz_bound=float(-NORMAL_FORCE_TOL * weight),
        z_bound=float(opts.min_clearance - _FLOOR_TOL),
    )
    if n_chunks >= 2:
        _score_sums_parallel(n_chunks, ins, r)
    else:
        _score_sums(ins, r)

    # J_e, eq. 10: trapezoid rule over the whole procedure
    if duration > 0:
        j_e = dt * (r[:, 0] - 0.5 * r[:, 1]) / duration
    else:  # one sample: the instantaneous power
        j_e = r[:, 0] / n_t
    # J_h, eq. 8
    n_valid = r[:, 4]
    denom = np.where(n_valid > 0, n_valid, np.nan)
    j_h = (a * r[:, 2] + b * r[:, 3]) / denom
    # J_v, eq. 9
    j_v = r[:, 5] * dt
    objectives = np.stack([j_e, j_h, j_v], axis=-1)

    # constraints: worst sample, normalised; the ZMP and yaw margins also estimate what happens between samples,
    # and the contact-edge probes (if taken) add what the samples miss where f_z crosses the masking thresholds
    moment_scale = mu * pivot_radius(X, Y) * weight
    m_zmp = np.fmin(r[:, 6], _lower_between_samples(margin))
    m_yaw = np.fmax(r[:, 7], -_lower_between_samples(-fr.excess(yaw)))
    f_n = r[:, 8]
    if edge is not None:
        m_zmp = np.fmin(np.fmin(m_zmp, edge.zmp_margin), edge.zmp_between)
        m_yaw = np.fmax(np.fmax(m_yaw, edge.yaw_excess), edge.yaw_between)
        f_n = np.fmax(f_n, edge.normal_force)
    g_zmp = (opts.zmp_safety - m_zmp) / Y
    g_yaw = m_yaw / moment_scale
    g_fz = f_n / weight
    g_joint = r[:, 9]
    g_reach = r[:, 10] / Y
    g_clear = r[:, 11] / Y
    # a gait without contact samples has no ZMP / yaw value at all: that is a violation, not a pass
    g_zmp = np.where(n_valid > 0, g_zmp, np.nan)
    g_yaw = np.where(n_valid > 0, g_yaw, np.nan)
    cols = [g_zmp, g_yaw, g_fz, _friction_cone(dyn, traj, opts, mu, edge), g_joint, g_reach, g_clear,
            np.zeros(traj.n)]
    if opts.flight_tolerance is not None:
        cols.append(dyn.flight.relative - opts.flight_tolerance)
    if opts.momentum_tolerance is not None:
        cols.append((dyn.flight.moment_integral_max - opts.momentum_tolerance) / opts.momentum_tolerance)
    # -inf (no sample of that kind, e.g. no swing phase) means nothing to violate
    constraints = np.stack(cols, axis=-1)
    constraints = np.where(np.isneginf(constraints), -1.0, constraints)
    return objectives, constraints
