"""Experiment: stance-foot yaw slip in MuJoCo against the floor friction, nominal vs optimised gait, next to the
plan's critical friction, open loop (``pd``) and closed loop (``wbc``). Not a test: it prints a table (about 30 s for
``pd``, about 2 minutes for ``wbc``) and can draw it.

Run: ``.venv/bin/python benchmarks/sim_friction_sweep.py [--controllers pd,wbc] [--optimised PARAMS]
[--figure docs/figures/sim_friction_sweep.png]``.

The optimised gait is the best compromise of the default OBL-MOPSO run (seed 0), as in
``rungait simulate --compare``. Each gait is replayed with the default simulation options (and the given
controller) on floors of friction μ, plus a floor of 1.1× its own planned critical friction μ* (``evaluate --json``
``critical_friction``, the default rigid-sole model at 1 kHz: below μ* the planned yaw moment exceeds what a rigid
flat sole on the plant's contact points holds at the planned CoP; the issue's acceptance floor) and a floor of
1.1× the critical friction with the uniform-pressure (``pivot``) limit, μ*_pivot. Per floor: whether it fell,
the total foot yaw slip (sum over stance phases of |yaw change|) and the largest |yaw| excursion of a stance foot
within one stance phase (``max_abs_foot_yaw_deg``). The floor μ is also the μ of the plan's and the controller's
friction limit.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot
from rungait.sim import SimOptions
from rungait.sim.run import simulate_gait
from rungait.workflow import critical_friction_coefficient, load_optimize_config, optimize_gait

FLOORS = (0.08, 0.1, 0.12, 0.14, 0.16, 0.2, 0.25, 0.3, 0.4, 0.6, 1.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", type=Path, default=None, help="also draw the sweep into this PNG")
    ap.add_argument("--controllers", default="pd,wbc")
    ap.add_argument("--optimised", default="", help="the optimised gait's six parameters (default: optimise, seed 0)")
    args = ap.parse_args()
    opt = (np.array([float(v) for v in args.optimised.split(",")]) if args.optimised
           else np.asarray(optimize_gait(load_optimize_config(None, {})).best.trajectory.params[0]))
    gaits = {"nominal": nominal_params(), "optimised": opt}
    robot = default_robot()
    rate = SimOptions().sample_rate
    critical = {n: critical_friction_coefficient(evaluate_gaits(x, robot, sample_rate=rate)) for n, x in gaits.items()}
    print("planned critical friction (rigid sole, 1 kHz): " + ", ".join(f"{n} {v:.3f}" for n, v in critical.items()))
    pivot = {n: critical_friction_coefficient(evaluate_gaits(x, robot, sample_rate=rate, friction_model="pivot"))
             for n, x in gaits.items()}
    print("uniform-pressure critical friction: " + ", ".join(f"{n} {v:.3f}" for n, v in pivot.items()))
    controllers = args.controllers.split(",")
    table: dict[tuple[str, str], list[tuple[float, bool, float, float]]] = {}
    for ctrl in controllers:
        print(f"\ncontroller {ctrl}")
        print(f"{'mu':>6} " + " ".join(f"{n + ': fell, total, max/stance [deg]':>42}" for n in gaits))
        floors = sorted(set(FLOORS) | {round(1.1 * c, 4) for c in (*critical.values(), *pivot.values())})
        for mu in floors:
            cells = []
            for name, x in gaits.items():
                s = simulate_gait(x, options=SimOptions(friction=mu, controller=ctrl)).summary
                row = (mu, bool(s["fell"]), float(s["total_abs_foot_yaw_deg"]), float(s["max_abs_foot_yaw_deg"]))
                table.setdefault((ctrl, name), []).append(row)
                tag = (" <- 1.1 mu*" if abs(mu - round(1.1 * critical[name], 4)) < 1e-9 else
                       " <- 1.1 mu*_pivot" if abs(mu - round(1.1 * pivot[name], 4)) < 1e-9 else "")
                cells.append(f"{'yes' if row[1] else 'no':>4} {row[2]:>8.1f} {row[3]:>8.1f}{tag}")
            print(f"{mu:>6g} " + " ".join(f"{c:>42}" for c in cells), flush=True)
    if args.figure is not None:
        from rungait.plots._mpl import pyplot

        plt = pyplot()
        fig, axes = plt.subplots(1, len(controllers), figsize=(6.5 * len(controllers), 4.2), squeeze=False,
                                 sharey=True)
        for ax, ctrl in zip(axes[0], controllers, strict=True):
            for name, colour in zip(gaits, ("tab:gray", "tab:green"), strict=True):
                rows = table[(ctrl, name)]
                mus = [r[0] for r in rows]
                ax.plot(mus, [r[2] for r in rows], "o-", color=colour, label=f"{name}: total foot yaw slip")
                ax.plot(mus, [r[3] for r in rows], "s--", color=colour, ms=4,
                        label=f"{name}: largest in one stance")
                fell = [(r[0], r[2]) for r in rows if r[1]]
                if fell:
                    ax.plot(*zip(*fell, strict=True), "x", color="tab:red", ms=10, mew=2, ls="none",
                            label=f"{name}: fell")
                ax.axvline(critical[name], color=colour, ls=":", lw=1.5,
                           label=f"{name}: planned μ* = {critical[name]:.3f} (rigid sole)")
                ax.axvline(pivot[name], color=colour, ls="--", lw=1.0,
                           label=f"{name}: uniform-pressure μ* = {pivot[name]:.3f}")
            ax.axhline(1.0, color="k", lw=0.8, ls="-.", label="1° (acceptance)")
            ax.set_xscale("log")
            ax.set_yscale("symlog", linthresh=1.0)
            ax.set_xlabel("floor friction μ [-]")
            ax.set_title({"pd": "open loop (pd: planned torques + servos)",
                          "wbc": "closed loop (wbc: whole-body QP)"}.get(ctrl, ctrl))
            ax.legend(fontsize=6)
        axes[0][0].set_ylabel("foot yaw slip [deg]")
        fig.suptitle("MuJoCo replay: stance-foot yaw slip against floor friction")
        fig.tight_layout()
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.figure, dpi=120)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
