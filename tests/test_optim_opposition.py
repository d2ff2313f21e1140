"""Opposition: the opposite stays in the box and is an involution; the dynamic box; worst-particle choice."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rungait.optim.opposition import OppositionBounds, opposite, opposition_box, worst_indices

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(finite, finite, st.floats(0.0, 1.0)), min_size=1, max_size=8))
def test_opposite_in_bounds_and_involution(cols: list[tuple[float, float, float]]) -> None:
    a = np.array([min(c[0], c[1]) for c in cols])
    b = np.array([max(c[0], c[1]) for c in cols]) + 1.0
    x = a + np.array([c[2] for c in cols]) * (b - a)
    X = np.vstack([x, a, b])
    O = opposite(X, a, b)
    assert np.all(O >= a) and np.all(O <= b)
    np.testing.assert_allclose(O[0], a + b - x, rtol=0, atol=1e-9 * (1 + np.abs(b).max()))
    # The box corners swap (up to one rounding of a + b).
    tol = 1e-12 * (1 + np.abs(a).max() + np.abs(b).max())
    np.testing.assert_allclose(O[1], b, rtol=0, atol=tol)
    np.testing.assert_allclose(O[2], a, rtol=0, atol=tol)
    np.testing.assert_allclose(opposite(O, a, b), X, rtol=0, atol=1e-9 * (1 + np.abs(b).max()))


def test_opposite_known_values() -> None:
    O = opposite(np.array([[0.2, -3.0]]), np.array([0.0, -5.0]), np.array([1.0, 5.0]))
    np.testing.assert_allclose(O, [[0.8, 3.0]], rtol=0, atol=1e-15)


def test_dynamic_box_is_population_min_max() -> None:
    X = np.array([[0.1, 0.5], [0.3, 0.2], [0.2, 0.9]])
    lo, hi = opposition_box(X, np.zeros(2), np.ones(2), OppositionBounds.DYNAMIC)
    np.testing.assert_array_equal(lo, [0.1, 0.2])
    np.testing.assert_array_equal(hi, [0.3, 0.9])
    lo, hi = opposition_box(X, np.zeros(2), np.ones(2), OppositionBounds.STATIC)
    np.testing.assert_array_equal(lo, [0.0, 0.0])
    np.testing.assert_array_equal(hi, [1.0, 1.0])
    # Opposites in the dynamic box stay within the population's hull box.
    O = opposite(X, *opposition_box(X, np.zeros(2), np.ones(2), OppositionBounds.DYNAMIC))
    np.testing.assert_allclose(O, [[0.3, 0.6], [0.1, 0.9], [0.2, 0.2]], atol=1e-15)


def test_worst_single_objective_follows_feasibility_rules() -> None:
    F = np.array([[1.0], [5.0], [0.5], [2.0], [np.nan]])
    cv = np.array([0.0, 0.0, 0.3, 0.0, np.inf])
    # Worst first: the NaN row, then the infeasible one, then feasible by decreasing F.
    np.testing.assert_array_equal(worst_indices(F, cv, 4), [4, 2, 1, 3])


def test_worst_multi_objective_is_last_front_first() -> None:
    F = np.array([[0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]])
    cv = np.zeros(5)
    w = worst_indices(F, cv, 2)
    assert list(w) == [3, 2]
