"""Figures 5–7 of the paper: 3D stick figure of the run, the sagittal view, and hip and ankle angles."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..gait import GaitTrajectory
from ..gait.skeleton import skeleton_points
from ._mpl import legend_outside, pyplot, save

__all__ = ["plot_gait", "plot_joint_angles", "plot_sagittal", "plot_stick_3d"]

_LEG = ("hip", "knee", "ankle", "heel", "toe", "ankle")
_COLOURS = {"l": ("tab:blue", "--"), "r": ("tab:red", "-")}  # as in the paper: left dotted blue, right solid red


def _frames(traj: GaitTrajectory, every: float) -> np.ndarray:
    step = max(1, int(round(every / traj.dt)))
    return np.arange(0, traj.t.shape[0], step)


def plot_stick_3d(traj: GaitTrajectory, path: Path, index: int = 0, every: float = 0.1) -> Path:
    """Fig. 5: the whole run as 3D stick figures every ``every`` seconds."""
    plt = pyplot()
    from matplotlib.ticker import MaxNLocator

    pts = {k: v[index] for k, v in skeleton_points(traj).items()}
    fig = plt.figure(figsize=(8, 4.5))
    ax = fig.add_subplot(projection="3d")
    for k in _frames(traj, every):
        ax.plot(*np.stack([pts["pelvis"][k], pts["head"][k]]).T, color="0.3", lw=1.2)
        ax.plot(*np.stack([pts["l_hip"][k], pts["r_hip"][k]]).T, color="0.3", lw=1.0)
        for side, (col, ls) in _COLOURS.items():
            chain = np.stack([pts[f"{side}_{p}"][k] for p in _LEG])
            ax.plot(*chain.T, color=col, ls=ls, lw=0.9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    span = float(np.ptp(pts["pelvis"][:, 0])) + 0.2
    top = max(0.4, float(np.nanmax(pts["head"][:, 2])) + 0.02)
    ax.set_box_aspect((span, 0.25, top))
    ax.set_ylim(-0.125, 0.125)
    ax.set_zlim(0, top)
    # Few, short tick labels: the default ones collide on the short y and z axes.
    ax.set_yticks([-0.1, 0.0, 0.1])
    ax.set_zticks(np.arange(0.0, top + 1e-9, 0.2 if top > 0.5 else 0.1))
    ax.tick_params(labelsize=7, pad=0)
    ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
    ax.view_init(elev=18, azim=-65)
    ax.set_title("Fig. 5: running gait, 3D (left leg blue dashed, right leg red)")
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path


def plot_sagittal(traj: GaitTrajectory, path: Path, index: int = 0, every: float = 0.05) -> Path:
    """Fig. 6: sagittal (x–z) stick figures, showing the forward-leaning trunk and the flight phases."""
    plt = pyplot()
    pts = {k: v[index] for k, v in skeleton_points(traj).items()}
    fig, ax = plt.subplots(figsize=(9, 4.5))
    flight = traj.flight[index]
    for k in _frames(traj, every):
        alpha = 0.9 if flight[k] else 0.45
        ax.plot(*np.stack([pts["pelvis"][k], pts["head"][k]])[:, [0, 2]].T, color="0.25", lw=1.2, alpha=alpha)
        for side, (col, ls) in _COLOURS.items():
            chain = np.stack([pts[f"{side}_{p}"][k] for p in _LEG])[:, [0, 2]]
            ax.plot(*chain.T, color=col, ls=ls, lw=0.8, alpha=alpha)
    ax.plot(pts["pelvis"][:, 0], pts["pelvis"][:, 2], color="k", lw=0.8, label="hip centre (CTHJ)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    legend_outside(ax)
    theta = traj.params[index, 3]
    ax.set_title(f"Fig. 6: sagittal view, trunk lean {np.degrees(theta):.1f}° (flight frames darker)")
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path


def _shade_flight(ax: object, traj: GaitTrajectory, index: int) -> None:
    flight = traj.flight[index]
    edges = np.flatnonzero(np.diff(flight.astype(int)))
    starts = [traj.t[e + 1] for e in edges if not flight[e]]
    ends = [traj.t[e] for e in edges if flight[e]]
    for a, b in zip(starts, ends, strict=False):
        ax.axvspan(a, b, color="0.85", lw=0)  # type: ignore[attr-defined]


def plot_joint_angles(traj: GaitTrajectory, path: Path, index: int = 0) -> Path:
    """Fig. 7: hip pitch and ankle pitch of both legs over time (flight phases shaded)."""
    plt = pyplot()
    names = traj.joint_names
    fig, axes = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
    for ax, side in zip(axes, ("l", "r"), strict=True):
        _shade_flight(ax, traj, index)
        styles = (("hip_pitch", "tab:blue", "-"), ("ankle_pitch", "0.5", "--"), ("knee", "tab:green", ":"))
        for joint, col, ls in styles:
            j = names.index(f"{side}_{joint}")
            ax.plot(traj.t, np.degrees(traj.q[index, :, j]), color=col, ls=ls, label=f"θ {joint.replace('_', ' ')}")
        ax.set_ylabel(f"{'left' if side == 'l' else 'right'} leg [deg]")
        legend_outside(ax)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Fig. 7: hip and ankle angles (flight shaded)")
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return path


def plot_gait(traj: GaitTrajectory, out_dir: Path, index: int = 0) -> list[Path]:
    """Write Fig. 5, 6 and 7 as PNGs into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        plot_stick_3d(traj, out / "fig5_gait_3d.png", index),
        plot_sagittal(traj, out / "fig6_sagittal.png", index),
        plot_joint_angles(traj, out / "fig7_joint_angles.png", index),
    ]
