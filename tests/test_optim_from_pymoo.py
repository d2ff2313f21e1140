"""from_pymoo, minimize on a pymoo problem, and the NSGA-III / MOEA/D adapters."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim import (
    OBLMOPSO,
    FunctionProblem,
    PymooMOEAD,
    PymooNSGA3,
    from_pymoo,
    hypervolume,
    minimize,
    reference_directions,
    to_pymoo_problem,
)
from rungait.optim.testproblems import DTLZ2, ZDT1

pymoo = pytest.importorskip("pymoo")


def test_from_pymoo_evaluates_like_pymoo_and_like_the_native_problem() -> None:
    from pymoo.problems import get_problem

    pp = get_problem("zdt1", n_var=30)
    p = from_pymoo(pp)
    assert (p.n_var, p.n_obj, p.n_constr, p.n_eq_constr) == (30, 2, 0, 0)
    X = np.random.default_rng(3).random((17, 30))
    F, G = p.evaluate(X)
    np.testing.assert_array_equal(F, pp.evaluate(X))
    np.testing.assert_allclose(F, ZDT1().evaluate(X)[0], rtol=1e-12)
    assert G.shape == (17, 0)


def test_from_pymoo_round_trip_through_to_pymoo_problem() -> None:
    from pymoo.problems import get_problem

    pp = get_problem("bnh")
    back = to_pymoo_problem(from_pymoo(pp))
    X = np.random.default_rng(0).uniform(pp.xl, pp.xu, (11, 2))
    F0, G0 = pp.evaluate(X, return_values_of=["F", "G"])
    F1, G1 = back.evaluate(X, return_values_of=["F", "G"])
    np.testing.assert_array_equal(F0, F1)
    np.testing.assert_array_equal(G0, G1)


def test_from_pymoo_puts_equality_constraints_after_the_inequalities() -> None:
    from pymoo.core.problem import Problem as PP

    class Eq(PP):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(n_var=2, n_obj=1, n_ieq_constr=1, n_eq_constr=1, xl=-2.0, xu=2.0)

        def _evaluate(self, x, out, *args, **kwargs):  # type: ignore[no-untyped-def]
            out["F"] = (x**2).sum(axis=1)
            out["G"] = -x[:, 0]  # x0 >= 0
            out["H"] = x[:, 0] + x[:, 1] - 1.0  # x0 + x1 = 1

    p = from_pymoo(Eq(), eq_tol=1e-3)
    assert (p.n_constr, p.n_eq_constr, p.eq_tol) == (2, 1, 1e-3)
    F, G = p.evaluate(np.array([[0.5, 0.5], [0.5, 0.6], [-1.0, 2.0]]))
    np.testing.assert_allclose(G, [[-0.5, 0.0], [-0.5, 0.1], [1.0, 0.0]])
    np.testing.assert_allclose(p.total_violation(F, G), [0.0, 0.099, 1.0])
    r = minimize(Eq(), OBLMOPSO(constraint_handling="epsilon"), max_nfc=4000, seed=0)
    # Optimum of x0^2 + x1^2 on x0 + x1 = 1: (0.5, 0.5), f = 0.5 (within the 1e-4 tolerance band).
    assert r.F[0, 0] == pytest.approx(0.5, abs=2e-3)
    assert abs(r.X[0].sum() - 1.0) <= 1e-4


def test_minimize_accepts_a_pymoo_problem_and_equals_the_wrapped_run() -> None:
    from pymoo.problems import get_problem

    a = minimize(get_problem("zdt1", n_var=30), OBLMOPSO(), max_nfc=1000, seed=4)
    b = minimize(from_pymoo(get_problem("zdt1", n_var=30)), OBLMOPSO(), max_nfc=1000, seed=4)
    assert a.nfc == 1000 and len(a.F) > 0
    assert a.same_as(b)


def test_minimize_says_what_to_pass_for_anything_else() -> None:
    with pytest.raises(ValueError, match="FunctionProblem"):
        minimize(lambda X: X, OBLMOPSO(), max_nfc=10, seed=0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rungait.optim.Algorithm"):
        minimize(ZDT1(), object(), max_nfc=10, seed=0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="pymoo Problem"):
        from_pymoo(ZDT1())


def test_das_dennis_direction_counts() -> None:
    assert reference_directions(2).shape == (100, 2)
    assert reference_directions(3).shape == (91, 3)
    np.testing.assert_allclose(reference_directions(3).sum(axis=1), 1.0)
    with pytest.raises(ValueError, match="at least 2"):
        reference_directions(1)


def test_nsga3_round_trip_on_dtlz2_is_exact_reproducible_and_converges() -> None:
    r = minimize(DTLZ2(), PymooNSGA3(), max_nfc=91 * 40, seed=1)
    again = minimize(DTLZ2(), PymooNSGA3(), max_nfc=91 * 40, seed=1)
    other = minimize(DTLZ2(), PymooNSGA3(), max_nfc=91 * 40, seed=2)
    assert r.nfc == 91 * 40 and [h.batch_size for h in r.history] == [91] * 40
    assert r.same_as(again) and not r.same_as(other)
    # Converging onto the unit sphere: the true front's HV at 1.1 is 1.1^3 - pi/6 = 0.807; seeds 1-3 give 0.696-0.709
    # and a median |F| of 1.016-1.023 (the random start: HV 0, |F| about 2).
    assert hypervolume(r.F, [1.1, 1.1, 1.1]) > 0.65
    assert np.median(np.linalg.norm(r.F, axis=1)) < 1.05


def test_nsga3_rejects_single_objective_and_bad_ref_dirs() -> None:
    sphere = FunctionProblem(lambda X: (X**2).sum(axis=1), [-1.0, -1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="multi-objective"):
        minimize(sphere, PymooNSGA3(), max_nfc=100, seed=0)
    with pytest.raises(ValueError, match="ref_dirs must have shape"):
        minimize(DTLZ2(), PymooNSGA3(ref_dirs=np.eye(2)), max_nfc=100, seed=0)


def test_moead_runs_one_point_at_a_time_and_refuses_constraints() -> None:
    r = minimize(ZDT1(), PymooMOEAD(), max_nfc=3000, seed=0)
    assert r.nfc == 3000
    assert r.history[0].batch_size == 100 and all(h.batch_size == 1 for h in r.history[1:])
    # The random start (100 points) has HV 0 at (1.1, 1.1) on ZDT1; after 3000 evaluations it is 0.395 (seed 0).
    assert hypervolume(r.F, [1.1, 1.1]) > 0.3
    constrained = FunctionProblem(lambda X: (X, X[:, :1] - 1.0), [0.0, 0.0], [1.0, 1.0], n_obj=2, n_constr=1)
    with pytest.raises(ValueError, match="does not handle constraints"):
        minimize(constrained, PymooMOEAD(), max_nfc=100, seed=0)
