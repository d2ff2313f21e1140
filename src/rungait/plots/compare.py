"""Fig. 10 of the paper as it is meant: the yaw moment of a gait without and with optimisation, against the
friction-moment limit."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..objectives import GaitEvaluation
from ._mpl import pyplot

__all__ = ["plot_yaw_with_without"]


def plot_yaw_with_without(without: GaitEvaluation, with_: GaitEvaluation, path: Path,
                          exceed_without: list[float] | None = None,
                          title: str = "Fig. 10: yaw moment with and without optimisation") -> Path:
    """Yaw moment about the ZMP of ``without`` (grey dotted) and ``with_`` (blue) with each gait's friction
    bounds (dashed); the instants where ``without`` exceeds its bound are marked."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 3.8))
    for ev, col, ls, name in ((without, "0.45", ":", "without optimisation"), (with_, "tab:blue", "-", "optimised")):
        t = ev.trajectory.t
        fr = ev.dynamics.friction
        ax.plot(t, ev.yaw_moment[0], color=col, ls=ls, lw=1.4, label=f"M_z, {name}")
        ax.plot(t, fr.upper[0], color=col, ls="--", lw=0.8, label=f"friction limit, {name}")
        ax.plot(t, fr.lower[0], color=col, ls="--", lw=0.8)
    if exceed_without:
        t = without.trajectory.t
        k = np.searchsorted(t, exceed_without).clip(0, len(t) - 1)
        ax.plot(t[k], without.yaw_moment[0][k], "x", color="tab:red", label="exceeds (without)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("yaw moment [N·m]")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
