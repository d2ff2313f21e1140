"""Experiment: stance-foot yaw slip in MuJoCo against the floor friction, nominal vs optimised gait, next to the
plan's critical friction. Not a test: it prints a table (about 30 s) and can draw it.

Run: ``.venv/bin/python benchmarks/sim_friction_sweep.py [--figure docs/figures/sim_friction_sweep.png]``.

The optimised gait is the best compromise of the default OBL-MOPSO run (seed 0), as in
``rungait simulate --compare``. Each gait is replayed with the default simulation options on floors of friction μ;
per floor: whether it fell, the total foot yaw slip (sum over stance phases of |yaw change|) and the largest
|yaw change| in one of the plan's stance phases. The plan's critical friction μ* (below it the planned yaw moment
exceeds the uniform-pressure limit) is printed for comparison.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.sim import SimOptions
from rungait.sim.run import simulate_gait
from rungait.workflow import critical_friction_coefficient, load_optimize_config, optimize_gait

FLOORS = (0.08, 0.1, 0.12, 0.14, 0.16, 0.2, 0.25, 0.3, 0.4, 0.6, 1.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", type=Path, default=None, help="also draw the sweep into this PNG")
    args = ap.parse_args()
    gaits = {"nominal": nominal_params(),
             "optimised": np.asarray(optimize_gait(load_optimize_config(None, {})).best.trajectory.params[0])}
    critical = {n: critical_friction_coefficient(evaluate_gaits(x)) for n, x in gaits.items()}
    print("planned critical friction: " + ", ".join(f"{n} {v:.3f}" for n, v in critical.items()))
    print(f"{'mu':>5} " + " ".join(f"{n + ': fell, total, max/phase [deg]':>42}" for n in gaits))
    table: dict[str, list[tuple[bool, float, float]]] = {n: [] for n in gaits}
    for mu in FLOORS:
        cells = []
        for name, x in gaits.items():
            s = simulate_gait(x, options=SimOptions(friction=mu)).summary
            planned = [abs(p["yaw_change_deg"]) for p in s["stance_phases"] if p["planned_contact_fraction"] > 0.5]
            table[name].append((s["fell"], s["total_abs_foot_yaw_deg"], max(planned, default=0.0)))
            fell, total, worst = table[name][-1]
            cells.append(f"{'yes' if fell else 'no':>4} {total:>8.1f} {worst:>8.1f}")
        print(f"{mu:>5g} " + " ".join(f"{c:>42}" for c in cells), flush=True)
    if args.figure is not None:
        from rungait.plots._mpl import pyplot

        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7, 4))
        for (name, rows), colour in zip(table.items(), ("tab:gray", "tab:green"), strict=True):
            ax.plot(FLOORS, [r[1] for r in rows], "o-", color=colour, label=f"{name}: total foot yaw slip")
            ax.plot(FLOORS, [r[2] for r in rows], "s--", color=colour, ms=4, label=f"{name}: largest in one stance")
            fell = [(mu, r[1]) for mu, r in zip(FLOORS, rows, strict=True) if r[0]]
            if fell:
                ax.plot(*zip(*fell, strict=True), "x", color="tab:red", ms=10, mew=2, ls="none",
                        label=f"{name}: fell")
            ax.axvline(critical[name], color=colour, ls=":", lw=1.5, label=f"{name}: planned μ* = {critical[name]:.3f}")
        ax.set_xscale("log")
        ax.set_xlabel("floor friction μ [-]")
        ax.set_ylabel("foot yaw slip [deg]")
        ax.set_title("MuJoCo replay: stance-foot yaw slip against floor friction")
        ax.legend(fontsize=7)
        fig.tight_layout()
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.figure, dpi=120)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
