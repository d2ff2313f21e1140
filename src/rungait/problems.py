"""The running-gait optimisation as a :class:`rungait.optim.Problem`: six gait parameters in, the three objectives
of eq. 11 (J_e, J_h, J_v) and the constraints of :mod:`rungait.objectives` out.

The paper's domain knowledge (Fig. 3, "DP(n) … which satisfy the ZMP criteria") enters through two hooks:

* :meth:`GaitProblem.initial_points` — a deterministic design of seed gaits: the nominal gait first, then the rest
  of its constant-speed family over D_s (×0.95, 1, 1.05) × H_f (×2/3, 1, 4/3) × θ_trunk (×0.5, 1, 1.5), 26 more
  gaits, then a Halton design of 33 gaits within ±15 % of the problem's ranges around the nominal one. No
  randomness: the same 60 seeds every run.
* :meth:`GaitProblem.screen` — the ZMP criterion: the ZMP stays inside the support polygon (``zmp_support <= 0``)
  and the evaluation is finite.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.stats import qmc

from .errors import ConfigError
from .gait import GaitOptions, nominal_params, param_bounds
from .objectives import OBJECTIVES, EvaluationOptions, constraint_names, evaluate_gaits
from .optim import Problem
from .robot import Robot, default_robot

__all__ = ["GaitProblem", "domain_knowledge_params", "gait_problem"]


def domain_knowledge_params(
    robot: Robot | None = None,
    options: GaitOptions | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Seed gaits (60, 6): the constant-speed family around the nominal gait and a Halton design near it, inside
    ``bounds`` (default: :func:`rungait.gait.param_bounds`)."""
    rb = default_robot() if robot is None else robot
    opts = options or GaitOptions()
    lo, hi = param_bounds(rb) if bounds is None else bounds
    x0 = nominal_params(rb, opts.step_time)
    shift = 0.5 * (x0[1] - x0[0])  # the nominal gait's stance interval sits this far ahead of centre [m]
    rows = []
    for d_s in x0[2] * np.array([0.95, 1.0, 1.05]):
        for h_f in x0[4] * np.array([2.0 / 3.0, 1.0, 4.0 / 3.0]):
            for theta in x0[3] * np.array([0.5, 1.0, 1.5]):
                flight = 2.0 * math.sqrt(2.0 * h_f / rb.gravity)
                speed = d_s / opts.step_time
                d_x = 0.5 * (d_s - speed * flight)
                rows.append([d_x - shift, d_x + shift, d_s, theta, h_f, speed])
    halton = qmc.Halton(d=6, scramble=False).random(34)[1:]  # skip the origin
    near = x0 + (2.0 * halton - 1.0) * 0.15 * (hi - lo)
    grid = np.array(rows)
    others = grid[np.any(np.abs(grid - x0) > 1e-12, axis=1)]
    seeds = np.vstack([x0, others, near])  # the nominal gait first: it is the reference of the scalar fitness
    return np.clip(seeds, lo, hi)


class GaitProblem(Problem):
    """Minimise (J_e [W], J_h [m], J_v [N²·m²·s]) over the six gait parameters, subject to g(x) <= 0.

    The paper's experiment sets the step length to 0.1 m while keeping D_s among the parameters. Left free within
    its physical bounds, D_s runs to its lower bound (shorter steps at the fixed cycle time are a slower run,
    which costs less energy and yaw moment), so by default the step length is held within ±10 % of the requested
    one; ``step_length=None`` frees it.

    Args:
        robot: the robot (default: the paper's Table 1 robot).
        evaluation: objective and constraint options (:class:`~rungait.objectives.EvaluationOptions`).
        gait: procedure options (:class:`~rungait.gait.GaitOptions`).
        step_length: requested step length [m] (default: the nominal gait's, 0.1 m), or None.
        step_tolerance: relative band around ``step_length`` that D_s may take [-].
    """

    def __init__(
        self,
        robot: Robot | None = None,
        evaluation: EvaluationOptions | None = None,
        gait: GaitOptions | None = None,
        step_length: float | None = 0.10,
        step_tolerance: float = 0.10,
    ) -> None:
        self.robot = default_robot() if robot is None else robot
        self.evaluation = evaluation or EvaluationOptions()
        self.gait = gait or GaitOptions()
        self.constraint_names = constraint_names(self.evaluation)
        lo, hi = param_bounds(self.robot)
        if step_length is not None:
            if not (np.isfinite(step_length) and lo[2] <= step_length <= hi[2] and 0 < step_tolerance < 1):
                raise ConfigError(
                    [f"step_length = {step_length!r}, step_tolerance = {step_tolerance!r}: need a step within "
                     f"[{lo[2]:.3g}, {hi[2]:.3g}] m and a tolerance in (0, 1)"], source="gait problem")
            lo[2] = max(lo[2], step_length * (1 - step_tolerance))
            hi[2] = min(hi[2], step_length * (1 + step_tolerance))
        _check_box_in_domain(lo, hi, self.gait.step_time, self.robot.gravity)
        super().__init__(lo, hi, n_obj=len(OBJECTIVES), n_constr=len(self.constraint_names), name="running-gait")
        self._zmp = self.constraint_names.index("zmp_support")
        # the scalar fitness normalises each objective by its value on the nominal gait
        self.reference_x = nominal_params(self.robot, self.gait.step_time)

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ev = evaluate_gaits(X, self.robot, self.evaluation, **self.gait.__dict__)
        return ev.objectives, ev.constraints

    def initial_points(self) -> np.ndarray:
        return domain_knowledge_params(self.robot, self.gait, (self.xl, self.xu))

    def screen(self, F: np.ndarray, G: np.ndarray) -> np.ndarray:
        ok = np.isfinite(F).all(axis=1) & np.isfinite(G).all(axis=1)
        return np.asarray(ok & (G[:, self._zmp] <= 0.0))


def _check_box_in_domain(lo: np.ndarray, hi: np.ndarray, step_time: float, gravity: float) -> None:
    """Every point of the search box must lie in the planner's domain (the flight of the highest H_f fits in the
    step), else an optimiser would meet a ParamsError mid-run: refuse the problem up front instead."""
    from .errors import ParamsError
    from .gait.params import check_param_domain

    try:
        check_param_domain(np.vstack([lo, hi]), step_time, gravity)
    except ParamsError as exc:
        raise ConfigError([f"the search box [{lo[4]:.4g}, {hi[4]:.4g}] m of H_f leaves the planner's domain at a "
                           f"{step_time:g} s step: {p}" for p in exc.problems] + [
                           "use a longer cycle_time or a robot with shorter legs"], source="gait problem") from None


def gait_problem(robot: Robot | str | None = None, **options: Any) -> GaitProblem:
    """Build the gait problem; ``robot`` may be a TOML path, ``options`` any field of EvaluationOptions or
    GaitOptions (e.g. ``sample_rate=50``, ``friction_model="cwc"``)."""
    from .robot import load_robot

    rb = load_robot(robot) if isinstance(robot, str) else robot
    ev_fields = set(EvaluationOptions.__dataclass_fields__)
    gait_fields = set(GaitOptions.__dataclass_fields__)
    own = {"step_length", "step_tolerance"}
    unknown = sorted(set(options) - ev_fields - gait_fields - own)
    if unknown:
        raise ConfigError([f"{k}: unknown gait-problem option" for k in unknown], source="gait problem")
    ev = EvaluationOptions(**{k: v for k, v in options.items() if k in ev_fields})
    gait = GaitOptions(**{k: v for k, v in options.items() if k in gait_fields})
    return GaitProblem(rb, ev, gait, **{k: v for k, v in options.items() if k in own})
