"""Multi-objective benchmark: OBLMOPSO vs its ablation (MOPSO, no opposition) vs pymoo NSGA-II.

ZDT1, ZDT2, ZDT3 (30 variables) and DTLZ2 (3 objectives, 12 variables); exactly 10,000 evaluations per run; 30
seeds. Hypervolume is pymoo's ``HV`` at reference point 1.1 per objective, computed on the front normalised by the
ideal and nadir points of pymoo's true Pareto front; IGD is pymoo's ``IGD`` against that front (not normalised).
"Below" counts the runs whose HV is under 0.85 for ZDT1 (the issue's threshold) and under 97 % of the true
front's HV for the other problems (0.85 / 0.8767 = 0.97 for ZDT1).

Run: ``.venv/bin/python benchmarks/bench_moo.py [--seeds 30] [--jobs 2]``. Needs the ``[baselines]`` extra.
Not run in CI.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
from joblib import Parallel, delayed

from rungait.optim import OBLMOPSO, PSO, PymooNSGA2, minimize
from rungait.optim.testproblems import DTLZ2, ZDT1, ZDT2, ZDT3

MAX_NFC = 10_000
PROBLEMS = {"ZDT1": ZDT1, "ZDT2": ZDT2, "ZDT3": ZDT3, "DTLZ2": DTLZ2}
ALGORITHMS = {"OBLMOPSO": OBLMOPSO, "MOPSO (no OBL)": PSO, "pymoo NSGA-II": PymooNSGA2}


def true_front(name: str) -> np.ndarray:
    from pymoo.problems import get_problem
    from pymoo.util.ref_dirs import get_reference_directions

    if name == "DTLZ2":
        return get_problem("dtlz2", n_var=12, n_obj=3).pareto_front(
            get_reference_directions("das-dennis", 3, n_partitions=30)
        )
    if name == "ZDT3":
        return get_problem("zdt3", n_var=30).pareto_front(n_points=400)  # 400 per each of the 5 pieces
    return get_problem(name.lower(), n_var=30).pareto_front(n_pareto_points=2000)


def one_run(problem: str, algorithm: str, seed: int) -> dict[str, Any]:
    from pymoo.indicators.hv import HV
    from pymoo.indicators.igd import IGD

    p = PROBLEMS[problem]()
    t0 = time.perf_counter()
    r = minimize(p, ALGORITHMS[algorithm](), max_nfc=MAX_NFC, seed=seed)
    elapsed = time.perf_counter() - t0
    assert r.nfc == MAX_NFC, r.nfc
    pf = true_front(problem)
    ideal, nadir = pf.min(axis=0), pf.max(axis=0)
    ref = np.full(p.n_obj, 1.1)
    hv = float(HV(ref_point=ref)((r.F - ideal) / (nadir - ideal))) if len(r.F) else 0.0
    igd = float(IGD(pf)(r.F)) if len(r.F) else float("inf")
    return dict(problem=problem, algorithm=algorithm, seed=seed, hv=hv, igd=igd, n=len(r.F), seconds=elapsed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    from pymoo.indicators.hv import HV

    jobs = [(pr, al, s) for pr in PROBLEMS for al in ALGORITHMS for s in range(args.seeds)]
    t0 = time.perf_counter()
    rows = Parallel(n_jobs=args.jobs)(delayed(one_run)(*j) for j in jobs)
    wall = time.perf_counter() - t0
    print(f"# bench_moo: {MAX_NFC} evaluations, {args.seeds} seeds, wall {wall:.0f} s on {args.jobs} jobs\n")
    print("| problem | algorithm | HV median | HV IQR | below thr. | thr. | IGD median | front size | s/run |")
    print("|---|---|---|---|---|---|---|---|---|")
    for pr in PROBLEMS:
        pf = true_front(pr)
        ideal, nadir = pf.min(axis=0), pf.max(axis=0)
        hv_true = float(HV(ref_point=np.full(pf.shape[1], 1.1))((pf - ideal) / (nadir - ideal)))
        thr = 0.85 if pr == "ZDT1" else round(0.97 * hv_true, 4)
        for al in ALGORITHMS:
            sel = [r for r in rows if r["problem"] == pr and r["algorithm"] == al]
            hv = np.array([r["hv"] for r in sel])
            igd = np.array([r["igd"] for r in sel])
            q1, q3 = np.percentile(hv, [25, 75])
            print(
                f"| {pr} | {al} | {np.median(hv):.4f} | {q3 - q1:.4f} | {int(np.sum(hv < thr))}/{len(hv)} | {thr} "
                f"| {np.median(igd):.4f} | {np.median([r['n'] for r in sel]):.0f} "
                f"| {np.mean([r['seconds'] for r in sel]):.2f} |"
            )
        print(f"| {pr} | true front (HV) | {hv_true:.4f} | | | | | | |")


if __name__ == "__main__":
    main()
