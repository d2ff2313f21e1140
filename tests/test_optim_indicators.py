"""Exact hypervolume and IGD, cross-checked against hand values and pymoo."""

from __future__ import annotations

import numpy as np
import pytest

from rungait.optim import hypervolume, hypervolume_2d, igd
from rungait.optim.testproblems import DTLZ2, ZDT1


def test_hv_2d_hand_values() -> None:
    F = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0], [0.6, 0.6], [2.0, 2.0]])
    # Staircase at ref (1.1, 1.1): 0.5 * 0.1 + 0.5 * 0.6 + 0.1 * 1.1 = 0.05 + 0.3 + 0.11.
    assert hypervolume_2d(F, [1.1, 1.1]) == pytest.approx(0.46, abs=1e-15)
    assert hypervolume_2d(np.array([[2.0, 2.0]]), [1.1, 1.1]) == 0.0


def test_hv_true_zdt1_front() -> None:
    f = ZDT1().pareto_front(200001)
    # Integral of 1.1 - (1 - sqrt(f1)) over [0, 1] plus the 0.1 x 1.1 strip: 1.21 - 1/3.
    assert hypervolume(f, [1.1, 1.1]) == pytest.approx(1.21 - 1 / 3, abs=1e-5)


def test_hv_3d_hand_value() -> None:
    F = np.array([[0.0, 0.0, 0.5], [0.5, 0.5, 0.0]])
    # Union of boxes [0,1]^2 x [0.5,1] (0.5) and [0.5,1]^2 x [0,1] (0.25), overlap [0.5,1]^2 x [0.5,1] (0.125).
    assert hypervolume(F, [1.0, 1.0, 1.0]) == pytest.approx(0.625, abs=1e-15)


def test_igd_hand_value() -> None:
    front = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert igd(np.array([[0.0, 1.0]]), front) == pytest.approx(np.sqrt(2) / 2, abs=1e-15)


def test_cross_check_with_pymoo() -> None:
    pytest.importorskip("pymoo")
    from pymoo.indicators.hv import HV
    from pymoo.indicators.igd import IGD

    rng = np.random.default_rng(0)
    F2 = rng.random((60, 2))
    assert hypervolume(F2, [1.1, 1.1]) == pytest.approx(HV(ref_point=np.array([1.1, 1.1]))(F2), rel=1e-12)
    F3 = DTLZ2().pareto_front(100) * (1 + 0.2 * rng.random((1, 1)))
    F3 = np.concatenate([F3, rng.random((30, 3))])
    assert hypervolume(F3, [1.1] * 3) == pytest.approx(HV(ref_point=np.full(3, 1.1))(F3), rel=1e-10)
    front = ZDT1().pareto_front(500)
    assert igd(F2, front) == pytest.approx(IGD(front)(F2), rel=1e-12)
