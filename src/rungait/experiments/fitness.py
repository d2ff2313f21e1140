"""The scalar fitness behind the paper's BFV/VTR stopping rule, and the single-objective view of a problem.

Definition (see ``docs/experiments.md``)::

    fitness(F, G) = sum_k w_k * F_k / s_k     if the row is feasible (every G <= 0, every value finite)
                  = +inf                      otherwise

- ``F_k`` are the problem's objectives (for the gait: J_e [W], J_h [m], J_v [(N m)^2 s]), all minimised;
- ``s_k > 0`` are fixed scales, by default ``|F_k|`` at :func:`reference_point` (for the gait: the nominal gait
  ``rungait.gait.nominal_params``), so each term is "objective as a fraction of the hand-designed gait" and the nominal
  gait itself scores ``sum_k w_k = 1`` when it is feasible;
- ``w_k >= 0`` are weights normalised to sum to 1 (equal by default).

Infeasible rows get ``+inf``: the VTR can only be reached by a feasible point, which is also how
:func:`rungait.optim.minimize` counts BFV. Inside the optimisers constraints are handled by each algorithm's own
feasibility rules (Deb's rules for one objective), because the single-objective problem keeps ``G`` untouched
(:class:`ScalarizedProblem`); no penalty factor is involved anywhere.

The fitness is a pure function of ``(F, G)`` once the weights and scales are fixed, so it can be handed to
``minimize(..., scalarize=fitness)`` and shipped to worker processes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..optim import Problem, constraint_violation

__all__ = ["Fitness", "ScalarizedProblem", "first_column_fitness", "reference_point"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# A reference objective this close to zero cannot serve as a scale; 1 is used instead (recorded in the manifest).
_TINY_SCALE = 1e-12


@dataclass(frozen=True)
class Fitness:
    """Normalised weighted sum of the objectives, ``+inf`` for infeasible rows.

    Attributes:
        weights: ``w_k``, non-negative and summing to 1 (one per objective).
        scales: ``s_k > 0``, in the units of the objectives, so that ``F_k / s_k`` is dimensionless.
        names: optional objective names, for reports.
    """

    weights: tuple[float, ...]
    scales: tuple[float, ...]
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        w = np.asarray(self.weights, dtype=float)
        s = np.asarray(self.scales, dtype=float)
        problems = []
        if w.ndim != 1 or w.size == 0:
            problems.append(f"weights must be a non-empty list, got {self.weights!r}")
        elif s.shape != w.shape:
            problems.append(f"got {w.size} weights but {s.size} scales")
        if w.size and (not np.all(np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0):
            problems.append(f"weights must be finite, >= 0 and not all 0, got {list(self.weights)}")
        if s.size and (not np.all(np.isfinite(s)) or np.any(s <= 0)):
            problems.append(f"scales must be finite and > 0, got {list(self.scales)}")
        if self.names and len(self.names) != w.size:
            problems.append(f"got {len(self.names)} names for {w.size} objectives")
        if problems:
            raise ValueError("invalid fitness: " + "; ".join(problems))
        # Normalise once here so that the stored definition is exactly the one evaluated.
        object.__setattr__(self, "weights", tuple(float(v) for v in w / w.sum()))
        object.__setattr__(self, "scales", tuple(float(v) for v in s))

    @property
    def n_obj(self) -> int:
        return len(self.weights)

    def objective(self, F: ArrayLike) -> FloatArray:
        """The weighted normalised sum ``(N,)`` regardless of feasibility (NaN/inf propagate)."""
        Fa = np.asarray(F, dtype=float)
        if Fa.ndim != 2 or Fa.shape[1] != self.n_obj:
            raise ValueError(f"fitness expects F of shape (N, {self.n_obj}), got {Fa.shape}")
        with np.errstate(invalid="ignore", over="ignore"):
            return np.asarray((Fa / np.asarray(self.scales)) @ np.asarray(self.weights), dtype=float)

    def __call__(self, F: ArrayLike, G: ArrayLike) -> FloatArray:
        """Fitness ``(N,)``: the weighted sum for feasible rows, ``+inf`` for infeasible or non-finite rows."""
        Fa = np.asarray(F, dtype=float)
        Ga = np.asarray(G, dtype=float).reshape(Fa.shape[0], -1)
        s = self.objective(Fa)
        ok = (constraint_violation(Fa, Ga) == 0) & np.isfinite(s)
        return np.where(ok, s, np.inf)

    def as_dict(self) -> dict[str, Any]:
        return {"weights": list(self.weights), "scales": list(self.scales), "names": list(self.names)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Fitness:
        return cls(tuple(d["weights"]), tuple(d["scales"]), tuple(d.get("names") or ()))

    @classmethod
    def for_problem(
        cls,
        problem: Problem,
        weights: Sequence[float] | None = None,
        scales: Sequence[float] | None = None,
        names: Sequence[str] = (),
    ) -> Fitness:
        """The fitness of ``problem``: equal weights by default, scales from :func:`reference_point` by default.

        Computing the default scales costs one evaluation of the problem (not counted in any run's NFC).
        """
        w = tuple(weights) if weights is not None else (1.0,) * problem.n_obj
        if scales is None:
            x0 = reference_point(problem)
            F0, _ = problem.evaluate(x0[None, :])
            f0 = np.abs(np.asarray(F0, dtype=float).reshape(-1))
            scales = tuple(float(v) if np.isfinite(v) and v > _TINY_SCALE else 1.0 for v in f0)
        return cls(w, tuple(scales), tuple(names))


def reference_point(problem: Problem) -> FloatArray:
    """The point the default scales are taken at.

    In order: the problem's ``reference_x`` attribute (the gait problem from the registry carries the nominal
    gait there), its first domain-knowledge seed point, the box centre.
    """
    ref = getattr(problem, "reference_x", None)
    if ref is not None:
        return np.asarray(ref, dtype=float).reshape(problem.n_var).copy()
    seeds = problem.initial_points()
    if seeds is not None and len(seeds):
        return np.asarray(seeds, dtype=float).reshape(-1, problem.n_var)[0].copy()
    return 0.5 * (problem.xl + problem.xu)


def first_column_fitness(F: FloatArray, G: FloatArray) -> FloatArray:
    """Fitness on a :class:`ScalarizedProblem`, whose only objective already is the weighted sum."""
    Fa = np.asarray(F, dtype=float)
    Ga = np.asarray(G, dtype=float).reshape(Fa.shape[0], -1)
    s = Fa[:, 0]
    ok = (constraint_violation(Fa, Ga) == 0) & np.isfinite(s)
    return np.where(ok, s, np.inf)


class ScalarizedProblem(Problem):
    """``inner`` seen as one objective, the weighted sum of :class:`Fitness`, with the constraints unchanged.

    Single-objective optimisers (GA, CMA-ES, OBL-PSO with one objective) minimise the very scalar the VTR is set
    on. The domain-knowledge hooks are forwarded: ``initial_points`` as is, and ``screen`` with the inner
    objectives of the batch that was just evaluated (the optimisers screen the batch they were told).
    """

    def __init__(self, inner: Problem, fitness: Fitness) -> None:
        if fitness.n_obj != inner.n_obj:
            raise ValueError(f"fitness has {fitness.n_obj} weights but the problem has {inner.n_obj} objectives")
        super().__init__(inner.xl, inner.xu, n_obj=1, n_constr=inner.n_constr, name=f"{inner.name}/scalar")
        self.inner = inner
        self.fitness = fitness
        self._last: tuple[FloatArray, FloatArray] | None = None

    def evaluate(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        F, G = self.inner.evaluate(X)
        F = np.asarray(F, dtype=float).reshape(X.shape[0], self.inner.n_obj)
        Fs = self.fitness.objective(F)[:, None]
        self._last = (Fs.copy(), F)
        return Fs, np.asarray(G, dtype=float).reshape(X.shape[0], self.n_constr)

    def initial_points(self) -> FloatArray | None:
        return self.inner.initial_points()

    def screen(self, F: FloatArray, G: FloatArray) -> BoolArray | None:
        F_inner: FloatArray
        if self._last is not None and np.array_equal(self._last[0], F, equal_nan=True):
            F_inner = self._last[1]
        elif self._last is not None and len(F) <= len(self._last[0]) and np.array_equal(
            self._last[0][: len(F)], F, equal_nan=True
        ):
            F_inner = self._last[1][: len(F)]
        else:
            # Screening a batch other than the last one evaluated would need its objectives again: refuse rather
            # than guess, since a silently wrong mask would change the domain-knowledge start.
            raise RuntimeError("ScalarizedProblem.screen called on a batch that was not the last one evaluated")
        return self.inner.screen(F_inner, G)

    def scalarize(self, F: FloatArray, G: FloatArray) -> FloatArray | None:
        return first_column_fitness(F, G)
