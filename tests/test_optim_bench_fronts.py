"""The analytic DTLZ5-7 fronts of benchmarks/bench_moo.py (pymoo downloads its own, which fails offline)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymoo")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bench_moo  # noqa: E402


def test_dtlz5_front_is_where_pymoo_puts_the_optimum() -> None:
    from pymoo.problems import get_problem

    front = bench_moo._dtlz5_front()
    for name in ("dtlz5", "dtlz6"):
        p = get_problem(name, n_var=12, n_obj=3)
        X = np.zeros((50, 12))
        X[:, 0] = np.linspace(0, 1, 50)
        X[:, 1] = np.random.default_rng(0).random(50)  # irrelevant at g = 0
        X[:, 2:] = 0.5 if name == "dtlz5" else 0.0  # g = 0
        F = p.evaluate(X)
        d = np.sqrt(((F[:, None, :] - front[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
        assert d.max() < 1e-3
    np.testing.assert_allclose((front**2).sum(axis=1), 1.0)


def test_dtlz7_front_points_are_pymoo_evaluations_at_g_equal_1() -> None:
    from pymoo.problems import get_problem

    front = bench_moo._dtlz7_front()
    p = get_problem("dtlz7", n_var=22, n_obj=3)
    X = np.zeros((len(front), 22))
    X[:, :2] = front[:, :2]
    np.testing.assert_allclose(p.evaluate(X), front, rtol=1e-12, atol=1e-12)
    # Disconnected: four regions in (f1, f2), and well under the 120 x 120 grid once dominated points are removed.
    assert 500 < len(front) < 120 * 120 / 2
    assert front[:, 2].min() > 2.6 and front[:, 2].max() <= 6.0 + 1e-12


def test_suite_covers_the_issue_families() -> None:
    names = set(bench_moo.PROBLEMS)
    assert {"ZDT1", "ZDT2", "ZDT3", "ZDT4", "ZDT6", "DTLZ2"} <= names
    assert {f"DTLZ{i}" for i in range(1, 8)} <= names
    assert {f"WFG{i}-{m}" for i in range(1, 10) for m in (2, 3)} <= names
    assert {"C1-DTLZ1", "C1-DTLZ3", "C2-DTLZ2", "C3-DTLZ4", "MW1", "MW2", "BNH", "TNK", "OSY", "SRN"} <= names
    # The held-out split: after issue 14's fifth round, which screened on every problem, all 45 are tuning problems.
    assert set(bench_moo.TUNING) <= names
    rounds = set(bench_moo.TUNING_ROUND3) | set(bench_moo.TUNING_ROUND4) | set(bench_moo.TUNING_ROUND5)
    assert rounds <= set(bench_moo.TUNING)
    assert len(names) == 45 and names == set(bench_moo.TUNING) and len(bench_moo.TUNING) == 45


def _nondominated_2d(F: np.ndarray) -> bool:
    o = np.lexsort((F[:, 1], F[:, 0]))
    return bool(np.all(np.diff(F[o, 1]) < 0))


def test_tnk_front_is_the_feasible_boundary_of_its_first_constraint() -> None:
    from pymoo.problems import get_problem

    front = bench_moo._tnk_front()
    _, G = get_problem("tnk").evaluate(front, return_values_of=["F", "G"])  # f = x for TNK
    assert np.all(G <= 0)
    # On the boundary g1 = 0 within the grid spacing (5e-4; |grad g1| <= about 4 there).
    assert np.abs(G[:, 0]).max() < 5e-3
    assert _nondominated_2d(front)
    # Deb (2001): the front spans f1, f2 in about [0.042, 1.039].
    np.testing.assert_allclose(front.min(axis=0), 0.0417, atol=2e-3)
    np.testing.assert_allclose(front.max(axis=0), 1.0385, atol=2e-3)


def test_osy_front_is_feasible_non_dominated_and_spans_debs_range() -> None:
    from pymoo.problems import get_problem

    front = bench_moo._osy_front()
    assert _nondominated_2d(front)
    np.testing.assert_allclose(front.min(axis=0), [-274.0, 4.0], atol=0.5)
    np.testing.assert_allclose(front.max(axis=0), [-42.0, 76.0], atol=0.5)
    # Every point is an evaluation of a feasible decision vector: pymoo agrees on the segment end points.
    X = np.array([[5, 1, 5, 0, 5, 0], [0, 2, 1, 0, 1, 0], [1, 1, 1, 0, 1, 0]], dtype=float)
    F, G = get_problem("osy").evaluate(X, return_values_of=["F", "G"])
    assert np.all(G <= 1e-9)
    d = np.abs(F[:, None, :] - front[None, :, :]).sum(axis=2).min(axis=1)
    assert d.max() < 1e-9


@pytest.mark.parametrize("m", [2, 3])
def test_wfg_sphere_front_holds_pymoos_wfg4_optimum(m: int) -> None:
    from pymoo.problems import get_problem

    front = bench_moo._wfg_sphere_front(m)()
    scale = 2.0 * np.arange(1, m + 1)
    np.testing.assert_allclose(((front / scale) ** 2).sum(axis=1), 1.0)
    p = get_problem("wfg4", n_var=24, n_obj=m)
    F = p.evaluate(p._calc_pareto_set(50))  # WFG4's optimum: distance variables at 0.35 x 2i
    np.testing.assert_allclose(((F / scale) ** 2).sum(axis=1), 1.0, atol=1e-9)
