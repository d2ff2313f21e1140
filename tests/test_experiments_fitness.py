import math

import numpy as np
import pytest

from rungait.errors import ConfigError
from rungait.experiments import (
    VARIANTS,
    CampaignConfig,
    Fitness,
    ScalarizedProblem,
    ToyGaitProblem,
    build_problem,
    get_variant,
    load_campaign_config,
    pooled_vtr,
)
from rungait.experiments.config import identity_dict
from rungait.optim import OBLMOPSO, OppositionBounds, OppositionMode, minimize


def test_fitness_is_normalised_weighted_sum_and_inf_when_infeasible():
    fit = Fitness((2.0, 1.0, 1.0), (10.0, 2.0, 4.0))
    assert fit.weights == (0.5, 0.25, 0.25)
    F = np.array([[10.0, 2.0, 4.0], [5.0, 1.0, 2.0], [1.0, 1.0, 1.0], [np.nan, 1.0, 1.0]])
    G = np.array([[0.0], [-1.0], [0.1], [0.0]])
    s = fit(F, G)
    assert s[0] == pytest.approx(1.0) and s[1] == pytest.approx(0.5)
    assert s[2] == math.inf and s[3] == math.inf
    np.testing.assert_allclose(fit.objective(F[:3]), [1.0, 0.5, 0.5 * 0.1 + 0.25 * 0.5 + 0.25 * 0.25])
    assert Fitness.from_dict(fit.as_dict()) == fit
    with pytest.raises(ValueError, match="scales"):
        Fitness((1.0,), (0.0,))


def test_default_scales_make_the_seed_point_score_one():
    p = ToyGaitProblem()
    fit = Fitness.for_problem(p)
    F0, G0 = p.evaluate(p.initial_points())
    assert fit(F0, G0)[0] == pytest.approx(1.0)
    assert np.allclose(fit.scales, np.abs(F0[0]))


def test_scalarized_problem_keeps_constraints_and_forwards_screening():
    p = ToyGaitProblem()
    fit = Fitness.for_problem(p)
    sp = ScalarizedProblem(p, fit)
    X = np.random.default_rng(0).uniform(p.xl, p.xu, (7, p.n_var))
    F, G = sp.evaluate(X)
    Fi, Gi = p.evaluate(X)
    assert F.shape == (7, 1)
    np.testing.assert_array_equal(G, Gi)
    np.testing.assert_allclose(F[:, 0], fit.objective(Fi))
    np.testing.assert_array_equal(sp.screen(F, G), p.screen(Fi, Gi))
    np.testing.assert_array_equal(sp.screen(F[:3], G[:3]), p.screen(Fi[:3], Gi[:3]))
    with pytest.raises(RuntimeError):
        sp.screen(F + 1.0, G)
    # OBL-PSO with the domain-knowledge start runs on it and reaches a decent fitness
    res = minimize(sp, OBLMOPSO(swarm_size=10, n_op=3), max_nfc=300, seed=4)
    assert res.best_scalar < 1.0


def test_variants_registry_defines_the_ablations():
    assert {"oblpso", "oblpso-noobl", "oblpso-nodk", "oblpso-paper", "oblpso-select", "oblpso-dynamic", "pso", "ga",
            "pymoo-ga", "nsga2", "cmaes"} <= set(VARIANTS)
    base = get_variant("oblpso").build({"swarm_size": 12}).settings
    noobl = get_variant("oblpso-noobl").build({"swarm_size": 12}).settings
    nodk = get_variant("oblpso-nodk").build({"swarm_size": 12}).settings
    paper = get_variant("oblpso-paper").build({}).settings
    assert base.opposition and base.domain_init and base.swarm_size == 12
    assert not noobl.opposition and noobl.domain_init and noobl.swarm_size == 12
    assert nodk.opposition and not nodk.domain_init
    assert paper.opposition_mode is OppositionMode.REPLACE and paper.opposition_bounds is OppositionBounds.STATIC
    combos = {(get_variant(n).build({}).settings.opposition_mode, get_variant(n).build({}).settings.opposition_bounds)
              for n in ("oblpso-paper", "oblpso-select", "oblpso-dynamic", "oblpso-ode")}
    assert len(combos) == 4
    # a variant's defining setting wins over the family settings from the config
    assert not get_variant("pso").build({"opposition": True}).settings.opposition
    with pytest.raises(KeyError, match="unknown algorithm"):
        get_variant("nope")


def test_config_reports_every_problem_at_once(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('trials = 0\nworkers = 0\nbackend = "spark"\nalgorithms = ["oblpso", "nope"]\ntypo = 1\n'
                    "[fitness]\nweights = [1.0, nan, 1.0]\n")
    with pytest.raises(ConfigError) as ei:
        load_campaign_config(path)
    text = "\n".join(ei.value.problems)
    for needle in ("trials", "workers", "backend", "nope", "typo", "weights"):
        assert needle in text, needle
    assert len(ei.value.problems) >= 6


def test_config_overrides_and_identity():
    cfg = load_campaign_config(None, {"trials": 3, "workers": None, "algorithms": ["ga", "oblpso"]})
    assert isinstance(cfg, CampaignConfig) and cfg.trials == 3 and cfg.workers == 1
    assert cfg.reference_algorithms == ["ga", "oblpso"] and cfg.reference_max_nfc == 4 * cfg.max_nfc
    other = cfg.model_copy(update={"workers": 2, "trials": 9, "backend": "dask"})
    assert identity_dict(other) == identity_dict(cfg)
    assert identity_dict(cfg.model_copy(update={"max_nfc": 7})) != identity_dict(cfg)


def test_build_problem_errors_are_config_errors():
    with pytest.raises(ConfigError, match="unknown problem"):
        build_problem("nope")
    with pytest.raises(ConfigError, match="problem_options"):
        build_problem("toy", {"n_vars": 3})


def test_pooled_vtr():
    info = pooled_vtr({"a": [1.0, 0.5], "b": [None, 0.8]}, rel_tol=0.1, abs_tol=0.0)
    assert info.f_star == 0.5 and info.vtr == pytest.approx(0.55)
    assert pooled_vtr({"a": [0.0]}, rel_tol=0.1, abs_tol=1e-3).vtr == pytest.approx(1e-3)
    with pytest.raises(ConfigError, match="feasible"):
        pooled_vtr({"a": [None]}, 0.1, 0.0)
