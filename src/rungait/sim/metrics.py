"""What a replay measured: falls, stance-foot yaw and slip, CoP against the planned ZMP, yaw moment against the
friction limit, joint tracking and distance. All arrays in, one JSON-ready summary out."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..dynamics.contact import mask_runs
from ..io import to_jsonable
from ..robot import Robot, rectangle_mean_distance
from .options import SimOptions
from .replay import Reference, SimRecord

__all__ = ["Measurements", "measure", "stance_phases"]


def stance_phases(contact: np.ndarray, dt: float, min_duration: float,
                  max_gap: float | None = None) -> list[tuple[int, int, int]]:
    """Stance phases ``(foot, start, stop)`` (half-open sample ranges) of a (S, 2) contact mask, in time order.

    Contact that flickers off for less than ``max_gap`` [s] (default ``min_duration``) stays one stance, and runs
    shorter than ``min_duration`` [s] (touch-down bounces, scuffs) are not stances.
    """
    gap = min_duration if max_gap is None else max_gap
    out = []
    for foot in range(contact.shape[1]):
        runs: list[list[int]] = []
        for a, b in mask_runs(contact[:, foot]):
            if runs and (a - runs[-1][1]) * dt < gap - 1e-12:
                runs[-1][1] = b
            else:
                runs.append([a, b])
        out += [(foot, a, b) for a, b in runs if (b - a) * dt >= min_duration - 1e-12]
    return sorted(out, key=lambda p: (p[1], p[0]))


@dataclass(frozen=True, eq=False)
class Measurements:
    """Per-sample quantities derived from a :class:`SimRecord` (S samples) and the summary of the run.

    Attributes:
        contact: (S, 2) foot in contact. cop: (S, 2) measured centre of pressure of the whole ground wrench, NaN
            when nothing touches [m]. planned_zmp: (S, 2) [m].
        foot_yaw: (S, 2) sole yaw angle, unwrapped [rad]. sole_center: (S, 2, 3) [m].
        foot_moment: (S, 2) each foot's ground yaw moment about its own CoP [N·m], NaN in the air.
        foot_limit: (S, 2) its uniform-pressure limit μ f_z k [N·m], NaN in the air.
        yaw_moment: (S,) whole ground wrench's M_z about the measured CoP [N·m]. planned_yaw_moment: (S,) [N·m].
        q_error: (S, 12) q − q_ref [rad].
        summary: the JSON-ready numbers (see ``docs/simulation.md``).
    """

    contact: np.ndarray
    cop: np.ndarray
    planned_zmp: np.ndarray
    foot_yaw: np.ndarray
    sole_center: np.ndarray
    foot_moment: np.ndarray
    foot_limit: np.ndarray
    yaw_moment: np.ndarray
    planned_yaw_moment: np.ndarray
    q_error: np.ndarray
    summary: dict[str, Any]


def _cop_and_yaw(wrench: np.ndarray, fz_min: float) -> tuple[np.ndarray, np.ndarray]:
    """CoP on the floor (z = 0) and M_z about it of wrenches ``[f, n_O]`` (…, 6); NaN where f_z ≤ fz_min."""
    f, n = wrench[..., :3], wrench[..., 3:]
    ok = f[..., 2] > fz_min
    fz = np.where(ok, f[..., 2], np.nan)
    px, py = -n[..., 1] / fz, n[..., 0] / fz
    mz = n[..., 2] - (px * f[..., 1] - py * f[..., 0])
    return np.stack([px, py], axis=-1), mz


def touchdown_errors(planned: np.ndarray, phases: list[tuple[int, int, int]], dt: float,
                     last: int) -> tuple[list[float], int]:
    """For every planned touchdown (rising edge of the (S, 2) plan contact mask) up to sample ``last``: the time
    from it to the nearest simulated touchdown of the same foot (start of a stance phase after sample 0) [s];
    positive = late.

    A planned touchdown of a foot that never touches down in the simulation is *missed*, not dropped: its error is
    the time from it to the end of the simulation (sample ``last``), positive (a lower bound of how late it is),
    so the largest error reports it.

    Returns:
        the errors, in foot order then time order, and how many of them are missed touchdowns.
    """
    out, missed = [], 0
    for foot in range(planned.shape[1]):
        up = np.flatnonzero(planned[1:last + 1, foot] & ~planned[:last, foot]) + 1
        starts = np.array([a for f, a, _ in phases if f == foot and a > 0])
        for u in up:
            if starts.size:
                out.append(float((starts[np.argmin(np.abs(starts - u))] - u) * dt))
            else:
                out.append(float((last - u) * dt))
                missed += 1
    return out, missed


def yaw_moment_agreement(measured: np.ndarray, planned: np.ndarray, mask: np.ndarray) -> tuple[float | None,
                                                                                                 float | None]:
    """RMS of the measured stance yaw moment over the planned one's, and their correlation, over ``mask`` samples
    where both are finite."""
    ok = mask & np.isfinite(measured) & np.isfinite(planned)
    if ok.sum() < 3:
        return None, None
    a, b = measured[ok], planned[ok]
    rms_b = float(np.sqrt(np.mean(b**2)))
    ratio = float(np.sqrt(np.mean(a**2)) / rms_b) if rms_b > 0 else None
    corr = float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else None
    return ratio, corr


def _nan_stat(fn: Any, a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(fn(a)) if a.size else None


def measure(record: SimRecord, reference: Reference, robot: Robot, options: SimOptions) -> Measurements:
    """Everything ``sim.json`` reports, from a replay of ``reference`` with ``options``."""
    mu = robot.mu if options.friction is None else options.friction
    min_stance, contact_threshold = options.min_stance, options.contact_threshold
    k = record.t.shape[0]
    dt = record.timestep
    weight = robot.total_mass * robot.gravity
    fz_min = contact_threshold * weight
    w = record.foot_wrench
    contact = w[..., 2] > fz_min
    cop, yaw_moment = _cop_and_yaw(w.sum(axis=1), fz_min)
    _, foot_moment = _cop_and_yaw(w, fz_min)
    k_pivot = rectangle_mean_distance(*robot.sole_half_sizes)
    foot_limit = np.where(contact, mu * k_pivot * w[..., 2], np.nan)
    foot_moment = np.where(contact, foot_moment, np.nan)
    rot = record.sole_rot
    foot_yaw = np.unwrap(np.arctan2(rot[..., 1, 0], rot[..., 0, 0]), axis=0)
    sole_center = record.sole_pos + np.einsum("sfij,j->sfi", rot, robot.sole_center)
    planned_zmp = reference.zmp[:k]
    planned_yaw = reference.yaw_moment[:k]
    q_err = record.qpos[:, 7:] - reference.q[:k]

    phases: list[dict[str, Any]] = []
    found = stance_phases(contact, dt, min_stance)
    td, td_missed = touchdown_errors(np.asarray(reference.contact[:k], bool), found, dt, k - 1)
    stance = np.asarray(np.asarray(reference.contact[:k], bool).any(axis=1) & contact.any(axis=1))
    yaw_ratio, yaw_corr = yaw_moment_agreement(yaw_moment, planned_yaw, stance)
    for foot, a, b in found:
        yaw = foot_yaw[a:b, foot] - foot_yaw[a, foot]
        xy = np.linalg.norm(sole_center[a:b, foot, :2] - sole_center[a, foot, :2], axis=-1)
        ratio = np.abs(foot_moment[a:b, foot]) / foot_limit[a:b, foot]
        phases.append({
            "foot": "lr"[foot], "start_s": float(record.t[a]), "end_s": float(record.t[b - 1]),
            "yaw_change_deg": float(np.degrees(yaw[-1])), "max_abs_yaw_deg": float(np.degrees(np.abs(yaw).max())),
            "slip_mm": float(1e3 * xy[-1]), "max_slip_mm": float(1e3 * xy.max()),
            "peak_moment_over_limit": _nan_stat(np.max, ratio),
            "planned_contact_fraction": float(np.mean(reference.contact[a:b, foot])),
        })
    both = np.isfinite(cop[:, 0]) & np.isfinite(planned_zmp[:, 0])
    d_cop = np.linalg.norm(cop[both] - planned_zmp[both], axis=-1)
    ratio = np.abs(foot_moment) / foot_limit
    peak = int(np.nanargmax(np.where(np.isfinite(ratio), ratio, -1.0).max(axis=1))) if np.isfinite(ratio).any() \
        else None
    planned_stop = int(min(k, reference.base_pos.shape[0])) - 1
    summary = {
        "fell": record.fell,
        "fall_time_s": record.fall_time if record.fell else None,
        "simulated_s": float(record.t[-1]),
        "planned_s": float(reference.t[-1]),
        "distance_m": float(record.qpos[-1, 0] - record.qpos[0, 0]),
        "planned_distance_m": float(reference.base_pos[-1, 0] - reference.base_pos[0, 0]),
        "planned_distance_to_end_of_sim_m": float(reference.base_pos[planned_stop, 0] - reference.base_pos[0, 0]),
        "stance_phases": phases,
        "total_abs_foot_yaw_deg": float(sum(abs(p["yaw_change_deg"]) for p in phases)),
        "max_abs_foot_yaw_deg": max((p["max_abs_yaw_deg"] for p in phases), default=0.0),
        "total_slip_mm": float(sum(p["slip_mm"] for p in phases)),
        "unplanned_contacts": sum(p["planned_contact_fraction"] < 0.5 for p in phases),
        "cop_error_rms_mm": float(1e3 * np.sqrt(np.mean(d_cop**2))) if d_cop.size else None,
        "cop_error_max_mm": float(1e3 * d_cop.max()) if d_cop.size else None,
        "yaw_moment_ratio_rms": yaw_ratio,
        "yaw_moment_correlation": yaw_corr,
        "touchdown_error_ms_max": float(1e3 * max(abs(v) for v in td)) if td else None,
        "touchdown_errors_ms": [1e3 * v for v in td],
        "missed_touchdowns": td_missed,
        "peak_moment_over_limit": _nan_stat(np.max, ratio),
        "peak_moment_time_s": float(record.t[peak]) if peak is not None else None,
        "friction_limit_model": "uniform pressure mu*f_z*k per foot",
        "mu": mu,
        "tracking_rms_deg": dict(zip(robot.joint_names, np.degrees(np.sqrt(np.mean(q_err**2, axis=0))).tolist(),
                                     strict=True)),
        "tracking_max_deg": float(np.degrees(np.abs(q_err).max())),
        "torque_limit_Nm": options.torque_limit,
        "torque_saturated_fraction": (float(np.mean(np.abs(record.tau) >= 0.999 * options.torque_limit))
                                      if options.torque_limit is not None else 0.0),
        "controller": options.controller.value,
        # the controller's settings, so that the file says how it was run: the servo gains (pd and computed torque;
        # wbc drives plain motors), the computed-torque error dynamics, every whole-body-controller setting (for
        # every controller: the defaults when another one ran) and the plant's perturbation
        "kp": float(options.kp),
        "kv": float(options.kv),
        "ct_frequency": float(options.ct_frequency),
        "ct_damping": float(options.ct_damping),
        "wbc": to_jsonable(dataclasses.asdict(options.wbc)),
        "perturbation": to_jsonable(dataclasses.asdict(options.perturbation)),
        "sole_grid": list(options.sole_grid) if options.sole_grid is not None else "box",
        "real_time_factor": record.real_time_factor,
        "timestep_s": dt,
        "physics_substeps": options.physics_substeps,
        # the sole-floor contact's solref time constant (build_model refuses one MuJoCo would raise to 2 plant steps)
        "contact_time_constant_s": robot.contact_time_constant,
        "wall_time_s": record.wall_time,
        "qp_solves": int(record.qp_solve_times.size),
        "qp_solve_time_us_median": (float(1e6 * np.median(record.qp_solve_times))
                                    if record.qp_solve_times.size else None),
        "qp_solve_time_us_p99": (float(1e6 * np.percentile(record.qp_solve_times, 99))
                                 if record.qp_solve_times.size else None),
        "qp_failures": record.qp_failures,
        "qp_torque_limits_relaxed": record.qp_relaxed,
    }
    return Measurements(contact=contact, cop=cop, planned_zmp=planned_zmp, foot_yaw=foot_yaw, sole_center=sole_center,
                        foot_moment=foot_moment, foot_limit=foot_limit, yaw_moment=yaw_moment,
                        planned_yaw_moment=planned_yaw, q_error=q_err, summary=summary)
