"""Campaign figures from plain arrays: convergence curves, final-fitness box plots and the Pareto front.

These functions know nothing about the optimisers or the campaign; callers pass NumPy arrays. Fitness is
minimised throughout. Files are written through :func:`rungait.io.atomic_write`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write
from ..objectives import OBJECTIVES
from ._mpl import legend_outside, pyplot

__all__ = ["convergence_band", "plot_convergence", "plot_final_boxplots", "plot_pareto_front", "step_on_grid"]

_DEFAULT_NAMES = tuple(o.axis_label for o in OBJECTIVES)


def _save(fig: Any, path: str | Path) -> Path:
    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or "png"
    return atomic_write(p, lambda fh: fig.savefig(fh, format=fmt, bbox_inches="tight"))


def _plain_log_ticks(ax: Any) -> None:
    """Label a logarithmic y axis with plain numbers (0.01, 0.1, 1, not 10⁻² or 8.1×10⁻¹); no minor labels."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:.3g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def _colours(n: int) -> list[Any]:
    plt = pyplot()
    cmap = plt.get_cmap("tab10")
    return [cmap(i % 10) for i in range(n)]


def step_on_grid(nfc: np.ndarray, best: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Best-so-far fitness of one run sampled on an NFC ``grid`` as a right-continuous step function.

    ``best`` is made monotone with a running minimum (so raw per-batch fitness is accepted too). Before the first
    recorded evaluation the value is NaN; after the last one it stays at the final value, because a run that stopped
    (VTR reached, or budget spent) keeps its best-so-far.

    Args:
        nfc: (m,) non-decreasing evaluation counts [-].
        best: (m,) fitness after ``nfc[i]`` evaluations [-].
        grid: (g,) evaluation counts to sample at [-].
    """
    x = np.asarray(nfc, dtype=float).ravel()
    y = np.asarray(best, dtype=float).ravel()
    if x.shape != y.shape or x.size == 0:
        raise ValueError(f"a history needs equal, non-empty nfc and fitness arrays, got {x.shape} and {y.shape}")
    if np.any(np.diff(x) < 0):
        raise ValueError("nfc must be non-decreasing")
    y = np.fmin.accumulate(y)  # fmin: a NaN (failed evaluation) never hides an earlier best
    pos = np.searchsorted(x, np.asarray(grid, dtype=float), side="right") - 1
    out = np.where(pos >= 0, y[np.clip(pos, 0, None)], np.nan)
    return np.asarray(out, dtype=float)


def convergence_band(
    runs: Sequence[tuple[np.ndarray, np.ndarray]], grid: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median, 25th and 75th percentile of the best-so-far over ``runs`` at each ``grid`` point.

    A grid point where any run has not started yet is NaN in all three, so the band never mixes a partial set of runs.

    Returns:
        ``(median, q25, q75)``, each (g,).
    """
    curves = np.stack([step_on_grid(n, f, grid) for n, f in runs])  # (runs, g)
    started = ~np.isnan(curves).any(axis=0)
    q = np.full((3, curves.shape[1]), np.nan)
    if started.any():
        q[:, started] = np.percentile(curves[:, started], [50, 25, 75], axis=0)
    return q[0], q[1], q[2]


def plot_convergence(
    histories: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]],
    path: str | Path,
    vtr: float | None = None,
    *,
    n_grid: int = 400,
    title: str = "Convergence: median and IQR of the best-so-far fitness over runs",
) -> Path:
    """Convergence curves, one colour per algorithm: median line and interquartile band over its runs.

    Each run's ``(nfc, best_so_far)`` history is sampled on a common NFC grid (``n_grid`` points from 0 to the
    largest NFC seen, plus every run's first NFC) with :func:`step_on_grid`. The y axis is logarithmic when every
    plotted value (and the VTR) is positive and they span at least a decade; its ticks are plain numbers.

    Args:
        histories: algorithm name -> list of runs; a run is ``(nfc, fitness)`` arrays (m,) [-].
        path: output image (format from the suffix; PNG by default).
        vtr: value to reach, drawn as a horizontal dashed line [-].
        n_grid: grid size.
        title: axes title.
    """
    runs_by_alg = {name: list(runs) for name, runs in histories.items() if len(runs) > 0}
    if not runs_by_alg:
        raise ValueError("plot_convergence needs at least one algorithm with at least one run")
    nfc_max = max(float(np.max(n)) for runs in runs_by_alg.values() for n, _ in runs)
    firsts = [float(np.asarray(n, dtype=float).ravel()[0]) for runs in runs_by_alg.values() for n, _ in runs]
    # Each run's first NFC is on the grid so every band starts exactly where its last run starts.
    grid = np.unique(np.concatenate([np.linspace(0.0, nfc_max, max(2, n_grid)), firsts]))

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    try:
        positive = vtr is None or vtr > 0
        span = [np.inf, -np.inf] if vtr is None else [float(vtr), float(vtr)]
        for (name, runs), col in zip(runs_by_alg.items(), _colours(len(runs_by_alg)), strict=True):
            med, q25, q75 = convergence_band(runs, grid)
            ok = np.isfinite(med)
            if not ok.any():
                continue
            positive = positive and bool(np.all(q25[ok] > 0))
            span = [min(span[0], float(np.min(q25[ok]))), max(span[1], float(np.max(q75[ok])))]
            ax.fill_between(grid[ok], q25[ok], q75[ok], color=col, alpha=0.22, lw=0, step="post")
            ax.plot(grid[ok], med[ok], color=col, lw=1.6, drawstyle="steps-post", label=f"{name} (n={len(runs)})")
        if vtr is not None:
            ax.axhline(vtr, color="k", ls="--", lw=1.0, label=f"VTR = {vtr:.4g}")
        if positive and span[1] > 10.0 * span[0]:  # a log axis only where the values span a decade or more
            ax.set_yscale("log")
            _plain_log_ticks(ax)
        ax.set_xlim(0.0, nfc_max)
        ax.set_xlabel("function evaluations NFC [-]")
        ax.set_ylabel("best-so-far fitness [-]")
        ax.set_title(title)
        legend_outside(ax, fontsize=8)
        fig.tight_layout()
        return _save(fig, path)
    finally:
        plt.close(fig)


def plot_final_boxplots(
    finals: Mapping[str, np.ndarray],
    path: str | Path,
    *,
    vtr: float | None = None,
    ylabel: str = "final fitness [-]",
    title: str = "Final fitness over runs",
) -> Path:
    """Box plot of the final fitness per algorithm, with every run drawn as a jittered dot.

    Whiskers are 1.5 IQR (matplotlib's default); the dots make outliers and run counts visible. Non-finite values are
    dropped and counted in the tick label. The y axis is logarithmic when all values are positive and span more
    than two decades.

    Args:
        finals: algorithm name -> (runs,) final fitness [-].
        path: output image.
        vtr: value to reach, drawn as a horizontal dashed line [-].
        ylabel: y-axis label.
        title: axes title.
    """
    if not finals:
        raise ValueError("plot_final_boxplots needs at least one algorithm")
    names = list(finals)
    data, labels = [], []
    for name in names:
        v = np.asarray(finals[name], dtype=float).ravel()
        good = v[np.isfinite(v)]
        dropped = v.size - good.size
        data.append(good)
        labels.append(f"{name}\n(n={good.size}" + (f", {dropped} non-finite)" if dropped else ")"))
    pooled = np.concatenate([d for d in data if d.size] or [np.zeros(0)])

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(max(4.5, 1.3 * len(names) + 2.0), 4.5))
    try:
        cols = _colours(len(names))
        bp = ax.boxplot(data, tick_labels=labels, widths=0.55, showfliers=False, patch_artist=True,
                        medianprops={"color": "k", "lw": 1.5})
        for patch, col in zip(bp["boxes"], cols, strict=True):
            patch.set_facecolor(col)
            patch.set_alpha(0.35)
        rng = np.random.default_rng(0)  # fixed jitter: the same data always gives the same picture
        for i, (d, col) in enumerate(zip(data, cols, strict=True), start=1):
            ax.scatter(i + rng.uniform(-0.17, 0.17, d.size), d, s=10, color=col, edgecolor="k", lw=0.3, zorder=3)
        if vtr is not None:
            ax.axhline(vtr, color="k", ls="--", lw=1.0, label=f"VTR = {vtr:.4g}")
            legend_outside(ax, fontsize=8)
        if pooled.size and np.all(pooled > 0) and pooled.max() > 100 * pooled.min() and (vtr is None or vtr > 0):
            ax.set_yscale("log")
            _plain_log_ticks(ax)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        fig.tight_layout()
        return _save(fig, path)
    finally:
        plt.close(fig)


def plot_pareto_front(
    F: np.ndarray,
    path: str | Path,
    names: Sequence[str] = _DEFAULT_NAMES,
    highlight: int | None = None,
    *,
    title: str = "Pareto front: pairwise projections",
) -> Path:
    """One panel per objective pair of an (approximate) Pareto front of m ≥ 2 minimised objectives (three
    panels in a row for the gait's three, up to three panels a row for more).

    With three or more objectives the points of each panel are coloured by the first objective not on its axes
    (colour bar under the panel), so with three every panel carries all three values. ``highlight`` marks the
    chosen compromise with a red star in every panel.

    Args:
        F: (n, m) objective values, in the units given by ``names``.
        path: output image.
        names: m axis labels, with units in brackets (default: the gait's objectives).
        highlight: row of ``F`` to mark, or None.
        title: figure title.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] < 2 or F.shape[0] < 1:
        raise ValueError(f"F must have shape (n, m) with n >= 1 and m >= 2 objectives, got {F.shape}")
    m = F.shape[1]
    if len(names) != m:
        raise ValueError(f"names needs {m} labels (one per column of F), got {len(names)}")
    if highlight is not None and not -F.shape[0] <= highlight < F.shape[0]:
        raise IndexError(f"highlight {highlight} out of range for {F.shape[0]} points")
    finite = np.all(np.isfinite(F), axis=1)
    pairs = list(itertools.combinations(range(m), 2))
    cols = min(3, len(pairs))
    rows = -(-len(pairs) // cols)

    plt = pyplot()
    from matplotlib.ticker import MaxNLocator

    fig, grid = plt.subplots(rows, cols, figsize=(4.0 * cols, 4.3 * rows), squeeze=False)
    axes = grid.ravel()
    try:
        for ax in axes[len(pairs):]:
            ax.set_axis_off()
        for ax, (i, j) in zip(axes, pairs, strict=False):
            k = next((c for c in range(m) if c not in (i, j)), None)
            if k is None:  # two objectives: nothing left to colour by
                ax.scatter(F[finite, i], F[finite, j], color="tab:blue", s=22, edgecolor="k", lw=0.3)
            else:
                sc = ax.scatter(F[finite, i], F[finite, j], c=F[finite, k], cmap="viridis", s=22, edgecolor="k",
                                lw=0.3)
            if highlight is not None:
                h = F[highlight]
                ax.scatter([h[i]], [h[j]], marker="*", s=220, color="tab:red", edgecolor="k", lw=0.8, zorder=5,
                           label="chosen compromise")
            ax.set_xlabel(names[i])
            ax.set_ylabel(names[j])
            ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4))
            # Few ticks: small objective values (e.g. 0.0125 m) otherwise collide along a 4 in wide axis.
            ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
            ax.yaxis.set_major_locator(MaxNLocator(nbins=6))
            if k is not None:
                cb = fig.colorbar(sc, ax=ax, orientation="horizontal", pad=0.2, fraction=0.06, aspect=30)
                cb.locator = MaxNLocator(nbins=5)
                cb.update_ticks()
                cb.set_label(names[k], fontsize=8)
        if highlight is not None:
            axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), borderaxespad=0.0, fontsize=8, frameon=False)
        fig.suptitle(f"{title} (n={int(finite.sum())})")
        fig.tight_layout()
        return _save(fig, path)
    finally:
        plt.close(fig)
