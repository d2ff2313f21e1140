"""Problem registry for campaigns: a name and JSON-able options build a :class:`rungait.optim.Problem`.

Workers receive the name and options, never a pickled problem, and build the problem once per process
(:func:`get_problem` caches it). Built in:

- ``gait``: the running-gait problem, ``rungait.problems.gait_problem(**options)`` (3 objectives J_e, J_h, J_v),
  with ``reference_x`` set to the nominal gait (where the fitness scales are taken);
- ``toy``: :class:`ToyGaitProblem`, a cheap analytic stand-in with the same shape (6 variables, 3 objectives,
  constraints, a domain-knowledge seed point and a screening rule), for tests and smoke runs.

:func:`register_problem` adds more (in the worker processes too, e.g. from an imported module).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..optim import Problem

__all__ = ["ToyGaitProblem", "build_problem", "get_problem", "problem_names", "register_problem"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
ProblemFactory = Callable[..., Problem]


def _gait(**options: Any) -> Problem:
    try:
        from ..problems import gait_problem  # type: ignore[attr-defined,import-not-found,unused-ignore]
    except ImportError as exc:
        raise ConfigError(
            [f"problem 'gait' needs rungait.problems.gait_problem, which is not importable here ({exc})"],
            source="campaign config",
        ) from None
    problem = gait_problem(**options)
    if getattr(problem, "reference_x", None) is None:
        # The fitness scales are taken at the nominal (hand-designed) gait, not at the first seed of the
        # domain-knowledge design, so that "fitness 1" means "as good as the nominal gait".
        from ..gait import nominal_params

        gait_opts = getattr(problem, "gait", None)
        step_time = getattr(gait_opts, "step_time", None)
        robot = getattr(problem, "robot", None)
        x0 = nominal_params(robot) if step_time is None else nominal_params(robot, step_time)
        problem.reference_x = np.clip(x0, problem.xl, problem.xu)  # type: ignore[attr-defined]
    return problem  # type: ignore[no-any-return]


class ToyGaitProblem(Problem):
    """Analytic 3-objective stand-in for the gait problem (same API, microseconds per evaluation).

    ``x`` in ``[-5.12, 5.12]^n_var``. Objectives (all >= 0, minimised):

    - ``f1 = 1 + Rastrigin(x - 1) / n_var`` (multimodal: a PSO can get stuck, as on the gait);
    - ``f2 = 1 + |x - 1|^2 / n_var``;
    - ``f3 = 1 + |x - 0.5|^2 / n_var``.

    Constraint ``G = sum(x) / n_var - 1.5 <= 0``. The domain-knowledge seed is ``x = 0.6`` and the screening rule
    accepts feasible rows with ``f1 < 8`` (a stand-in for "satisfies the ZMP criterion").

    Args:
        n_var: number of variables.
        eval_delay: seconds slept per ``evaluate`` call, to make campaigns slow enough for kill/resume tests.
    """

    def __init__(self, n_var: int = 6, eval_delay: float = 0.0) -> None:
        super().__init__(np.full(n_var, -5.12), np.full(n_var, 5.12), n_obj=3, n_constr=1, name="ToyGait")
        self.eval_delay = float(eval_delay)

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        if self.eval_delay > 0:
            time.sleep(self.eval_delay)
        X = np.asarray(X, dtype=float)
        d = self.n_var
        z = X - 1.0
        f1 = 1.0 + (10.0 * d + np.sum(z**2 - 10.0 * np.cos(2 * np.pi * z), axis=1)) / d
        f2 = 1.0 + np.sum(z**2, axis=1) / d
        f3 = 1.0 + np.sum((X - 0.5) ** 2, axis=1) / d
        G = (X.sum(axis=1) / d - 1.5)[:, None]
        return np.column_stack([f1, f2, f3]), G

    def initial_points(self) -> FloatArray | None:
        return np.full((1, self.n_var), 0.6)

    def screen(self, F: FloatArray, G: FloatArray) -> BoolArray | None:
        return np.asarray((np.max(G, axis=1) <= 0) & (F[:, 0] < 8.0), dtype=bool)


_PROBLEMS: dict[str, ProblemFactory] = {"gait": _gait, "toy": ToyGaitProblem}


def register_problem(name: str, factory: ProblemFactory) -> None:
    """Make ``factory(**options)`` available as problem ``name`` in this process."""
    _PROBLEMS[name] = factory
    _cached_problem.cache_clear()


def problem_names() -> list[str]:
    return sorted(_PROBLEMS)


def build_problem(name: str, options: Mapping[str, Any] | None = None) -> Problem:
    """Build problem ``name`` with ``options``; unknown names and bad options raise :class:`ConfigError`."""
    if name not in _PROBLEMS:
        raise ConfigError(
            [f"problem = {name!r}: unknown problem (choose one of {', '.join(problem_names())})"],
            source="campaign config",
        )
    try:
        problem = _PROBLEMS[name](**dict(options or {}))
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError([f"problem_options for {name!r}: {exc}"], source="campaign config") from None
    if not isinstance(problem, Problem):
        raise ConfigError([f"problem {name!r} did not build a rungait.optim.Problem"], source="campaign config")
    return problem


def get_problem(name: str, options_json: str) -> Problem:
    """The problem for ``(name, options)``, built once per process (options as canonical JSON text)."""
    return _cached_problem(name, options_json)


@lru_cache(maxsize=8)
def _cached_problem(name: str, options_json: str) -> Problem:
    return build_problem(name, json.loads(options_json))
