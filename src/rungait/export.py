"""Trajectory export: one gait as NPZ (loads with ``allow_pickle=False``) or a controller-friendly CSV."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from .gait import GaitTrajectory
from .io import write_npz, write_text

__all__ = ["trajectory_arrays", "write_trajectory_csv", "write_trajectory_npz"]


def trajectory_arrays(
    traj: GaitTrajectory, index: int = 0, extra: dict[str, Any] | None = None
) -> dict[str, np.ndarray]:
    """The arrays of gait ``index`` in the exported layout (T, …); ``extra`` adds fields such as dynamics."""
    i = index
    out: dict[str, np.ndarray] = {
        "t": traj.t,
        "joint_names": np.array(traj.joint_names, dtype=np.str_),
        "params": traj.params[i],
        "q": traj.q[i],
        "qd": traj.qd[i],
        "qdd": traj.qdd[i],
        "base_pos": traj.base_pos[i],
        "base_quat": traj.base_quat[i],
        "base_lin_vel": traj.base_lin_vel[i],
        "base_ang_vel": traj.base_ang_vel[i],
        "base_lin_acc": traj.base_lin_acc[i],
        "base_ang_acc": traj.base_ang_acc[i],
        "contact": traj.contact[i],
        "sole_pos": traj.sole_pos[i],
    }
    for name in ("com_pos", "com_vel", "com_acc"):  # the planned whole-body CoM [m, m/s, m/s²]
        value = getattr(traj, name)
        if value is not None:
            out[name] = value[i]
    for k, v in (extra or {}).items():
        out[k] = np.asarray(v)
    return out


def write_trajectory_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    return write_npz(path, **arrays)


def write_trajectory_csv(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    """One row per sample: t, base pose (xyz, quaternion xyzw), contact flags, then q, qd, qdd per joint."""
    names = [str(n) for n in arrays["joint_names"]]
    header = (
        ["t", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw", "contact_left", "contact_right"]
        + names
        + [f"{n}_vel" for n in names]
        + [f"{n}_acc" for n in names]
    )
    cols = np.column_stack(
        [arrays["t"], arrays["base_pos"], arrays["base_quat"], arrays["contact"].astype(float),
         arrays["q"], arrays["qd"], arrays["qdd"]]
    )
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows([[f"{v:.10g}" for v in row] for row in cols])
    return write_text(path, buf.getvalue())
