"""Experiment: how robust the MuJoCo replay's verdicts are. Not a test and not a speed benchmark: it prints tables.

Two scans (``--scan gains|wbc|both``, default ``wbc``):

* ``gains`` (about 3 minutes on 2 cores), the open-loop replay: the nominal gait and the best compromise of the
  default OBL-MOPSO run for seeds 0 … S-1, replayed with PD + planned torques (k_v = k_p / 40 s) at 1 ms and 0.5 ms
  steps, on the robot's floor (μ = 0.6) and on the slippery test floor that ``rungait simulate --compare`` would
  choose for the nominal and the seed-0 gait (``rungait.pipelines.simulate.slippery_floor``: halfway between the two
  gaits' planned critical friction μ*, or between the smaller μ* and 0.6 when the larger is above 0.6; it depends
  on the plan, and the scan prints it), unless ``--floors`` names the floors. Per cell: F<t> for a fall at t [s] or
  "ok", and the total foot yaw slip [deg].

  Run: ``.venv/bin/python benchmarks/sim_robustness.py --scan gains [--seeds 6] [--gains 20,30,40,60]
  [--floors 0.6,0.4]``.

* ``wbc`` (about 15 minutes on 2 shared cores), the closed loop: the nominal gait and the optimised gait (seed 0) under
  ``--controller wbc`` (and, where it applies, ``pd``), on the assumed floor, with the plant differing from the
  plan and the controller's model: trunk mass ×0.9 and ×1.1; every link's CoM moved 5 mm forward, backward,
  left; floor μ ×0.7 and ×1.3; joint-encoder noise (σ = 0.002 rad on the angles, 0.2 rad/s on the velocities);
  2 ms of actuation latency; and a forward and a lateral push on the trunk at mid-run (100 ms), for which the
  largest survived impulse is found by bisection. Per row: fell, and each metric against the unperturbed run.

  Run: ``.venv/bin/python benchmarks/sim_robustness.py --scan wbc [--controllers wbc,pd] [--optimised PARAMS]``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from rungait.gait import nominal_params
from rungait.objectives import critical_friction_coefficient, evaluate_gaits
from rungait.pipelines.simulate import slippery_floor
from rungait.robot import default_robot
from rungait.sim import SimOptions
from rungait.sim.options import Perturbation
from rungait.sim.run import simulate_gait
from rungait.workflow import load_optimize_config, optimize_gait

METRICS = (("cop_error_rms_mm", "CoP-ZMP RMS [mm]"), ("max_abs_foot_yaw_deg", "max foot yaw [deg]"),
           ("yaw_moment_ratio_rms", "M_z RMS ratio"), ("yaw_moment_correlation", "M_z corr"),
           ("touchdown_error_ms_max", "max touchdown err [ms]"), ("distance_ratio", "distance/plan"))


def optimised(seed: int) -> np.ndarray:
    cfg = load_optimize_config(None, {"seed": seed})
    return np.asarray(optimize_gait(cfg).best.trajectory.params[0])


def compare_floors(gaits: dict[str, np.ndarray]) -> list[float]:
    """The floors of ``rungait simulate --compare`` for the nominal and the seed-0 gait: the robot's, and the
    slippery test floor between their planned critical friction coefficients (when they differ)."""
    robot = default_robot()
    floors = [robot.mu]
    if "optimised s0" in gaits:
        critical = {name: critical_friction_coefficient(evaluate_gaits(gaits[name], robot, mu=robot.mu))
                    for name in ("nominal", "optimised s0")}
        slippery = slippery_floor(critical, robot.mu)
        print("planned critical friction: " + ", ".join(f"{k} {v:.4g}" for k, v in critical.items())
              + f"; --compare's slippery floor {slippery}")
        floors += [slippery] if slippery is not None else []
    return floors


def gain_scan(args: argparse.Namespace) -> None:
    gaits = {"nominal": nominal_params()}
    for seed in range(args.seeds):
        gaits[f"optimised s{seed}"] = optimised(seed)
    floors = [float(v) for v in args.floors.split(",")] if args.floors else compare_floors(gaits)
    steps = (1e-3, 5e-4)
    print(f"{'k_p':>4} {'mu':>6} {'gait':<14} " + " ".join(f"{f'{1e3 * dt:g} ms':>16}" for dt in steps))
    for kp in (float(v) for v in args.gains.split(",")):
        for mu in floors:
            falls = {name: 0 for name in gaits}
            yaw: dict[str, list[float]] = {name: [] for name in gaits}
            for name, x in gaits.items():
                cells = []
                for dt in steps:
                    # the plant at the named step (one MuJoCo step per control step)
                    s = simulate_gait(x, options=SimOptions(kp=kp, kv=kp / 40, timestep=dt, physics_substeps=1,
                                                            friction=mu)).summary
                    falls[name] += s["fell"]
                    yaw[name].append(s["total_abs_foot_yaw_deg"])
                    verdict = f"F{s['fall_time_s']:.2f}" if s["fell"] else "ok"
                    cells.append(f"{verdict:>6} {s['total_abs_foot_yaw_deg']:>5.0f} deg")
                print(f"{kp:>4g} {mu:>6g} {name:<14} " + " ".join(f"{c:>16}" for c in cells), flush=True)
            opt = [v for n, vs in yaw.items() if n != "nominal" for v in vs]
            print(f"{'':>4} {'':>6} {'summary':<14} nominal falls {falls['nominal']}/2, optimised falls "
                  f"{sum(v for n, v in falls.items() if n != 'nominal')}/{2 * args.seeds}; yaw slip optimised "
                  f"{min(opt):.0f}-{max(opt):.0f} deg, nominal {min(yaw['nominal']):.0f}-{max(yaw['nominal']):.0f}")


def summary(x: np.ndarray, controller: str, pert: Perturbation) -> dict[str, Any]:
    s = dict(simulate_gait(x, options=SimOptions(controller=controller, perturbation=pert)).summary)
    s["distance_ratio"] = s["distance_m"] / s["planned_distance_m"]
    return s


def _fmt(v: Any) -> str:
    return "-" if v is None else f"{v:.3g}"


def largest_push(x: np.ndarray, controller: str, direction: np.ndarray, t_mid: float, duration: float,
                 hi: float, iters: int) -> tuple[float, dict[str, Any] | None]:
    """The largest impulse [N·s] (force × ``duration``) along ``direction`` survived, by bisection in [0, hi]."""
    lo, best = 0.0, None
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        pert = Perturbation(push_force=tuple(float(v) for v in direction * mid / duration),  # type: ignore[arg-type]
                            push_time=t_mid, push_duration=duration)
        s = summary(x, controller, pert)
        if s["fell"]:
            hi = mid
        else:
            lo, best = mid, s
    return lo, best


def wbc_scan(args: argparse.Namespace) -> None:
    gaits = {"nominal": nominal_params(),
             "optimised": (np.array([float(v) for v in args.optimised.split(",")]) if args.optimised
                           else optimised(0))}
    print("optimised gait: " + ", ".join(f"{v:.6g}" for v in gaits["optimised"]))
    rows: list[tuple[str, Perturbation, bool]] = [  # label, perturbation, applies to pd
        ("none", Perturbation(), True),
        ("trunk mass x0.9", Perturbation(trunk_mass_scale=0.9), True),
        ("trunk mass x1.1", Perturbation(trunk_mass_scale=1.1), True),
        ("link CoMs +5 mm x", Perturbation(com_offset=(0.005, 0.0, 0.0)), True),
        ("link CoMs -5 mm x", Perturbation(com_offset=(-0.005, 0.0, 0.0)), True),
        ("link CoMs +5 mm y", Perturbation(com_offset=(0.0, 0.005, 0.0)), True),
        ("floor mu x0.7", Perturbation(floor_friction_scale=0.7), True),
        ("floor mu x1.3", Perturbation(floor_friction_scale=1.3), True),
        ("encoder noise", Perturbation(encoder_noise=0.002), False),
        ("2 ms latency", Perturbation(latency=0.002), False),
    ]
    head = f"{'gait':<10} {'ctrl':<5} {'perturbation':<18} {'fell':>5} " + " ".join(f"{h:>22}" for _, h in METRICS)
    for name, x in gaits.items():
        for ctrl in args.controllers.split(","):
            print("\n" + head)
            base = None
            for label, pert, for_pd in rows:
                if ctrl == "pd" and not for_pd:
                    continue
                s = summary(x, ctrl, pert)
                if base is None:
                    base = s
                cells = []
                for key, _ in METRICS:
                    v, b = s[key], base[key]
                    cells.append(f"{_fmt(v):>12} ({_fmt(None if v is None or b is None else v - b):>7})"
                                 if s is not base else f"{_fmt(v):>22}")
                fell = f"F{s['fall_time_s']:.2f}" if s["fell"] else "no"
                print(f"{name:<10} {ctrl:<5} {label:<18} {fell:>5} " + " ".join(f"{c:>22}" for c in cells),
                      flush=True)
            t_mid = 0.5 * base["planned_s"] if base else 2.4
            for label, direction in (("forward", np.array([1.0, 0.0, 0.0])), ("lateral", np.array([0.0, 1.0, 0.0]))):
                impulse, s = largest_push(x, ctrl, direction, t_mid, 0.1, args.max_impulse, args.bisections)
                extra = "" if s is None else (f"; then CoP RMS {_fmt(s['cop_error_rms_mm'])} mm, max foot yaw "
                                              f"{_fmt(s['max_abs_foot_yaw_deg'])} deg")
                print(f"{name:<10} {ctrl:<5} push {label:<13} largest impulse survived {impulse:.3f} N·s "
                      f"(100 ms at t = {t_mid:.2f} s){extra}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", choices=("gains", "wbc", "both"), default="wbc")
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--gains", default="20,30,40,60")
    ap.add_argument("--floors", default="", help="floor μ of the gain scan, comma-separated (default: the robot's "
                    "and the slippery floor of `rungait simulate --compare`)")
    ap.add_argument("--controllers", default="wbc,pd")
    ap.add_argument("--optimised", default="", help="the optimised gait's six parameters (default: optimise, seed 0)")
    ap.add_argument("--max-impulse", type=float, default=2.0, help="upper end of the push bisection [N·s]")
    ap.add_argument("--bisections", type=int, default=6)
    args = ap.parse_args()
    if args.scan in ("gains", "both"):
        gain_scan(args)
    if args.scan in ("wbc", "both"):
        wbc_scan(args)


if __name__ == "__main__":
    main()
