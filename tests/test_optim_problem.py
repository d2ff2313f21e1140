"""Problem validation: bounds errors name the index and values; evaluation shapes are enforced; NFC counting."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim import CountingProblem, FunctionProblem, Problem, validate_bounds
from rungait.optim.problem import check_evaluation
from rungait.optim.testproblems import ZDT1, Sphere


def test_bounds_lower_not_below_upper_names_index_and_values() -> None:
    with pytest.raises(ValueError, match=r"index 2: lower bound must be < upper bound, got xl=3\.0 >= xu=3\.0"):
        validate_bounds([0, 0, 3.0], [1, 1, 3.0])
    with pytest.raises(ValueError, match=r"index 0: .*xl=2\.0 >= xu=1\.0"):
        validate_bounds([2.0], [1.0])


def test_bounds_non_finite_names_index() -> None:
    with pytest.raises(ValueError, match=r"index 1: bounds must be finite, got xl=-inf, xu=1\.0"):
        validate_bounds([0.0, -np.inf], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"index 0: bounds must be finite, got xl=nan"):
        validate_bounds([np.nan], [1.0])


def test_bounds_reports_every_bad_index_at_once() -> None:
    with pytest.raises(ValueError) as exc:
        validate_bounds([0.0, np.nan, 5.0, 0.0], [1.0, 1.0, 4.0, 1.0])
    msg = str(exc.value)
    assert "index 1" in msg and "index 2" in msg and "index 0" not in msg and "index 3" not in msg


def test_bounds_shape_errors() -> None:
    with pytest.raises(ValueError, match="shapes differ"):
        validate_bounds([0.0, 0.0], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="1-D"):
        validate_bounds([[0.0]], [[1.0]])
    with pytest.raises(ValueError, match="n_var = 3"):
        validate_bounds([0.0, 0.0], [1.0, 1.0], n_var=3)
    with pytest.raises(ValueError, match="empty"):
        validate_bounds([], [])
    lo, hi = validate_bounds(-1.0, 2.0, n_var=3)
    np.testing.assert_array_equal(lo, [-1.0, -1.0, -1.0])
    np.testing.assert_array_equal(hi, [2.0, 2.0, 2.0])


def test_problem_constructor_validates() -> None:
    with pytest.raises(ValueError, match="index 0"):
        Problem([1.0], [0.0])
    with pytest.raises(ValueError, match="n_obj"):
        Problem([0.0], [1.0], n_obj=0)
    p = Problem([0.0, -1.0], [1.0, 1.0], n_obj=2, n_constr=1)
    assert (p.n_var, p.n_obj, p.n_constr) == (2, 2, 1)
    assert p.initial_points() is None and p.screen(np.zeros((1, 2)), np.zeros((1, 1))) is None


def test_check_evaluation_shapes() -> None:
    F, G = check_evaluation(np.arange(3.0), None, 3, 1, 0)
    assert F.shape == (3, 1) and G.shape == (3, 0)
    with pytest.raises(ValueError, match=r"F of shape \(3, 1\), expected \(3, 2\)"):
        check_evaluation(np.zeros((3, 1)), None, 3, 2, 0)
    with pytest.raises(ValueError, match="no G"):
        check_evaluation(np.zeros((3, 1)), None, 3, 1, 2)
    with pytest.raises(ValueError, match=r"G of shape \(3, 1\), expected \(3, 2\)"):
        check_evaluation(np.zeros((3, 1)), np.zeros((3, 1)), 3, 1, 2)


def test_function_problem_and_hooks() -> None:
    seeds = np.array([[0.1, 0.2]])
    p = FunctionProblem(
        lambda X: (X.sum(axis=1), X[:, :1] - 0.5),
        [0.0, 0.0],
        [1.0, 1.0],
        n_constr=1,
        initial_points=seeds,
        screen=lambda F, G: F[:, 0] < 1.0,
        scalarize=lambda F, G: 2 * F[:, 0],
    )
    F, G = p.evaluate(np.array([[0.25, 0.5], [1.0, 1.0]]))
    np.testing.assert_allclose(F[:, 0], [0.75, 2.0])
    np.testing.assert_allclose(G[:, 0], [-0.25, 0.5])
    np.testing.assert_array_equal(p.initial_points(), seeds)
    np.testing.assert_array_equal(p.screen(F, G), [True, False])
    np.testing.assert_allclose(p.scalarize(F, G), [1.5, 4.0])


def test_counting_problem_logs_every_row() -> None:
    c = CountingProblem(Sphere(3))
    X1 = np.ones((4, 3))
    X2 = np.zeros((2, 3))
    c.evaluate(X1)
    c.evaluate(X2)
    assert c.n_calls == 2 and c.n_evals == 6 and c.batch_sizes == [4, 2]
    np.testing.assert_array_equal(c.X_log, np.concatenate([X1, X2]))
    np.testing.assert_allclose(c.F_log[:, 0], [3, 3, 3, 3, 0, 0])


def test_zdt1_known_values() -> None:
    p = ZDT1()
    X = np.zeros((2, 30))
    X[0, 0] = 0.25
    X[1, :] = 1.0
    F, _ = p.evaluate(X)
    # On the front (g = 1): f2 = 1 - sqrt(0.25) = 0.5. At x = 1: g = 10, f2 = 10 (1 - sqrt(0.1)).
    np.testing.assert_allclose(F[0], [0.25, 0.5], rtol=0, atol=1e-15)
    np.testing.assert_allclose(F[1], [1.0, 10 * (1 - np.sqrt(0.1))], rtol=1e-14)
