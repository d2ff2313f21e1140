"""Experiment: how robust the MuJoCo replay's verdicts are to the servo gains, the time step and the optimisation
seed. Not a test and not a speed benchmark: it prints a table (about 3 minutes on 2 cores).

Run: ``.venv/bin/python benchmarks/sim_robustness.py [--seeds 6] [--gains 20,30,40,60]``.

Gaits: the nominal gait and the best compromise of the default OBL-MOPSO run for seeds 0 … S-1. Each is replayed
with PD + planned torques (k_v = k_p / 40 s) at 1 ms and 0.5 ms steps, on the robot's floor (μ = 0.6) and on the
slippery floor μ = 0.124 of ``rungait simulate --compare``. Per cell: F<t> for a fall at t [s] or "ok", and the total
foot yaw slip [deg] (sum over stance phases of |yaw change|).
"""

from __future__ import annotations

import argparse

import numpy as np

from rungait.gait import nominal_params
from rungait.sim import SimOptions
from rungait.sim.run import simulate_gait
from rungait.workflow import load_optimize_config, optimize_gait


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--gains", default="20,30,40,60")
    ap.add_argument("--floors", default="0.6,0.124")
    args = ap.parse_args()
    gaits = {"nominal": nominal_params()}
    for seed in range(args.seeds):
        cfg = load_optimize_config(None, {"seed": seed})
        gaits[f"optimised s{seed}"] = np.asarray(optimize_gait(cfg).best.trajectory.params[0])
    steps = (1e-3, 5e-4)
    print(f"{'k_p':>4} {'mu':>6} {'gait':<14} " + " ".join(f"{f'{1e3 * dt:g} ms':>16}" for dt in steps))
    for kp in (float(v) for v in args.gains.split(",")):
        for mu in (float(v) for v in args.floors.split(",")):
            falls = {name: 0 for name in gaits}
            yaw: dict[str, list[float]] = {name: [] for name in gaits}
            for name, x in gaits.items():
                cells = []
                for dt in steps:
                    s = simulate_gait(x, options=SimOptions(kp=kp, kv=kp / 40, timestep=dt, friction=mu)).summary
                    falls[name] += s["fell"]
                    yaw[name].append(s["total_abs_foot_yaw_deg"])
                    verdict = f"F{s['fall_time_s']:.2f}" if s["fell"] else "ok"
                    cells.append(f"{verdict:>6} {s['total_abs_foot_yaw_deg']:>5.0f} deg")
                print(f"{kp:>4g} {mu:>6g} {name:<14} " + " ".join(f"{c:>16}" for c in cells), flush=True)
            opt = [v for n, vs in yaw.items() if n != "nominal" for v in vs]
            print(f"{'':>4} {'':>6} {'summary':<14} nominal falls {falls['nominal']}/2, optimised falls "
                  f"{sum(v for n, v in falls.items() if n != 'nominal')}/{2 * args.seeds}; yaw slip optimised "
                  f"{min(opt):.0f}-{max(opt):.0f} deg, nominal {min(yaw['nominal']):.0f}-{max(yaw['nominal']):.0f}")


if __name__ == "__main__":
    main()
