import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import mannwhitneyu

from rungait.experiments import (
    RunOutcome,
    a12,
    convergence_matrix,
    mann_whitney_p,
    quantile,
    summarize,
    table_csv,
    table_markdown,
)
from rungait.experiments.stats import aar_mean_of_ratios, aar_ratio_of_means, bootstrap_aar


def _runs(alg, nfc_to_vtr, spent=1000, fitness=None):
    return [
        RunOutcome(alg, i, spent if v is None else v, v, (1.0 if fitness is None else fitness[i]))
        for i, v in enumerate(nfc_to_vtr)
    ]


def test_quantile_handles_inf_and_matches_numpy_on_finite():
    x = [3.0, 1.0, 2.0, 4.0]
    for q in (0.25, 0.5, 0.75):
        assert quantile(x, q) == pytest.approx(float(np.quantile(x, q)))
    assert quantile([1.0, 2.0, math.inf], 0.5) == 2.0
    assert quantile([1.0, 2.0, math.inf], 0.75) == math.inf
    assert quantile([1.0, math.inf, math.inf, math.inf], 0.75) == math.inf
    assert quantile([], 0.5) is None


def test_a12_and_mwu_known_values():
    assert a12([1, 2, 3], [1, 2, 3]) == 0.5
    assert a12([4, 5], [1, 2]) == 1.0
    assert a12([1, 2], [4, 5]) == 0.0
    assert a12([1, math.inf], [math.inf, 2]) == pytest.approx((0 + 0 + 0.5 + 1) / 4)
    x, y = [1.0, 4.0, 2.5, 7.0, 3.0], [5.0, 6.0, 8.0, 9.0, 2.0]
    assert mann_whitney_p(x, y) == pytest.approx(mannwhitneyu(x, y, alternative="two-sided").pvalue)
    assert mann_whitney_p([3, 3], [3, 3]) == 1.0
    # inf ranks last: same p as a large finite stand-in
    assert mann_whitney_p([1, 2, math.inf], [5, 6, 7]) == pytest.approx(mann_whitney_p([1, 2, 1e9], [5, 6, 7]))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.integers(0, 20), min_size=1, max_size=12),
    st.lists(st.integers(0, 20), min_size=1, max_size=12),
)
def test_a12_complement(x, y):
    assert a12(x, y) + a12(y, x) == pytest.approx(1.0)


def test_aar_definitions_by_hand():
    nan = np.nan
    base = [100, 200, nan, 400]
    alg = [50, nan, 100, 100]
    # mean of ratios: only trials 0 and 3 have both successes -> (2 + 4) / 2
    assert aar_mean_of_ratios(base, alg) == pytest.approx(3.0)
    # ratio of means: each over its own successes
    assert aar_ratio_of_means(base, alg) == pytest.approx((700 / 3) / (250 / 3))
    m, r = bootstrap_aar(base, alg, 500, seed=3)
    assert m.estimate == pytest.approx(3.0) and m.n == 2
    assert m.lo <= 3.0 <= m.hi and 2.0 <= m.lo and m.hi <= 4.0
    assert r.lo <= r.estimate <= r.hi
    m2, r2 = bootstrap_aar(base, alg, 500, seed=3)
    assert (m2, r2) == (m, r)
    assert aar_mean_of_ratios([nan], [10]) is None


def test_summarize_row_values():
    outcomes = (
        _runs("ga", [100, 200, None, 400])
        + _runs("oblpso", [50, None, 100, 100], spent=1000, fitness=[0.5, 0.9, 0.6, 0.4])
        + _runs("pso", [None, None, None, None], spent=800, fitness=[math.inf, 2.0, 2.0, 3.0])
    )
    rows = {s.algorithm: s for s in summarize(outcomes, ["oblpso", "ga", "pso"], n_boot=200, seed=1)}
    o = rows["oblpso"]
    assert (o.runs, o.stuck, o.success_rate) == (4, 1, 0.75)
    assert o.nfc_mean == pytest.approx(250 / 3) and o.nfc_median == 100
    assert o.ert == pytest.approx((250 + 1000) / 3)
    assert o.aar_mean_of_ratios.estimate == pytest.approx(3.0) and o.aar_mean_of_ratios.n == 2
    assert o.aar_ratio_of_means.estimate == pytest.approx(2.8)
    # censored: trials 0, 2, 3 (OBL-PSO succeeded); the stuck GA run of trial 2 counts its 1000 evaluations
    assert o.aar_lower_bound == pytest.approx((100 / 50 + 1000 / 100 + 400 / 100) / 3) and o.aar_lower_bound_n == 3
    assert o.fitness_median == pytest.approx(0.55)
    assert o.mwu_p_nfc is None and o.a12_nfc is None  # the reference row itself
    g = rows["ga"]
    assert g.aar_mean_of_ratios.estimate == 1.0 and g.aar_ratio_of_means.estimate == 1.0
    p = rows["pso"]
    assert p.stuck == 4 and p.success_rate == 0.0 and p.nfc_mean is None and p.ert is None
    assert p.aar_mean_of_ratios.estimate is None and p.aar_ratio_of_means.estimate is None
    assert p.aar_lower_bound is None and p.aar_lower_bound_n == 0
    assert p.a12_nfc > 0.5  # never reaching the VTR ranks worse than OBL-PSO
    assert p.fitness_median == 2.5 and p.fitness_q75 == math.inf  # a never-feasible run counts as inf
    assert p.a12_fitness == 1.0
    csv = table_csv(list(rows.values()))
    assert csv.splitlines()[0].startswith("algorithm,label,runs,stuck,success_rate")
    md = table_markdown(list(rows.values()), meta={"vtr": 0.5, "max_nfc": 1000, "trials": 4})
    assert "| OBL-PSO" not in md and "`oblpso`" in md and "MAX_NFC = 1000" in md


def test_summarize_ignores_extra_trials_and_duplicates():
    outcomes = _runs("ga", [10, 20, 30]) + [RunOutcome("ga", 0, 99, 99, 1.0)]
    (row,) = summarize(outcomes, ["ga"], trials=2, n_boot=100)
    assert row.runs == 2 and row.nfc_mean == 15


def test_convergence_matrix_from_history_steps():
    recs = [
        {"history_nfc": [10, 30, 50], "history_best": [None, 2.0, 1.0]},
        {"history_nfc": [10, 20], "history_best": [3.0, 0.5]},
        {"history_nfc": [], "history_best": []},
    ]
    m = convergence_matrix(recs, [5, 10, 25, 30, 100])
    inf = math.inf
    np.testing.assert_array_equal(m, [[inf, inf, inf, 2.0, 1.0], [inf, 3.0, 0.5, 0.5, 0.5], [inf] * 5])
