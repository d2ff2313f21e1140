"""Single-objective benchmark: OBL-PSO vs PSO (its ablation) vs rungait's GA vs pymoo's GA.

Sphere, Ackley and Rastrigin in D = 10, 30 seeds, MAX_NFC = 30,000, two VTRs per function (loose and tight).
Each run stops at the tight VTR; a wrapper records the exact index of the first evaluation at or below each VTR.

Columns, per function, VTR and algorithm:

- success: runs that reached the VTR within MAX_NFC;
- stuck: failed runs whose best value improved by less than 1 % over the second half of the budget
  (evaluations 15,001-30,000); the other failures were still making progress;
- NFC mean / median: evaluations to the VTR over the successful runs;
- AAR (mean of ratios): mean over seeds where both this algorithm and the GA succeeded of NFC_GA / NFC_alg;
- AAR (ratio of means): mean NFC_GA over the GA's successful runs / mean NFC_alg over this algorithm's successful
  runs. Both are > 1 when the algorithm is faster than rungait's GA; "-" when no run qualifies.

Run: ``.venv/bin/python benchmarks/bench_soo.py [--seeds 30] [--jobs 2]``. Needs the ``[baselines]`` extra for
pymoo's GA. Not run in CI.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
from joblib import Parallel, delayed

from rungait.optim import GA, OBLMOPSO, PSO, Problem, PymooGA, minimize
from rungait.optim.testproblems import Ackley, Rastrigin, Sphere

MAX_NFC = 30_000
HALF = MAX_NFC // 2
D = 10
# (loose, tight) VTRs
PROBLEMS: dict[str, tuple[type[Problem], float, float]] = {
    "sphere": (Sphere, 1e-2, 1e-8),
    "ackley": (Ackley, 1e-1, 1e-4),
    "rastrigin": (Rastrigin, 10.0, 1.0),
}
ALGORITHMS = {"OBL-PSO": OBLMOPSO, "PSO": PSO, "GA": GA, "pymoo GA": PymooGA}


class FirstHits(Problem):
    """Wrap a problem; record the 1-based index of the first evaluation <= each threshold, and the best so far
    after HALF evaluations."""

    def __init__(self, inner: Problem, thresholds: tuple[float, ...]) -> None:
        super().__init__(inner.xl, inner.xu, n_obj=1, name=inner.name)
        self.inner = inner
        self.thresholds = thresholds
        self.first: list[int | None] = [None] * len(thresholds)
        self.n = 0
        self.best = np.inf
        self.best_at_half: float | None = None

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, G = self.inner.evaluate(X)
        f = F[:, 0]
        for k, t in enumerate(self.thresholds):
            if self.first[k] is None:
                hits = np.flatnonzero(f <= t)
                if hits.size:
                    self.first[k] = self.n + int(hits[0]) + 1
        if self.best_at_half is None and self.n + len(f) >= HALF:
            self.best_at_half = float(min(self.best, f[: HALF - self.n].min()))
        self.best = float(min(self.best, f.min()))
        self.n += len(f)
        return F, G


def one_run(problem: str, algorithm: str, seed: int) -> dict[str, Any]:
    cls, loose, tight = PROBLEMS[problem]
    p = FirstHits(cls(D), (loose, tight))
    t0 = time.perf_counter()
    r = minimize(p, ALGORITHMS[algorithm](), max_nfc=MAX_NFC, seed=seed, vtr=tight)
    assert r.nfc_to_vtr == p.first[1], (r.nfc_to_vtr, p.first)
    stalled = p.best_at_half is not None and p.best >= 0.99 * p.best_at_half
    return dict(
        problem=problem,
        algorithm=algorithm,
        seed=seed,
        nfc={"loose": p.first[0], "tight": p.first[1]},
        stalled=stalled,
        best=p.best,
        seconds=time.perf_counter() - t0,
    )


def _fmt(x: float | None, digits: int = 0) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    jobs = [(pr, al, s) for pr in PROBLEMS for al in ALGORITHMS for s in range(args.seeds)]
    t0 = time.perf_counter()
    rows = Parallel(n_jobs=args.jobs)(delayed(one_run)(*j) for j in jobs)
    wall = time.perf_counter() - t0
    print(f"# bench_soo: D = {D}, MAX_NFC = {MAX_NFC}, {args.seeds} seeds, wall {wall:.0f} s on {args.jobs} jobs\n")
    print(
        "| function | VTR | algorithm | success | stuck | NFC mean | NFC median | AAR mean of ratios (pairs) "
        "| AAR ratio of means | median best | s/run |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for pr, (_, loose, tight) in PROBLEMS.items():
        for level, vtr in (("loose", loose), ("tight", tight)):
            by_alg = {al: [r for r in rows if r["problem"] == pr and r["algorithm"] == al] for al in ALGORITHMS}
            ga = {r["seed"]: r["nfc"][level] for r in by_alg["GA"]}
            ga_ok = [v for v in ga.values() if v is not None]
            for al, sel in by_alg.items():
                nfc = [r["nfc"][level] for r in sel]
                ok = [v for v in nfc if v is not None]
                stuck = sum(1 for r in sel if r["nfc"][level] is None and r["stalled"])
                pairs = [ga[r["seed"]] / r["nfc"][level] for r in sel if r["nfc"][level] and ga[r["seed"]]]
                aar_pairs = float(np.mean(pairs)) if pairs else None
                aar_means = float(np.mean(ga_ok) / np.mean(ok)) if ok and ga_ok else None
                print(
                    f"| {pr} | {vtr:g} ({level}) | {al} | {len(ok)}/{len(sel)} | {stuck} "
                    f"| {_fmt(np.mean(ok) if ok else None)} | {_fmt(np.median(ok) if ok else None)} "
                    f"| {_fmt(aar_pairs, 2)} ({len(pairs)}) | {_fmt(aar_means, 2)} "
                    f"| {np.median([r['best'] for r in sel]):.2e} | {np.mean([r['seconds'] for r in sel]):.2f} |"
                )


if __name__ == "__main__":
    main()
