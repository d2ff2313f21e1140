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
    assert {"C1-DTLZ1", "C1-DTLZ3", "C2-DTLZ2", "MW1", "BNH"} <= names
