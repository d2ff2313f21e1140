"""Bridges to pymoo (optional extra ``[baselines]``): pymoo algorithms on rungait problems, and back.

- :class:`PymooGA`, :class:`PymooNSGA2`, :class:`PymooCMAES` run pymoo's algorithm through its ask/tell interface,
  so they work with :func:`rungait.optim.minimize` exactly like the native algorithms (same NFC accounting, VTR,
  history and Result). Keyword arguments go to the pymoo constructor unchanged.
- :class:`PymooNSGA3` and :class:`PymooMOEAD` need reference directions; by default they get
  :func:`reference_directions` for the problem's number of objectives.
- :func:`from_pymoo` wraps a pymoo problem as a rungait :class:`~rungait.optim.problem.Problem` (equality
  constraints included); :func:`rungait.optim.minimize` does this by itself when handed a pymoo problem.
- :func:`to_pymoo_problem` turns any rungait :class:`~rungait.optim.problem.Problem` into a ``pymoo`` Problem, so
  that pymoo users can run any pymoo algorithm on, e.g., the gait problem.

pymoo is imported only inside these functions. Seeding: the integer seed handed to pymoo is drawn from the run's
``SeedSequence``. pymoo 0.6.2 itself uses a ``Generator``, but the ``cma`` package behind CMA-ES seeds and draws from
numpy's legacy global RNG; every call into pymoo therefore runs with the global RNG (numpy's and Python's
``random``) swapped to the adapter's own state and back, so runs stay reproducible and leave the caller's global
state untouched.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._checks import int_problem
from .base import Algorithm
from .pareto import constraint_violation
from .problem import Problem

__all__ = [
    "PymooAlgorithm",
    "PymooCMAES",
    "PymooGA",
    "PymooMOEAD",
    "PymooNSGA2",
    "PymooNSGA3",
    "PymooProblem",
    "from_pymoo",
    "das_dennis",
    "reference_directions",
    "to_pymoo_problem",
]

FloatArray = NDArray[np.float64]

# Large but finite: pymoo's sorting and crowding need finite numbers; 1e100 still loses to every real value.
_HUGE = 1e100


class PymooProblem(Problem):
    """A pymoo problem as a rungait :class:`Problem` (made by :func:`from_pymoo`).

    ``G`` holds pymoo's inequality constraints ``G <= 0`` followed by its equality constraints ``H = 0``
    (``n_eq_constr`` of them, satisfied within ``eq_tol``). The whole batch goes to pymoo's ``evaluate`` at once.

    Attributes:
        pymoo_problem: the wrapped pymoo problem.
    """

    def __init__(self, pymoo_problem: Any, *, eq_tol: float = 1e-4, name: str | None = None) -> None:
        pp = pymoo_problem
        n_var = int(pp.n_var)
        xl, xu = pp.xl, pp.xu
        if xl is None or xu is None:
            raise ValueError(f"{type(pp).__name__} has no box bounds (xl/xu is None); rungait needs finite bounds")
        n_ieq = int(getattr(pp, "n_ieq_constr", 0))
        n_eq = int(getattr(pp, "n_eq_constr", 0))
        super().__init__(
            np.broadcast_to(np.asarray(xl, dtype=float), (n_var,)).copy(),
            np.broadcast_to(np.asarray(xu, dtype=float), (n_var,)).copy(),
            n_obj=int(pp.n_obj),
            n_constr=n_ieq + n_eq,
            n_eq_constr=n_eq,
            eq_tol=eq_tol,
            name=name or type(pp).__name__,
        )
        self.n_ieq_constr = n_ieq
        self.pymoo_problem = pp

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        want = ["F"] + (["G"] if self.n_ieq_constr else []) + (["H"] if self.n_eq_constr else [])
        out = self.pymoo_problem.evaluate(np.atleast_2d(X), return_values_of=want, return_as_dictionary=True)
        n = X.shape[0]
        F = np.asarray(out["F"], dtype=float).reshape(n, self.n_obj)
        parts = []
        if self.n_ieq_constr:
            parts.append(np.asarray(out["G"], dtype=float).reshape(n, self.n_ieq_constr))
        if self.n_eq_constr:
            parts.append(np.asarray(out["H"], dtype=float).reshape(n, self.n_eq_constr))
        G = np.concatenate(parts, axis=1) if parts else np.zeros((n, 0))
        return F, G


def from_pymoo(problem: Any, *, eq_tol: float = 1e-4) -> PymooProblem:
    """Wrap a ``pymoo.core.problem.Problem`` as a rungait :class:`Problem` (see :class:`PymooProblem`).

    Args:
        problem: a pymoo problem with box bounds, e.g. ``pymoo.problems.get_problem("zdt4")``.
        eq_tol: tolerance of its equality constraints ``|H| <= eq_tol``.
    """
    try:
        from pymoo.core.problem import Problem as _PP
    except ImportError as exc:  # pragma: no cover - only without the extra
        raise ValueError("from_pymoo needs pymoo: pip install 'rungait[baselines]'") from exc
    if not isinstance(problem, _PP):
        raise ValueError(f"from_pymoo expects a pymoo Problem, got {type(problem).__module__}.{type(problem).__name__}")
    return PymooProblem(problem, eq_tol=eq_tol)


def to_pymoo_problem(problem: Problem, *, guard_nonfinite: bool = False) -> Any:
    """A ``pymoo.core.problem.Problem`` that evaluates ``problem`` in batches.

    Args:
        problem: the rungait problem.
        guard_nonfinite: add one inequality constraint that is 1 on rows with NaN/inf (0 otherwise), so that pymoo
            treats them as infeasible, as rungait does. Off by default because pymoo's PSOs refuse constraints.
            Either way NaN/inf are replaced by 1e100 before pymoo sees them.
    """
    from pymoo.core.problem import Problem as _PymooBase

    n_g = problem.n_constr + (1 if guard_nonfinite else 0)
    n_eq = problem.n_eq_constr

    class _Wrapped(_PymooBase):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(
                n_var=problem.n_var, n_obj=problem.n_obj, n_ieq_constr=n_g, xl=problem.xl.copy(), xu=problem.xu.copy()
            )
            self.rungait_problem = problem

        def _evaluate(self, x: FloatArray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            F, G = problem.evaluate(np.atleast_2d(x))
            F, G = _sanitize(F, _as_inequalities(G, n_eq, problem.eq_tol), guard_nonfinite)
            out["F"] = F
            if n_g:
                out["G"] = G

    return _Wrapped()


def _as_inequalities(G: FloatArray, n_eq: int, eq_tol: float) -> FloatArray:
    """Equality columns ``h`` as inequalities ``|h| - eq_tol <= 0``, so pymoo sees exactly rungait's feasibility."""
    G = np.asarray(G, dtype=float)
    if not n_eq:
        return G
    k = G.shape[1] - n_eq
    return np.concatenate([G[:, :k], np.abs(G[:, k:]) - eq_tol], axis=1)


def _sanitize(F: FloatArray, G: FloatArray, guard: bool) -> tuple[FloatArray, FloatArray]:
    bad = ~np.isfinite(constraint_violation(F, G))
    F = np.nan_to_num(np.asarray(F, dtype=float), nan=_HUGE, posinf=_HUGE, neginf=_HUGE)
    G = np.nan_to_num(np.asarray(G, dtype=float), nan=_HUGE, posinf=_HUGE, neginf=_HUGE)
    if guard:
        G = np.column_stack([G, bad.astype(float)]) if G.size else bad.astype(float)[:, None]
    return F, G


def _settings_problems(kwargs: dict[str, Any]) -> list[str]:
    """Problems with the sizes and the step of pymoo's keyword arguments, which pymoo does not check: a population
    of 0 ends the run without an evaluation, a negative one fails deep inside it, CMA-ES's sigma <= 0 stops at once."""
    checks = [int_problem(k, kwargs[k], lo) for k, lo in (("pop_size", 2), ("n_offsprings", 1))
              if kwargs.get(k) is not None]
    sigma = kwargs.get("sigma")
    if sigma is not None and not (isinstance(sigma, int | float) and not isinstance(sigma, bool)
                                  and math.isfinite(sigma) and sigma > 0):
        checks.append(f"sigma = {sigma!r}: must be a finite number > 0 (the initial step as a share of the box, "
                      "e.g. 0.1)")
    return [c for c in checks if c is not None]


def _keyword_names(module: str, cls_name: str) -> set[str]:
    """The keyword arguments pymoo's ``module.cls_name`` and its base classes name in their ``__init__`` (pymoo
    passes the rest on in ``**kwargs`` and then ignores them without a word)."""
    import importlib
    import inspect

    cls = getattr(importlib.import_module(module), cls_name)
    names: set[str] = set()
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        for par in inspect.signature(init).parameters.values():
            if par.kind in (par.POSITIONAL_OR_KEYWORD, par.KEYWORD_ONLY) and par.name != "self":
                names.add(par.name)
    return names


class PymooAlgorithm(Algorithm):
    """Run a pymoo algorithm built by ``factory(**kwargs)`` through ask/tell on a rungait problem."""

    name = "Pymoo"
    #: Give pymoo one extra constraint that is 1 on NaN/inf rows; algorithms that refuse constraints turn it off.
    _guard = True
    #: (module, class) of the pymoo algorithm a subclass builds: its keyword arguments are checked by name
    _pymoo_class: tuple[str, str] | None = None

    def __init__(self, factory: Callable[..., Any] | None = None, **kwargs: Any) -> None:
        super().__init__()
        problems = _settings_problems(kwargs)
        if self._pymoo_class is not None:
            known = _keyword_names(*self._pymoo_class)
            problems += [f"{k}: not a setting of pymoo's {self._pymoo_class[1]} (it would be ignored); known: "
                         f"{', '.join(sorted(known))}" for k in sorted(set(kwargs) - known)]
        if problems:
            raise ValueError(f"invalid {self.name} settings: " + "; ".join(problems))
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
        self._pp = to_pymoo_problem(p, guard_nonfinite=self._guard)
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
        self._single = pop is not None and not hasattr(pop, "__len__")
        if self._single:
            # Loop-wise algorithms (MOEA/D) ask for one Individual at a time and want it back in tell.
            from pymoo.core.population import Population

            pop = Population.create(pop)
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

        p = self.problem
        assert p is not None
        k = X.shape[0]
        if k < len(self._pop):
            # A partial batch happens only when the budget runs out; pymoo cannot digest it, and no ask follows,
            # so its rows are offered to the answer directly.
            self._last_X, self._last_F, self._last_G = X, F, G
            self._done = True
            return
        Fs, Gs = _sanitize(F, _as_inequalities(G, p.n_eq_constr, p.eq_tol), self._guard)
        with self._own_global_rng():
            static = StaticProblem(self._pp, F=Fs, G=Gs)
            Evaluator().eval(static, self._pop)
            self._pop.set("rungait_G", np.asarray(G, dtype=float))
            self._alg.tell(infills=self._pop[0] if self._single else self._pop)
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
            X = np.asarray(opt.get("X"), dtype=float)
            F = np.asarray(opt.get("F"), dtype=float)
            if self._guard:
                G_raw = np.asarray(opt.get("G"), dtype=float).reshape(len(opt), -1)
                ok = G_raw[:, -1] <= 0
            else:
                ok = np.all(F < _HUGE, axis=1)
            X, F = X[ok], F[ok]
            # pymoo keeps the transformed G (equalities as |h| - tol, plus the guard); each individual also
            # carries the raw G rungait evaluated, under "rungait_G".
            G = np.asarray(opt.get("rungait_G"), dtype=float).reshape(len(opt), p.n_constr)[ok]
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
    _pymoo_class = ("pymoo.algorithms.soo.nonconvex.ga", "GA")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_ga, **kwargs)


class PymooNSGA2(PymooAlgorithm):
    """pymoo's NSGA-II (defaults: pop 100, SBX eta 15, PM eta 20, binary tournament, rank and crowding)."""

    name = "PymooNSGA2"
    _pymoo_class = ("pymoo.algorithms.moo.nsga2", "NSGA2")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_nsga2, **kwargs)


class PymooCMAES(PymooAlgorithm):
    """pymoo's CMA-ES (single objective; defaults: sigma 0.1 of the normalised box, no restarts)."""

    name = "PymooCMAES"
    _pymoo_class = ("pymoo.algorithms.soo.nonconvex.cmaes", "CMAES")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_cmaes, **kwargs)


def das_dennis(n_obj: int, partitions: int) -> FloatArray:
    """pymoo's Das & Dennis lattice of unit-simplex points, ``partitions`` divisions per axis (the generator its
    ``"das-dennis"`` reference directions come from)."""
    from pymoo.util.reference_direction import UniformReferenceDirectionFactory

    return np.asarray(UniformReferenceDirectionFactory(n_obj, n_partitions=partitions)(), dtype=float)


def reference_directions(n_obj: int) -> FloatArray:
    """Default reference directions (Das & Dennis lattice): 100 for 2 objectives, 91 for 3 (12 partitions), then
    8, 6, 5, 4 ... partitions as the objectives grow (at least 2), as usual for NSGA-III and MOEA/D."""
    if n_obj < 2:
        raise ValueError(f"reference directions need at least 2 objectives, got {n_obj}")
    return das_dennis(n_obj, {2: 99, 3: 12, 4: 8, 5: 6, 6: 5}.get(n_obj, 4 if n_obj <= 8 else 3))


class _RefDirAlgorithm(PymooAlgorithm):
    """A pymoo algorithm that needs reference directions: made for the problem's ``n_obj`` unless given."""

    def _build(self) -> Any:
        p = self.problem
        assert p is not None
        if p.n_obj < 2:
            raise ValueError(f"{self.name} is multi-objective; the problem has n_obj = {p.n_obj}")
        kw = dict(self.kwargs)
        if kw.get("ref_dirs") is None:
            kw["ref_dirs"] = reference_directions(p.n_obj)
        else:
            rd = np.asarray(kw["ref_dirs"], dtype=float)
            if rd.ndim != 2 or rd.shape[1] != p.n_obj:
                raise ValueError(f"{self.name}: ref_dirs must have shape (k, {p.n_obj}), got {rd.shape}")
        assert self._factory is not None
        return self._factory(**kw)


def _nsga3(**kw: Any) -> Any:
    from pymoo.algorithms.moo.nsga3 import NSGA3

    return NSGA3(**kw)


def _moead(**kw: Any) -> Any:
    from pymoo.algorithms.moo.moead import MOEAD

    return MOEAD(**kw)


class PymooNSGA3(_RefDirAlgorithm):
    """pymoo's NSGA-III (Deb & Jain 2014): population = number of reference directions (default
    :func:`reference_directions`), SBX eta 30, PM eta 20, reference-point niching; handles constraints."""

    name = "PymooNSGA3"
    _pymoo_class = ("pymoo.algorithms.moo.nsga3", "NSGA3")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_nsga3, **kwargs)


class PymooMOEAD(_RefDirAlgorithm):
    """pymoo's MOEA/D (Zhang & Li 2007): one subproblem per reference direction, 20 neighbours, PBI-free default
    decomposition (Tchebycheff), SBX eta 20, PM eta 20. It asks for one point at a time. pymoo's MOEA/D refuses
    constraints, so a constrained problem raises ``ValueError``, and NaN/inf rows reach it as 1e100 objectives."""

    name = "PymooMOEAD"
    _pymoo_class = ("pymoo.algorithms.moo.moead", "MOEAD")
    _guard = False

    def _setup(self) -> None:
        p = self.problem
        assert p is not None
        if p.n_constr:
            raise ValueError(
                f"pymoo's MOEA/D does not handle constraints and {p.name} has {p.n_constr}; use PymooNSGA2, "
                "PymooNSGA3 or OBLMOPSO"
            )
        super()._setup()

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(_moead, **kwargs)
