"""Table 2 statistics from per-run outcomes: stuck count, NFC to VTR, AAR with bootstrap CIs, MWU and A12.

Which runs enter what (also in ``docs/experiments.md``), for a row algorithm A, the baseline B (the GA) and the
reference R (OBL-PSO); trial ``i`` of every algorithm shares one seed, so runs pair by trial index:

- **stuck**: runs whose ``nfc_to_vtr`` is ``None``, i.e. the VTR was not reached within MAX_NFC (including runs
  whose algorithm stopped early, e.g. CMA-ES without restarts); **success rate** = 1 - stuck / runs.
- **mean / median NFC to VTR**: over A's successful runs only (``None`` when there are none).
- **ERT** (expected running time): (sum of NFC to VTR of successes + sum of NFC spent by stuck runs) / successes;
  it charges stuck runs their evaluations instead of dropping them.
- **AAR, mean of ratios** (the paper's eq. 13): ``mean_i NFC_B^i / NFC_A^i`` over the trials ``i`` where *both* B
  and A reached the VTR; a trial where either got stuck has no ratio and is left out (``aar_pairs`` counts the
  rest).
- **AAR, ratio of means**: ``mean NFC_B / mean NFC_A``, each mean over that algorithm's own successful runs (the
  ratio of the two "average NFC" columns, which is what the paper's 13.16 / 6.8 = 1.93 is).
- **AAR lower bound (censored)**: ``mean_i NFC_B^i / NFC_A^i`` over the trials where A succeeded, a stuck B run
  counting with the evaluations it spent (less than its unobserved NFC to VTR); defined even when B never succeeds.
- **Bootstrap 95 % CIs** for the first two AARs: trial indices are resampled with replacement (the same resamples
  for every row, from the root seed), both statistics recomputed per resample, percentile interval; resamples where
  the statistic is undefined (no successful pair) are dropped and counted.
- **final fitness**: each run's best feasible fitness (``inf`` if it never found a feasible point); median, 25th and
  75th percentile over all runs.
- **Mann-Whitney U** (two-sided, scipy) and **Vargha-Delaney A12** of A against R, on NFC to VTR (stuck runs rank
  last, as ``inf``) and on final fitness, unpaired over all runs. ``A12 = P(a > r) + P(a = r) / 2``: for these
  minimised quantities A12 < 0.5 means A tends to be better (fewer evaluations, lower fitness) than R.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BOOTSTRAP_KEY",
    "AlgorithmStats",
    "Interval",
    "RunOutcome",
    "a12",
    "aar_lower_bound",
    "aar_mean_of_ratios",
    "aar_ratio_of_means",
    "bootstrap_aar",
    "convergence_matrix",
    "mann_whitney_p",
    "quantile",
    "summarize",
]

FloatArray = NDArray[np.float64]
# Spawn key of the bootstrap generator: SeedSequence(root_seed, spawn_key=(BOOTSTRAP_KEY,)).
BOOTSTRAP_KEY = 2**31 - 2


@dataclass(frozen=True)
class RunOutcome:
    """What the statistics need of one run.

    Attributes:
        algorithm: variant name; trial: trial index.
        nfc: evaluations spent; nfc_to_vtr: 1-based index of the evaluation that reached the VTR, or ``None``.
        best_fitness: best feasible scalar fitness of the run, ``inf`` if none was feasible.
    """

    algorithm: str
    trial: int
    nfc: int
    nfc_to_vtr: int | None
    best_fitness: float

    @property
    def stuck(self) -> bool:
        return self.nfc_to_vtr is None


@dataclass(frozen=True)
class Interval:
    """A point estimate with a bootstrap percentile interval.

    Attributes:
        estimate: the statistic on the data (``None`` if undefined).
        lo, hi: the 2.5th and 97.5th percentiles of its bootstrap distribution (``None`` if undefined).
        n: runs or pairs the estimate rests on.
        n_boot_valid: bootstrap resamples where the statistic was defined.
    """

    estimate: float | None
    lo: float | None
    hi: float | None
    n: int
    n_boot_valid: int


@dataclass(frozen=True)
class AlgorithmStats:
    """One row of Table 2 (NFC in function evaluations, fitness dimensionless). ``None`` means undefined."""

    algorithm: str
    runs: int
    stuck: int
    success_rate: float
    nfc_mean: float | None
    nfc_median: float | None
    ert: float | None
    aar_mean_of_ratios: Interval | None
    aar_ratio_of_means: Interval | None
    aar_lower_bound: float | None
    aar_lower_bound_n: int
    fitness_median: float | None
    fitness_q25: float | None
    fitness_q75: float | None
    mwu_p_nfc: float | None
    a12_nfc: float | None
    mwu_p_fitness: float | None
    a12_fitness: float | None


def quantile(x: ArrayLike, q: float) -> float | None:
    """Linear-interpolation quantile that accepts ``+inf`` (inf - inf never turns into NaN); None if empty."""
    a = np.sort(np.asarray(x, dtype=float))
    if a.size == 0:
        return None
    pos = q * (a.size - 1)
    lo, hi = int(math.floor(pos)), int(math.ceil(pos))
    frac = pos - lo
    if frac == 0 or a[lo] == a[hi]:
        return float(a[lo])
    if not np.isfinite(a[hi]):
        return float("inf")
    return float(a[lo] + frac * (a[hi] - a[lo]))


def a12(x: ArrayLike, y: ArrayLike) -> float | None:
    """Vargha-Delaney ``A12 = P(X > Y) + 0.5 P(X = Y)`` over all pairs (``inf`` allowed); None if a side is empty."""
    xa = np.asarray(x, dtype=float)[:, None]
    ya = np.asarray(y, dtype=float)[None, :]
    if xa.size == 0 or ya.size == 0:
        return None
    return float(np.mean((xa > ya) + 0.5 * (xa == ya)))


def mann_whitney_p(x: ArrayLike, y: ArrayLike) -> float | None:
    """Two-sided Mann-Whitney U p-value (scipy); ``inf`` ranks last; 1.0 when every value is the same."""
    from scipy.stats import mannwhitneyu, rankdata

    xa = np.asarray(x, dtype=float)
    ya = np.asarray(y, dtype=float)
    if xa.size == 0 or ya.size == 0:
        return None
    both = np.concatenate([xa, ya])
    if np.all(both == both[0]):
        return 1.0
    # U depends on ranks only; ranking first lets inf (never reached / never feasible) take part as "worst".
    r = rankdata(both)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        p = float(mannwhitneyu(r[: xa.size], r[xa.size :], alternative="two-sided").pvalue)
    return p if np.isfinite(p) else None


def aar_mean_of_ratios(base: ArrayLike, alg: ArrayLike) -> float | None:
    """``mean(base_i / alg_i)`` over pairs where both are finite (NaN marks a stuck run); None if no pair."""
    b, a = np.asarray(base, dtype=float), np.asarray(alg, dtype=float)
    ok = np.isfinite(b) & np.isfinite(a)
    return float(np.mean(b[ok] / a[ok])) if ok.any() else None


def aar_ratio_of_means(base: ArrayLike, alg: ArrayLike) -> float | None:
    """``mean(base) / mean(alg)``, each over its own finite entries; None if either has none."""
    b, a = np.asarray(base, dtype=float), np.asarray(alg, dtype=float)
    if not np.isfinite(b).any() or not np.isfinite(a).any():
        return None
    return float(np.mean(b[np.isfinite(b)]) / np.mean(a[np.isfinite(a)]))


def aar_lower_bound(base: ArrayLike, base_spent: ArrayLike, alg: ArrayLike) -> tuple[float | None, int]:
    """Censored AAR: ``mean_i NFC_B^i / NFC_A^i`` over the trials where A succeeded, a stuck baseline run counting
    with the evaluations it spent (a lower bound of its unobserved NFC to VTR); so a lower bound of the AAR over
    those trials. Defined even when the baseline never succeeds. Returns (value or None, trials used)."""
    b, s, a = (np.asarray(v, dtype=float) for v in (base, base_spent, alg))
    ok = np.isfinite(a)
    if not ok.any():
        return None, 0
    num = np.where(np.isfinite(b), b, s)
    return float(np.mean(num[ok] / a[ok])), int(ok.sum())


def bootstrap_aar(base: ArrayLike, alg: ArrayLike, n_boot: int, seed: int) -> tuple[Interval, Interval]:
    """Both AAR definitions with percentile 95 % CIs over ``n_boot`` resamples of the (paired) trial indices."""
    b, a = np.asarray(base, dtype=float), np.asarray(alg, dtype=float)
    n = b.size
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(BOOTSTRAP_KEY,)))
    idx = rng.integers(0, n, size=(n_boot, n)) if n else np.zeros((n_boot, 0), dtype=np.intp)
    B, A = b[idx], a[idx]
    ok = np.isfinite(B) & np.isfinite(A)
    with np.errstate(invalid="ignore", divide="ignore"):
        npair = ok.sum(axis=1)
        mr = np.where(npair > 0, np.where(ok, B / np.where(ok, A, 1.0), 0.0).sum(axis=1) / np.maximum(npair, 1),
                      np.nan)
        fb, fa = np.isfinite(B), np.isfinite(A)
        mb = np.where(fb, B, 0.0).sum(axis=1) / fb.sum(axis=1)
        ma = np.where(fa, A, 0.0).sum(axis=1) / fa.sum(axis=1)
        rm = mb / ma

    def interval(est: float | None, boot: FloatArray, n_used: int) -> Interval:
        v = boot[np.isfinite(boot)]
        if est is None or v.size == 0:
            return Interval(est, None, None, n_used, int(v.size))
        lo, hi = np.percentile(v, [2.5, 97.5])
        return Interval(est, float(lo), float(hi), n_used, int(v.size))

    pairs = int((np.isfinite(b) & np.isfinite(a)).sum())
    return interval(aar_mean_of_ratios(b, a), mr, pairs), interval(aar_ratio_of_means(b, a), rm, n)


def _nfc_vector(runs: dict[int, RunOutcome], trials: Sequence[int]) -> FloatArray:
    vals = [runs[i].nfc_to_vtr for i in trials]
    return np.array([np.nan if v is None else float(v) for v in vals], dtype=float)


def summarize(
    outcomes: Iterable[RunOutcome],
    algorithms: Sequence[str],
    *,
    trials: int | None = None,
    baseline: str | None = "ga",
    reference: str | None = "oblpso",
    n_boot: int = 2000,
    seed: int = 0,
) -> list[AlgorithmStats]:
    """One :class:`AlgorithmStats` per algorithm, in the given order (see the module docstring for definitions).

    Args:
        outcomes: the runs (others than ``algorithms`` and trials ``>= trials`` are ignored; duplicates keep the
            first).
        algorithms: the rows.
        trials: use trials ``0 .. trials-1`` only (``None``: all).
        baseline: the AAR numerator algorithm (``None`` or absent: no AAR columns).
        reference: the MWU/A12 comparison algorithm (``None`` or absent: no test columns).
        n_boot: bootstrap resamples; seed: root seed of the bootstrap generator.
    """
    by: dict[str, dict[int, RunOutcome]] = {}
    for o in outcomes:
        if trials is not None and o.trial >= trials:
            continue
        by.setdefault(o.algorithm, {}).setdefault(o.trial, o)
    rows = []
    for name in algorithms:
        runs = by.get(name, {})
        vals = [runs[i] for i in sorted(runs)]
        n = len(vals)
        succ = np.array([o.nfc_to_vtr for o in vals if o.nfc_to_vtr is not None], dtype=float)
        stuck = n - succ.size
        spent = succ.sum() + sum(o.nfc for o in vals if o.nfc_to_vtr is None)
        fit = np.array([o.best_fitness for o in vals], dtype=float)
        aar_m = aar_r = aar_lb = None
        aar_lb_n = 0
        if baseline is not None and baseline in by and n:
            common = sorted(set(runs) & set(by[baseline]))
            if common:
                base_v, alg_v = _nfc_vector(by[baseline], common), _nfc_vector(runs, common)
                aar_m, aar_r = bootstrap_aar(base_v, alg_v, n_boot, seed)
                base_spent = np.array([float(by[baseline][i].nfc) for i in common])
                aar_lb, aar_lb_n = aar_lower_bound(base_v, base_spent, alg_v)
        p_n = a_n = p_f = a_f = None
        if reference is not None and reference in by and name != reference and n:
            ref = [by[reference][i] for i in sorted(by[reference])]
            x_n = [np.inf if o.nfc_to_vtr is None else o.nfc_to_vtr for o in vals]
            y_n = [np.inf if o.nfc_to_vtr is None else o.nfc_to_vtr for o in ref]
            p_n, a_n = mann_whitney_p(x_n, y_n), a12(x_n, y_n)
            y_f = [o.best_fitness for o in ref]
            p_f, a_f = mann_whitney_p(fit, y_f), a12(fit, y_f)
        rows.append(
            AlgorithmStats(
                algorithm=name,
                runs=n,
                stuck=int(stuck),
                success_rate=float(succ.size / n) if n else 0.0,
                nfc_mean=float(succ.mean()) if succ.size else None,
                nfc_median=quantile(succ, 0.5),
                ert=float(spent / succ.size) if succ.size else None,
                aar_mean_of_ratios=aar_m,
                aar_ratio_of_means=aar_r,
                aar_lower_bound=aar_lb,
                aar_lower_bound_n=aar_lb_n,
                fitness_median=quantile(fit, 0.5),
                fitness_q25=quantile(fit, 0.25),
                fitness_q75=quantile(fit, 0.75),
                mwu_p_nfc=p_n,
                a12_nfc=a_n,
                mwu_p_fitness=p_f,
                a12_fitness=a_f,
            )
        )
    return rows


def convergence_matrix(records: Iterable[Mapping[str, Any]], grid: ArrayLike) -> FloatArray:
    """Best-so-far fitness of each run at each NFC of ``grid``: an array ``(n_runs, len(grid))``.

    Built from the ``history_nfc`` / ``history_best`` step curves of ``runs.jsonl`` records (one row per record, in
    the given order). Before a run's first feasible point the value is ``inf``; after the run stopped (VTR reached,
    or budget spent) it keeps its last value, so a run that stopped at the VTR stays at or below it.
    """
    g = np.asarray(grid, dtype=float).reshape(-1)
    rows = []
    for r in records:
        nfc = np.asarray(r.get("history_nfc") or [], dtype=float)
        best = np.array([np.inf if v is None else float(v) for v in (r.get("history_best") or [])], dtype=float)
        k = np.searchsorted(nfc, g, side="right") - 1
        rows.append(np.where(k >= 0, best[np.clip(k, 0, None)] if best.size else np.inf, np.inf))
    return np.array(rows, dtype=float).reshape(len(rows), g.size)
