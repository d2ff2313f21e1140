"""``minimize``: drive any ask/tell algorithm on a problem with an exact evaluation budget and a VTR.

NFC is counted here, row by row, for every algorithm alike: every row passed to ``problem.evaluate`` is one
function call, whether it is a start point, a screening candidate, a swarm move or an opposite point. When the last
batch would overshoot ``max_nfc`` it is cut to the remaining budget, so a run spends exactly ``max_nfc`` evaluations
unless it reaches the VTR first (then it stops after the batch that reached it; ``nfc_to_vtr`` is still exact).

The scalar fitness for BFV/VTR comes from, in order: the ``scalarize`` argument, the problem's ``scalarize`` hook,
or :func:`default_scalarize`. Only feasible rows (violation 0, all values finite) with a finite scalar count.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .base import Algorithm
from .pareto import non_dominated_mask
from .problem import Problem, check_evaluation
from .result import HistoryEntry, LeastInfeasible, Progress, Result, Status

__all__ = ["as_problem", "default_scalarize", "minimize"]

FloatArray = NDArray[np.float64]
Scalarize = Callable[[FloatArray, FloatArray], FloatArray]


def default_scalarize(F: FloatArray, G: FloatArray) -> FloatArray:
    """``F[:, 0]`` for one objective; the plain sum of the objectives for several (pass your own for anything else)."""
    return F[:, 0] if F.shape[1] == 1 else F.sum(axis=1)


def as_problem(problem: Any) -> Problem:
    """``problem`` itself if it is a rungait :class:`Problem`; a pymoo problem wrapped by
    :func:`~rungait.optim.pymoo_adapters.from_pymoo`; anything else raises ``ValueError`` saying what to pass."""
    if isinstance(problem, Problem):
        return problem
    if _is_pymoo_problem(problem):
        from .pymoo_adapters import from_pymoo

        return from_pymoo(problem)
    raise ValueError(
        f"problem must be a rungait.optim.Problem, got {type(problem).__module__}.{type(problem).__qualname__}; "
        "wrap a batched function with rungait.optim.FunctionProblem(func, xl, xu, n_obj=..., n_constr=...), "
        "or pass a pymoo problem (it is wrapped by rungait.optim.from_pymoo)"
    )


def _is_pymoo_problem(obj: Any) -> bool:
    return any(c.__module__ == "pymoo.core.problem" and c.__name__ == "Problem" for c in type(obj).__mro__)


def minimize(
    problem: Problem | Any,
    algorithm: Algorithm,
    *,
    max_nfc: int,
    seed: int,
    vtr: float | None = None,
    callback: Callable[[Progress], bool | None] | None = None,
    scalarize: Scalarize | None = None,
    stop_at_vtr: bool = True,
) -> Result:
    """Run ``algorithm`` on ``problem`` until ``max_nfc`` evaluations or until the scalar fitness reaches ``vtr``.

    Args:
        problem: the problem (batched ``evaluate``); a pymoo problem is accepted and wrapped by ``from_pymoo``.
        algorithm: an :class:`~rungait.optim.base.Algorithm` (OBLMOPSO, PSO, GA or a pymoo adapter); it is set up
            afresh, so one instance can be reused for several runs.
        max_nfc: evaluation budget (>= 1).
        seed: non-negative integer; the only source of randomness (``numpy.random.SeedSequence(seed)``).
        vtr: value to reach for the scalar fitness, or None to always spend the whole budget.
        callback: called with a :class:`Progress` after every round; returning True stops the run.
        scalarize: ``(F, G) -> (N,)`` scalar fitness, lower is better; overrides the problem's hook.
        stop_at_vtr: stop once the VTR is reached (True) or only record ``nfc_to_vtr`` and go on (False).
    """
    if isinstance(max_nfc, bool) or not isinstance(max_nfc, int | np.integer) or max_nfc < 1:
        raise ValueError(f"max_nfc must be a positive integer, got {max_nfc!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if vtr is not None and not np.isfinite(vtr):
        raise ValueError(f"vtr must be finite or None, got {vtr!r}")
    problem = as_problem(problem)
    if not isinstance(algorithm, Algorithm):
        raise ValueError(
            f"algorithm must be a rungait.optim.Algorithm (OBLMOPSO, PSO, GA or a Pymoo* adapter), got "
            f"{type(algorithm).__module__}.{type(algorithm).__qualname__}; for a pymoo algorithm use "
            "PymooAlgorithm(lambda **kw: <your pymoo algorithm>)"
        )
    algorithm.setup(problem, np.random.SeedSequence(int(seed)), max_nfc=int(max_nfc))

    def scal(F: FloatArray, G: FloatArray) -> FloatArray:
        out = scalarize(F, G) if scalarize is not None else problem.scalarize(F, G)
        if out is None:
            out = default_scalarize(F, G)
        s = np.asarray(out, dtype=float).reshape(-1)
        if s.shape != (F.shape[0],):
            raise ValueError(f"scalarize returned shape {s.shape}, expected ({F.shape[0]},)")
        return s

    nfc = 0
    n_nonfinite = 0
    best = np.inf
    best_x: FloatArray | None = None
    best_fg: tuple[FloatArray, FloatArray] | None = None
    nfc_to_vtr: int | None = None
    history: list[HistoryEntry] = []
    status = Status.MAX_NFC
    least_cv = np.inf
    least: tuple[FloatArray, FloatArray, FloatArray, int] | None = None
    while nfc < max_nfc:
        if algorithm.finished:
            status = Status.ALGORITHM_DONE
            break
        X = algorithm.ask()
        X = X[: max_nfc - nfc]
        if X.shape[0] == 0:
            status = Status.ALGORITHM_DONE
            break
        F, G = problem.evaluate(X)
        F, G = check_evaluation(F, G, X.shape[0], problem.n_obj, problem.n_constr)
        cv = problem.total_violation(F, G)
        n_nonfinite += int(np.sum(~np.isfinite(cv)))
        if len(cv) and float(np.min(cv)) < least_cv:
            i = int(np.argmin(cv))
            least_cv = float(cv[i])
            least = (X[i].copy(), F[i].copy(), G[i].copy(), nfc + i + 1)
        with np.errstate(invalid="ignore"):
            s = scal(F, G)
        eligible = (cv == 0) & np.isfinite(s)
        s_ok = np.where(eligible, s, np.inf)
        if np.any(eligible):
            i = int(np.argmin(s_ok))
            if s_ok[i] < best:
                best = float(s_ok[i])
                best_x = X[i].copy()
                best_fg = (F[i].copy(), G[i].copy())
        if vtr is not None and nfc_to_vtr is None:
            hits = np.flatnonzero(eligible & (s_ok <= vtr))
            if hits.size:
                nfc_to_vtr = nfc + int(hits[0]) + 1
        nfc += X.shape[0]
        algorithm.tell(F, G)
        history.append(HistoryEntry(algorithm.n_iter, nfc, best, algorithm.archive_size, int(X.shape[0])))
        if nfc_to_vtr is not None and stop_at_vtr:
            status = Status.VTR_REACHED
            break
        if callback is not None:
            progress = Progress(nfc, max_nfc, algorithm.n_iter, best, algorithm.archive_size, nfc_to_vtr)
            if callback(progress):
                status = Status.CALLBACK
                break
    if nfc_to_vtr is not None:
        status = Status.VTR_REACHED if stop_at_vtr else status
    if problem.n_obj == 1:
        # The best point ever evaluated, not the algorithm's final one: CMA-ES, for one, may have moved away from it.
        if best_x is None or best_fg is None:
            RX, RF, RG = np.zeros((0, problem.n_var)), np.zeros((0, 1)), np.zeros((0, problem.n_constr))
        else:
            RX, RF, RG = best_x[None, :].copy(), best_fg[0][None, :], best_fg[1][None, :]
    else:
        RX, RF, RG = _answer(algorithm, problem)
    settings = dict(algorithm.settings_dict())
    least_infeasible = None
    if least is not None and least_cv > 0:
        least_infeasible = LeastInfeasible(least[0], least[1], least[2], least_cv, least[3])
    return Result(
        X=RX,
        F=RF,
        G=RG,
        nfc=nfc,
        nfc_to_vtr=nfc_to_vtr,
        history=tuple(history),
        seed=int(seed),
        status=status,
        n_nonfinite=n_nonfinite,
        best_scalar=best,
        best_x=best_x,
        algorithm=algorithm.name,
        max_nfc=int(max_nfc),
        vtr=None if vtr is None else float(vtr),
        settings=settings,
        min_violation=least_cv,
        least_infeasible=least_infeasible,
    )


def _answer(algorithm: Algorithm, problem: Problem) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Feasible non-dominated rows of the algorithm's answer (archive, or final population)."""
    X, F, G = algorithm.result_set()
    cv = problem.total_violation(F, G)
    ok = cv == 0
    X, F, G = X[ok], F[ok], G[ok]
    if len(X):
        nd = non_dominated_mask(F, np.zeros(len(F)))
        X, F, G = X[nd], F[nd], G[nd]
    return X.copy(), F.copy(), G.copy()
