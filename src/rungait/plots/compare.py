"""Fig. 10 of the paper as it is meant: the yaw moment of a gait without and with optimisation, against the
friction-moment limit."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..objectives import GaitEvaluation
from ._mpl import legend_outside, pyplot, save

__all__ = ["plot_yaw_with_without"]


def plot_yaw_with_without(without: GaitEvaluation, with_: GaitEvaluation, path: Path,
                          exceed_without: list[float] | None = None,
                          title: str = "Fig. 10: yaw moment with and without optimisation") -> Path:
    """Yaw moment about the ZMP of ``without`` (orange) and ``with_`` (blue), each with its own friction bounds
    (dashed, same colour); the instants where ``without`` exceeds its bound are marked. The legend sits to the
    right of the axes."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10.0, 3.8))
    for ev, col, lw, name in ((without, "tab:orange", 1.3, "without optimisation"),
                              (with_, "tab:blue", 1.6, "optimised")):
        t = ev.trajectory.t
        fr = ev.dynamics.friction
        ax.plot(t, ev.yaw_moment[0], color=col, ls="-", lw=lw, label=f"M_z, {name}")
        ax.plot(t, fr.upper[0], color=col, ls="--", lw=0.9, label=f"± friction limit, {name}")
        ax.plot(t, fr.lower[0], color=col, ls="--", lw=0.9)
    if exceed_without:
        t = without.trajectory.t
        k = np.searchsorted(t, exceed_without).clip(0, len(t) - 1)
        ax.plot(t[k], without.yaw_moment[0][k], "x", color="tab:red", ms=8, mew=2,
                label="|M_z| > limit, without optimisation")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("yaw moment [N·m]")
    ax.set_title(title)
    legend_outside(ax)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path
