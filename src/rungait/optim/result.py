"""The outcome of :func:`rungait.optim.minimize`: frozen dataclasses and the stop status."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["HistoryEntry", "LeastInfeasible", "Progress", "Result", "Status"]

FloatArray = NDArray[np.float64]


class Status(StrEnum):
    """Why the run stopped."""

    VTR_REACHED = "vtr_reached"
    MAX_NFC = "max_nfc"
    CALLBACK = "callback"
    ALGORITHM_DONE = "algorithm_done"


@dataclass(frozen=True)
class HistoryEntry:
    """One ask/tell round (a swarm move, an opposition batch, a generation or a start batch).

    Attributes:
        iteration: the algorithm's iteration counter after the round (swarm moves or generations).
        nfc: evaluations so far, including this round.
        best_scalar: best feasible scalar fitness so far (``inf`` if nothing feasible yet).
        archive_size: points the algorithm currently keeps as its answer.
        batch_size: evaluations in this round.
    """

    iteration: int
    nfc: int
    best_scalar: float
    archive_size: int
    batch_size: int


@dataclass(frozen=True)
class Progress:
    """What a ``minimize`` callback receives after every round; return True from the callback to stop."""

    nfc: int
    max_nfc: int
    iteration: int
    best_scalar: float
    archive_size: int
    nfc_to_vtr: int | None


@dataclass(frozen=True, eq=False)
class LeastInfeasible:
    """The evaluated point with the smallest total constraint violation, reported when no point was feasible.

    Attributes:
        x, f, g: the point, its objectives and its raw constraint values (``(n_var,)``, ``(n_obj,)``, ``(n_constr,)``).
        violation: its total violation (inequalities ``max(g, 0)``, equalities ``max(|h| - eq_tol, 0)``), > 0.
        nfc: 1-based index of its evaluation.
    """

    x: FloatArray
    f: FloatArray
    g: FloatArray
    violation: float
    nfc: int


@dataclass(frozen=True, eq=False)
class Result:
    """Result of one optimisation run.

    Attributes:
        X, F, G: the feasible non-dominated set found (several objectives), or the single best feasible point
            (one objective), shapes ``(k, n_var)``, ``(k, n_obj)``, ``(k, n_constr)``; ``k = 0`` if nothing feasible.
        nfc: total number of evaluations (every row passed to ``evaluate``).
        nfc_to_vtr: 1-based index of the first evaluation whose scalar fitness was feasible and ``<= vtr``, or None.
        history: one :class:`HistoryEntry` per ask/tell round.
        seed: the seed the run used.
        status: why it stopped.
        n_nonfinite: evaluations with NaN or inf anywhere in their ``F`` or ``G`` row.
        best_scalar: best feasible scalar fitness over all evaluations (``inf`` if none was feasible).
        best_x: the point of ``best_scalar`` (``None`` if none was feasible).
        algorithm: the algorithm's name; ``settings``: its settings; ``vtr``, ``max_nfc``: the stopping rule.
        min_violation: the smallest total constraint violation over all evaluations: 0 when a feasible point was
            found, ``inf`` when every evaluation was non-finite.
        least_infeasible: when nothing was feasible, the evaluated point of ``min_violation`` (a
            :class:`LeastInfeasible`); ``None`` when a feasible point exists or every evaluation was non-finite.
    """

    X: FloatArray
    F: FloatArray
    G: FloatArray
    nfc: int
    nfc_to_vtr: int | None
    history: tuple[HistoryEntry, ...]
    seed: int
    status: Status
    n_nonfinite: int
    best_scalar: float
    best_x: FloatArray | None
    algorithm: str
    max_nfc: int
    vtr: float | None
    settings: dict[str, Any] = field(default_factory=dict)
    min_violation: float = 0.0
    least_infeasible: LeastInfeasible | None = None

    @property
    def history_array(self) -> FloatArray:
        """History as an array with columns (iteration, nfc, best_scalar, archive_size, batch_size)."""
        return np.array(
            [(h.iteration, h.nfc, h.best_scalar, h.archive_size, h.batch_size) for h in self.history], dtype=float
        ).reshape(-1, 5)

    def same_as(self, other: Result) -> bool:
        """Bit-for-bit equality of every field (NaN equal to NaN), used by the reproducibility tests."""
        arrays = ("X", "F", "G")
        for name in arrays:
            if not np.array_equal(getattr(self, name), getattr(other, name), equal_nan=True):
                return False
        if (self.best_x is None) != (other.best_x is None):
            return False
        if self.best_x is not None and other.best_x is not None and not np.array_equal(self.best_x, other.best_x):
            return False
        scalars = (
            "nfc", "nfc_to_vtr", "seed", "status", "n_nonfinite", "algorithm", "max_nfc", "vtr", "settings",
            "min_violation",
        )
        if any(getattr(self, n) != getattr(other, n) for n in scalars):
            return False
        a, b = self.least_infeasible, other.least_infeasible
        if (a is None) != (b is None):
            return False
        if a is not None and b is not None:
            if a.violation != b.violation or a.nfc != b.nfc:
                return False
            if not all(np.array_equal(getattr(a, n), getattr(b, n), equal_nan=True) for n in ("x", "f", "g")):
                return False
        return np.array_equal(self.history_array, other.history_array, equal_nan=True) and (
            self.best_scalar == other.best_scalar or (np.isnan(self.best_scalar) and np.isnan(other.best_scalar))
        )
