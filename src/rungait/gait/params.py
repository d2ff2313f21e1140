"""The six gait parameters of eq. 3, their physical bounds and the nominal (domain-knowledge) gait.

``X = [d_xs, d_xe, D_s, theta_trunk, H_f, S_f]``:

========== ======= ========================================================================== =========
name        unit    meaning                                                                    bounds
========== ======= ========================================================================== =========
d_xs        [m]     hip centre (CTHJ) behind the stance ankle at landing                       0 … 0.07
d_xe        [m]     hip centre ahead of the stance ankle at leaving (take-off)                 0 … 0.07
D_s         [m]     step length, ankle to ankle                                                0.04 … 0.14
theta_trunk [rad]   forward lean of the trunk from the vertical                                0 … 0.30
H_f         [m]     rise of the hip above its take-off height during flight                    0.003 … 0.03
S_f         [m/s]   horizontal hip speed during flight (eq. 4)                                 0 … 0.5
========== ======= ========================================================================== =========

These bounds are the paper's "physical restriction" x⁻ < x < x⁺ and live only here.

The *domain* of the planner is wider than the bounds: every gait the compiled kernels can plan safely. It is
checked by :func:`check_param_domain` at the public boundary (``generate_gaits``, hence ``evaluate_gaits`` and
everything built on them), which raises :class:`~rungait.errors.ParamsError` (a ``ValueError``) naming the
parameter, the row and the value:

* every value finite (no nan, no inf);
* H_f > 0, and the flight 2·√(2·H_f/g) at least 1 ms (shorter flights make knot times coincide) and shorter
  than 0.9 × the step time T_st (a stance must remain);
* D_s > 0;
* |θ_trunk| < π/2.

Inside the domain but outside the bounds, a gait is planned and scored (usually infeasible); outside the domain
nothing is planned.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ParamsError
from ..robot import Robot

__all__ = [
    "PARAM_NAMES",
    "PARAM_UNITS",
    "as_param_batch",
    "check_param_domain",
    "check_trajectory",
    "nominal_params",
    "param_bounds",
    "parse_params",
]

PARAM_NAMES = ("d_xs", "d_xe", "D_s", "theta_trunk", "H_f", "S_f")
PARAM_UNITS = ("m", "m", "m", "rad", "m", "m/s")

_LOWER = np.array([0.0, 0.0, 0.04, 0.0, 0.003, 0.0])
_UPPER = np.array([0.07, 0.07, 0.14, 0.30, 0.03, 0.5])


def _size_scale(robot: Robot | None) -> float:
    """Leg length relative to the paper's robot (0.32 m hip to sole)."""
    return 1.0 if robot is None else robot.leg_length / 0.32


def param_bounds(robot: Robot | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (6,) of the gait parameters.

    The bounds are those of a robot of the paper's size. They are scaled by the robot's leg length relative to
    the paper's (0.32 m), except the angle, so that a larger robot gets proportionally larger steps.
    """
    scale = _size_scale(robot)
    s = np.array([scale, scale, scale, 1.0, scale, math.sqrt(scale)])
    return _LOWER * s, _UPPER * s


def nominal_params(robot: Robot | None = None, step_time: float = 0.4) -> np.ndarray:
    """The domain-knowledge gait: one constant forward speed D_s / step_time through stance and flight.

    D_s = 0.10 m (the paper's step), H_f = 1.2 cm, θ_trunk = 0.15 rad; S_f is the mean speed, and d_xs + d_xe =
    D_s − S_f T_f is split with the stance interval 4 mm ahead of centre (d_xe − d_xs = 4 mm), so the body neither
    brakes nor surges at landing or take-off. ``step_time`` is half the cycle (0.4 s at the default 0.8 s cycle).
    This gait is feasible on the default robot at 100 Hz and at 1 kHz (tested).
    """
    scale = _size_scale(robot)
    g = 9.81 if robot is None else robot.gravity
    d_s, h_f, theta = 0.10 * scale, 0.012 * scale, 0.15
    flight = 2.0 * math.sqrt(2.0 * h_f / g)
    speed = d_s / step_time
    d_x = 0.5 * (d_s - speed * flight)
    shift = 0.002 * scale
    return np.array([d_x - shift, d_x + shift, d_s, theta, h_f, speed])


def as_param_batch(
    params: np.ndarray | list[float] | tuple[float, ...],
    step_time: float | None = None,
    gravity: float | Robot | None = None,
) -> np.ndarray:
    """Return a float (N, 6) array; a single (6,) set becomes N = 1.

    With ``step_time`` [s] and ``gravity`` [m/s²] the rows are also checked against the planner's domain
    (:func:`check_param_domain`). ``gravity`` may be the robot itself: it is then also checked
    (:func:`rungait.robot.model.check_robot`: a robot built around the file validation is refused).

    Raises:
        ParamsError: wrong shape, values that are not numbers, or (with ``step_time``) outside the domain.
    """
    try:
        raw = np.asarray(params)
        x = None if np.iscomplexobj(raw) else np.asarray(params, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParamsError([f"params are not numbers ({exc}); need (6,) or (N, 6) floats in the order "
                           f"{PARAM_NAMES}"]) from None
    if x is None:  # numpy would drop the imaginary part with only a warning
        raise ParamsError([f"params are complex numbers; need (6,) or (N, 6) real floats in the order {PARAM_NAMES}"])
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != 6 or x.shape[0] < 1:
        raise ParamsError([f"params have shape {np.shape(params)}; need (6,) or (N, 6) with N >= 1, in the order "
                           f"{PARAM_NAMES}"])
    if isinstance(gravity, Robot):
        from ..robot.model import check_robot

        check_robot(gravity)
        gravity = gravity.gravity
    if step_time is not None:
        check_param_domain(x, step_time, 9.81 if gravity is None else gravity)
    return x


#: the shortest flight phase the planner accepts [s]
MIN_FLIGHT_TIME = 1e-3
#: at most this many bad rows are listed in one error
_MAX_LISTED = 10


def check_param_domain(params: np.ndarray, step_time: float, gravity: float = 9.81) -> None:
    """Raise :class:`ParamsError` unless every row of ``params`` (N, 6) lies in the planner's domain.

    The domain (see the module docstring): all values finite; H_f > 0 with the flight time
    1 ms <= 2·√(2·H_f/g) < 0.9·``step_time``; D_s > 0; |θ_trunk| < π/2. ``step_time`` [s] and ``gravity`` [m/s²] must
    be finite and positive. Each problem names the parameter, the row and the value (at most 10 are listed).
    """
    if not (isinstance(step_time, (int, float, np.floating)) and math.isfinite(step_time) and step_time > 0):
        raise ParamsError([f"step_time = {step_time!r}: must be a finite number > 0 [s]"], source="gait options")
    if not (isinstance(gravity, (int, float, np.floating)) and math.isfinite(gravity) and gravity > 0):
        raise ParamsError([f"gravity = {gravity!r}: must be a finite number > 0 [m/s²]"], source="robot")
    x = np.asarray(params, dtype=float).reshape(-1, 6)
    problems: list[str] = []
    n_bad = 0

    def add(row: int, text: str) -> None:
        nonlocal n_bad
        n_bad += 1
        if len(problems) < _MAX_LISTED:
            where = f" (row {row})" if x.shape[0] > 1 else ""
            problems.append(text.replace("{where}", where))

    max_flight = 0.9 * float(step_time)
    finite = np.isfinite(x)
    with np.errstate(invalid="ignore"):
        flight = 2.0 * np.sqrt(2.0 * np.where(finite[:, 4] & (x[:, 4] > 0), x[:, 4], 0.0) / float(gravity))
        bad = (~finite.all(axis=1) | ~(x[:, 2] > 0) | ~(np.abs(x[:, 3]) < 0.5 * math.pi) | ~(x[:, 4] > 0)
               | ~(flight >= MIN_FLIGHT_TIME) | ~(flight < max_flight))
    for i in np.flatnonzero(bad).tolist():  # only the bad rows are looked at one by one
        row = x[i]
        for k in np.flatnonzero(~finite[i]).tolist():
            add(i, f"{PARAM_NAMES[k]}{{where}} = {float(row[k])!r}: must be finite (nan and inf are not allowed)")
        d_s, theta, h_f = float(row[2]), float(row[3]), float(row[4])
        if finite[i, 2] and not d_s > 0:
            add(i, f"D_s{{where}} = {d_s!r}: the step length must be > 0 m")
        if finite[i, 3] and not abs(theta) < 0.5 * math.pi:
            add(i, f"theta_trunk{{where}} = {theta!r}: the trunk lean must satisfy |theta_trunk| < pi/2 rad")
        if finite[i, 4]:
            if not h_f > 0:
                add(i, f"H_f{{where}} = {h_f!r}: the flight height must be > 0 m")
            elif not flight[i] >= MIN_FLIGHT_TIME:
                add(i, f"H_f{{where}} = {h_f!r}: gives a flight of 2*sqrt(2*H_f/g) = {flight[i]:.3g} s at "
                       f"g = {gravity:g} m/s², shorter than the {1e3 * MIN_FLIGHT_TIME:g} ms the planner needs "
                       "(use a larger H_f)")
            elif not flight[i] < max_flight:
                add(i, f"H_f{{where}} = {h_f!r}: gives a flight of 2*sqrt(2*H_f/g) = {flight[i]:.4g} s at "
                       f"g = {gravity:g} m/s², which must be < 0.9 x the step time = {max_flight:.4g} s "
                       "(use a smaller H_f)")
    if n_bad:
        if n_bad > len(problems):
            problems.append(f"... and {n_bad - len(problems)} more problem(s)")
        raise ParamsError(problems, source="gait parameters")


def parse_params(text: str, robot: Robot | None = None, check_bounds: bool = True) -> np.ndarray:
    """Parse ``"d_xs,d_xe,D_s,theta_trunk,H_f,S_f"`` into a (6,) array, reporting every problem at once.

    Raises:
        ParamsError: wrong count, a value that is not a finite number, or (``check_bounds``) out of bounds.
    """
    parts = [p.strip() for p in text.split(",")]
    problems: list[str] = []
    if len(parts) != 6:
        problems.append(
            f"got {len(parts)} value(s) {text!r}; need exactly 6: {','.join(PARAM_NAMES)} "
            f"(units {','.join(PARAM_UNITS)})"
        )
        raise ParamsError(problems)
    values = []
    for name, p in zip(PARAM_NAMES, parts, strict=True):
        try:
            v = float(p)
        except ValueError:
            problems.append(f"{name} = {p!r}: not a number (use a decimal such as 0.02)")
            continue
        if not math.isfinite(v):
            problems.append(f"{name} = {p!r}: must be finite (nan and inf are not allowed)")
            continue
        values.append((name, v))
    if not problems and check_bounds:
        lo, hi = param_bounds(robot)
        for k, (name, v) in enumerate(values):
            if not lo[k] <= v <= hi[k]:
                problems.append(
                    f"{name} = {v}: outside the physical bounds [{lo[k]:.4g}, {hi[k]:.4g}] {PARAM_UNITS[k]}"
                )
    if problems:
        raise ParamsError(problems)
    return np.array([v for _, v in values])


# trailing shape of every array of a GaitTrajectory after (N, T); None: the array is (N, …) only
_TRAJ_SHAPES: dict[str, tuple[int, ...] | None] = {
    "base_pos": (3,), "base_rot": (3, 3), "base_quat": (4,), "base_lin_vel": (3,), "base_ang_vel": (3,),
    "base_lin_acc": (3,), "base_ang_acc": (3,), "q": (12,), "qd": (12,), "qdd": (12,), "contact": (2,),
    "sole_pos": (2, 3), "sole_vel": (2, 3), "sole_acc": (2, 3), "reach_violation": (2,),
}


# the poses the kernels build geometry from (support polygons, contact points): never handed to them non-finite.
# Rates, accelerations and the reach violation may be non-finite (a singular leg): the gait is scored infeasible.
# Each with the largest magnitude the kernels are safe with: beyond it products overflow to inf and inf - inf
# gives the nan that must never reach them (positions within 1000 km, rotations and quaternions unit, angles
# within 1000 rad).
_GEOMETRY = {"base_pos": 1e6, "base_rot": 1.0 + 1e-6, "base_quat": 1.0 + 1e-6, "q": 1e3, "sole_pos": 1e6}


def check_trajectory(traj: Any) -> Any:
    """Check a :class:`~rungait.gait.GaitTrajectory` before compiled code sees it, and return the one to score.

    Raises :class:`ParamsError` unless ``traj`` has a checked robot, strictly increasing finite sample times and
    every array of the shape (N, T, …) and dtype the dynamics kernels index. A gait whose poses (base position,
    rotation, quaternion, joint angles, sole positions) are not all finite and within range (positions 1e6 m,
    rotation entries 1, angles 1e3 rad) is not refused but made harmless: those values are replaced by 0 and its
    joint accelerations by nan, so that the kernels never build geometry from nan and the gait is scored
    infeasible (``finite`` constraint), as documented for ``evaluate_trajectory``.
    Called by ``evaluate_trajectory``; returns ``traj`` itself when nothing needed replacing.
    """
    import dataclasses

    from ..robot.model import check_robot

    check_robot(getattr(traj, "robot", None))
    x = as_param_batch(np.asarray(getattr(traj, "params", np.zeros((0, 0)))))
    t = np.asarray(getattr(traj, "t", None), dtype=float)
    problems: list[str] = []
    n = x.shape[0]
    if t.ndim == 2 and t.shape[0] == n and t.shape[1] >= 1 and np.isfinite(t).all():
        n_t = t.shape[1]  # per-gait probe instants (GaitPlan.sample): no integrals are taken over them
    elif t.ndim != 1 or t.size < 1 or not np.isfinite(t).all() or (t.size > 1 and not (np.diff(t) > 0).all()):
        problems.append(f"t: shape {t.shape}; need (T,) finite, strictly increasing sample times [s] (or (N, T) "
                        "finite per-gait probe instants)")
        n_t = -1
    else:
        n_t = t.shape[0]
    for name, tail in _TRAJ_SHAPES.items():
        a = np.asarray(getattr(traj, name, None))
        want = (n, n_t, *tail) if tail is not None else None
        if want is not None and a.shape != want:
            problems.append(f"{name}: shape {a.shape}; need {want}")
        elif name == "contact" and a.dtype != bool:
            problems.append(f"contact: dtype {a.dtype}; need bool")
        elif name != "contact" and a.dtype != np.float64:
            problems.append(f"{name}: dtype {a.dtype}; need float64")
    if problems:
        raise ParamsError(problems, source="gait trajectory")
    bad = np.zeros(n, dtype=bool)
    ok = {}
    with np.errstate(invalid="ignore"):
        for name, limit in _GEOMETRY.items():
            ok[name] = np.abs(getattr(traj, name)) <= limit  # False for nan too
            bad |= ~ok[name].reshape(n, -1).all(axis=1)
    if not bad.any():
        return traj
    fixed = {name: np.where(ok[name], getattr(traj, name), 0.0) for name in _GEOMETRY}
    qdd = traj.qdd.copy()
    qdd[bad] = np.nan
    return dataclasses.replace(traj, **fixed, qdd=qdd)
