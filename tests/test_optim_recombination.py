"""OBLMOPSO's archive recombination and feasibility-first phase (issue 14, third and fourth rounds).

The values asserted here were measured with the code they test (docs/optim.md, "Tuning record ... third round"
and "... fourth round"):
- WFG4 (2 objectives, 24 variables), 5,000 evaluations, HV of F / (2, 4) at (1.1, 1.1): defaults 0.3631, 0.3623,
  0.3692 for seeds 0-2; without recombination 0.3455, 0.3386, 0.3438.
- MW1, 5,000 evaluations, seeds 0-7: smallest violation 0, 0, 0, 0.706, 0, 0, 0, 0 with the defaults (seven runs
  feasible; the fourth round's, mutation index 20: 0, 0, 0, 0.591, 0, 0, 0, 0.797); 0.797, 0, 0, 0.689, 0.810, 0, 0,
  0.761 with the third round's parents, the pbests (``feasibility_pool=0``, four feasible); 3.15, 2.92, 0.886, 2.04,
  4.33, 2.92, 3.70, 3.00 without the feasibility-first phase (none feasible).
- ZDT1, 10,000 evaluations, seed 1: 58.2 % of the moves are children with the default ramp (0.33 of the budget),
  34.6 % with the ramp over the whole budget, 70.2 % with the constant share.
"""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest

from rungait.optim import OBLMOPSO, OBLMOPSOSettings, hypervolume, minimize
from rungait.optim.testproblems import ZDT1, ConstrainedSphere, Sphere


def test_paper_preset_and_one_objective_have_neither_mechanism() -> None:
    s = OBLMOPSOSettings.paper()
    assert s.recombination_share == 0.0 and s.feasibility_first is False and s.feasibility_pool == 0
    r = OBLMOPSO.paper()
    minimize(ZDT1(10), r, max_nfc=2000, seed=0)
    assert r.n_recombined == 0
    # One objective: the clerc_kennedy preset switches both off, so OBL-PSO's defaults are what they were.
    for problem in (Sphere(5), ConstrainedSphere(5)):
        a = minimize(problem, OBLMOPSO(), max_nfc=2000, seed=4)
        b = minimize(problem, OBLMOPSO(recombination_share=0.0, feasibility_first=False), max_nfc=2000, seed=4)
        for field in ("X", "F", "G", "history_array"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    alg = OBLMOPSO()
    alg.setup(Sphere(5), seed=0, max_nfc=1000)
    assert alg.params.recombination_share == 0.0 and alg.params.feasibility_first is False
    assert alg.params.feasibility_pool == 0


@pytest.mark.parametrize(
    ("schedule", "ramp", "budget", "nfc", "infeasible", "share"),
    [
        ("rise", 0.33, 1000, 0, False, 0.0),
        ("rise", 0.33, 1000, 165, False, 0.35),
        ("rise", 0.33, 1000, 330, False, 0.7),
        ("rise", 0.33, 1000, 1000, False, 0.7),
        ("rise", 1.0, 1000, 500, False, 0.35),
        ("rise", 1.0, 1000, 1000, False, 0.7),
        ("rise", 0.33, None, 500, False, 0.35),
        ("rise", 0.33, 1000, 100, True, 0.7),
        ("constant", 0.33, 1000, 100, False, 0.7),
    ],
)
def test_recombination_share_follows_the_schedule(
    schedule: str, ramp: float, budget: int | None, nfc: int, infeasible: bool, share: float
) -> None:
    alg = OBLMOPSO(recombination_schedule=schedule, recombination_ramp=ramp)
    assert OBLMOPSOSettings().recombination_ramp == 0.33
    alg.setup(ZDT1(5), seed=0, max_nfc=budget)
    alg.nfc = nfc
    assert alg._recombination_share(infeasible) == pytest.approx(share)


def test_share_of_recombined_particles_over_a_run() -> None:
    # Rising as 0.7 t / (0.33 T), then 0.7, the share averages 0.7 (1 - 0.33 / 2) = 0.58 over the run; over the
    # whole budget (ramp 1), 0.35; constant, 0.7.
    for kw, lo, hi in (
        ({}, 0.55, 0.61),
        ({"recombination_ramp": 1.0}, 0.32, 0.38),
        ({"recombination_schedule": "constant"}, 0.67, 0.73),
    ):
        alg = OBLMOPSO(**kw)  # type: ignore[arg-type]
        minimize(ZDT1(), alg, max_nfc=10_000, seed=1)
        moves = alg.n_iter * alg.settings.swarm_size
        assert lo <= alg.n_recombined / moves <= hi
    alg = OBLMOPSO(recombination_share=0.0)
    minimize(ZDT1(), alg, max_nfc=2000, seed=1)
    assert alg.n_recombined == 0


def test_recombination_raises_hv_on_wfg4() -> None:
    pytest.importorskip("pymoo")
    from pymoo.problems import get_problem

    from rungait.optim import from_pymoo

    with_r, without = [], []
    for seed in range(3):
        for out, kw in ((with_r, {}), (without, {"recombination_share": 0.0})):
            r = minimize(from_pymoo(get_problem("wfg4", n_var=24, n_obj=2)), OBLMOPSO(**kw), max_nfc=5000, seed=seed)
            out.append(hypervolume(r.F / [2.0, 4.0], [1.1, 1.1]))
    assert min(with_r) >= 0.36
    assert max(without) <= 0.35


def test_feasibility_first_gets_closer_to_mw1s_feasible_region() -> None:
    pytest.importorskip("pymoo")
    from pymoo.problems import get_problem

    from rungait.optim import from_pymoo

    ff, plain = [], []
    for seed in range(4):
        a = minimize(from_pymoo(get_problem("mw1")), OBLMOPSO(), max_nfc=5000, seed=seed)
        b = minimize(from_pymoo(get_problem("mw1")), OBLMOPSO(feasibility_first=False), max_nfc=5000, seed=seed)
        ff.append(a)
        plain.append(b)
    assert max(r.min_violation for r in ff) < 0.8 < 0.85 < min(r.min_violation for r in plain)
    assert sum(len(r.F) > 0 for r in ff) == 3 and all(len(r.F) == 0 for r in plain)
    for r in ff:
        assert (r.least_infeasible is None) == (len(r.F) > 0)


def test_feasibility_pool_finds_mw1s_feasible_region_more_often_than_pbest_parents() -> None:
    pytest.importorskip("pymoo")
    from pymoo.problems import get_problem

    from rungait.optim import from_pymoo

    viol: dict[int, list[float]] = {100: [], 0: []}
    for pool, out in viol.items():
        for seed in range(8):
            r = minimize(from_pymoo(get_problem("mw1")), OBLMOPSO(feasibility_pool=pool), max_nfc=5000, seed=seed)
            out.append(r.min_violation)
    assert OBLMOPSO().settings.feasibility_pool is None  # resolved from the preset: 100 for several objectives
    assert sum(v == 0 for v in viol[100]) == 7
    assert sum(v == 0 for v in viol[0]) == 4
    assert max(viol[100]) < 0.8


def test_feasibility_pool_holds_the_least_violated_points_evaluated() -> None:
    pytest.importorskip("pymoo")
    from pymoo.problems import get_problem

    from rungait.optim import from_pymoo

    p = from_pymoo(get_problem("mw1"))
    alg = OBLMOPSO()
    alg.setup(p, seed=0, max_nfc=5000)
    assert alg.params.feasibility_pool == 100
    Xs, cvs = [], []
    for _ in range(12):  # 40 + about 11 moves of 40 and a few opposition batches: more than 100 points
        X = alg.ask()
        F, G = p.evaluate(X)
        alg.tell(F, G)
        Xs.append(X)
        cvs.append(p.total_violation(F, G))
    assert not np.any(alg.archive.cv == 0)  # still infeasible, so the pool is still kept
    # Distinct points only (a point can be evaluated twice, e.g. clipped to the same wall).
    _, first = np.unique(np.concatenate(Xs), axis=0, return_index=True)
    cv = np.concatenate(cvs)[first]
    assert len(cv) > 100 and len(alg._pool_c) == 100
    np.testing.assert_array_equal(np.sort(alg._pool_c), np.sort(cv)[:100])
    seen = {tuple(x) for x in np.concatenate(Xs)}
    assert all(tuple(x) in seen for x in alg._pool_x)


def _constrained_run(seed: int) -> object:
    from pymoo.problems import get_problem

    from rungait.optim import from_pymoo

    return minimize(from_pymoo(get_problem("mw1")), OBLMOPSO(), max_nfc=2000, seed=seed)


def test_feasibility_first_run_is_identical_in_a_spawned_process() -> None:
    pytest.importorskip("pymoo")
    here = _constrained_run(3)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        there = pool.apply(_constrained_run, (3,))
    assert here.same_as(there)  # type: ignore[attr-defined]
    assert not here.same_as(_constrained_run(4))  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"recombination_share": 1.5}, "recombination_share"),
        ({"recombination_share": -0.1}, "recombination_share"),
        ({"recombination_schedule": "fall"}, "recombination_schedule"),
        ({"recombination_eta": -1.0}, "recombination_eta"),
        ({"recombination_ramp": 0.0}, "recombination_ramp"),
        ({"recombination_ramp": 1.5}, "recombination_ramp"),
        ({"feasibility_pool": -1}, "feasibility_pool"),
    ],
)
def test_recombination_settings_are_validated(kw: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        OBLMOPSOSettings(**kw)  # type: ignore[arg-type]


def test_children_stay_in_the_box_and_have_no_velocity() -> None:
    p = ZDT1(6)
    for share, moving in ((1.0, False), (0.0, True)):
        alg = OBLMOPSO(recombination_schedule="constant", recombination_share=share)
        alg.setup(p, seed=2, max_nfc=5000)
        for _ in range(30):
            X = alg.ask()
            assert np.all((X >= p.xl) & (X <= p.xu))
            F, G = p.evaluate(X)
            alg.tell(F, G)
        # With share 1 every moved particle is a child, which has no motion history; without, particles move.
        assert bool(np.any(alg.v != 0.0)) is moving
        assert (alg.n_recombined > 0) is not moving
