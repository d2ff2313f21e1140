"""Sagittal stick-figure GIF of one gait, with the ZMP marker on the ground.

Frames are rendered one by one on an Agg canvas and encoded with Pillow; there is no ``FuncAnimation`` and no
blitting, so every frame holds every artist (the blit gotcha in the field notes cannot happen). The GIF bytes go
through :func:`rungait.io.atomic_write`, so a crash never leaves a half-written file.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..gait import GaitTrajectory
from ..gait.skeleton import skeleton_points
from ..io import atomic_write
from ._mpl import pyplot

__all__ = ["gif_frame_indices", "write_gait_gif"]

_LEG = ("hip", "knee", "ankle", "heel", "toe", "ankle")
_COLOURS = {"l": ("tab:blue", "--"), "r": ("tab:red", "-")}  # house style, as in plots/gait.py
_DPI = 100


def gif_frame_indices(n_samples: int, dt: float, fps: float = 20, max_frames: int = 100) -> np.ndarray:
    """Sample indices drawn as GIF frames.

    Rule: ``n_frames = min(max_frames, n_samples, floor((n_samples - 1) * dt * fps + 1e-9) + 1)``, and the indices
    are ``round(linspace(0, n_samples - 1, n_frames))``. So the GIF plays in real time at ``fps`` unless
    ``max_frames`` caps it (then it plays faster; the time label always shows the true time). First and last
    samples are always included, and indices are strictly increasing.

    Args:
        n_samples: number of trajectory samples T (>= 1).
        dt: sample period [s] (> 0).
        fps: GIF frame rate [1/s] (> 0).
        max_frames: frame cap (>= 1).
    """
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    if not (dt > 0 and fps > 0):
        raise ValueError(f"dt and fps must be positive, got dt={dt}, fps={fps}")
    if max_frames < 1:
        raise ValueError(f"max_frames must be >= 1, got {max_frames}")
    real_time = math.floor((n_samples - 1) * dt * fps + 1e-9) + 1
    n_frames = min(int(max_frames), int(n_samples), real_time)
    if n_frames == 1:
        return np.zeros(1, dtype=int)
    return np.rint(np.linspace(0, n_samples - 1, n_frames)).astype(int)


def _view(pts: dict[str, np.ndarray]) -> tuple[float, float, float, float, bool]:
    """Axis limits ``(x0, x1, z0, z1)`` [m] and whether the camera follows the pelvis.

    A short run fits one static view; a long one would shrink the robot to a few pixels, so the window then
    follows the pelvis and the ground ticks carry the sense of motion.
    """
    all_pts = np.concatenate([p[:, :, None] for p in pts.values()], axis=2)  # (T, 3, P)
    z_top = float(np.nanmax(all_pts[:, 2]))
    height = max(z_top, 1e-3)
    margin = 0.15 * height
    x_lo = float(np.nanmin(all_pts[:, 0])) - margin
    x_hi = float(np.nanmax(all_pts[:, 0])) + margin
    z0, z1 = -0.12 * height, z_top + 0.12 * height
    window = 2.2 * height
    if x_hi - x_lo <= window:
        mid = 0.5 * (x_lo + x_hi)
        half = max(0.5 * (x_hi - x_lo), 0.5 * (z1 - z0))  # never narrower than tall: keeps the frame landscape-ish
        return mid - half, mid + half, z0, z1, False
    return -0.5 * window, 0.5 * window, z0, z1, True


def _tick_step(span: float) -> float:
    """A 1-2-5 step giving about 8 ground ticks over ``span`` [m]."""
    raw = span / 8.0
    mag = 10.0 ** math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if raw <= m * mag:
            return m * mag
    return 10.0 * mag


def write_gait_gif(
    traj: GaitTrajectory,
    path: str | Path,
    index: int = 0,
    zmp: np.ndarray | None = None,
    fps: float = 20,
    width_px: int = 320,
    max_frames: int = 100,
) -> Path:
    """Write an animated GIF of gait ``index`` seen from the side (x forward, z up).

    Each frame shows the trunk, both legs (left blue dashed, right red solid), the ground line with distance ticks,
    the hip path so far, the ZMP as a green diamond on the ground where it is defined, and the time. Frames are
    ``gif_frame_indices(T, traj.dt, fps, max_frames)`` — see there for the frame-count rule.

    Args:
        traj: planned gaits.
        path: output ``.gif`` file.
        index: which of the N gaits.
        zmp: (T, 2) ZMP ``[x, y]`` [m] of this gait, NaN where undefined (flight); (N, T, 2) is also accepted and
            row ``index`` is used. None draws no marker.
        fps: playback rate [frames/s]; GIF stores frame durations in 10 ms units, so e.g. 30 fps plays at 33.3 fps.
        width_px: image width [px]; the height follows the view's aspect ratio.
        max_frames: frame cap.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    from PIL import Image

    if not 0 <= index < traj.n:
        raise IndexError(f"gait index {index} out of range for {traj.n} gaits")
    if width_px < 64:
        raise ValueError(f"width_px must be >= 64, got {width_px}")
    n_t = int(traj.t.shape[0])
    zmp_xy: np.ndarray | None = None
    if zmp is not None:
        z = np.asarray(zmp, dtype=float)
        if z.ndim == 3:
            z = z[index]
        if z.ndim != 2 or z.shape[0] != n_t or z.shape[1] < 1:
            raise ValueError(f"zmp must have shape (T, 2) with T={n_t}, got {np.shape(zmp)}")
        zmp_xy = z
    frames = gif_frame_indices(n_t, traj.dt if n_t > 1 else 1.0, fps, max_frames)  # traj.dt needs two samples

    pts = {k: v[index] for k, v in skeleton_points(traj).items()}
    x0, x1, z0, z1, follow = _view(pts)
    aspect = (z1 - z0) / (x1 - x0)
    # Reserve a strip above the axes for the time label, and keep the axes box at the data aspect (equal scaling).
    ax_h_frac = 0.86
    height_px = int(round(width_px * aspect / ax_h_frac))
    height_px += height_px % 2

    plt = pyplot()
    fig = plt.figure(figsize=(width_px / _DPI, height_px / _DPI), dpi=_DPI)
    try:
        ax = fig.add_axes((0.0, 0.0, 1.0, ax_h_frac))
        ax.set_axis_off()
        ax.set_ylim(z0, z1)
        ax.set_xlim(x0, x1)

        pelvis = pts["pelvis"]
        step = _tick_step(x1 - x0)
        run_lo = float(np.nanmin(pelvis[:, 0])) - 5 * (x1 - x0)
        run_hi = float(np.nanmax(pelvis[:, 0])) + 5 * (x1 - x0)
        ticks = np.arange(math.floor(run_lo / step), math.ceil(run_hi / step) + 1) * step
        ax.axhline(0.0, color="0.2", lw=1.2, zorder=1)
        ax.fill_between([run_lo, run_hi], z0, 0.0, color="0.92", lw=0, zorder=0)
        ax.vlines(ticks, -0.035 * (z1 - z0), 0.0, color="0.45", lw=0.8, zorder=1)
        fs = max(6.0, 7.0 * width_px / 320)
        ax.text(0.98, 0.02, f"ticks {step * 100:g} cm", transform=ax.transAxes, ha="right", va="bottom",
                fontsize=fs * 0.85, color="0.35")

        trail, = ax.plot([], [], color="0.6", lw=0.8, zorder=2)
        trunk, = ax.plot([], [], color="0.2", lw=2.2, solid_capstyle="round", zorder=4)
        legs = {s: ax.plot([], [], color=c, ls=ls, lw=1.8, zorder=3 if s == "l" else 5)[0]
                for s, (c, ls) in _COLOURS.items()}
        joints, = ax.plot([], [], "o", color="0.2", ms=2.5, zorder=6)
        zmp_mark, = ax.plot([], [], "D", color="tab:green", mec="k", mew=0.6, ms=5.5, zorder=7)
        label = fig.text(0.03, 0.5 * (1 + ax_h_frac), "", ha="left", va="center", fontsize=fs, family="monospace")
        fig.text(0.97, 0.5 * (1 + ax_h_frac), "◆ ZMP" if zmp_xy is not None else "", ha="right", va="center",
                 fontsize=fs, color="tab:green")

        # Enough decimals that consecutive labels differ: Pillow merges identical consecutive frames, which would
        # silently change the frame count.
        spacing = float(np.min(np.diff(traj.t[frames]))) if len(frames) > 1 else 1.0
        decimals = max(2, math.ceil(-math.log10(spacing) - 1e-9))
        images: list[Any] = []
        flight = traj.flight[index]
        for k in frames:
            trunk.set_data(*np.stack([pelvis[k], pts["head"][k]])[:, [0, 2]].T)
            jx: list[float] = []
            jz: list[float] = []
            for side, line in legs.items():
                chain = np.stack([pts[f"{side}_{p}"][k] for p in _LEG])[:, [0, 2]]
                line.set_data(*chain.T)
                jx += list(chain[:3, 0])
                jz += list(chain[:3, 1])
            joints.set_data(jx, jz)
            trail.set_data(pelvis[: k + 1, 0], pelvis[: k + 1, 2])
            shown_zmp = zmp_xy is not None and bool(np.isfinite(zmp_xy[k, 0]))
            if shown_zmp:
                assert zmp_xy is not None
                zmp_mark.set_data([zmp_xy[k, 0]], [0.0])
            else:
                zmp_mark.set_data([], [])
            phase = "flight" if flight[k] else ("double" if traj.contact[index, k].all() else "stance")
            label.set_text(f"t = {traj.t[k]:.{decimals}f} s  {phase}")
            if follow:
                cx = float(pelvis[k, 0])
                ax.set_xlim(cx + x0, cx + x1)
            fig.canvas.draw()
            rgba = np.asarray(fig.canvas.buffer_rgba())
            # A fixed adaptive palette per frame is fine: the figure uses a dozen colours.
            images.append(Image.fromarray(rgba[..., :3].copy()).convert("P", palette=Image.Palette.ADAPTIVE,
                                                                         colors=64))
    finally:
        plt.close(fig)

    duration_ms = max(10, int(round(1000.0 / fps)))

    def _save(fh: Any) -> None:
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=duration_ms, loop=0,
                       optimize=False, disposal=1)
        fh.write(buf.getvalue())

    return atomic_write(path, _save)
