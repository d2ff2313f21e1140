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
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParamsError
from ..robot import Robot

__all__ = [
    "PARAM_NAMES",
    "PARAM_UNITS",
    "as_param_batch",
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


def as_param_batch(params: np.ndarray | list[float] | tuple[float, ...]) -> np.ndarray:
    """Return a float (N, 6) array; a single (6,) set becomes N = 1."""
    x = np.asarray(params, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != 6:
        raise ParamsError([f"params have shape {np.shape(params)}; need (6,) or (N, 6) in the order {PARAM_NAMES}"])
    return x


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
