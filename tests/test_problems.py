import numpy as np
import pytest

from rungait.errors import ConfigError
from rungait.gait import nominal_params, param_bounds
from rungait.objectives import evaluate_gaits
from rungait.optim import OBLMOPSO, CountingProblem, minimize
from rungait.problems import domain_knowledge_params, gait_problem


@pytest.fixture(scope="module")
def problem():
    return gait_problem(sample_rate=50.0)


def test_problem_shape_and_bounds(problem):
    lo, hi = param_bounds()
    keep = [0, 1, 3, 4, 5]
    np.testing.assert_array_equal(problem.xl[keep], lo[keep])
    np.testing.assert_array_equal(problem.xu[keep], hi[keep])
    # the paper's experiment sets the step to 0.1 m: D_s stays within ±10 % of it
    np.testing.assert_allclose([problem.xl[2], problem.xu[2]], [0.09, 0.11], rtol=1e-15)
    free = gait_problem(step_length=None)
    np.testing.assert_array_equal(free.xl, lo)
    np.testing.assert_array_equal(free.xu, hi)
    with pytest.raises(ConfigError, match="step_length"):
        gait_problem(step_length=1.0)
    assert (problem.n_var, problem.n_obj, problem.n_constr) == (6, 3, len(problem.constraint_names))


def test_evaluate_matches_evaluate_gaits(problem):
    X = np.vstack([nominal_params(), domain_knowledge_params()[:3]])
    F, G = problem.evaluate(X)
    ev = evaluate_gaits(X, sample_rate=50.0)
    np.testing.assert_array_equal(F, ev.objectives)
    np.testing.assert_array_equal(G, ev.constraints)


def test_nominal_gait_satisfies_the_zmp_criterion():
    ev = evaluate_gaits(nominal_params())
    assert ev.feasible[0], ev.violated(0)  # on μ = 0.6, with the rigid sole (it needs about 0.5) …
    assert ev.constraint_dict(0)["zmp_support"] < 0  # … and its ZMP stays inside the support
    assert evaluate_gaits(nominal_params(), mu=0.45).violated(0) == ["yaw_friction"]


def test_domain_knowledge_seeds(problem):
    s = problem.initial_points()
    assert s.shape == (60, 6)
    assert np.all((s >= problem.xl) & (s <= problem.xu))
    np.testing.assert_array_equal(s, domain_knowledge_params(bounds=(problem.xl, problem.xu)))  # no RNG
    np.testing.assert_array_equal(s[0], nominal_params())  # the reference gait of the scalar fitness
    assert len(np.unique(s.round(12), axis=0)) == 60
    F, G = problem.evaluate(s)
    ok = problem.screen(F, G)
    assert 10 <= ok.sum() < 60  # the screen is selective (measured: 12 of the 60 seeds pass it)
    # random gaits rarely satisfy the ZMP criterion: that is what the domain knowledge buys
    rng = np.random.default_rng(0)
    X = problem.xl + rng.random((60, 6)) * (problem.xu - problem.xl)
    assert problem.screen(*problem.evaluate(X)).sum() < ok.sum() / 2


def test_screen_rejects_unreachable_and_non_finite(problem):
    x = nominal_params()
    F, G = problem.evaluate(np.vstack([x, x]))
    G[1, 0] = 0.5
    F[0, 0] = np.nan
    np.testing.assert_array_equal(problem.screen(F, G), [False, False])


def test_unknown_option_is_a_config_error():
    with pytest.raises(ConfigError, match="sample_rat"):
        gait_problem(sample_rat=10)


def test_short_oblmopso_run_finds_feasible_gaits(problem):
    counting = CountingProblem(problem)
    res = minimize(counting, OBLMOPSO(swarm_size=20, archive_size=20), max_nfc=120, seed=3)
    assert res.nfc == counting.n_evals == 120
    assert len(res.X) >= 1
    assert np.all(res.G <= 0)
    assert np.all(np.isfinite(res.F))


def _short_run(seed):
    res = minimize(gait_problem(sample_rate=25.0), OBLMOPSO(swarm_size=10, archive_size=10), max_nfc=40, seed=seed)
    return res.X, res.F, res.nfc_to_vtr, [h.best_scalar for h in res.history]


def test_same_seed_same_gait_result_in_a_spawned_process():
    import multiprocessing as mp

    here = _short_run(11)
    with mp.get_context("spawn").Pool(1) as pool:
        there = pool.apply(_short_run, (11,))
    np.testing.assert_array_equal(here[0], there[0])
    np.testing.assert_array_equal(here[1], there[1])
    assert here[2:] == there[2:]
    other = _short_run(12)
    assert not np.array_equal(here[1], other[1])
