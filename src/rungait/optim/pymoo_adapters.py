"""Bridges to pymoo (optional extra ``[baselines]``): pymoo algorithms on rungait problems, and back.

- :class:`PymooGA`, :class:`PymooNSGA2`, :class:`PymooCMAES` run pymoo's algorithm through its ask/tell interface,
  so they work with :func:`rungait.optim.minimize` exactly like the native algorithms (same NFC accounting, VTR,
  history and Result). Keyword arguments go to the pymoo constructor unchanged.
- :func:`to_pymoo_problem` turns any rungait :class:`~rungait.optim.problem.Problem` into a ``pymoo`` Problem, so
  that pymoo users can run any pymoo algorithm on, e.g., the gait problem.

pymoo is imported only inside these functions. Seeding: the integer seed handed to pymoo is drawn from the run's
``SeedSequence``. pymoo 0.6.2 itself uses a ``Generator``, but the ``cma`` package behind CMA-ES seeds and draws from
numpy's legacy global RNG; every call into pymoo therefore runs with the global RNG (numpy's and Python's
``random``) swapped to the adapter's own state and back, so runs stay reproducible and leave the caller's global
state untouched.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .base import Algorithm
from .pareto import constraint_violation
from .problem import Problem

__all__ = ["PymooAlgorithm", "PymooCMAES", "PymooGA", "PymooNSGA2", "to_pymoo_problem"]

FloatArray = NDArray[np.float64]

# Large but finite: pymoo's sorting and crowding need finite numbers; 1e100 still loses to every real value.
_HUGE = 1e100


def to_pymoo_problem(problem: Problem, *, guard_nonfinite: bool = False) -> Any:
    """A ``pymoo.core.problem.Problem`` that evaluates ``problem`` in batches.

    Args:
        problem: the rungait problem.
        guard_nonfinite: add one inequality constraint that is 1 on rows with NaN/inf (0 otherwise), so that pymoo
            treats them as infeasible, as rungait does. Off by default because pymoo's PSOs refuse constraints.
            Either way NaN/inf are replaced by 1e100 before pymoo sees them.
    """
    from pymoo.core.problem import Problem as PymooProblem

    n_g = problem.n_constr + (1 if guard_nonfinite else 0)

    class _Wrapped(PymooProblem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(
                n_var=problem.n_var, n_obj=problem.n_obj, n_ieq_constr=n_g, xl=problem.xl.copy(), xu=problem.xu.copy()
            )
            self.rungait_problem = problem

        def _evaluate(self, x: FloatArray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            F, G = problem.evaluate(np.atleast_2d(x))
            F, G = _sanitize(F, G, guard_nonfinite)
            out["F"] = F
            if n_g:
                out["G"] = G

    return _Wrapped()


def _sanitize(F: FloatArray, G: FloatArray, guard: bool) -> tuple[FloatArray, FloatArray]:
    bad = ~np.isfinite(constraint_violation(F, G))
    F = np.nan_to_num(np.asarray(F, dtype=float), nan=_HUGE, posinf=_HUGE, neginf=_HUGE)
    G = np.nan_to_num(np.asarray(G, dtype=float), nan=_HUGE, posinf=_HUGE, neginf=_HUGE)
    if guard:
        G = np.column_stack([G, bad.astype(float)]) if G.size else bad.astype(float)[:, None]
    return F, G


class PymooAlgorithm(Algorithm):
    """Run a pymoo algorithm built by ``factory(**kwargs)`` through ask/tell on a rungait problem."""

    name = "Pymoo"

    def __init__(self, factory: Callable[..., Any] | None = None, **kwargs: Any) -> None:
        super().__init__()
        self._factory = factory
        self.kwargs = dict(kwargs)
        self._done = False
        self._np_state: Any = None
        self._py_state: Any = None

    def settings_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.kwargs.items() if isinstance(v, int | float | str | bool | type(None))}

    def _build(self) -> Any:
        if self._factory is None:
            raise NotImplementedError
        return self._factory(**self.kwargs)

    @contextmanager
    def _own_global_rng(self) -> Iterator[None]:
        saved_np = np.random.get_state()  # noqa: NPY002
        saved_py = random.getstate()
        np.random.set_state(self._np_state)  # noqa: NPY002
        random.setstate(self._py_state)
        try:
            yield
        finally:
            self._np_state = np.random.get_state()  # noqa: NPY002
            self._py_state = random.getstate()
            np.random.set_state(saved_np)  # noqa: NPY002
            random.setstate(saved_py)

    def _setup(self) -> None:
        from pymoo.core.termination import NoTermination

        p = self.problem
        assert p is not None
        int_seed = int(self.rng.integers(0, 2**31 - 1))
        self._np_state = np.random.RandomState(int_seed).get_state()
        self._py_state = random.Random(int_seed).getstate()
        self._pp = to_pymoo_problem(p, guard_nonfinite=True)
        self._done = False
        self._last_X = np.zeros((0, p.n_var))
        self._last_F = np.zeros((0, p.n_obj))
        self._last_G = np.zeros((0, p.n_constr))
        with self._own_global_rng():
            self._alg = self._build()
            self._alg.setup(self._pp, termination=NoTermination(), seed=int_seed, verbose=False)

    @property
    def finished(self) -> bool:
        return self._done

    def _ask(self) -> FloatArray:
        with self._own_global_rng():
            pop = self._alg.ask() if self._alg.has_next() else None
        if pop is None or len(pop) == 0:
            self._done = True
            p = self.problem
            assert p is not None
            return np.zeros((0, p.n_var))
        self._pop = pop
        return np.asarray(pop.get("X"), dtype=float)

    def _tell(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        from pymoo.core.evaluator import Evaluator
        from pymoo.problems.static import StaticProblem

        k = X.shape[0]
        if k < len(self._pop):
            # A partial batch happens only when the budget runs out; pymoo cannot digest it, and no ask follows,
            # so its rows are offered to the answer directly.
            self._last_X, self._last_F, self._last_G = X, F, G
            self._done = True
            return
        Fs, Gs = _sanitize(F, G, True)
        with self._own_global_rng():
            static = StaticProblem(self._pp, F=Fs, G=Gs)
            Evaluator().eval(static, self._pop)
            self._alg.tell(infills=self._pop)
        self.n_iter += 1
        if not self._alg.has_next():
            self._done = True

    def result_set(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        p = self.problem
        assert p is not None
        alg = getattr(self, "_alg", None)
        opt = None if alg is None else alg.opt
        X, F, G = np.zeros((0, p.n_var)), np.zeros((0, p.n_obj)), np.zeros((0, p.n_constr))
        if opt is not None and len(opt):
            # pymoo holds the sanitised values, exact for finite rows; rows that were NaN/inf fail the guard column.
            G_raw = np.asarray(opt.get("G"), dtype=float).reshape(len(opt), -1)
            ok = G_raw[:, -1] <= 0
            X = np.asarray(opt.get("X"), dtype=float)[ok]
            F = np.asarray(opt.get("F"), dtype=float)[ok]
            G = G_raw[ok, : p.n_constr]
        return (
            np.concatenate([X, self._last_X]),
            np.concatenate([F, self._last_F]),
            np.concatenate([G, self._last_G]),
        )

    @property
    def archive_size(self) -> int:
        opt = getattr(self, "_alg", None)
        opt = None if opt is None else opt.opt
        return 0 if opt is None else len(opt)


def _ga(**kw: Any) -> Any:
    from pymoo.algorithms.soo.nonconvex.ga import GA

    return GA(**kw)


def _nsga2(**kw: Any) -> Any:
    from pymoo.algorithms.moo.nsga2 import NSGA2

    return NSGA2(**kw)


def _cmaes(**kw: Any) -> Any:
    from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

    return CMAES(**kw)


class PymooGA(PymooAlgorithm):
    """pymoo's single-objective GA (defaults: pop 100, SBX, PM, tournament, duplicate elimination)."""

    name = "PymooGA"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_ga, **kwargs)


class PymooNSGA2(PymooAlgorithm):
    """pymoo's NSGA-II (defaults: pop 100, SBX eta 15, PM eta 20, binary tournament, rank and crowding)."""

    name = "PymooNSGA2"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_nsga2, **kwargs)


class PymooCMAES(PymooAlgorithm):
    """pymoo's CMA-ES (single objective; defaults: sigma 0.1 of the normalised box, no restarts)."""

    name = "PymooCMAES"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_cmaes, **kwargs)
