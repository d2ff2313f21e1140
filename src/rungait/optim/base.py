"""The ask/tell contract every rungait optimiser follows.

Usage without :func:`rungait.optim.minimize` (e.g. when evaluations run on a cluster)::

    alg = OBLMOPSO()
    alg.setup(problem, seed=1)
    for _ in range(100):
        X = alg.ask()                 # (n, n_var), always inside [xl, xu]
        F, G = evaluate_elsewhere(X)  # (n, n_obj), (n, n_constr)
        alg.tell(F, G)                # the first len(F) rows of X were evaluated

``tell`` accepts fewer rows than ``ask`` returned (the first ``k``); that is how ``minimize`` spends exactly
``max_nfc`` evaluations when the last batch does not fit.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .problem import Problem, check_evaluation

__all__ = ["Algorithm", "make_rng"]

FloatArray = NDArray[np.float64]


def make_rng(seed: int | np.random.SeedSequence | None) -> np.random.Generator:
    """The only way rungait.optim creates randomness: a PCG64 ``Generator`` from a ``SeedSequence``."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return np.random.default_rng(ss)


class Algorithm:
    """Base class: holds the problem, the random generator and the pending batch; subclasses implement the rest.

    Subclasses implement ``_setup``, ``_ask`` and ``_tell`` and may override ``result_set`` and ``archive_size``.
    """

    name = "Algorithm"

    def __init__(self) -> None:
        self.problem: Problem | None = None
        self.rng: np.random.Generator = make_rng(0)
        self.n_iter = 0
        self._pending: FloatArray | None = None
        self._max_nfc: int | None = None

    # -- public API -------------------------------------------------------------------------------------------
    def setup(
        self, problem: Problem, seed: int | np.random.SeedSequence | None = None, *, max_nfc: int | None = None
    ) -> None:
        """Reset the state for ``problem``; ``seed`` drives every random draw; ``max_nfc`` is an optional hint."""
        self.problem = problem
        self.rng = make_rng(seed)
        self.n_iter = 0
        self._pending = None
        self._max_nfc = max_nfc
        self._setup()

    def ask(self) -> FloatArray:
        """The next batch of points to evaluate, ``(n, n_var)``; asking twice without telling returns the same."""
        if self.problem is None:
            raise RuntimeError(f"{self.name}: call setup(problem, seed) before ask()")
        if self._pending is None:
            X = np.asarray(self._ask(), dtype=float)
            self._pending = np.clip(X, self.problem.xl, self.problem.xu)
        return self._pending.copy()

    def tell(self, F: ArrayLike, G: ArrayLike | None = None) -> None:
        """Report ``F (k, n_obj)`` and ``G (k, n_constr)`` for the first ``k`` rows of the last ``ask``."""
        if self.problem is None or self._pending is None:
            raise RuntimeError(f"{self.name}: tell() without a pending ask()")
        p = self.problem
        Fa = np.asarray(F, dtype=float)
        k = Fa.shape[0] if Fa.ndim >= 1 else 0
        if k > self._pending.shape[0] or k == 0:
            raise ValueError(f"{self.name}: told {k} rows, but the last ask() returned {self._pending.shape[0]}")
        Fa, Ga = check_evaluation(Fa, G, k, p.n_obj, p.n_constr)
        X = self._pending[:k]
        self._pending = None
        self._tell(X, Fa, Ga, p.total_violation(Fa, Ga))

    def result_set(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Candidate output ``(X, F, G)``: ``minimize`` keeps its feasible non-dominated rows."""
        raise NotImplementedError

    @property
    def finished(self) -> bool:
        """True when the algorithm has nothing more to ask (e.g. CMA-ES converged without restarts)."""
        return False

    @property
    def archive_size(self) -> int:
        """Number of points currently kept as the answer (archive or elite)."""
        return int(self.result_set()[0].shape[0])

    def settings_dict(self) -> dict[str, Any]:
        """The algorithm's settings as plain JSON-able values."""
        return {}

    # -- subclass hooks ---------------------------------------------------------------------------------------
    def _setup(self) -> None:
        raise NotImplementedError

    def _ask(self) -> FloatArray:
        raise NotImplementedError

    def _tell(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        raise NotImplementedError
