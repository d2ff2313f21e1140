"""Figures and the GIF of a MuJoCo replay (:class:`~rungait.sim.run.Simulation`): the planned against the
simulated trunk path, the planned ZMP against the measured centre of pressure, each foot's yaw and its yaw
moment against the friction limit, and a sagittal stick animation of the simulated run.

The replay stops at a fall, so the record holds K ≤ S + 1 samples; the plan's arrays are cut to those K samples
except where a figure says otherwise. Every file goes through :func:`rungait.io.atomic_write`. matplotlib is
imported inside the functions (Agg backend), never at module import.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..dynamics.contact import mask_runs
from ..io import atomic_write
from ._mpl import pyplot
from .animation import write_gait_gif
from .stability import shade_flight

if TYPE_CHECKING:
    from ..gait import GaitTrajectory
    from ..sim.run import Simulation

__all__ = [
    "plot_cop_vs_zmp",
    "plot_foot_yaw",
    "plot_simulation",
    "plot_trunk_path",
    "simulated_trajectory",
    "simulation_series",
    "write_simulation_gif",
]

_FEET = (("left", "tab:blue", "--"), ("right", "tab:red", "-"))  # house style: left blue dashed, right red solid
_PLAN = {"color": "k", "ls": "--", "lw": 1.1}
_SIM = {"color": "tab:green", "ls": "-", "lw": 1.3}
_FALL = {"color": "tab:orange", "ls": "-.", "lw": 1.2}
_NOT_PER_SAMPLE = frozenset({"knot_times"})  # (N, K) knots, not (N, T) samples, even if K happened to equal T


def _save(fig: Any, path: str | Path) -> Path:
    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or "png"
    return atomic_write(p, lambda fh: fig.savefig(fh, format=fmt))


def simulation_series(sim: Simulation) -> dict[str, np.ndarray]:
    """The arrays the figures plot, by name. K = samples of the record, S + 1 = samples of the plan.

    * ``t`` (K,) [s]; ``trunk`` (K, 3) simulated trunk origin [m]; ``trunk_plan`` (K, 3) planned trunk origin
      over the same samples [m]; ``trunk_plan_rest`` (S + 2 − K, 3) the rest of the plan, from sample K − 1 on
      (one row when the run completed) [m].
    * ``planned_zmp``, ``cop`` (K, 2) [m], NaN where undefined; ``plan_flight`` (K,) bool: the plan has no foot
      down.
    * ``contact`` (K, 2) bool, measured; ``foot_yaw_deg`` (K, 2) sole yaw relative to its initial value [deg];
      ``moment_ratio`` (K, 2) |foot_moment| / foot_limit [-], NaN in the air.
    """
    r, m, ref = sim.record, sim.measurements, sim.reference
    k = int(r.t.shape[0])
    return {
        "t": r.t,
        "trunk": r.qpos[:, :3],
        "trunk_plan": ref.base_pos[:k],
        "trunk_plan_rest": ref.base_pos[k - 1 :],
        "planned_zmp": ref.zmp[:k],
        "cop": m.cop,
        "plan_flight": ~np.asarray(ref.contact[:k], bool).any(axis=1),
        "contact": np.asarray(m.contact, bool),
        "foot_yaw_deg": np.degrees(m.foot_yaw - m.foot_yaw[0]),
        "moment_ratio": np.abs(m.foot_moment) / m.foot_limit,
    }


def _fall_line(ax: Any, sim: Simulation, label: bool = True) -> None:
    if sim.record.fell:
        ax.axvline(sim.record.fall_time, **_FALL, label=f"fall (t = {sim.record.fall_time:.3f} s)" if label else None)


def _trunk_path_figure(sim: Simulation) -> Any:
    """Side view (x–z, top panel) and top view (x–y, bottom panel) of the planned and simulated trunk origin."""
    plt = pyplot()
    s = simulation_series(sim)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.6), sharex=True)
    rest = s["trunk_plan_rest"]
    for ax, j, name in ((axes[0], 2, "z"), (axes[1], 1, "y")):
        ax.plot(s["trunk_plan"][:, 0], s["trunk_plan"][:, j], **_PLAN, label="planned")
        if rest.shape[0] > 1:
            ax.plot(rest[:, 0], rest[:, j], color="0.6", ls=":", lw=1.0, label="planned, after the replay stopped")
        ax.plot(s["trunk"][:, 0], s["trunk"][:, j], **_SIM, label="simulated")
        if sim.record.fell:
            end = s["trunk"][-1]
            ax.plot([end[0]], [end[j]], "X", color=_FALL["color"], mec="k", mew=0.6, ms=8, ls="none",
                    label=f"fall (t = {sim.record.fall_time:.3f} s)")
        ax.set_ylabel(f"{name} [m]")
        ax.legend(loc="best", fontsize=7)
    axes[0].set_title("Trunk origin, side view (x–z): planned vs simulated")
    axes[1].set_title("Trunk origin, top view (x–y)")
    axes[1].set_xlabel("x [m]")
    fig.tight_layout()
    return fig


def _cop_vs_zmp_figure(sim: Simulation) -> Any:
    """x and y of the planned ZMP and the measured CoP over time, the plan's flight phases shaded."""
    plt = pyplot()
    s = simulation_series(sim)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.2), sharex=True)
    for axis, ax in enumerate(axes):
        name = "xy"[axis]
        shade_flight(ax, s["t"], s["plan_flight"], label=axis == 0)
        ax.plot(s["t"], s["planned_zmp"][:, axis], **_PLAN, label=f"planned {name}-ZMP")
        ax.plot(s["t"], s["cop"][:, axis], **_SIM, label=f"measured {name}-CoP")
        _fall_line(ax, sim)
        ax.set_ylabel(f"{name} [m]")
        ax.legend(loc="best", fontsize=7)
    axes[0].set_title("Planned ZMP vs measured centre of pressure (plan's flight phases shaded)")
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def _foot_yaw_figure(sim: Simulation) -> Any:
    """Top: each sole's yaw since t = 0, measured contact shaded. Bottom: |M_z| / friction limit per foot."""
    plt = pyplot()
    s = simulation_series(sim)
    t = s["t"]
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    fig, (ax_yaw, ax_ratio) = plt.subplots(2, 1, figsize=(8, 5.2), sharex=True)
    for foot, (name, colour, ls) in enumerate(_FEET):
        for k, (a, b) in enumerate(mask_runs(s["contact"][:, foot])):
            ax_yaw.axvspan(t[a] - 0.5 * dt, t[b - 1] + 0.5 * dt, color=colour, alpha=0.1, lw=0, zorder=0,
                           label=f"{name} foot in contact" if k == 0 else None)
        ax_yaw.plot(t, s["foot_yaw_deg"][:, foot], color=colour, ls=ls, lw=1.3, label=f"{name} foot yaw")
        ax_ratio.plot(t, s["moment_ratio"][:, foot], color=colour, ls=ls, lw=1.1, label=f"{name} foot")
    ax_ratio.axhline(1.0, color="k", ls=":", lw=1.0, label="limit")
    _fall_line(ax_yaw, sim)
    _fall_line(ax_ratio, sim, label=False)
    ax_yaw.set_ylabel("foot yaw − initial [deg]")
    ax_yaw.set_title("Foot yaw (measured contact shaded)")
    ax_yaw.legend(loc="best", fontsize=7, ncols=2)
    ax_ratio.set_ylabel("|M_z| / friction limit [-]")
    ax_ratio.set_xlabel("t [s]")
    ax_ratio.set_title("Each foot's yaw moment about its CoP over its friction limit μ f_z k")
    ax_ratio.legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig


def _write(build: Any, sim: Simulation, path: str | Path) -> Path:
    plt = pyplot()
    fig = build(sim)
    try:
        return _save(fig, path)
    finally:
        plt.close(fig)


def plot_trunk_path(sim: Simulation, path: str | Path) -> Path:
    """Planned vs simulated trunk-origin path, side (x–z) and top (x–y) views; the fall point marked."""
    return _write(_trunk_path_figure, sim, path)


def plot_cop_vs_zmp(sim: Simulation, path: str | Path) -> Path:
    """x and y of the planned ZMP and the measured CoP against time; plan's flight shaded; fall time marked."""
    return _write(_cop_vs_zmp_figure, sim, path)


def plot_foot_yaw(sim: Simulation, path: str | Path) -> Path:
    """Foot yaw [deg] since the start with measured contact shaded, and |foot moment| / friction limit."""
    return _write(_foot_yaw_figure, sim, path)


def simulated_trajectory(sim: Simulation) -> GaitTrajectory:
    """The simulated run as a one-gait :class:`~rungait.gait.GaitTrajectory` of the record's K samples.

    Every per-sample (1, T, …) array of the plan is cut to K samples; from the record come ``base_pos``,
    ``base_rot``, ``base_quat`` (x y z w), ``base_lin_vel`` and ``base_ang_vel`` (world), ``q``, ``qd``,
    ``sole_pos`` and the measured ``contact``. The accelerations, ``sole_vel``, ``sole_acc`` and
    ``reach_violation`` stay the plan's: the record does not have them.

    ``base_rot`` is the record's ``trunk_rot``, taken by the replay from the same state as ``qpos``.
    """
    tr, r = sim.plan.trajectory, sim.record
    k, n_t = int(r.t.shape[0]), int(tr.t.shape[0])
    if tr.n != 1:
        raise ValueError(f"a simulation plans one gait, got {tr.n}")
    cut: dict[str, Any] = {"t": tr.t[:k]}
    for f in dataclasses.fields(tr):
        v = getattr(tr, f.name)
        if f.name not in _NOT_PER_SAMPLE and isinstance(v, np.ndarray) and v.ndim >= 2 and v.shape[1] == n_t:
            cut[f.name] = v[:, :k]
    qpos, qvel = r.qpos, r.qvel
    rot = r.trunk_rot
    cut.update(
        base_pos=qpos[None, :, :3],
        base_rot=rot[None],
        base_quat=qpos[:, [4, 5, 6, 3]][None],  # MuJoCo w x y z -> x y z w
        base_lin_vel=qvel[None, :, :3],
        base_ang_vel=np.einsum("kij,kj->ki", rot, qvel[:, 3:6])[None],  # MuJoCo's free-joint ω is in the body frame
        q=qpos[None, :, 7:],
        qd=qvel[None, :, 6:],
        sole_pos=r.sole_pos[None],
        contact=np.asarray(sim.measurements.contact, bool)[None],
    )
    return dataclasses.replace(tr, **cut)


def write_simulation_gif(sim: Simulation, path: str | Path, fps: float = 20, width_px: int = 320,
                         max_frames: int = 100) -> Path:
    """Sagittal stick GIF of the simulated run (:func:`~rungait.plots.animation.write_gait_gif` on
    :func:`simulated_trajectory`), with the measured CoP as the ground marker. Frames are
    ``gif_frame_indices(K, timestep, fps, max_frames)``."""
    return write_gait_gif(simulated_trajectory(sim), path, zmp=sim.measurements.cop, fps=fps, width_px=width_px,
                          max_frames=max_frames)


def plot_simulation(sim: Simulation, out_dir: str | Path) -> list[Path]:
    """Write ``sim_trunk_path.png``, ``sim_cop_vs_zmp.png``, ``sim_foot_yaw.png`` and ``sim_run.gif`` into
    ``out_dir``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        plot_trunk_path(sim, out / "sim_trunk_path.png"),
        plot_cop_vs_zmp(sim, out / "sim_cop_vs_zmp.png"),
        plot_foot_yaw(sim, out / "sim_foot_yaw.png"),
        write_simulation_gif(sim, out / "sim_run.gif"),
    ]
