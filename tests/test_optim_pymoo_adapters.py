"""pymoo adapters: pymoo's GA, NSGA-II and CMA-ES on rungait problems, and rungait problems in pymoo."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pymoo")

from rungait.optim import (  # noqa: E402
    CountingProblem,
    FunctionProblem,
    PymooCMAES,
    PymooGA,
    PymooNSGA2,
    minimize,
    to_pymoo_problem,
)
from rungait.optim.testproblems import ZDT1, ConstrainedSphere, Sphere  # noqa: E402


def test_to_pymoo_problem_evaluates_identically() -> None:
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.population import Population

    p = ConstrainedSphere(4)
    pp = to_pymoo_problem(p)
    assert (pp.n_var, pp.n_obj, pp.n_ieq_constr) == (4, 1, 1)
    np.testing.assert_array_equal(pp.xl, p.xl)
    X = np.linspace(-1, 1, 20).reshape(5, 4)
    pop = Evaluator().eval(pp, Population.new("X", X))
    F, G = p.evaluate(X)
    np.testing.assert_array_equal(pop.get("F"), F)
    np.testing.assert_array_equal(pop.get("G"), G)


def test_any_pymoo_algorithm_runs_on_a_rungait_problem() -> None:
    from pymoo.algorithms.soo.nonconvex.de import DE
    from pymoo.optimize import minimize as pymoo_minimize

    res = pymoo_minimize(to_pymoo_problem(Sphere(3)), DE(pop_size=20), ("n_evals", 2000), seed=1, verbose=False)
    assert res.F[0] < 1e-2


def test_guard_makes_nonfinite_rows_infeasible_for_pymoo() -> None:
    p = FunctionProblem(lambda X: np.where(X[:, 0] > 0.5, np.nan, X[:, 0]), [0.0], [1.0])
    out = to_pymoo_problem(p, guard_nonfinite=True).evaluate(np.array([[0.2], [0.9]]), return_as_dictionary=True)
    np.testing.assert_array_equal(out["F"][:, 0], [0.2, 1e100])
    np.testing.assert_array_equal(out["G"][:, 0], [0.0, 1.0])


def test_nsga2_adapter_exact_nfc_and_front() -> None:
    prob = CountingProblem(ZDT1(10))
    r = minimize(prob, PymooNSGA2(pop_size=40), max_nfc=2010, seed=0)
    assert r.nfc == prob.n_evals == 2010
    assert prob.batch_sizes == [40] * 50 + [10]
    assert r.algorithm == "PymooNSGA2" and len(r.F) >= 10
    # The answer is non-dominated and made of points that were actually evaluated.
    for f in r.F:
        assert np.any(np.all(prob.F_log == f, axis=1))


def test_ga_adapter_vtr_and_reproducibility() -> None:
    a = minimize(Sphere(5), PymooGA(pop_size=50), max_nfc=20000, seed=3, vtr=1e-2)
    b = minimize(Sphere(5), PymooGA(pop_size=50), max_nfc=20000, seed=3, vtr=1e-2)
    c = minimize(Sphere(5), PymooGA(pop_size=50), max_nfc=20000, seed=4, vtr=1e-2)
    assert a.nfc_to_vtr is not None and a.best_scalar <= 1e-2
    assert a.same_as(b) and not a.same_as(c)


def test_cmaes_adapter_is_reproducible_and_leaves_global_rng_alone() -> None:
    state = np.random.get_state()  # noqa: NPY002
    a = minimize(Sphere(5), PymooCMAES(), max_nfc=3000, seed=1, vtr=1e-8)
    after = np.random.get_state()  # noqa: NPY002
    assert np.array_equal(state[1], after[1]) and state[2] == after[2]
    b = minimize(Sphere(5), PymooCMAES(), max_nfc=3000, seed=1, vtr=1e-8)
    assert a.same_as(b)
    assert a.nfc_to_vtr is not None and a.best_scalar <= 1e-8


@pytest.mark.parametrize("cls_name", ["PymooGA", "PymooNSGA2", "PymooCMAES", "PymooNSGA3", "PymooMOEAD"])
def test_a_keyword_pymoo_would_silently_ignore_is_refused_by_name(cls_name):
    import rungait.optim.pymoo_adapters as pa

    cls = getattr(pa, cls_name)
    with pytest.raises(ValueError, match=r"bogus: not a setting of pymoo's \w+ \(it would be ignored\)"):
        cls(bogus=1)
    cls(seed=None) if cls_name != "PymooCMAES" else cls(restarts=9, incpopsize=2)  # real keywords pass


def test_a_campaign_config_with_a_misspelt_pymoo_setting_exits_2_before_writing(tmp_path):
    from typer.testing import CliRunner

    from rungait.cli import app

    cfg = tmp_path / "c.toml"
    cfg.write_text('algorithms = ["ga", "cmaes"]\ntrials = 1\nmax_nfc = 40\nproblem = "gait"\n'
                   "[optimizer.pymoo-cmaes]\nsigmaa = 0.2\n")
    res = CliRunner().invoke(app, ["compare", "--config", str(cfg), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2 and "sigmaa: not a setting of pymoo's CMAES" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "out").exists()
