"""Figures 8–10 of the paper and a top view: x- and y-ZMP inside their support bounds, the yaw moment against
the friction limit, and the footprints with the ZMP path. Reads a :class:`~rungait.objectives.GaitEvaluation`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..dynamics.contact import mask_runs
from ._mpl import legend_outside, pyplot, save

if TYPE_CHECKING:
    from ..objectives import GaitEvaluation

__all__ = ["plot_stability", "plot_yaw_moment", "plot_zmp_axis", "plot_zmp_top_view"]


def shade_flight(ax: Any, t: np.ndarray, flight: np.ndarray, label: bool = True) -> None:
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    for k, (a, b) in enumerate(mask_runs(flight)):
        ax.axvspan(t[a] - 0.5 * dt, t[b - 1] + 0.5 * dt, color="0.85", zorder=0,
                   label="flight" if (label and k == 0) else None)


def plot_zmp_axis(ev: GaitEvaluation, path: Path, axis: int, index: int = 0) -> Path:
    """Fig. 8 (axis 0) / Fig. 9 (axis 1): one ZMP coordinate with the support polygon's min and max over time."""
    plt = pyplot()
    t = ev.trajectory.t
    poly = ev.dynamics.support
    verts = poly.vertices[index, :, :, axis]
    has = poly.count[index] > 0
    lo = np.where(has, np.nanmin(np.where(np.isfinite(verts), verts, np.inf), axis=-1), np.nan)
    hi = np.where(has, np.nanmax(np.where(np.isfinite(verts), verts, -np.inf), axis=-1), np.nan)
    name = "xy"[axis]
    colour = "tab:red" if axis == 0 else "tab:blue"
    fig, ax = plt.subplots(figsize=(8, 3.6))
    shade_flight(ax, t, ev.trajectory.flight[index])
    ax.plot(t, lo, color="k", lw=1.0, label=f"min {name} bound")
    ax.plot(t, hi, color="k", lw=1.0, ls="--", label=f"max {name} bound")
    ax.plot(t, ev.zmp[index, :, axis], color=colour, lw=1.4, label=f"{name}-ZMP (multibody)")
    ax.plot(t, ev.zmp_pointmass[index, :, axis], color=colour, lw=0.8, ls=":", label=f"{name}-ZMP (point mass, eq. 2)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{name} [m]")
    fig_no = 8 if axis == 0 else 9
    ax.set_title(f"Fig. {fig_no}: {name}-axis ZMP and support-polygon bounds")
    legend_outside(ax)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path


def plot_yaw_moment(ev: GaitEvaluation, path: Path, index: int = 0) -> Path:
    """Fig. 10: yaw moment about the ZMP with the friction-moment bounds; flight phases shaded."""
    plt = pyplot()
    t = ev.trajectory.t
    fr = ev.dynamics.friction
    fig, ax = plt.subplots(figsize=(8, 3.6))
    shade_flight(ax, t, ev.trajectory.flight[index])
    ax.plot(t, fr.upper[index], color="k", ls="--", lw=1.0, label=f"friction limit ({fr.model})")
    ax.plot(t, fr.lower[index], color="k", ls="--", lw=1.0)
    ax.plot(t, ev.yaw_moment[index], color="tab:blue", lw=1.4, label="M_z (multibody)")
    ax.plot(t, ev.yaw_moment_pointmass[index], color="0.4", lw=0.8, ls=":", label="M_z (point mass, eq. 1)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("yaw moment [N·m]")
    ax.set_title("Fig. 10: yaw moment about the ZMP and the maximum friction moment")
    legend_outside(ax)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path


def plot_zmp_top_view(ev: GaitEvaluation, path: Path, index: int = 0) -> Path:
    """Top view: every footprint (support polygon at each new foot placement) and the ZMP path."""
    plt = pyplot()
    poly = ev.dynamics.support
    contact = ev.trajectory.contact[index]
    fig, ax = plt.subplots(figsize=(9, 3.2))
    colours = ("tab:blue", "tab:red")
    for s in range(2):
        for a, _b in mask_runs(contact[:, s]):  # one rectangle per placement of foot s
            sole_pos = ev.dynamics.inverse.sole_pos[index, a, s]
            rot = ev.dynamics.inverse.sole_rot[index, a, s]
            x0, x1, y0, y1 = ev.trajectory.robot.sole_rectangle
            corners = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0], [x0, y0, 0]], dtype=float)
            w = sole_pos + corners @ rot.T
            ax.fill(w[:, 0], w[:, 1], color=colours[s], alpha=0.15, lw=0)
            ax.plot(w[:, 0], w[:, 1], color=colours[s], lw=0.8)
    ds = np.nonzero(poly.count[index] > 4)[0]
    for k in ds[:: max(1, ds.size // 4)] if ds.size else []:
        v = poly.vertices[index, k, : poly.count[index, k]]
        v = np.vstack([v, v[:1]])
        ax.plot(v[:, 0], v[:, 1], color="0.5", lw=0.6, ls="--")
    ax.plot(ev.zmp[index, :, 0], ev.zmp[index, :, 1], color="k", lw=1.2, label="ZMP (multibody)")
    com = ev.dynamics.inverse.com[index]
    ax.plot(com[:, 0], com[:, 1], color="tab:green", lw=0.8, ls=":", label="CoM")
    ax.plot([], [], color=colours[0], label="left footprints")
    ax.plot([], [], color=colours[1], label="right footprints")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Top view: footprints, double-support hulls (dashed) and the ZMP path")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), fontsize=7.5, ncols=4, frameon=False)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path


def plot_stability(evaluation: GaitEvaluation, out_dir: Path | str, index: int = 0) -> list[Path]:
    """Write Fig. 8, 9, 10 and the top view as PNGs into ``out_dir``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        plot_zmp_axis(evaluation, out / "fig8_zmp_x.png", 0, index),
        plot_zmp_axis(evaluation, out / "fig9_zmp_y.png", 1, index),
        plot_yaw_moment(evaluation, out / "fig10_yaw_moment.png", index),
        plot_zmp_top_view(evaluation, out / "zmp_top_view.png", index),
    ]
