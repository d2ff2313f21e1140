"""OBLMOPSO: domain-knowledge start, ZDT1 quality, constraints, NaN safety, reproducibility, ask/tell."""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rungait.optim import OBLMOPSO, PSO, CountingProblem, FunctionProblem, OBLMOPSOSettings, hypervolume, minimize
from rungait.optim.oblmopso import Phase, constriction_factor
from rungait.optim.testproblems import ZDT1, ConstrainedSphere, Sphere

# Documented in docs/optim.md: with the defaults, 4000 evaluations on ZDT1 reach HV >= 0.84 at (1.1, 1.1) for
# seeds 0-2 (0.8422, 0.8550, 0.8710; over seeds 0-19: median 0.8657, minimum 0.8422, 1 of 20 below 0.85, since the
# fifth round's mutation index 5; the fourth round's, index 20: 0.8526, 0.8605, 0.8558, median 0.8639, minimum
# 0.7725, 5 of 20 below 0.85; the third round's defaults: median 0.8704, minimum 0.8597; the paper preset:
# minimum 0.816, median about 0.84; pymoo NSGA-II about 0.53). 10,000 evaluations reach >= 0.870 (seeds 0-4:
# 0.8720 each).
ZDT1_HV_4000 = 0.84


def test_constriction_factor_values() -> None:
    # Clerc-Kennedy: phi = 4.1 gives chi = 0.7298 (the classic constants 0.7298 * 2.05 = 1.49618).
    np.testing.assert_allclose(constriction_factor(np.array([4.1])), [0.72984379], rtol=1e-7)
    np.testing.assert_allclose(constriction_factor(np.array([3.0, 4.0])), [1.0, 1.0])
    np.testing.assert_allclose(constriction_factor(np.array([4.1]), signed=True), [-0.72984379], rtol=1e-7)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_zdt1_small_budget_reaches_documented_hv(seed: int) -> None:
    r = minimize(ZDT1(), OBLMOPSO(), max_nfc=4000, seed=seed)
    assert r.nfc == 4000
    assert 1 <= len(r.F) <= 100
    hv = hypervolume(r.F, [1.1, 1.1])
    assert hv >= ZDT1_HV_4000
    # The true front's HV is 1.21 - 1/3 = 0.8767; nothing can exceed it.
    assert hv < 0.8767


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_zdt1_full_budget_keeps_the_acceptance_level(seed: int) -> None:
    r = minimize(ZDT1(), OBLMOPSO(), max_nfc=10_000, seed=seed)
    assert 0.870 <= hypervolume(r.F, [1.1, 1.1]) < 0.8767


def test_zdt1_opposition_beats_plain_pso_on_the_same_seeds() -> None:
    # The paper's claim, on the paper preset (with the general defaults the 4000-evaluation runs overlap).
    paper = OBLMOPSOSettings.paper()
    hv_obl = [hypervolume(minimize(ZDT1(), OBLMOPSO(paper), max_nfc=4000, seed=s).F, [1.1, 1.1]) for s in range(3)]
    hv_pso = [hypervolume(minimize(ZDT1(), PSO(paper), max_nfc=4000, seed=s).F, [1.1, 1.1]) for s in range(3)]
    assert min(hv_obl) > max(hv_pso)


def test_sphere_reaches_vtr() -> None:
    for seed in range(3):
        r = minimize(Sphere(10), OBLMOPSO(), max_nfc=30000, seed=seed, vtr=1e-8)
        assert r.nfc_to_vtr is not None and r.nfc_to_vtr < 15000
        assert r.best_scalar <= 1e-8 and r.F[0, 0] == r.best_scalar
        assert np.all(np.abs(r.X[0]) < 1e-3)


def test_constrained_sphere_finds_the_constrained_optimum() -> None:
    p = ConstrainedSphere(5)
    for seed in range(3):
        r = minimize(p, OBLMOPSO(), max_nfc=6000, seed=seed)
        assert r.G[0, 0] <= 0.0
        # Optimum f = 1/D = 0.2 on the boundary sum(x) = 1; the unconstrained optimum f = 0 is infeasible.
        assert r.F[0, 0] == pytest.approx(0.2, abs=2e-3)


def _start_swarm(alg: OBLMOPSO, prob: CountingProblem) -> None:
    alg.setup(prob, seed=4)
    while alg.phase is Phase.INIT:
        X = alg.ask()
        alg.tell(*prob.evaluate(X))


def test_domain_knowledge_start_uses_seeds_and_screen() -> None:
    seeds = np.array([[0.5, 0.5, 0.5], [0.9, -0.2, 0.1]])
    inner = FunctionProblem(
        lambda X: np.sum(X**2, axis=1),
        np.full(3, -1.0),
        np.full(3, 1.0),
        initial_points=seeds,
        screen=lambda F, G: F[:, 0] < 0.5,
    )
    prob = CountingProblem(inner)
    alg = OBLMOPSO(swarm_size=20)
    _start_swarm(alg, prob)
    np.testing.assert_array_equal(prob.X_log[:2], seeds)
    assert alg.x.shape == (20, 3)
    # Seeds are kept whatever the screen says (seed 0 has f = 0.75); every other particle passes the screen.
    in_seeds = np.array([np.any(np.all(x == seeds, axis=1)) for x in alg.x])
    assert in_seeds.sum() == 2
    assert np.all(np.sum(alg.x[~in_seeds] ** 2, axis=1) < 0.5)
    # Screening evaluations: every candidate after the first batch, all logged and counted.
    assert alg.n_screen_evals == prob.n_evals - 20
    assert prob.n_evals > 20
    np.testing.assert_array_equal(alg.v, 0.0)


def test_plain_pso_ignores_domain_knowledge() -> None:
    seeds = np.array([[0.5, 0.5, 0.5]])
    inner = FunctionProblem(
        lambda X: np.sum(X**2, axis=1),
        np.full(3, -1.0),
        np.full(3, 1.0),
        initial_points=seeds,
        screen=lambda F, G: F[:, 0] < 0.01,
    )
    prob = CountingProblem(inner)
    alg = PSO(swarm_size=20)
    _start_swarm(alg, prob)
    assert prob.n_evals == 20 and not np.any(np.all(prob.X_log == seeds, axis=1))


def test_seed_points_outside_bounds_are_rejected() -> None:
    p = FunctionProblem(lambda X: X[:, 0], [0.0, 0.0], [1.0, 1.0], initial_points=[[0.5, 1.5]])
    with pytest.raises(ValueError, match=r"row 0, variable 1 = 1\.5 is outside \[0\.0, 1\.0\]"):
        minimize(p, OBLMOPSO(), max_nfc=10, seed=0)


def test_settings_are_validated() -> None:
    with pytest.raises(ValueError, match="jcr"):
        OBLMOPSO(jcr=1.5)
    with pytest.raises(ValueError, match="n_op"):
        OBLMOPSO(swarm_size=10, n_op=11)
    with pytest.raises(ValueError, match="'replace'|is not a valid"):
        OBLMOPSO(opposition_mode="swap")
    with pytest.raises(ValueError, match="PSO is OBLMOPSO"):
        PSO(opposition=True)
    s = OBLMOPSO(opposition_mode="select").settings
    assert s.opposition_mode.value == "select" and s.as_dict()["opposition_mode"] == "select"


@pytest.mark.parametrize("mode", ["replace", "select"])
@pytest.mark.parametrize("bounds", ["static", "dynamic"])
def test_opposition_variants_run_and_stay_in_bounds(mode: str, bounds: str) -> None:
    prob = CountingProblem(ZDT1(8))
    alg = OBLMOPSO(swarm_size=20, jcr=0.0, n_op=5, opposition_mode=mode, opposition_bounds=bounds)
    r = minimize(prob, alg, max_nfc=1500, seed=0)
    assert alg.n_opposition_steps > 0 and alg.n_opposition_evals == 5 * alg.n_opposition_steps
    assert np.all(prob.X_log >= 0.0) and np.all(prob.X_log <= 1.0)
    assert r.nfc == 1500 and len(r.F) > 5


def test_same_seed_same_result_different_seed_different_result() -> None:
    a = minimize(ZDT1(10), OBLMOPSO(), max_nfc=1500, seed=11)
    b = minimize(ZDT1(10), OBLMOPSO(), max_nfc=1500, seed=11)
    c = minimize(ZDT1(10), OBLMOPSO(), max_nfc=1500, seed=12)
    assert a.same_as(b)
    assert not a.same_as(c)
    assert not np.array_equal(a.history_array[:, 2], c.history_array[:, 2])


def test_identical_result_in_a_spawned_process() -> None:
    kwargs = dict(max_nfc=1500, seed=7, vtr=0.5)
    here = minimize(ZDT1(10), OBLMOPSO(), **kwargs)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        there = pool.apply(minimize, (ZDT1(10), OBLMOPSO()), kwargs)
    assert here.same_as(there)
    assert len(here.F) > 0


def test_ask_tell_by_hand_equals_minimize() -> None:
    p = ZDT1(10)
    r = minimize(p, OBLMOPSO(swarm_size=20), max_nfc=1000, seed=3)
    alg = OBLMOPSO(swarm_size=20)
    # The default 'decay' constriction follows the budget, so the hand-driven run gets the same hint as minimize.
    alg.setup(p, np.random.SeedSequence(3), max_nfc=1000)
    n = 0
    while n < 1000:
        X = alg.ask()[: 1000 - n]
        F, G = p.evaluate(X)
        alg.tell(F, G)
        n += len(X)
    _, F, _ = alg.result_set()
    np.testing.assert_array_equal(F, r.F)


def test_ask_is_idempotent_until_tell() -> None:
    alg = OBLMOPSO(swarm_size=5)
    alg.setup(Sphere(2), seed=0)
    np.testing.assert_array_equal(alg.ask(), alg.ask())
    with pytest.raises(ValueError, match="told 6 rows"):
        alg.tell(np.zeros((6, 1)))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    period=st.integers(2, 7),
    phase=st.integers(0, 6),
    kind=st.sampled_from(["nan_f", "inf_f", "neg_inf_f", "nan_g", "inf_g"]),
    n_obj=st.sampled_from([1, 2]),
    seed=st.integers(0, 2**16),
)
def test_nonfinite_evaluations_never_become_pbest_gbest_or_archive(
    period: int, phase: int, kind: str, n_obj: int, seed: int
) -> None:
    def func(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F = np.column_stack([X[:, 0], 1.0 + X[:, 1:].sum(axis=1) - np.sqrt(X[:, 0])])[:, :n_obj]
        G = (0.1 - X[:, 1:2]) * 0.0 - 1.0  # always feasible when finite
        # A deterministic pattern over the box: a fraction 1/period of all points is poisoned.
        bad = np.floor(X[:, 0] * 97 + X[:, 1] * 89) % period == phase % period
        if kind == "nan_f":
            F[bad, 0] = np.nan
        elif kind == "inf_f":
            F[bad, -1] = np.inf
        elif kind == "neg_inf_f":
            F[bad, 0] = -np.inf  # a "perfect" -inf must not win either
        elif kind == "nan_g":
            G[bad] = np.nan
        else:
            G[bad] = np.inf
        return F, G

    prob = CountingProblem(FunctionProblem(func, np.zeros(4), np.ones(4), n_obj=n_obj, n_constr=1))
    alg = OBLMOPSO(swarm_size=12, jcr=0.3, n_op=3)
    r = minimize(prob, alg, max_nfc=400, seed=seed)
    logged_bad = ~(np.all(np.isfinite(prob.F_log), axis=1) & np.all(np.isfinite(prob.G_log), axis=1))
    assert r.n_nonfinite == int(logged_bad.sum())
    assert np.all(np.isfinite(alg.archive.F)) and np.all(np.isfinite(alg.archive.G))
    assert np.all(np.isfinite(alg.pbest_f[alg.pbest_valid])) and np.all(np.isfinite(alg.pbest_cv[alg.pbest_valid]))
    assert np.all(np.isfinite(r.F)) and np.all(np.isfinite(r.G))
    if logged_bad.all():
        assert len(r.F) == 0
    else:
        assert len(r.F) >= 1
        assert np.isfinite(r.best_scalar)


def test_copied_state_resumes_identically() -> None:
    # a deep copy goes through the same reduce protocol as pickling (the state is all in the object), without
    # unpickling anything
    import copy

    p = ZDT1(10)

    def run(alg: OBLMOPSO, n_rounds: int) -> None:
        for _ in range(n_rounds):
            X = alg.ask()
            alg.tell(*p.evaluate(X))

    a = OBLMOPSO(swarm_size=20)
    a.setup(p, seed=5)
    run(a, 10)
    b = copy.deepcopy(a)
    run(a, 15)
    run(b, 15)
    np.testing.assert_array_equal(a.archive.F, b.archive.F)
    np.testing.assert_array_equal(a.x, b.x)


@pytest.mark.parametrize(
    ("hold", "nfc", "lo", "hi"),
    [(0.0, 0, 0.99, 1.0), (0.0, 500, 0.47, 0.53), (0.0, 999, 0.0, 0.01), (0.5, 400, 1.0, 1.0), (0.5, 750, 0.47, 0.53)],
)
def test_decaying_sign_share_follows_the_budget(hold: float, nfc: int, lo: float, hi: float) -> None:
    alg = OBLMOPSO(signed_constriction="decay", signed_hold=hold)
    alg.setup(ZDT1(5), seed=0, max_nfc=1000)
    alg.nfc = nfc
    chi = alg._chi(np.full((20000, 1), 4.5))
    share = float(np.mean(chi < 0))
    assert lo <= share <= hi
    np.testing.assert_allclose(np.abs(chi), constriction_factor(np.array([4.5]))[0])
    # phi <= 4 has chi = 1 whatever the sign rule.
    assert np.all(alg._chi(np.full((100, 1), 3.9)) == 1.0)


def _per_dim_rows(r: np.ndarray) -> np.ndarray:
    """Rows of an (N, d) draw whose values differ across dimensions (per-dimension r) rather than repeat."""
    return np.any(r != r[:, :1], axis=1)


@pytest.mark.parametrize(("q", "nfc", "lo", "hi"), [(0.5, 0, 0.47, 0.53), (0.25, 0, 0.22, 0.28)])
def test_r_share_draws_per_dimension_r_for_that_share_of_particles(q: float, nfc: int, lo: float, hi: float) -> None:
    alg = OBLMOPSO(r_per_dimension=q)
    alg.setup(ZDT1(5), seed=0, max_nfc=1000)
    alg.nfc = nfc
    r1, r2 = alg._r(20000, 5)
    share = float(np.mean(_per_dim_rows(r1)))
    assert lo <= share <= hi
    # r1 and r2 are drawn per dimension for the same particles; the others repeat one value across the row.
    np.testing.assert_array_equal(_per_dim_rows(r1), _per_dim_rows(r2))
    assert r1.shape == (20000, 5) and np.all((r1 >= 0) & (r1 < 1))


@pytest.mark.parametrize("bad", [1.5, -0.1, "time"])
def test_r_share_is_validated(bad: object) -> None:
    with pytest.raises(ValueError, match="r_per_dimension"):
        OBLMOPSOSettings(r_per_dimension=bad)  # type: ignore[arg-type]


def test_fifth_round_defaults_and_their_validation() -> None:
    # Issue 14, fifth round (docs/optim.md): polynomial-mutation index 5 and alpha-filtered leaders for 3+ objectives;
    # the paper preset keeps index 20 and no filter.
    s, paper = OBLMOPSOSettings(), OBLMOPSOSettings.paper()
    assert (s.mutation_eta, s.leader_alpha) == (5.0, 0.2)
    assert (paper.mutation_eta, paper.leader_alpha) == (20.0, 0.0)
    for bad in (-0.1, 1.0):
        with pytest.raises(ValueError, match="leader_alpha"):
            OBLMOPSOSettings(leader_alpha=bad)
    alg = OBLMOPSO()
    alg.setup(ZDT1(6), 0, max_nfc=1000)
    assert alg.archive.leader_alpha == 0.0  # two objectives: off
