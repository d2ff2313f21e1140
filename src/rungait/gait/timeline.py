"""The running procedure: key states, knot times and the contact schedule.

Procedure (defaults: cycle 1.2 s, so a step takes T_st = 0.6 s; two periodic cycles; 4.8 s in all)::

    [0, T_st]            start: double support, the hip sways over the left foot and the trunk leans
    step k = 0           start: left stance from t_0 = T_st (hip 1/6 sole length behind the ankle), then the first
                         flight; the right foot lands at D_s
    steps k = 1 … 2c     periodic running (c cycles of two steps)
    step k = 2c + 1      stop: right stance without flight, the left foot lands beside it
    [end − T_st, end]    stop: double support, the hip comes to rest over both feet

Each running step k starts at t_k = (k + 1)·T_st with the stance ankle at X_k = k·D_s and lasts T_st:
stance for T_s = T_st − T_f, then flight for T_f = 2·√(2 H_f / g) (rise time √(2 H_f / g) up, the same down).
The key states of step k (the paper's t_2 … t_7 of Fig. 1, made explicit) are::

    landing     t_k                x = X_k − d_xs                  z = z_c
    stance/4    t_k + T_s/4        linear landing → leaving        z = z_c − H_f·sin(π/4)
    mid-stance  t_k + T_s/2        x = X_k + (d_xe − d_xs)/2       z = z_c − H_f
    stance·3/4  t_k + 3T_s/4       linear landing → leaving        z = z_c − H_f·sin(π/4)
    leaving     t_k + T_s          x = X_k + d_xe                  z = z_c
    rise/2      + T_r/2            x = x_leave + S_f·T_r/2         z = z_c + 3/4·H_f   (ballistic)
    apex        + T_r              x = x_leave + S_f·T_r           z = z_c + H_f       (eq. 4's t_3 → t_4)
    fall/2      + 3/2·T_r          halfway from apex to landing    z = z_c + 3/4·H_f   (ballistic)

z_c is the stance hip height. The vertical knots of the flight lie on the ballistic parabola of apex H_f.
The lateral knots follow a periodic linear inverted pendulum (:class:`_LateralSway`). The generator then shifts
the x and y knots so that the whole-body CoM, not the bare hip centre, follows these key states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..robot import Robot

# The start gait stands, and begins the first stance, with the hip this fraction of the sole length behind the
# ankles: the body then accelerates to running speed over the whole first stance with its ZMP on the sole.
_START_HIP_X_PER_SOLE = -1.0 / 6.0
__all__ = ["ContactInterval", "GaitOptions", "Timeline", "plan_timeline"]


@dataclass(frozen=True)
class GaitOptions:
    """Options of the running procedure.

    Attributes:
        cycle_time: one running cycle = two steps [s]; the paper's 1.2 s.
        running_cycles: periodic cycles between the start and the stop gait; 2 gives the paper's 4.8 s.
        sample_rate: samples per second [Hz]; default 100 Hz (481 samples over 4.8 s, both ends included).
        hip_height_ratio: stance hip height above the ankle as a fraction of thigh + shank [-].
        swing_height: apex height of the swing sole above the floor [m].
        sway_gain: lateral hip sway relative to the linear-inverted-pendulum amplitude that puts the ZMP under
            the stance ankle [-].
        com_iterations: fixed-point iterations that move the hip so that the whole-body CoM follows the key
            states (0 plans the hip centre itself, as the paper does).
    """

    cycle_time: float = 1.2
    running_cycles: int = 2
    sample_rate: float = 100.0
    hip_height_ratio: float = 0.9
    swing_height: float = 0.02
    sway_gain: float = 1.0
    com_iterations: int = 4

    def __post_init__(self) -> None:
        problems = []
        for name in ("cycle_time", "sample_rate", "hip_height_ratio", "swing_height"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                problems.append(f"{name} = {v!r}: must be a finite number > 0")
        if not (isinstance(self.com_iterations, int) and self.com_iterations >= 0):
            problems.append(f"com_iterations = {self.com_iterations!r}: must be an integer >= 0")
        if not (isinstance(self.running_cycles, int) and self.running_cycles >= 0):
            problems.append(f"running_cycles = {self.running_cycles!r}: must be an integer >= 0")
        if not (isinstance(self.sway_gain, (int, float)) and math.isfinite(self.sway_gain) and self.sway_gain >= 0):
            problems.append(f"sway_gain = {self.sway_gain!r}: must be a finite number >= 0")
        if isinstance(self.hip_height_ratio, (int, float)) and self.hip_height_ratio >= 1:
            problems.append(f"hip_height_ratio = {self.hip_height_ratio}: must be < 1 (a straight knee is singular)")
        if problems:
            raise ConfigError(problems, source="gait options")

    @property
    def step_time(self) -> float:
        """T_st = cycle_time / 2 [s]."""
        return 0.5 * self.cycle_time

    @property
    def n_running_steps(self) -> int:
        """Steps with a flight phase: the start step plus two per periodic cycle."""
        return 2 * self.running_cycles + 1

    @property
    def duration(self) -> float:
        """Whole procedure [s]: double support, running steps, the stop step and double support."""
        return (self.n_running_steps + 3) * self.step_time

    def sample_times(self) -> np.ndarray:
        """(T,) sample instants from 0 to :attr:`duration` inclusive [s]."""
        n = int(round(self.duration * self.sample_rate))
        return np.linspace(0.0, self.duration, n + 1)


@dataclass(frozen=True, eq=False)
class ContactInterval:
    """One foot flat on the floor over [start, end] at ``x`` (arrays (N,)) [s, s, m]."""

    start: np.ndarray
    end: np.ndarray
    x: np.ndarray


@dataclass(frozen=True, eq=False)
class Timeline:
    """Knots of the base spline and the contact schedule, per particle.

    Attributes:
        knot_times: (N, K) [s].
        base_knots: (N, K, 4) hip-centre x, y, z [m] and trunk pitch [rad] at the knots.
        contacts: per foot (left, right), the ordered contact intervals.
        flight_time: (N,) T_f [s].
        stance_time: (N,) T_s of a running step [s].
        hip_height: z_c [m].
        sway_amplitude: (N,) lateral hip offset at mid-stance [m].
    """

    knot_times: np.ndarray
    base_knots: np.ndarray
    contacts: tuple[tuple[ContactInterval, ...], tuple[ContactInterval, ...]]
    flight_time: np.ndarray
    stance_time: np.ndarray
    hip_height: float
    sway_amplitude: np.ndarray


def plan_timeline(params: np.ndarray, robot: Robot, options: GaitOptions) -> Timeline:
    """Key states and contact intervals for (N, 6) parameters. Vectorised over N; loops only over the steps."""
    d_xs, d_xe, d_s, theta, h_f, s_f = (params[:, i] for i in range(6))
    n = params.shape[0]
    g = robot.gravity
    t_st = options.step_time
    h_f_safe = np.maximum(h_f, 0.0)
    t_r = np.sqrt(2.0 * h_f_safe / g)  # rise time
    t_f = 2.0 * t_r
    t_s = t_st - t_f
    z_c = robot.ankle_height + options.hip_height_ratio * (robot.thigh_length + robot.shank_length)
    n_run = options.n_running_steps
    sway = _LateralSway(robot, options, z_c, t_s, t_f)

    ones = np.ones(n)
    knots: list[tuple[np.ndarray, ...]] = []

    def add(t: np.ndarray | float, x: np.ndarray | float, y: np.ndarray | float, z: np.ndarray | float,
            pitch: np.ndarray | float) -> None:
        knots.append(tuple(np.asarray(v, dtype=float) * ones for v in (t, x, y, z, pitch)))

    # start: standing over both ankles; swing out to the right first so that the hip arrives over the left
    # foot with the pendulum's landing velocity
    y_land, v_land = sway.landing_state()
    x_rest = x_first = _START_HIP_X_PER_SOLE * robot.spec.foot.sole_length
    add(0.0, x_rest, 0.0, z_c, 0.0)
    add(0.5 * t_st, x_rest, y_land - 0.25 * t_st * v_land, z_c, 0.5 * theta)
    for k in range(n_run):
        t_k = (k + 1) * t_st
        x_k = k * d_s
        x_leave = x_k + d_xe
        x_apex = x_leave + s_f * t_r
        x_next = (k + 1) * d_s - d_xs
        side = 1.0 if k % 2 == 0 else -1.0
        dip = np.sin(np.pi * 0.25) * h_f
        x_land = x_k - d_xs if k else x_first * ones
        span = x_leave - x_land
        for tau, x, z in (
            (0.0, x_land, z_c),
            (0.25 * t_s, x_land + 0.25 * span, z_c - dip),
            (0.5 * t_s, x_land + 0.5 * span, z_c - h_f),
            (0.75 * t_s, x_land + 0.75 * span, z_c - dip),
            (t_s, x_leave, z_c),
            (t_s + 0.5 * t_r, x_leave + 0.5 * s_f * t_r, z_c + 0.75 * h_f),
            (t_s + t_r, x_apex, z_c + h_f),
            (t_s + 1.5 * t_r, 0.5 * (x_apex + x_next), z_c + 0.75 * h_f),
        ):
            tau_arr = np.asarray(tau) * ones
            add(t_k + tau_arr, x, side * sway(tau_arr), z, theta)
    # stop step: stance on the right foot without flight, the left lands beside it at t_end − T_st
    t_k = (n_run + 1) * t_st
    x_k = n_run * d_s
    y_mid = sway.mid_stance()
    add(t_k, x_k - d_xs, -y_land, z_c, theta)
    add(t_k + 0.5 * t_st, x_k - 0.25 * d_xs, -y_mid, z_c - 0.5 * h_f, theta)
    add(t_k + t_st, x_k, -0.5 * y_mid, z_c, 0.5 * theta)
    add(t_k + 1.5 * t_st, x_k, -0.1 * y_mid, z_c, 0.1 * theta)
    add(t_k + 2.0 * t_st, x_k, 0.0, z_c, 0.0)

    arr = np.stack([np.stack(kn, axis=-1) for kn in knots], axis=1)  # (N, K, 5)
    knot_times, base_knots = arr[:, :, 0], arr[:, :, 1:]

    end = np.full(n, options.duration)
    step_start = [np.full(n, (k + 1) * t_st) for k in range(n_run + 2)]
    left = [ContactInterval(np.zeros(n), step_start[0] + t_s, np.zeros(n))]
    right = [ContactInterval(np.zeros(n), step_start[0].copy(), np.zeros(n))]
    for k in range(1, n_run):
        foot = left if k % 2 == 0 else right
        foot.append(ContactInterval(step_start[k], step_start[k] + t_s, np.full(n, k) * d_s))
    stop_foot, close_foot = (right, left) if n_run % 2 == 1 else (left, right)
    stop_foot.append(ContactInterval(step_start[n_run], end, n_run * d_s))
    close_foot.append(ContactInterval(step_start[n_run + 1], end, n_run * d_s))
    return Timeline(
        knot_times=knot_times,
        base_knots=base_knots,
        contacts=(tuple(left), tuple(right)),
        flight_time=t_f,
        stance_time=t_s,
        hip_height=z_c,
        sway_amplitude=sway.mid_stance(),
    )


class _LateralSway:
    """Lateral hip motion of a periodic linear-inverted-pendulum run, evaluated at the knots.

    During a stance on the foot at y = p (p = ±w_hip/2 · sway_gain) the pendulum keeps its ZMP under the ankle:
    y(τ) = p + a·cosh((τ − T_s/2)/T_c), T_c = √(z_G/g). In flight ÿ = 0 (ballistic), and by symmetry y crosses 0
    at mid-flight, which fixes a = −p / (cosh(T_s/2T_c) + sinh(T_s/2T_c)·T_f/(2T_c)).
    """

    def __init__(self, robot: Robot, options: GaitOptions, z_c: float, t_s: np.ndarray, t_f: np.ndarray) -> None:
        self.t_c = math.sqrt(max(z_c + _com_height_offset(robot), 1e-3) / robot.gravity)
        self.t_s = np.maximum(t_s, 1e-6)
        self.p = options.sway_gain * 0.5 * robot.spec.hip_width
        half = self.t_s / (2 * self.t_c)
        self.a = -self.p / (np.cosh(half) + np.sinh(half) * t_f / (2 * self.t_c))

    def __call__(self, tau: np.ndarray) -> np.ndarray:
        """y at time ``tau`` after landing on the left foot (mirror for the right) [m]."""
        stance = self.p + self.a * np.cosh((np.minimum(tau, self.t_s) - 0.5 * self.t_s) / self.t_c)
        v_leave = self.a / self.t_c * np.sinh(0.5 * self.t_s / self.t_c)
        return np.where(tau <= self.t_s, stance, stance + v_leave * (tau - self.t_s))

    def landing_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at landing on the left foot [m, m/s]."""
        half = 0.5 * self.t_s / self.t_c
        return self.p + self.a * np.cosh(half), -self.a / self.t_c * np.sinh(half)

    def mid_stance(self) -> np.ndarray:
        return self.p + self.a


def _com_height_offset(robot: Robot) -> float:
    """Whole-body CoM height relative to the hip centre in the nominal stance pose [m] (legs straight below)."""
    tree = robot.tree
    z = np.zeros(tree.n_bodies)
    for b in range(1, tree.n_bodies):
        z[b] = z[tree.parent[b]] + tree.joint_origin[b, 2]
    return float((tree.mass * (z + tree.com[:, 2])).sum() / tree.mass.sum())
