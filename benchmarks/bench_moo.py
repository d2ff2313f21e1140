"""Multi-objective benchmark on a broad suite: OBLMOPSO (defaults and paper preset) against its peers in one run.

Problems (``--suite``):

- ``tuned``: the problems the paper preset was tuned on, ZDT1-3 (30 variables) and DTLZ2 (3 objectives, 12 var.);
- ``multimodal``: ZDT4 (10 var.), ZDT6 (10 var.), DTLZ1 (7 var.), DTLZ3 (12 var.);
- ``dtlz``: DTLZ4-7 (3 objectives; DTLZ5-7 fronts computed analytically, pymoo would download them);
- ``wfg2``, ``wfg3``: WFG1-9 with 2 and 3 objectives (24 variables, pymoo's k = 4 and l = 20; WFG1-3 fronts from
  pymoo, WFG4-9 the analytic sphere sum (f_i / 2i)^2 = 1);
- ``constrained``: C1-DTLZ1, C1-DTLZ3, C2-DTLZ2, C3-DTLZ4 (3 objectives), MW1-4, MW6, MW8, MW12, BNH, SRN, TNK and
  OSY (TNK and OSY fronts computed here: pymoo would download them);
- ``all``: everything above (45 problems).

``TUNING`` is the held-out split: the problems the general defaults were tuned on; ``--split`` reports them and the
unseen rest apart.

Each run spends exactly ``max(--budgets)`` evaluations (default 10,000 and 25,000); its state after exactly each
smaller budget is measured as well (the algorithm is copied before the batch that crosses it and told only the part
of that batch that fits, which is what ``minimize(max_nfc=...)`` does), so one run gives every budget. OBLMOPSO's
sign rule follows the budget, so its rows should come from runs with one budget each (``--budgets 10000``, then
``--budgets 25000``). pymoo's algorithms go through rungait's adapters; SMPSO is jMetalPy's (``[bench]`` extra),
with a batched evaluator and a seeded ``Generator`` for every operator.

Hypervolume: the feasible non-dominated output, normalised by the ideal and nadir of the true front, reference
point 1.1 per objective (pymoo's ``HV``). Rows go to a JSON-lines file as they finish, so a long run can be
stopped and summarised at any time (``--report``).

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_moo.py --suite all --seeds 21 --jobs 2 --out moo.jsonl``
and ``... --report --split --out moo.jsonl``. Needs the ``[baselines]`` and ``[bench]`` extras. Not run in CI.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rungait.optim import (
    OBLMOPSO,
    PSO,
    Algorithm,
    Problem,
    PymooNSGA2,
    PymooNSGA3,
    from_pymoo,
)
from rungait.optim.pareto import non_dominated_mask
from rungait.optim.testproblems import DTLZ2, ZDT1, ZDT2, ZDT3

BUDGETS = (10_000, 25_000)


# -- problems and true fronts -------------------------------------------------------------------------------------
def _pymoo(name: str, **kw: Any) -> Callable[[], Problem]:
    def make() -> Problem:
        from pymoo.problems import get_problem

        p = from_pymoo(get_problem(name, **kw))
        p.name = _label(name, kw)
        return p

    return make


def _label(name: str, kw: dict[str, Any]) -> str:
    base = name.upper().replace("DTLZ", "-DTLZ") if name.startswith("c") else name.upper()
    return f"{base}-{kw['n_obj']}" if name.startswith("wfg") else base


def _pymoo_front(name: str, **kw: Any) -> Callable[[], np.ndarray]:
    def front() -> np.ndarray:
        from pymoo.problems import get_problem

        from rungait.optim.pymoo_adapters import das_dennis

        p = get_problem(name, **kw)
        if p.n_obj == 3 and name.startswith(("dtlz", "c1dtlz", "c3dtlz", "wfg")):
            pf = p.pareto_front(das_dennis(3, 30))
        elif name.startswith(("zdt", "wfg")):
            pf = p.pareto_front(n_pareto_points=2000) if name != "zdt3" else p.pareto_front(n_points=400)
        else:
            pf = p.pareto_front()
        return np.asarray(pf, dtype=float)

    return front


def _dtlz5_front() -> np.ndarray:
    # g = 0 gives theta_2 = pi/4: the front is the curve (cos t cos pi/4, cos t sin pi/4, sin t), t in [0, pi/2].
    t = np.linspace(0.0, np.pi / 2, 2000)
    return np.column_stack([np.cos(t) / np.sqrt(2), np.cos(t) / np.sqrt(2), np.sin(t)])


def _dtlz7_front() -> np.ndarray:
    # g = 1 at the optimum: f3 = 2 (3 - sum_i f_i / 2 (1 + sin(3 pi f_i))), f1, f2 in [0, 1]; keep the non-dominated.
    u = np.linspace(0.0, 1.0, 120)
    f1, f2 = (a.ravel() for a in np.meshgrid(u, u))
    h = 3.0 - (f1 / 2 * (1 + np.sin(3 * np.pi * f1)) + f2 / 2 * (1 + np.sin(3 * np.pi * f2)))
    F = np.column_stack([f1, f2, 2.0 * h])
    # On the grid, f1 and f2 grow strictly along the axes, so a point is dominated exactly when some other point
    # with f1' <= f1 and f2' <= f2 has f3' <= f3: compare f3 with the 2-D running minimum of its lower-left quadrant.
    f3 = F[:, 2].reshape(len(u), len(u))
    run = np.minimum.accumulate(np.minimum.accumulate(f3, axis=0), axis=1)
    left = np.full_like(f3, np.inf)
    left[:, 1:] = run[:, :-1]
    below = np.full_like(f3, np.inf)
    below[1:, :] = run[:-1, :]
    return F[(np.minimum(left, below) > f3).ravel()]


def _nd_2d(F: np.ndarray) -> np.ndarray:
    """The non-dominated rows of a large 2-objective set: sort by f1 (then f2), keep strict new minima of f2."""
    F = F[np.lexsort((F[:, 1], F[:, 0]))]
    prev = np.concatenate([[np.inf], np.minimum.accumulate(F[:, 1])[:-1]])
    return F[F[:, 1] < prev]


def _tnk_front() -> np.ndarray:
    # TNK's front is the part of the boundary of its first constraint inside the second (f = x): a dense grid of
    # feasible points, the non-dominated ones kept. Spacing 5e-4, well below the HV resolution that matters here.
    from pymoo.problems import get_problem

    u = np.linspace(1e-9, 1.2, 2401)
    X = np.column_stack([a.ravel() for a in np.meshgrid(u, u)])
    p = get_problem("tnk")
    F, G = p.evaluate(X, return_values_of=["F", "G"])
    return _nd_2d(F[np.all(G <= 0, axis=1)])


def _osy_front() -> np.ndarray:
    # Deb (2001), Sec. 8.x: the five segments of OSY's front, x4 = x6 = 0 throughout (evaluated with pymoo's OSY).
    from pymoo.problems import get_problem

    t = np.linspace(0.0, 1.0, 400)
    one, zero = np.ones_like(t), np.zeros_like(t)
    seg = [
        np.column_stack([5 * one, one, 1 + 4 * t, zero, 5 * one, zero]),
        np.column_stack([5 * one, one, 1 + 4 * t, zero, one, zero]),
        np.column_stack([4.056 + (5 - 4.056) * t, (4.056 + (5 - 4.056) * t - 2) / 3, one, zero, one, zero]),
        np.column_stack([zero, 2 * one, 1 + (3.732 - 1) * t, zero, one, zero]),
        np.column_stack([t, 2 - t, one, zero, one, zero]),
    ]
    X = np.concatenate(seg)
    p = get_problem("osy")
    F, G = p.evaluate(X, return_values_of=["F", "G"])
    return _nd_2d(F[np.all(G <= 1e-9, axis=1)])


def _wfg_sphere_front(m: int) -> Callable[[], np.ndarray]:
    """WFG4-9: the concave sphere sum_i (f_i / 2i)^2 = 1, f >= 0 (Huband et al. 2006). pymoo samples it with its
    distance variables at 0.35, which is not optimal for WFG8 and WFG9, and WFG9's own front takes no point count."""

    def front() -> np.ndarray:
        from rungait.optim.pymoo_adapters import das_dennis

        if m == 2:
            t = np.linspace(0.0, np.pi / 2, 2000)
            D = np.column_stack([np.cos(t), np.sin(t)])
        else:
            D = das_dennis(m, 30)
            D = D / np.linalg.norm(D, axis=1, keepdims=True)
        return D * (2.0 * np.arange(1, m + 1))

    return front


def _native_front(p: Callable[[], Any], n: int) -> Callable[[], np.ndarray]:
    return lambda: np.asarray(p().pareto_front(n), dtype=float)


Spec = tuple[str, Callable[[], Problem], Callable[[], np.ndarray]]


def _suite() -> dict[str, list[Spec]]:
    s: dict[str, list[Spec]] = {
        "tuned": [
            ("ZDT1", ZDT1, _native_front(ZDT1, 2000)),
            ("ZDT2", ZDT2, _native_front(ZDT2, 2000)),
            ("ZDT3", ZDT3, _native_front(ZDT3, 400)),
            ("DTLZ2", DTLZ2, _pymoo_front("dtlz2", n_var=12, n_obj=3)),
        ],
        "multimodal": [
            ("ZDT4", _pymoo("zdt4", n_var=10), _pymoo_front("zdt4", n_var=10)),
            ("ZDT6", _pymoo("zdt6", n_var=10), _pymoo_front("zdt6", n_var=10)),
            ("DTLZ1", _pymoo("dtlz1", n_var=7, n_obj=3), _pymoo_front("dtlz1", n_var=7, n_obj=3)),
            ("DTLZ3", _pymoo("dtlz3", n_var=12, n_obj=3), _pymoo_front("dtlz3", n_var=12, n_obj=3)),
        ],
        "dtlz": [
            ("DTLZ4", _pymoo("dtlz4", n_var=12, n_obj=3), _pymoo_front("dtlz4", n_var=12, n_obj=3)),
            ("DTLZ5", _pymoo("dtlz5", n_var=12, n_obj=3), _dtlz5_front),
            ("DTLZ6", _pymoo("dtlz6", n_var=12, n_obj=3), _dtlz5_front),
            ("DTLZ7", _pymoo("dtlz7", n_var=22, n_obj=3), _dtlz7_front),
        ],
        "constrained": [
            ("C1-DTLZ1", _pymoo("c1dtlz1", n_var=7, n_obj=3), _pymoo_front("c1dtlz1", n_var=7, n_obj=3)),
            ("C1-DTLZ3", _pymoo("c1dtlz3", n_var=12, n_obj=3), _pymoo_front("c1dtlz3", n_var=12, n_obj=3)),
            ("C2-DTLZ2", _pymoo("c2dtlz2", n_var=12, n_obj=3), _pymoo_front("c2dtlz2", n_var=12, n_obj=3)),
            ("C3-DTLZ4", _pymoo("c3dtlz4", n_var=7, n_obj=3), _pymoo_front("c3dtlz4", n_var=7, n_obj=3)),
            ("MW1", _pymoo("mw1"), _pymoo_front("mw1")),
            ("MW2", _pymoo("mw2"), _pymoo_front("mw2")),
            ("MW3", _pymoo("mw3"), _pymoo_front("mw3")),
            ("MW4", _pymoo("mw4"), _pymoo_front("mw4")),
            ("MW6", _pymoo("mw6"), _pymoo_front("mw6")),
            ("MW8", _pymoo("mw8"), _pymoo_front("mw8")),
            ("MW12", _pymoo("mw12"), _pymoo_front("mw12")),
            ("BNH", _pymoo("bnh"), _pymoo_front("bnh")),
            ("SRN", _pymoo("srn"), _pymoo_front("srn")),
            ("TNK", _pymoo("tnk"), _tnk_front),
            ("OSY", _pymoo("osy"), _osy_front),
        ],
    }
    for m in (2, 3):
        s[f"wfg{m}"] = [
            (
                f"WFG{i}-{m}",
                _pymoo(f"wfg{i}", n_var=24, n_obj=m),
                _pymoo_front(f"wfg{i}", n_var=24, n_obj=m) if i <= 3 else _wfg_sphere_front(m),
            )
            for i in range(1, 10)
        ]
    s["all"] = [x for key in ("multimodal", "tuned", "dtlz", "constrained", "wfg2", "wfg3") for x in s[key]]
    return s


SUITE = _suite()
PROBLEMS: dict[str, Spec] = {spec[0]: spec for spec in SUITE["all"]}

# -- algorithms ---------------------------------------------------------------------------------------------------
NATIVE: dict[str, Callable[[], Algorithm]] = {
    "OBLMOPSO": OBLMOPSO,
    "OBLMOPSO paper": OBLMOPSO.paper,
    "MOPSO (no OBL)": PSO,
    "NSGA-II": PymooNSGA2,
    "NSGA-III": PymooNSGA3,
}
#: OBLMOPSO's ``decay`` constriction and epsilon schedule follow the budget, so its 10k state inside a 25k run is
#: not a 10k run: "OBLMOPSO (10k run)" is a separate run with max_nfc = 10,000 (the report shows it as OBLMOPSO at 10k).
TEN_K = "OBLMOPSO (10k run)"
ALGORITHMS = [*NATIVE, "SMPSO (jMetalPy)", TEN_K]
OURS = ("OBLMOPSO", "OBLMOPSO paper", "MOPSO (no OBL)")
PEERS = ("NSGA-II", "NSGA-III", "SMPSO (jMetalPy)")


def _answer(problem: Problem, X: np.ndarray, F: np.ndarray, G: np.ndarray) -> np.ndarray:
    ok = problem.total_violation(F, G) == 0
    F = F[ok]
    return F[non_dominated_mask(F, np.zeros(len(F)))] if len(F) else F


def run_native(
    problem: Problem, alg: Algorithm, seed: int, budgets: tuple[int, ...] = BUDGETS
) -> dict[int, np.ndarray]:
    """Ask/tell like ``minimize(max_nfc=budgets[-1])``; the answer after each of ``budgets`` evaluations."""
    alg.setup(problem, np.random.SeedSequence(seed), max_nfc=budgets[-1])
    nfc, out = 0, {}
    todo = list(budgets)
    while todo:
        X = alg.ask()
        if X.shape[0] == 0:
            break
        F, G = problem.evaluate(X)
        b = todo[0]
        if nfc + len(X) >= b:
            k = b - nfc
            snap = alg if nfc + len(X) == b or b == budgets[-1] else copy.deepcopy(alg)
            snap.tell(F[:k], G[:k])
            out[b] = _answer(problem, *snap.result_set())
            todo.pop(0)
            if snap is alg:
                nfc += k
                continue
        alg.tell(F, G)
        nfc += len(X)
    return out


def run_smpso(problem: Problem, seed: int, budgets: tuple[int, ...] = BUDGETS) -> dict[int, np.ndarray]:
    """jMetalPy's SMPSO (swarm 100, archive 100, PM with probability 1/n and index 20), as published."""
    import logging

    logging.getLogger("jmetal").setLevel(logging.WARNING)
    from jmetal.algorithm.multiobjective.smpso import SMPSO
    from jmetal.core.problem import FloatProblem
    from jmetal.operator.mutation import PolynomialMutation
    from jmetal.util.archive import CrowdingDistanceArchive
    from jmetal.util.comparator import DominanceComparator, DominanceWithConstraintsComparator
    from jmetal.util.evaluator import Evaluator
    from jmetal.util.termination_criterion import StoppingByEvaluations

    class Wrapped(FloatProblem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__()
            self.lower_bound = problem.xl.tolist()
            self.upper_bound = problem.xu.tolist()

        def number_of_objectives(self) -> int:
            return problem.n_obj

        def number_of_constraints(self) -> int:
            return 1 if problem.n_constr else 0

        def name(self) -> str:
            return problem.name

        def evaluate(self, solution: Any) -> Any:  # one at a time: only reached if the batched evaluator is not used
            raise RuntimeError("use the batched evaluator")

    class Batched(Evaluator):  # type: ignore[misc]
        def evaluate(self, solution_list: list[Any], p: Any) -> list[Any]:
            X = np.array([s.variables for s in solution_list], dtype=float)
            F, G = problem.evaluate(X)
            cv = problem.total_violation(F, G)
            for s, f, c in zip(solution_list, F, cv, strict=True):
                s.objectives = [float(v) for v in f]
                if problem.n_constr:
                    s.constraints = [-float(c)]  # jMetal: a negative constraint value is a violation
            return solution_list

    snaps: dict[int, np.ndarray] = {}

    class Snap:
        def update(self, *args: Any, **kwargs: Any) -> None:
            ev = kwargs["EVALUATIONS"]
            if ev in budgets and ev not in snaps:
                sols = kwargs["SOLUTIONS"]
                F = np.array([s.objectives for s in sols], dtype=float).reshape(len(sols), problem.n_obj)
                cv = np.array([-sum(s.constraints) if problem.n_constr else 0.0 for s in sols])
                F = F[cv <= 0]
                snaps[ev] = F[non_dominated_mask(F, np.zeros(len(F)))] if len(F) else F

    rng = np.random.default_rng(np.random.SeedSequence(seed))
    dom = DominanceWithConstraintsComparator() if problem.n_constr else DominanceComparator()
    alg = SMPSO(
        problem=Wrapped(),
        swarm_size=100,
        mutation=PolynomialMutation(probability=1.0 / problem.n_var, distribution_index=20, rng=rng),
        leaders=CrowdingDistanceArchive(100, dominance_comparator=dom),
        dominance_comparator=dom,
        termination_criterion=StoppingByEvaluations(max_evaluations=budgets[-1]),
        swarm_evaluator=Batched(),
        rng=rng,
    )
    alg.observable.register(Snap())
    alg.run()
    return snaps


def hv_of(F: np.ndarray, front: np.ndarray) -> float:
    from pymoo.indicators.hv import HV

    if len(F) == 0:
        return 0.0
    ideal, nadir = front.min(axis=0), front.max(axis=0)
    return float(HV(ref_point=np.full(front.shape[1], 1.1))((F - ideal) / (nadir - ideal)))


_FRONTS: dict[str, np.ndarray] = {}


def true_front(problem: str) -> np.ndarray:
    """The true front of ``problem``, computed once per process (some take seconds)."""
    if problem not in _FRONTS:
        _FRONTS[problem] = PROBLEMS[problem][2]()
    return _FRONTS[problem]


def one_run(problem: str, algorithm: str, seed: int, budgets: tuple[int, ...] = BUDGETS) -> list[dict[str, Any]]:
    name, make, _ = PROBLEMS[problem]
    p = make()
    t0 = time.perf_counter()
    if algorithm == "SMPSO (jMetalPy)":
        answers = run_smpso(p, seed, budgets)
    elif algorithm == TEN_K:
        answers = run_native(p, OBLMOPSO(), seed, budgets=(budgets[0],))
    else:
        answers = run_native(p, NATIVE[algorithm](), seed, budgets)
    elapsed = time.perf_counter() - t0
    front = true_front(problem)
    return [
        dict(problem=name, n_obj=p.n_obj, algorithm=algorithm, seed=seed, budget=b, hv=hv_of(F, front), n=len(F),
             seconds=elapsed)
        for b, F in sorted(answers.items())
    ]


# -- report -------------------------------------------------------------------------------------------------------
def true_front_hv(problem: str) -> float:
    front = true_front(problem)
    return hv_of(front, front)


def report(rows: list[dict[str, Any]], ours: str = "OBLMOPSO") -> str:
    from scipy.stats import mannwhitneyu

    out = []
    head = "| problem | M | budget | algorithm | HV median | IQR | runs < 0.9 x best median | U test vs best peer |"
    out += [head, "|---|---|---|---|---|---|---|---|"]
    verdicts = []
    by: dict[tuple[str, int], dict[str, np.ndarray]] = {}
    for r in rows:
        by.setdefault((r["problem"], r["budget"]), {}).setdefault(r["algorithm"], [])  # type: ignore[arg-type]
        by[(r["problem"], r["budget"])][r["algorithm"]].append(r["hv"])  # type: ignore[union-attr]
    order = {name: i for i, name in enumerate(PROBLEMS)}
    for (pr, b), algs in sorted(by.items(), key=lambda kv: (order.get(kv[0][0], 99), kv[0][1])):
        hv = {a: np.asarray(v, dtype=float) for a, v in algs.items()}
        med = {a: float(np.median(v)) for a, v in hv.items()}
        best_all = max(med.values())
        peers = [a for a in PEERS if a in hv]
        best_peer = max(peers, key=lambda a: med[a]) if peers else None
        m = next(r["n_obj"] for r in rows if r["problem"] == pr)
        for a in [x for x in ALGORITHMS if x in hv]:
            q1, q3 = np.percentile(hv[a], [25, 75])
            below = int(np.sum(hv[a] < 0.9 * best_all))
            test = ""
            if best_peer is not None and a in OURS:
                if np.all(hv[a] == hv[best_peer][0]) and np.all(hv[best_peer] == hv[best_peer][0]):
                    test = f"= {best_peer}"
                else:
                    pv = float(mannwhitneyu(hv[a], hv[best_peer], alternative="two-sided").pvalue)
                    sign = ">" if med[a] > med[best_peer] else ("<" if med[a] < med[best_peer] else "=")
                    test = f"{sign} {best_peer}, p = {pv:.2g}"
            mark = "**" if a == ours else ""
            out.append(
                f"| {pr} | {m} | {b // 1000}k | {mark}{a}{mark} | {med[a]:.4f} | {q3 - q1:.4f} | {below}/{len(hv[a])} "
                f"| {test} |"
            )
        if best_peer is not None and ours in hv:
            pv = float(mannwhitneyu(hv[ours], hv[best_peer], alternative="two-sided").pvalue)
            ratio = med[ours] / med[best_peer] if med[best_peer] > 0 else (1.0 if med[ours] >= 0 else 0.0)
            verdicts.append((pr, b, med[ours], med[best_peer], best_peer, ratio, pv))
    out.append("")
    out.append(f"Summary for {ours} against the best peer (the peer with the highest median in each setting):")
    out.append("")
    out.append("| problem | budget | ours | best peer | ratio | p | at/above | within 0.9x |")
    out.append("|---|---|---|---|---|---|---|---|")
    n_at = n_ok = 0
    for pr, b, mo, mp, bp, ratio, pv in verdicts:
        at = mo >= mp
        ok = mo >= 0.9 * mp
        n_at += at
        n_ok += ok
        out.append(
            f"| {pr} | {b // 1000}k | {mo:.4f} | {mp:.4f} ({bp}) | {ratio:.3f} | {pv:.2g} | {'yes' if at else 'no'} "
            f"| {'yes' if ok else 'NO'} |"
        )
    n = len(verdicts)
    if n:
        out.append("")
        out.append(
            f"At or above the best peer: {n_at}/{n} settings ({100 * n_at / n:.0f} %); within 0.9x: {n_ok}/{n}."
        )
    return "\n".join(out)


#: The held-out split. The general defaults were tuned on these problems (the earlier screening, issue 14's second
#: round, in its third round the eight of ``TUNING_ROUND3`` and in its fourth round the ten of ``TUNING_ROUND4``,
#: which had been unseen until then: the screening looked at them); every other problem of the suite is "unseen":
#: no setting was chosen on it and no screening looked at it.
TUNING_ROUND3 = ("DTLZ4", "WFG8-2", "WFG3-3", "WFG5-3", "WFG7-3", "MW1", "MW4", "MW8")
TUNING_ROUND4 = ("MW3", "MW6", "MW12", "WFG2-3", "WFG8-3", "C3-DTLZ4", "BNH", "SRN", "TNK", "OSY")
#: The fifth round screened its candidates on every problem of the suite (3 seeds, as guards), so the last 11
#: unseen problems joined the tuning split: nothing in the suite is unseen any more.
TUNING_ROUND5 = (
    "DTLZ5", "DTLZ6", "DTLZ7", "WFG2-2", "WFG3-2", "WFG5-2", "WFG6-2", "WFG7-2", "WFG1-3", "WFG6-3", "WFG9-3",
)
TUNING = (
    "ZDT1", "ZDT2", "ZDT3", "ZDT4", "ZDT6", "DTLZ1", "DTLZ2", "DTLZ3", "WFG1-2", "WFG4-2", "WFG4-3", "WFG9-2",
    "C1-DTLZ1", "C1-DTLZ3", "C2-DTLZ2", "MW2", *TUNING_ROUND3, *TUNING_ROUND4, *TUNING_ROUND5,
)


def report_split(rows: list[dict[str, Any]], ours: str = "OBLMOPSO") -> str:
    """:func:`report_wide` for the tuning problems, then for the unseen ones, then the counts over both."""
    tuned = [r for r in rows if r["problem"] in TUNING]
    unseen = [r for r in rows if r["problem"] not in TUNING]
    parts = []
    for title, sub in (("Tuning problems", tuned), ("Unseen problems", unseen), ("All problems", rows)):
        if not sub:
            continue
        table = report_wide(sub, ours)
        parts.append(f"#### {title}\n\n" + (table if title != "All problems" else table.rsplit("\n", 1)[-1]))
    return "\n\n".join(parts)


def report_wide(rows: list[dict[str, Any]], ours: str = "OBLMOPSO", ablation: str = "MOPSO (no OBL)") -> str:
    """The docs table: one row per (problem, budget); each cell "median (IQR) below", where "below" counts the runs
    under 0.9 x the best median of the row; then the Mann-Whitney U test of ``ours`` against the best peer, and of
    ``ours`` against ``ablation`` (the opposition effect)."""
    from scipy.stats import mannwhitneyu

    # Where separate 10k runs exist, they are OBLMOPSO's 10k column; its 10k state inside the 25k runs is kept
    # for the opposition effect only, where the ablation has the same (25k) schedule.
    has_10k = {r["problem"] for r in rows if r["algorithm"] == TEN_K}
    snap = f"{ours} (25k run at 10k)"
    relabel = []
    for r in rows:
        if r["algorithm"] == ours and r["budget"] == BUDGETS[0] and r["problem"] in has_10k:
            r = {**r, "algorithm": snap}
        elif r["algorithm"] == TEN_K:
            r = {**r, "algorithm": ours}
        relabel.append(r)
    rows = relabel
    algs = [a for a in ALGORITHMS if any(r["algorithm"] == a for r in rows)]
    by: dict[tuple[str, int], dict[str, list[float]]] = {}
    per_seed: dict[tuple[str, int, str], dict[int, float]] = {}
    for r in rows:
        by.setdefault((r["problem"], r["budget"]), {}).setdefault(r["algorithm"], []).append(r["hv"])
        per_seed.setdefault((r["problem"], r["budget"], r["algorithm"]), {})[r["seed"]] = r["hv"]
    order = {name: i for i, name in enumerate(PROBLEMS)}
    head = ["problem", "budget", *algs, "best peer", f"{ours} vs best peer", "OBL effect (vs no OBL)"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    n_at = n_ok = n = 0
    misses: list[str] = []
    for (pr, b), d in sorted(by.items(), key=lambda kv: (order.get(kv[0][0], 99), kv[0][1])):
        hv = {a: np.asarray(v) for a, v in d.items()}
        med = {a: float(np.median(v)) for a, v in hv.items()}
        best = max(med.values())
        cells = []
        for a in algs:
            if a not in hv:
                cells.append("")
                continue
            q1, q3 = np.percentile(hv[a], [25, 75])
            below = int(np.sum(hv[a] < 0.9 * best))
            txt = f"{med[a]:.4f} ({q3 - q1:.4f}) {below}/{len(hv[a])}"
            cells.append(f"**{txt}**" if a == ours else txt)
        peers = [a for a in PEERS if a in hv]
        bp = max(peers, key=lambda a: med[a]) if peers else None
        verdict = effect = ""
        if bp is not None and ours in hv:
            n += 1
            at = med[ours] >= med[bp]
            ok = med[ours] >= 0.9 * med[bp]
            n_at += at
            n_ok += ok
            if not ok:
                misses.append(f"{pr} {b // 1000}k ({med[ours] / med[bp] if med[bp] > 0 else 0.0:.3f})")
            pv = _u(hv[ours], hv[bp], mannwhitneyu)
            verdict = f"{'at/above' if at else ('below' if ok else 'BELOW 0.9x')}, p = {pv}"
        mine = snap if snap in hv else ours
        if ablation in hv and mine in hv:
            # On the seeds both were run with (the ablation may have fewer).
            a_s, m_s = per_seed[(pr, b, ablation)], per_seed[(pr, b, mine)]
            common = sorted(set(a_s) & set(m_s))
            x = np.array([m_s[k] for k in common])
            y = np.array([a_s[k] for k in common])
            diff = float(np.median(x)) - float(np.median(y))
            effect = f"{diff:+.4f}, p = {_u(x, y, mannwhitneyu)} ({len(common)} seeds)"
        out.append(f"| {pr} | {b // 1000}k | " + " | ".join(cells) + f" | {bp or ''} | {verdict} | {effect} |")
    if n:
        out.append("")
        out.append(f"{ours} at or above the best peer's median: {n_at}/{n} settings ({100 * n_at / n:.0f} %); "
                   f"at least 0.9x the best peer: {n_ok}/{n}" + (f"; below 0.9x: {', '.join(misses)}." if misses
                                                                  else "."))
    return "\n".join(out)


def _u(a: np.ndarray, b: np.ndarray, test: Any) -> str:
    if np.all(a == a[0]) and np.all(b == a[0]):
        return "1"
    return f"{float(test(a, b, alternative='two-sided').pvalue):.2g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--suite", default="all", help=f"one of {sorted(SUITE)} or comma-separated problem names")
    ap.add_argument("--algorithms", default=",".join(ALGORITHMS), help="comma-separated subset")
    ap.add_argument("--seeds", type=int, default=21)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--budgets", default="10000,25000",
                    help="comma-separated evaluation budgets, measured in one run of the largest (default 10000,25000)")
    ap.add_argument("--out", type=Path, default=Path("bench_moo.jsonl"))
    ap.add_argument("--report", action="store_true", help="only summarise --out")
    ap.add_argument("--more", type=Path, nargs="*", default=[], help="further JSON-lines files to summarise")
    ap.add_argument("--ours", default="OBLMOPSO")
    ap.add_argument("--wide", action="store_true", help="print the compact docs table instead")
    ap.add_argument("--split", action="store_true", help="the docs tables, tuning and unseen problems apart")
    args = ap.parse_args()
    if not args.report:
        from joblib import Parallel, delayed

        names = [s[0] for s in SUITE[args.suite]] if args.suite in SUITE else args.suite.split(",")
        algs = args.algorithms.split(",")
        unknown = [n for n in names if n not in PROBLEMS] + [a for a in algs if a not in ALGORITHMS]
        if unknown:
            raise SystemExit(f"unknown problem/algorithm: {unknown}")
        budgets = tuple(sorted(int(b) for b in args.budgets.split(",")))
        done = set()
        if args.out.exists():
            for line in args.out.read_text().splitlines():
                r = json.loads(line)
                done.add((r["problem"], r["algorithm"], r["seed"], r["budget"]))
        # Problem by problem, so that a run stopped early leaves whole problems (all seeds) behind.
        jobs = [
            (pr, al, s)
            for pr in names
            for s in range(args.first_seed, args.first_seed + args.seeds)
            for al in algs
            if any((pr, al, s, b) not in done for b in budgets)
            and not (al == "NSGA-III" and PROBLEMS[pr][1]().n_obj < 3)
        ]
        t0 = time.perf_counter()
        with args.out.open("a") as fh:
            for rows in Parallel(n_jobs=args.jobs, return_as="generator_unordered")(
                delayed(one_run)(*j, budgets) for j in jobs
            ):
                for r in rows:
                    fh.write(json.dumps(r) + "\n")
                fh.flush()
                os.fsync(fh.fileno())
        print(f"# {len(jobs)} runs in {time.perf_counter() - t0:.0f} s on {args.jobs} jobs")
    rows = load_rows([args.out, *args.more])
    if args.split:
        print(report_split(rows, args.ours))
    else:
        print(report_wide(rows, args.ours) if args.wide else report(rows, args.ours))


def load_rows(paths: list[Path]) -> list[dict[str, Any]]:
    """Rows of the JSON-lines files, the first of each (problem, algorithm, seed, budget) kept: a run repeated
    after an interruption (it is deterministic) must not count twice."""
    seen, out = set(), []
    for path in paths:
        for line in path.read_text().splitlines():
            r = json.loads(line)
            key = (r["problem"], r["algorithm"], r["seed"], r["budget"])
            if key not in seen:
                seen.add(key)
                out.append(r)
    return out


if __name__ == "__main__":
    main()
