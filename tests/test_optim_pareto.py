"""Constraint domination, non-dominated sorting, crowding and the bounded archive."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rungait.optim.pareto import (
    Archive,
    alpha_dominated,
    constraint_violation,
    crowding_distance,
    dominance_matrix,
    dominates,
    non_dominated_mask,
    non_dominated_sort,
    truncate,
    truncate_nearest,
    truncate_reference,
)

small = st.floats(min_value=-10, max_value=10, allow_nan=False, allow_infinity=False)


def _brute_dominates(fa: np.ndarray, ca: float, fb: np.ndarray, cb: float) -> bool:
    if ca == 0 and cb > 0:
        return True
    if ca > 0 and cb == 0:
        return False
    if ca > 0 and cb > 0:
        return bool(ca < cb)
    return bool(np.all(fa <= fb) and np.any(fa < fb))


def test_constraint_violation_values() -> None:
    F = np.array([[1.0, 2.0], [1.0, np.nan], [0.0, 0.0], [0.0, 0.0]])
    G = np.array([[-1.0, 0.5], [0.0, 0.0], [np.inf, -1.0], [-2.0, 0.0]])
    np.testing.assert_array_equal(constraint_violation(F, G), [0.5, np.inf, np.inf, 0.0])
    np.testing.assert_array_equal(constraint_violation(np.array([[1.0], [np.inf]]), np.zeros((2, 0))), [0.0, np.inf])


@settings(max_examples=100, deadline=None)
@given(
    arrays(np.float64, (12, 2), elements=small),
    arrays(np.float64, 12, elements=st.sampled_from([0.0, 0.0, 0.5, 1.0, 2.0, np.inf])),
)
def test_dominance_matrix_matches_definition(F: np.ndarray, cv: np.ndarray) -> None:
    D = dominance_matrix(F, cv)
    for i in range(len(F)):
        for j in range(len(F)):
            assert D[i, j] == _brute_dominates(F[i], cv[i], F[j], cv[j])
    # Any feasible point beats any infeasible one, whatever the objectives.
    feas = cv == 0
    assert np.all(D[np.ix_(feas, ~feas)])
    assert not np.any(D[np.ix_(~feas, feas)])
    np.testing.assert_array_equal(dominates(F, cv, F[::-1], cv[::-1]), np.diag(D[:, ::-1]))


def test_feasible_beats_infeasible_even_with_far_better_objectives() -> None:
    Fa = np.array([[100.0, 100.0]])
    Fb = np.array([[-100.0, -100.0]])
    assert dominates(Fa, np.array([0.0]), Fb, np.array([1e-12]))[0]
    assert not dominates(Fb, np.array([1e-12]), Fa, np.array([0.0]))[0]


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (15, 3), elements=small))
def test_non_dominated_sort_fronts_are_consistent(F: np.ndarray) -> None:
    cv = np.zeros(len(F))
    rank = non_dominated_sort(F, cv)
    D = dominance_matrix(F, cv)
    assert np.all(rank >= 0)
    np.testing.assert_array_equal(rank == 0, non_dominated_mask(F, cv))
    # Within a front nobody dominates anybody; every point of front k>0 is dominated by someone in front k-1.
    for r in np.unique(rank):
        idx = np.flatnonzero(rank == r)
        assert not np.any(D[np.ix_(idx, idx)])
        if r > 0:
            prev = np.flatnonzero(rank == r - 1)
            assert np.all(np.any(D[np.ix_(prev, idx)], axis=0))


def test_crowding_distance_known_values() -> None:
    F = np.array([[0.0, 1.0], [0.25, 0.5], [0.5, 0.25], [1.0, 0.0]])
    cd = crowding_distance(F)
    # Interior i: (f1[i+1]-f1[i-1]) / 1 + (f2[i-1]-f2[i+1]) / 1.
    np.testing.assert_allclose(cd[1:3], [0.5 + 0.75, 0.75 + 0.5], rtol=0, atol=1e-15)
    assert np.isinf(cd[0]) and np.isinf(cd[3])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 12),
    st.lists(arrays(np.float64, (9, 2), elements=small), min_size=1, max_size=5),
)
def test_archive_is_non_dominated_bounded_and_finite(capacity: int, batches: list[np.ndarray]) -> None:
    bounded = Archive(capacity, n_var=2, n_obj=2, n_constr=0)
    unbounded = Archive(1000, n_var=2, n_obj=2, n_constr=0)
    seen = []
    truncated = False
    for k, F in enumerate(batches):
        F = F.copy()
        F[k % 9, 0] = np.nan  # one non-finite row per batch must never enter
        for arch in (bounded, unbounded):
            arch.update(F.copy(), F, np.zeros((len(F), 0)))
        seen.append(F)
        truncated |= len(unbounded) > capacity
        assert 1 <= len(bounded) <= capacity
        for arch in (bounded, unbounded):
            assert np.all(np.isfinite(arch.F))
            assert np.all(non_dominated_mask(arch.F, arch.cv))
            assert len(np.unique(arch.F, axis=0)) == len(arch)
    allF = np.concatenate(seen)
    allF = allF[np.all(np.isfinite(allF), axis=1)]
    # Without truncation the archive is exactly the set of distinct non-dominated vectors ever offered.
    expected = np.unique(allF[non_dominated_mask(allF, np.zeros(len(allF)))], axis=0)
    np.testing.assert_array_equal(np.unique(unbounded.F, axis=0), expected)
    # The bounded one equals it as long as nothing ever had to be removed (a removed point can let a dominated
    # later one in).
    if not truncated:
        np.testing.assert_array_equal(np.unique(bounded.F, axis=0), expected)


@pytest.mark.parametrize(
    ("mode", "expected"),
    [("crowding", [0.0, 0.25, 0.45, 0.65, 1.0]), ("hv", [0.0, 0.35, 0.55, 0.8, 1.0]), ("nearest", None)],
)
def test_archive_truncation_keeps_extremes_and_spreads(mode: str, expected: list[float] | None) -> None:
    f1 = np.linspace(0, 1, 21)
    F = np.column_stack([f1, 1 - f1])
    arch = Archive(5, n_var=2, n_obj=2, n_constr=0, truncation=mode)
    arch.update(F.copy(), F, np.zeros((21, 0)))
    assert len(arch) == 5
    got = np.sort(arch.F[:, 0])
    # One-at-a-time removal (ties go to the lowest index) keeps both extremes and spreads the rest.
    if expected is not None:
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    else:
        assert got[0] == 0.0 and got[-1] == 1.0 and np.max(np.diff(got)) <= 0.35 + 1e-12


def test_archive_prefers_feasible_and_least_violation() -> None:
    arch = Archive(10, n_var=1, n_obj=2, n_constr=1)
    F = np.array([[0.0, 0.0], [5.0, 5.0]])
    X = np.zeros((2, 1))
    arch.update(X, F, np.array([[0.5], [0.1]]))
    # Both infeasible: only the smaller violation survives.
    np.testing.assert_array_equal(arch.F, [[5.0, 5.0]])
    arch.update(np.ones((1, 1)), np.array([[9.0, 9.0]]), np.array([[-1.0]]))
    np.testing.assert_array_equal(arch.F, [[9.0, 9.0]])
    assert np.all(arch.cv == 0)


@settings(max_examples=80, deadline=None)
@given(
    st.integers(1, 30),
    st.sampled_from(["crowding", "hv"]),
    st.integers(2, 3),
    st.integers(0, 2**16),
    st.booleans(),
)
def test_fast_truncation_equals_reference(capacity: int, mode: str, m: int, seed: int, on_front: bool) -> None:
    rng = np.random.default_rng(seed)
    n = 40
    if on_front:
        # Mutually non-dominated points (the archive's case), with some exactly tied coordinates.
        W = rng.random((n, m))
        F = W / W.sum(axis=1, keepdims=True)
        F[: n // 4, 0] = np.round(F[: n // 4, 0], 1)
    else:
        F = np.round(rng.random((n, m)), 2)
    np.testing.assert_array_equal(truncate(F, capacity, mode), truncate_reference(F, capacity, mode))


def _nearest_naive(F: np.ndarray, capacity: int) -> np.ndarray:
    alive = np.ones(len(F), dtype=bool)
    lo, hi = F.min(axis=0), F.max(axis=0)
    Z = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    while alive.sum() > capacity:
        idx = np.flatnonzero(alive)
        D = np.sqrt(((Z[idx, None, :] - Z[None, idx, :]) ** 2).sum(axis=2))
        np.fill_diagonal(D, np.inf)
        Ds = np.sort(D, axis=1)
        # Lexicographic on (nearest, second nearest), lowest index first.
        j = np.lexsort((np.arange(len(idx)), Ds[:, 1], Ds[:, 0]))[0]
        alive[idx[j]] = False
    return alive


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 35), st.integers(2, 4), st.integers(0, 2**16))
def test_nearest_truncation_equals_naive(capacity: int, m: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    W = rng.random((40, m))
    F = np.round(W / W.sum(axis=1, keepdims=True), 3)
    np.testing.assert_array_equal(truncate_nearest(F, capacity), _nearest_naive(F, capacity))


# A dominance-resistant point: D loses 1 in f1 (the whole range) for a gain of 0.001 in f2 and f3 over A.
_DRS = np.array([[0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [0.5, 0.5, 0.0], [1.0, 0.499, 0.499]])


def test_alpha_dominance_flags_dominance_resistant_points_only() -> None:
    assert not np.any(non_dominated_mask(_DRS, np.zeros(4)) == 0)  # all four are Pareto non-dominated
    assert alpha_dominated(_DRS, 0.2).tolist() == [False, False, False, True]
    assert not np.any(alpha_dominated(_DRS, 0.0))  # alpha 0 is Pareto dominance
    assert alpha_dominated(_DRS[:1], 0.2).tolist() == [False]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([0.0, 0.1, 0.2]))
def test_alpha_dominance_is_weaker_than_pareto_dominance(seed: int, alpha: float) -> None:
    # Every Pareto-dominated row is alpha-dominated, and alpha = 0 flags exactly the Pareto-dominated rows.
    F = np.random.default_rng(seed).random((30, 3))
    dominated = ~non_dominated_mask(F, np.zeros(30))
    flagged = alpha_dominated(F, alpha)
    assert np.all(flagged[dominated])
    if alpha == 0.0:
        assert np.array_equal(flagged, dominated)


def test_leaders_skip_alpha_dominated_members_with_three_objectives() -> None:
    a = Archive(10, 1, 3, 0, leader_alpha=0.2)
    a.update(np.zeros((4, 1)), _DRS, np.zeros((4, 0)))
    assert len(a) == 4 and a.leader_ok is not None and a.leader_ok.tolist() == [True, True, True, False]
    picks = a.select_leaders(np.random.default_rng(0), 500)
    assert set(picks.tolist()) == {0, 1, 2}
    off = Archive(10, 1, 3, 0)
    off.update(np.zeros((4, 1)), _DRS, np.zeros((4, 0)))
    assert off.leader_ok is None and 3 in off.select_leaders(np.random.default_rng(0), 500)
    two = Archive(10, 1, 2, 0, leader_alpha=0.2)  # two objectives: ignored
    two.update(np.zeros((3, 1)), np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]]), np.zeros((3, 0)))
    assert two.leader_alpha == 0.0 and two.leader_ok is None
