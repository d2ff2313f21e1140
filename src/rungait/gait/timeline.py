"""The running procedure: phases, their times, the contact schedule and the whole-body CoM plan.

Procedure (defaults: cycle 0.8 s, so a step takes T_st = 0.4 s; two periodic cycles; 3.2 s in all; the paper's
1.2 s cycle is ``cycle_time=1.2``, 4.8 s in all: docs/model.md §4, *The cycle*)::

    phase            interval                       feet          CoM (docs/model.md §4)
    start            [0, T_st]                      both          from rest to the state of the first stance
    stance k         [t_k, t_k + T_s]               one           quintic-class polynomial, unilateral force
    flight k         [t_k + T_s, t_{k+1}]           none          the exact parabola of its take-off state
    stop stance      [t_n, t_n + T_st]              one           from the last landing to rest
    stop             [t_n + T_st, t_n + 2 T_st]     both          the CoM settles over both feet

with t_k = (k + 1)·T_st, k = 0 … n − 1 running steps (n = 2·cycles + 1), T_f = 2·√(2 H_f / g) [s] and
T_s = T_st − T_f [s]. Stance k stands on the foot at X_k = k·D_s (left for even k).

Each phase's CoM is a polynomial in its normalised time s ∈ [0, 1] (:mod:`rungait.gait.com`); the table of its
boundary conditions is in :func:`rungait.gait.com.plan_com`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import (
    CYCLE_TIME_CAP,
    GAIT_ITERATIONS_CAP,
    GAIT_NODES_CAP,
    RUNNING_CYCLES_CAP,
    SAMPLE_RATE_CAP,
    SAMPLE_RATE_MIN,
)
from ..errors import ConfigError
from ..robot import Robot

__all__ = ["ContactInterval", "GaitOptions", "Timeline", "plan_timeline", "PHASE_DOUBLE", "PHASE_STANCE",
           "PHASE_FLIGHT"]

#: phase kinds of :attr:`Timeline.kind`
PHASE_DOUBLE, PHASE_STANCE, PHASE_FLIGHT = 0, 1, 2


@dataclass(frozen=True)
class GaitOptions:
    """Options of the running procedure.

    Attributes:
        cycle_time: one running cycle = two steps [s]; default 0.8 s, the paper's is 1.2 s (docs/model.md §4: with
            a stance force that vanishes at touchdown and take-off, 1.2 s needs a 10–16 cm stance dip).
        running_cycles: periodic cycles between the start and the stop gait; 2 gives 3.2 s (the paper's 4.8 s at
            its 1.2 s cycle).
        sample_rate: samples per second of the returned trajectory [Hz]; default 100 Hz (321 samples over 3.2 s).
        hip_height_ratio: hip height above the ankle at touchdown and take-off, and standing, as a fraction of
            thigh + shank [-]. The stance dip below it follows from the impulse balance (docs/model.md §4).
        swing_height: apex height of the swing sole above the floor [m].
        sway_gain: lateral sway relative to the one that puts the mid-stance ZMP under the stance ankle [-].
        stance_force_shape: n of the stance vertical force profile f_z ∝ 1 − (2s − 1)^(2n): 1 is a parabola,
            larger n is flatter (a faster rise after touchdown and a shallower dip) [-].
        momentum_iterations: Newton iterations of the trunk rotation that conserves the angular momentum about the
            CoM in flight (0: the trunk keeps its nominal orientation and L_G is not conserved) [-].
        stance_yaw_iterations: Gauss–Newton iterations of the stance trunk-yaw correction that minimises the stance
            feet's friction use (their yaw moment about the ZMP over its friction limit; docs/model.md §4; 0: off) [-].
        nodes_per_stance, nodes_per_flight, nodes_per_double: intervals of the planning grid per phase: the base
            is solved from the CoM at these nodes and splined between them [-].
    """

    cycle_time: float = 0.8
    running_cycles: int = 2
    sample_rate: float = 100.0
    hip_height_ratio: float = 0.9
    swing_height: float = 0.02
    sway_gain: float = 1.0
    stance_force_shape: int = 3
    momentum_iterations: int = 5
    stance_yaw_iterations: int = 6
    nodes_per_stance: int = 16
    nodes_per_flight: int = 12
    nodes_per_double: int = 8

    def __post_init__(self) -> None:
        problems = []
        for name in ("cycle_time", "sample_rate", "hip_height_ratio", "swing_height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                problems.append(f"{name} = {v!r}: must be a finite number > 0")
        if isinstance(self.sample_rate, (int, float)) and 0 < self.sample_rate < SAMPLE_RATE_MIN:
            problems.append(f"sample_rate = {self.sample_rate!r}: must be >= {SAMPLE_RATE_MIN:g} Hz (fewer samples "
                            "per gait cannot be scored)")
        for name, lo in (("running_cycles", 0), ("momentum_iterations", 0), ("stance_yaw_iterations", 0),
                         ("stance_force_shape", 1),
                         ("nodes_per_stance", 2), ("nodes_per_flight", 2), ("nodes_per_double", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, int) and v >= lo):
                problems.append(f"{name} = {v!r}: must be an integer >= {lo}")
        for name, hi in (("running_cycles", RUNNING_CYCLES_CAP), ("momentum_iterations", GAIT_ITERATIONS_CAP),
                         ("stance_yaw_iterations", GAIT_ITERATIONS_CAP), ("nodes_per_stance", GAIT_NODES_CAP),
                         ("nodes_per_flight", GAIT_NODES_CAP), ("nodes_per_double", GAIT_NODES_CAP),
                         ("cycle_time", CYCLE_TIME_CAP), ("sample_rate", SAMPLE_RATE_CAP)):
            v = getattr(self, name)  # sizes a typo could make run for days or allocate gigabytes
            if isinstance(v, (int, float)) and not isinstance(v, bool) and v > hi:
                problems.append(f"{name} = {v!r}: must be <= {hi:g}")
        if isinstance(self.stance_force_shape, int) and self.stance_force_shape > 8:
            problems.append(f"stance_force_shape = {self.stance_force_shape}: must be <= 8")
        if isinstance(self.sway_gain, bool) or not (isinstance(self.sway_gain, (int, float))
                                                     and math.isfinite(self.sway_gain) and self.sway_gain >= 0):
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

    def rows(self, rows: slice) -> ContactInterval:
        """The same interval for the gaits ``rows`` only."""
        return ContactInterval(self.start[rows], self.end[rows], self.x[rows])


@dataclass(frozen=True, eq=False)
class Timeline:
    """Phases and the contact schedule, per particle.

    Attributes:
        bounds: (N, P + 1) phase boundaries [s]; phase i spans [bounds[:, i], bounds[:, i + 1]].
        kind: (P,) :data:`PHASE_DOUBLE`, :data:`PHASE_STANCE` or :data:`PHASE_FLIGHT`.
        stance_foot: (P,) 0 left, 1 right, −1 for double support and flight.
        contacts: per foot (left, right), the ordered contact intervals.
        flight_time: (N,) T_f [s]. stance_time: (N,) T_s of a running step [s].
    """

    bounds: np.ndarray
    kind: np.ndarray
    stance_foot: np.ndarray
    contacts: tuple[tuple[ContactInterval, ...], tuple[ContactInterval, ...]]
    flight_time: np.ndarray
    stance_time: np.ndarray

    @property
    def n_phases(self) -> int:
        return int(self.kind.size)

    def rows(self, rows: slice) -> Timeline:
        """The timeline of the gaits ``rows`` only (the phase kinds and stance feet are every gait's)."""
        return Timeline(self.bounds[rows], self.kind, self.stance_foot,
                        (tuple(c.rows(rows) for c in self.contacts[0]), tuple(c.rows(rows) for c in self.contacts[1])),
                        self.flight_time[rows], self.stance_time[rows])


def plan_timeline(params: np.ndarray, robot: Robot, options: GaitOptions) -> Timeline:
    """Phase boundaries and contact intervals for (N, 6) parameters. Vectorised over N; loops over the steps."""
    d_s, h_f = params[:, 2], params[:, 4]
    n = params.shape[0]
    t_st = options.step_time
    t_f = 2.0 * np.sqrt(2.0 * np.maximum(h_f, 0.0) / robot.gravity)
    t_s = t_st - t_f
    n_run = options.n_running_steps

    bounds = [np.zeros(n), np.full(n, t_st)]
    kind, foot = [PHASE_DOUBLE], [-1]
    for k in range(n_run):
        t_k = (k + 1) * t_st
        bounds += [t_k + t_s, np.full(n, t_k + t_st)]
        kind += [PHASE_STANCE, PHASE_FLIGHT]
        foot += [k % 2, -1]
    t_n = (n_run + 1) * t_st
    bounds += [np.full(n, t_n + t_st), np.full(n, options.duration)]
    kind += [PHASE_STANCE, PHASE_DOUBLE]
    foot += [n_run % 2, -1]

    end = np.full(n, options.duration)
    step_start = [np.full(n, (k + 1) * t_st) for k in range(n_run + 2)]
    left = [ContactInterval(np.zeros(n), step_start[0] + t_s, np.zeros(n))]
    right = [ContactInterval(np.zeros(n), step_start[0].copy(), np.zeros(n))]
    for k in range(1, n_run):
        sole = left if k % 2 == 0 else right
        sole.append(ContactInterval(step_start[k], step_start[k] + t_s, np.full(n, k) * d_s))
    stop_foot, close_foot = (right, left) if n_run % 2 == 1 else (left, right)
    stop_foot.append(ContactInterval(step_start[n_run], end, n_run * d_s))
    close_foot.append(ContactInterval(step_start[n_run + 1], end, n_run * d_s))
    return Timeline(
        bounds=np.stack(bounds, axis=1),
        kind=np.array(kind, dtype=np.int64),
        stance_foot=np.array(foot, dtype=np.int64),
        contacts=(tuple(left), tuple(right)),
        flight_time=t_f,
        stance_time=t_s,
    )
