"""minimize: exact NFC accounting, exact nfc_to_vtr, budget truncation, VTR stop, scalarize, callback, errors."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim import GA, OBLMOPSO, PSO, CountingProblem, FunctionProblem, Status, minimize
from rungait.optim.testproblems import ZDT1, Sphere


def _screened_sphere() -> FunctionProblem:
    # The screen rejects every random point, and one seed point is supplied.
    return FunctionProblem(
        lambda X: np.sum(X**2, axis=1),
        np.full(4, -5.0),
        np.full(4, 5.0),
        initial_points=np.array([[1.0, 1.0, 1.0, 1.0]]),
        screen=lambda F, G: np.zeros(len(F), dtype=bool),
    )


@pytest.mark.parametrize("max_nfc", [1, 37, 100, 1234])
@pytest.mark.parametrize("make", [OBLMOPSO, PSO, GA])
def test_nfc_is_exact_and_every_evaluation_counted(make: type, max_nfc: int) -> None:
    prob = CountingProblem(Sphere(5))
    alg = make(jcr=0.0, n_op=7, swarm_size=20) if make is OBLMOPSO else make()
    r = minimize(prob, alg, max_nfc=max_nfc, seed=3)
    assert r.nfc == max_nfc == prob.n_evals
    assert r.history[-1].nfc == max_nfc
    assert [h.batch_size for h in r.history] == prob.batch_sizes
    assert r.status is Status.MAX_NFC


def test_screening_and_opposition_evaluations_count_toward_nfc() -> None:
    prob = CountingProblem(_screened_sphere())
    alg = OBLMOPSO(swarm_size=10, jcr=0.0, n_op=3, screen_budget=25)
    r = minimize(prob, alg, max_nfc=500, seed=0)
    assert r.nfc == prob.n_evals == 500
    # Start: 1 seed + 9 random, then the screen rejects all random points, so 9, 9, 7 more are drawn (25 in all).
    assert prob.batch_sizes[:4] == [10, 9, 9, 7]
    assert alg.n_screen_evals == 25
    # jcr = 0 means an opposition step after every move: batches alternate 10 (move) and 3 (opposites).
    assert prob.batch_sizes[4:10] == [10, 3, 10, 3, 10, 3]
    # 465 evaluations after the start = 35 (move + opposition) rounds of 13, then one last move of 10.
    assert alg.n_iter == 36 and alg.n_opposition_evals == 105 and alg.n_opposition_steps == 35
    assert prob.batch_sizes[-2:] == [3, 10]


def test_nfc_to_vtr_is_the_exact_index_of_the_first_hit() -> None:
    prob = CountingProblem(Sphere(4))
    vtr = 1e-3
    r = minimize(prob, PSO(swarm_size=15), max_nfc=20000, seed=5, vtr=vtr)
    F = prob.F_log[:, 0]
    first = int(np.flatnonzero(F <= vtr)[0]) + 1
    assert r.nfc_to_vtr == first
    assert r.status is Status.VTR_REACHED
    # It stops at the end of the batch that hit the VTR.
    assert first <= r.nfc < first + 15
    assert r.best_scalar == pytest.approx(F.min(), rel=0, abs=0)
    np.testing.assert_array_equal(r.X[0], prob.X_log[int(np.argmin(F))])


def test_vtr_ignores_infeasible_and_nonfinite_rows() -> None:
    # f = -1 everywhere but only x0 > 0.9 is feasible, where f = 5; NaN on x1 > 0.5.
    def func(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F = np.where(X[:, 0] > 0.9, 5.0, -1.0)
        F = np.where(X[:, 1] > 0.5, np.nan, F)
        return F, (0.9 - X[:, :1])

    prob = CountingProblem(FunctionProblem(func, [0.0, 0.0], [1.0, 1.0], n_constr=1))
    r = minimize(prob, PSO(swarm_size=10), max_nfc=300, seed=1, vtr=0.0)
    assert r.nfc_to_vtr is None and r.status is Status.MAX_NFC
    assert r.best_scalar == 5.0
    n_nan = int(np.sum(prob.X_log[:, 1] > 0.5))
    assert r.n_nonfinite == n_nan > 0


def test_scalarize_argument_drives_vtr_for_multi_objective() -> None:
    prob = CountingProblem(ZDT1(10))

    def scal(F: np.ndarray, G: np.ndarray) -> np.ndarray:
        return F.max(axis=1)

    r = minimize(prob, OBLMOPSO(swarm_size=20), max_nfc=3000, seed=2, vtr=0.45, scalarize=scal)
    s = prob.F_log.max(axis=1)
    assert r.nfc_to_vtr == int(np.flatnonzero(s <= 0.45)[0]) + 1
    assert r.best_scalar == s[: r.nfc].min()


def test_stop_at_vtr_false_spends_the_budget() -> None:
    r = minimize(Sphere(3), PSO(swarm_size=10), max_nfc=2000, seed=0, vtr=1.0, stop_at_vtr=False)
    assert r.nfc == 2000 and r.nfc_to_vtr is not None and r.nfc_to_vtr < 2000
    assert r.best_scalar < 1e-3


def test_callback_sees_progress_and_can_stop() -> None:
    seen: list[int] = []

    def cb(p) -> bool:  # type: ignore[no-untyped-def]
        seen.append(p.nfc)
        return p.nfc >= 200

    r = minimize(Sphere(3), PSO(swarm_size=50), max_nfc=10000, seed=0, callback=cb)
    assert seen == [50, 100, 150, 200]
    assert r.nfc == 200 and r.status is Status.CALLBACK


def test_history_is_monotone() -> None:
    r = minimize(Sphere(5), OBLMOPSO(swarm_size=20), max_nfc=2000, seed=0)
    H = r.history_array
    assert np.all(np.diff(H[:, 1]) > 0)
    assert np.all(np.diff(H[:, 2]) <= 0)
    assert H[-1, 1] == 2000 and np.all(H[:, 3] == 1)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="max_nfc"):
        minimize(Sphere(2), PSO(), max_nfc=0, seed=0)
    with pytest.raises(ValueError, match="seed"):
        minimize(Sphere(2), PSO(), max_nfc=10, seed=-1)
    with pytest.raises(ValueError, match="vtr"):
        minimize(Sphere(2), PSO(), max_nfc=10, seed=0, vtr=float("nan"))
    bad = FunctionProblem(lambda X: np.zeros((len(X), 2)), [0.0], [1.0])
    with pytest.raises(ValueError, match="expected"):
        minimize(bad, PSO(), max_nfc=10, seed=0)
