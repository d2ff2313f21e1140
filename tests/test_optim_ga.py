"""GA baseline and its operators: bounds, exact NFC, elitism, convergence on sphere and Rastrigin."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim import GA, CountingProblem, minimize
from rungait.optim.base import make_rng
from rungait.optim.operators import polynomial_mutation, sbx_crossover
from rungait.optim.testproblems import ZDT1, ConstrainedSphere, Rastrigin, Sphere


def test_sbx_and_pm_stay_in_bounds_and_change_something() -> None:
    rng = make_rng(0)
    xl, xu = np.full(6, -2.0), np.full(6, 3.0)
    P1 = xl + rng.random((200, 6)) * 5
    P2 = xl + rng.random((200, 6)) * 5
    C1, C2 = sbx_crossover(P1, P2, xl, xu, rng)
    for C in (C1, C2):
        assert np.all(C >= xl) and np.all(C <= xu)
    changed = np.mean(C1 != P1)
    # Pair probability 0.9 x variable probability 0.5 (one of the two children may keep a parent's value).
    assert 0.35 < changed < 0.5
    # Far from the bounds the two spread factors coincide and SBX preserves the parents' mean per variable.
    wide_l, wide_u = np.full(6, -1e9), np.full(6, 1e9)
    W1, W2 = sbx_crossover(P1, P2, wide_l, wide_u, rng)
    np.testing.assert_allclose(W1 + W2, P1 + P2, rtol=0, atol=1e-6)
    assert np.mean(W1 != P1) > 0.35
    M = polynomial_mutation(P1, xl, xu, rng, eta=20.0)
    assert np.all(M >= xl) and np.all(M <= xu)
    # Per-variable probability 1/6 by default.
    assert 0.12 < np.mean(M != P1) < 0.22


def test_ga_counts_and_elitism() -> None:
    prob = CountingProblem(Sphere(5))
    r = minimize(prob, GA(pop_size=30, n_offspring=20), max_nfc=1000, seed=1)
    assert r.nfc == prob.n_evals == 1000
    # 30 start points, 48 generations of 20, and a last generation cut to the 10 evaluations left.
    assert prob.batch_sizes == [30] + [20] * 48 + [10]
    # (mu + lambda) survival: the best scalar never gets worse and equals the best ever evaluated.
    assert r.best_scalar == prob.F_log[:, 0].min()
    assert np.all(np.diff(r.history_array[:, 2]) <= 0)


def test_ga_reaches_loose_vtr_on_sphere_and_rastrigin() -> None:
    r = minimize(Sphere(10), GA(), max_nfc=30000, seed=0, vtr=1e-2)
    assert r.nfc_to_vtr is not None and r.nfc_to_vtr < 30000
    r = minimize(Rastrigin(10), GA(), max_nfc=30000, seed=0, vtr=1.0)
    assert r.nfc_to_vtr is not None


def test_ga_handles_constraints_and_several_objectives() -> None:
    r = minimize(ConstrainedSphere(5), GA(), max_nfc=6000, seed=0)
    assert r.G[0, 0] <= 0 and r.F[0, 0] == pytest.approx(0.2, abs=0.02)
    r = minimize(ZDT1(10), GA(), max_nfc=3000, seed=0)
    assert len(r.F) > 10
    assert np.all(r.F[:, 0] >= 0) and np.all(r.F[:, 0] <= 1)


def test_ga_settings_validated() -> None:
    with pytest.raises(ValueError, match="prob_c"):
        GA(prob_c=2.0)
    with pytest.raises(ValueError, match="pop_size"):
        GA(pop_size=1)
