"""PSO is the ablation: OBLMOPSO without opposition or domain start, otherwise the same algorithm."""

from __future__ import annotations

import numpy as np

from rungait.optim import OBLMOPSO, PSO, CountingProblem, minimize
from rungait.optim.testproblems import Ackley, Sphere


def test_pso_is_oblmopso_with_opposition_off() -> None:
    a = minimize(Sphere(6), PSO(swarm_size=20), max_nfc=3000, seed=9)
    b = minimize(Sphere(6), OBLMOPSO(swarm_size=20, opposition=False, domain_init=False), max_nfc=3000, seed=9)
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.history_array, b.history_array)


def test_pso_batches_are_whole_swarms() -> None:
    prob = CountingProblem(Sphere(4))
    minimize(prob, PSO(swarm_size=25), max_nfc=1000, seed=0)
    assert prob.batch_sizes == [25] * 40


def test_pso_reaches_vtr_on_sphere_and_ackley() -> None:
    r = minimize(Sphere(10), PSO(), max_nfc=30000, seed=0, vtr=1e-8)
    assert r.nfc_to_vtr is not None and r.nfc_to_vtr < 15000
    r = minimize(Ackley(10), PSO(), max_nfc=30000, seed=0, vtr=1e-4)
    assert r.nfc_to_vtr is not None and r.best_scalar <= 1e-4
