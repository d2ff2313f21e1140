"""The optimisation problem: box bounds plus a batched objective/constraint function.

A problem is minimised. ``evaluate`` receives a whole population at once, ``X`` of shape ``(N, n_var)``, and returns
``F`` of shape ``(N, n_obj)`` and ``G`` of shape ``(N, n_constr)``; a row is feasible when every ``G <= 0``.
Non-finite values are allowed in the output: the optimisers treat such rows as infeasible with the worst possible
violation (see :func:`rungait.optim.pareto.constraint_violation`).

Three optional hooks carry domain knowledge into the optimisers (see ``docs/optim.md``):

- ``initial_points()`` returns seed points ``(k, n_var)`` (or ``None``), e.g. hand-designed gaits;
- ``screen(F, G)`` returns a boolean mask ``(N,)`` of the rows acceptable as start points (for the gait problem:
  "satisfies the ZMP criterion"); ``None`` means no screening;
- ``scalarize(F, G)`` returns one scalar fitness per row ``(N,)`` used for the best fitness value (BFV) and the
  value to reach (VTR); ``None`` means the default of :func:`rungait.optim.minimize.default_scalarize`.

This module knows nothing about robots.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .pareto import constraint_violation

__all__ = [
    "CountingProblem",
    "FunctionProblem",
    "Problem",
    "check_evaluation",
    "validate_bounds",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def validate_bounds(xl: ArrayLike, xu: ArrayLike, n_var: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Return the bounds as float arrays of shape ``(n_var,)`` or raise ``ValueError`` naming the bad entries.

    Args:
        xl, xu: lower and upper bounds, one per variable (a scalar is broadcast when ``n_var`` is given).
        n_var: expected number of variables, or ``None`` to take it from ``xl``.
    """
    lo = np.asarray(xl, dtype=float)
    hi = np.asarray(xu, dtype=float)
    if n_var is not None:
        if n_var < 1:
            raise ValueError(f"n_var must be >= 1, got {n_var}")
        if lo.ndim == 0:
            lo = np.full(n_var, float(lo))
        if hi.ndim == 0:
            hi = np.full(n_var, float(hi))
    if lo.ndim != 1 or hi.ndim != 1:
        raise ValueError(f"bounds must be 1-D arrays, got xl shape {lo.shape} and xu shape {hi.shape}")
    if lo.shape != hi.shape:
        raise ValueError(f"bounds shapes differ: xl shape {lo.shape}, xu shape {hi.shape}")
    if n_var is not None and lo.shape[0] != n_var:
        raise ValueError(f"bounds have {lo.shape[0]} entries but n_var = {n_var}")
    if lo.shape[0] == 0:
        raise ValueError("bounds are empty: a problem needs at least one variable")
    problems = []
    for i in np.flatnonzero(~np.isfinite(lo) | ~np.isfinite(hi)):
        problems.append(f"index {i}: bounds must be finite, got xl={float(lo[i])!r}, xu={float(hi[i])!r}")
    finite = np.isfinite(lo) & np.isfinite(hi)
    for i in np.flatnonzero(finite & (lo >= hi)):
        problems.append(f"index {i}: lower bound must be < upper bound, got xl={float(lo[i])!r} >= xu={float(hi[i])!r}")
    if problems:
        raise ValueError("invalid bounds: " + "; ".join(problems))
    return lo, hi


def check_evaluation(
    F: ArrayLike, G: ArrayLike | None, n: int, n_obj: int, n_constr: int
) -> tuple[FloatArray, FloatArray]:
    """Coerce one evaluation result to float arrays ``(n, n_obj)`` and ``(n, n_constr)`` or raise ``ValueError``.

    A 1-D ``F`` is accepted for single-objective problems and a ``None`` ``G`` for unconstrained ones.
    """
    Fa = np.asarray(F, dtype=float)
    if Fa.ndim == 1 and n_obj == 1:
        Fa = Fa[:, None]
    if Fa.shape != (n, n_obj):
        raise ValueError(f"evaluate returned F of shape {Fa.shape}, expected {(n, n_obj)}")
    if G is None:
        if n_constr != 0:
            raise ValueError(f"evaluate returned no G but the problem has n_constr = {n_constr}")
        Ga = np.zeros((n, 0))
    else:
        Ga = np.asarray(G, dtype=float)
        if Ga.ndim == 1 and n_constr == 1:
            Ga = Ga[:, None]
        if Ga.size == 0 and n_constr == 0:
            Ga = np.zeros((n, 0))
        if Ga.shape != (n, n_constr):
            raise ValueError(f"evaluate returned G of shape {Ga.shape}, expected {(n, n_constr)}")
    return Fa, Ga


class Problem:
    """Base class of a box-bounded minimisation problem evaluated in batches.

    Subclasses call ``super().__init__`` and override :meth:`evaluate` (and optionally the hooks).

    Attributes:
        n_var: number of decision variables.
        n_obj: number of objectives (all minimised).
        n_constr: number of constraint columns of ``G``: inequalities ``g <= 0`` first, then ``n_eq_constr``
            equalities.
        n_eq_constr: how many of the last columns of ``G`` are equalities ``h = 0``; a row satisfies one when
            ``|h| <= eq_tol``.
        eq_tol: tolerance of the equality constraints (default 1e-4).
        xl, xu: lower and upper bounds ``(n_var,)``, in the units of the decision variables.
        name: a short label used in reports.
    """

    def __init__(
        self,
        xl: ArrayLike,
        xu: ArrayLike,
        *,
        n_obj: int = 1,
        n_constr: int = 0,
        n_var: int | None = None,
        name: str | None = None,
        n_eq_constr: int = 0,
        eq_tol: float = 1e-4,
    ) -> None:
        if n_obj < 1:
            raise ValueError(f"n_obj must be >= 1, got {n_obj}")
        if n_constr < 0:
            raise ValueError(f"n_constr must be >= 0, got {n_constr}")
        if not 0 <= n_eq_constr <= n_constr:
            raise ValueError(
                f"n_eq_constr must be in [0, n_constr={n_constr}] (equalities are the last columns of G), "
                f"got {n_eq_constr}"
            )
        if not (np.isfinite(eq_tol) and eq_tol >= 0):
            raise ValueError(f"eq_tol must be finite and >= 0, got {eq_tol!r}")
        self.xl, self.xu = validate_bounds(xl, xu, n_var)
        self.n_var = int(self.xl.shape[0])
        self.n_obj = int(n_obj)
        self.n_constr = int(n_constr)
        self.n_eq_constr = int(n_eq_constr)
        self.eq_tol = float(eq_tol)
        self.name = name or type(self).__name__

    def total_violation(self, F: FloatArray, G: FloatArray) -> FloatArray:
        """Total constraint violation per row (0 = feasible), equalities within ``eq_tol``; see
        :func:`rungait.optim.pareto.constraint_violation`."""
        return constraint_violation(F, G, getattr(self, "n_eq_constr", 0), getattr(self, "eq_tol", 1e-4))

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Evaluate a batch ``X (N, n_var)``; return ``F (N, n_obj)`` and ``G (N, n_constr)`` (G <= 0 feasible)."""
        raise NotImplementedError

    # Hooks are methods returning None by default so that subclasses can override them without touching __init__.
    def initial_points(self) -> FloatArray | None:
        """Seed points ``(k, n_var)`` inside the bounds to start from, or ``None``."""
        return None

    def screen(self, F: FloatArray, G: FloatArray) -> BoolArray | None:
        """Mask ``(N,)`` of evaluated rows acceptable as start points, or ``None`` when there is no screening rule."""
        return None

    def scalarize(self, F: FloatArray, G: FloatArray) -> FloatArray | None:
        """Scalar fitness ``(N,)`` (lower is better) for BFV/VTR, or ``None`` to use the optimiser's default."""
        return None

    def __repr__(self) -> str:
        return f"{self.name}(n_var={self.n_var}, n_obj={self.n_obj}, n_constr={self.n_constr})"


class FunctionProblem(Problem):
    """A problem from a batched function ``func(X) -> F`` or ``func(X) -> (F, G)``.

    Args:
        func: batched function; returns ``F`` (unconstrained) or ``(F, G)``.
        xl, xu: bounds.
        n_obj, n_constr: output sizes (``n_constr`` counts every column of ``G``, equalities included).
        n_eq_constr, eq_tol: the last ``n_eq_constr`` columns of ``G`` are equalities ``|h| <= eq_tol``.
        initial_points: optional seed points ``(k, n_var)``.
        screen: optional screening rule ``(F, G) -> bool (N,)``.
        scalarize: optional scalar fitness ``(F, G) -> (N,)``.
    """

    def __init__(
        self,
        func: Callable[[FloatArray], Any],
        xl: ArrayLike,
        xu: ArrayLike,
        *,
        n_obj: int = 1,
        n_constr: int = 0,
        n_var: int | None = None,
        name: str | None = None,
        initial_points: ArrayLike | None = None,
        screen: Callable[[FloatArray, FloatArray], BoolArray] | None = None,
        scalarize: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
        n_eq_constr: int = 0,
        eq_tol: float = 1e-4,
    ) -> None:
        super().__init__(
            xl,
            xu,
            n_obj=n_obj,
            n_constr=n_constr,
            n_var=n_var,
            name=name or "FunctionProblem",
            n_eq_constr=n_eq_constr,
            eq_tol=eq_tol,
        )
        self._func = func
        self._initial = None if initial_points is None else np.atleast_2d(np.asarray(initial_points, dtype=float))
        self._screen = screen
        self._scalarize = scalarize

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        out = self._func(X)
        if isinstance(out, tuple):
            return check_evaluation(out[0], out[1], X.shape[0], self.n_obj, self.n_constr)
        return check_evaluation(out, None, X.shape[0], self.n_obj, self.n_constr)

    def initial_points(self) -> FloatArray | None:
        return None if self._initial is None else self._initial.copy()

    def screen(self, F: FloatArray, G: FloatArray) -> BoolArray | None:
        return None if self._screen is None else np.asarray(self._screen(F, G), dtype=bool)

    def scalarize(self, F: FloatArray, G: FloatArray) -> FloatArray | None:
        return None if self._scalarize is None else np.asarray(self._scalarize(F, G), dtype=float)


class CountingProblem(Problem):
    """Wrap a problem and record every evaluated row, so that tests and users can audit NFC exactly.

    Attributes:
        inner: the wrapped problem.
        n_calls: number of ``evaluate`` calls (batches).
        n_evals: number of evaluated rows (function evaluations).
        batch_sizes: the size of every batch, in order.
        X_log, F_log, G_log: every evaluated row, in evaluation order (row ``i`` is evaluation ``i + 1``).
    """

    def __init__(self, inner: Problem) -> None:
        super().__init__(
            inner.xl,
            inner.xu,
            n_obj=inner.n_obj,
            n_constr=inner.n_constr,
            name=f"Counting({inner.name})",
            n_eq_constr=getattr(inner, "n_eq_constr", 0),
            eq_tol=getattr(inner, "eq_tol", 1e-4),
        )
        self.inner = inner
        self.n_calls = 0
        self.n_evals = 0
        self.batch_sizes: list[int] = []
        self._X: list[FloatArray] = []
        self._F: list[FloatArray] = []
        self._G: list[FloatArray] = []

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        F, G = self.inner.evaluate(X)
        F, G = check_evaluation(F, G, X.shape[0], self.n_obj, self.n_constr)
        self.n_calls += 1
        self.n_evals += X.shape[0]
        self.batch_sizes.append(int(X.shape[0]))
        self._X.append(np.array(X, dtype=float))
        self._F.append(F.copy())
        self._G.append(G.copy())
        return F, G

    @property
    def X_log(self) -> FloatArray:
        return np.concatenate(self._X) if self._X else np.zeros((0, self.n_var))

    @property
    def F_log(self) -> FloatArray:
        return np.concatenate(self._F) if self._F else np.zeros((0, self.n_obj))

    @property
    def G_log(self) -> FloatArray:
        return np.concatenate(self._G) if self._G else np.zeros((0, self.n_constr))

    def initial_points(self) -> FloatArray | None:
        return self.inner.initial_points()

    def screen(self, F: FloatArray, G: FloatArray) -> BoolArray | None:
        return self.inner.screen(F, G)

    def scalarize(self, F: FloatArray, G: FloatArray) -> FloatArray | None:
        return self.inner.scalarize(F, G)
