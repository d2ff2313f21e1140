"""Constraint handling: equality constraints with a tolerance, the epsilon level, least-infeasible reporting."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim import (
    GA,
    OBLMOPSO,
    CountingProblem,
    FunctionProblem,
    OBLMOPSOSettings,
    constraint_violation,
    minimize,
)
from rungait.optim.testproblems import ConstrainedSphere


def _eq_problem(n: int = 5, tol: float = 1e-4) -> FunctionProblem:
    # min sum(x^2) s.t. sum(x) = 1: optimum x = 1/n, f = 1/n.
    return FunctionProblem(
        lambda X: ((X**2).sum(axis=1), (X.sum(axis=1) - 1.0)[:, None]),
        [-2.0] * n,
        [2.0] * n,
        n_constr=1,
        n_eq_constr=1,
        eq_tol=tol,
    )


def test_violation_of_equalities_uses_the_tolerance() -> None:
    F = np.zeros((4, 1))
    G = np.array([[-1.0, 5e-5], [0.5, -5e-5], [-1.0, 0.1], [0.0, -0.3]])
    np.testing.assert_allclose(constraint_violation(F, G, n_eq=1, eq_tol=1e-4), [0.0, 0.5, 0.0999, 0.2999])
    # Without n_eq the second column is an inequality: 5e-5 > 0 violates it, -0.3 satisfies it.
    np.testing.assert_allclose(constraint_violation(F, G), [5e-5, 0.5, 0.1, 0.0])
    p = _eq_problem(2, tol=1e-3)
    assert (p.n_constr, p.n_eq_constr, p.eq_tol) == (1, 1, 1e-3)
    np.testing.assert_allclose(p.total_violation(np.zeros((2, 1)), np.array([[5e-4], [-2e-3]])), [0.0, 1e-3])


def test_problem_rejects_bad_equality_declarations() -> None:
    f = lambda X: X[:, :1]  # noqa: E731
    with pytest.raises(ValueError, match="n_eq_constr must be in"):
        FunctionProblem(f, [0.0], [1.0], n_constr=1, n_eq_constr=2)
    with pytest.raises(ValueError, match="eq_tol"):
        FunctionProblem(f, [0.0], [1.0], n_constr=1, n_eq_constr=1, eq_tol=-1.0)


@pytest.mark.parametrize("seed", range(4))
def test_epsilon_level_finds_the_equality_constrained_optimum(seed: int) -> None:
    r = minimize(_eq_problem(), OBLMOPSO(constraint_handling="epsilon"), max_nfc=10_000, seed=seed)
    assert r.min_violation == 0.0 and r.least_infeasible is None
    assert abs(r.X[0].sum() - 1.0) <= 1e-4
    assert r.F[0, 0] == pytest.approx(0.2, abs=2e-3)


def test_plain_feasibility_rules_get_stuck_on_the_equality_where_epsilon_does_not() -> None:
    # Measured with seeds 0-5: the paper's rules end at f = 1.5-6.9, the epsilon level at 0.200-0.202.
    plain = [minimize(_eq_problem(), OBLMOPSO.paper(), max_nfc=10_000, seed=s).F[0, 0] for s in range(3)]
    eps = [minimize(_eq_problem(), OBLMOPSO(constraint_handling="epsilon"), max_nfc=10_000, seed=s).F[0, 0]
           for s in range(3)]
    assert min(plain) > 1.0 > 0.25 > max(eps)


def test_epsilon_level_falls_to_zero_by_the_set_fraction_of_the_budget() -> None:
    alg = OBLMOPSO(constraint_handling="epsilon", epsilon_until=0.5)
    levels: list[tuple[int, float]] = []
    p = _eq_problem()
    minimize(p, alg, max_nfc=4000, seed=0, callback=lambda pr: levels.append((pr.nfc, alg.epsilon)) and None)
    early = [e for n, e in levels if n <= 400]
    late = [e for n, e in levels if n >= 2000]
    assert early[0] > 0.0
    assert all(a >= b for (_, a), (_, b) in zip(levels, levels[1:], strict=False))  # never increases
    assert late and all(e == 0.0 for e in late)


def test_epsilon_is_plain_feasibility_without_constraints() -> None:
    f = lambda X: np.column_stack([X[:, 0], 1.0 - X[:, 0] + (X[:, 1:] ** 2).sum(axis=1)])  # noqa: E731
    p = FunctionProblem(f, [0.0] * 4, [1.0] * 4, n_obj=2)
    a = minimize(p, OBLMOPSO(constraint_handling="epsilon"), max_nfc=1500, seed=2)
    b = minimize(p, OBLMOPSO(), max_nfc=1500, seed=2)
    np.testing.assert_array_equal(a.F, b.F)


def test_nothing_feasible_reports_the_least_infeasible_point() -> None:
    # g = 1 + sum(x^2) > 0 everywhere: no feasible point; the least violated is the origin, violation 1.
    p = CountingProblem(
        FunctionProblem(
            lambda X: (np.column_stack([X[:, 0], -X[:, 0]]), (1.0 + (X**2).sum(axis=1))[:, None]),
            [-1.0] * 3,
            [1.0] * 3,
            n_obj=2,
            n_constr=1,
        )
    )
    for alg in (OBLMOPSO(), OBLMOPSO.paper(), GA()):
        r = minimize(p, alg, max_nfc=3000, seed=1)
        assert r.F.shape == (0, 2) and r.X.shape == (0, 3)
        li = r.least_infeasible
        assert li is not None
        assert r.min_violation == li.violation >= 1.0
        assert li.violation < 1.01  # converged close to the origin
        g_log = p.G_log[-3000:]
        assert li.violation == pytest.approx(float(g_log.min()))
        np.testing.assert_array_equal(p.X_log[-3000:][li.nfc - 1], li.x)
        np.testing.assert_array_equal(li.g, [1.0 + float(li.x @ li.x)])


def test_feasible_runs_report_zero_violation_and_no_least_infeasible() -> None:
    r = minimize(ConstrainedSphere(3), OBLMOPSO(), max_nfc=500, seed=0)
    assert len(r.F) == 1 and r.G[0, 0] <= 0.0
    assert r.min_violation == 0.0 and r.least_infeasible is None


def test_equality_not_met_within_a_tiny_budget_is_reported_as_least_infeasible() -> None:
    # 500 evaluations do not hit |x0 + x1 - 1| <= 1e-4 (measured, seed 0): the closest point is reported.
    r = minimize(_eq_problem(2), OBLMOPSO.paper(), max_nfc=500, seed=0)
    li = r.least_infeasible
    assert len(r.F) == 0 and li is not None
    assert r.min_violation == li.violation == pytest.approx(abs(li.x.sum() - 1.0) - 1e-4)
    assert 0.0 < li.violation < 0.01


def test_all_nonfinite_gives_infinite_min_violation() -> None:
    p = FunctionProblem(lambda X: np.full((X.shape[0], 2), np.nan), [0.0], [1.0], n_obj=2)
    r = minimize(p, OBLMOPSO(), max_nfc=100, seed=0)
    assert r.min_violation == np.inf and r.least_infeasible is None and r.n_nonfinite == 100


def test_epsilon_settings_are_validated() -> None:
    with pytest.raises(ValueError, match="constraint_handling"):
        OBLMOPSOSettings(constraint_handling="penalty")
    with pytest.raises(ValueError, match="epsilon_until"):
        OBLMOPSOSettings(epsilon_until=0.0)
    with pytest.raises(ValueError, match="signed_constriction"):
        OBLMOPSOSettings(signed_constriction="sometimes")
