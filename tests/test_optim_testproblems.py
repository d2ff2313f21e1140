"""Test problems agree with pymoo's definitions and with their known optima."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim.testproblems import DTLZ2, ZDT1, ZDT2, ZDT3, Ackley, ConstrainedSphere, Rastrigin, Sphere


def test_single_objective_optima() -> None:
    for p in (Sphere(10), Ackley(10), Rastrigin(10)):
        F, G = p.evaluate(np.zeros((1, 10)))
        assert F.shape == (1, 1) and G.shape == (1, 0)
        assert F[0, 0] == pytest.approx(0.0, abs=1e-12)
    F, _ = Rastrigin(2).evaluate(np.array([[1.0, 0.0]]))
    assert F[0, 0] == pytest.approx(1.0, abs=1e-12)
    p = ConstrainedSphere(4)
    F, G = p.evaluate(np.full((1, 4), 0.25))
    assert F[0, 0] == pytest.approx(0.25) and G[0, 0] == pytest.approx(0.0, abs=1e-15)


def test_dtlz2_front_points_lie_on_the_unit_sphere() -> None:
    p = DTLZ2()
    assert p.n_var == 12
    rng = np.random.default_rng(0)
    X = rng.random((50, 12))
    X[:, 2:] = 0.5
    F, _ = p.evaluate(X)
    np.testing.assert_allclose(np.sum(F**2, axis=1), 1.0, rtol=1e-12)
    front = p.pareto_front(100)
    np.testing.assert_allclose(np.linalg.norm(front, axis=1), 1.0, rtol=1e-12)


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3", "dtlz2"])
def test_same_values_as_pymoo(name: str) -> None:
    pytest.importorskip("pymoo")
    from pymoo.problems import get_problem

    ours = {"zdt1": ZDT1(), "zdt2": ZDT2(), "zdt3": ZDT3(), "dtlz2": DTLZ2()}[name]
    theirs = get_problem(name, n_var=ours.n_var) if name != "dtlz2" else get_problem("dtlz2", n_var=12, n_obj=3)
    X = np.random.default_rng(1).random((40, ours.n_var))
    np.testing.assert_allclose(ours.evaluate(X)[0], theirs.evaluate(X), rtol=1e-12, atol=1e-14)
    if name.startswith("zdt"):
        pf = theirs.pareto_front()
        mine = ours.pareto_front(2000)
        # Both fronts span the same box.
        np.testing.assert_allclose(mine.min(axis=0), pf.min(axis=0), atol=2e-3)
        np.testing.assert_allclose(mine.max(axis=0), pf.max(axis=0), atol=2e-3)
