"""Benchmark: the MuJoCo replay of the nominal run (3.2 s), against a bare ``mj_step`` loop in the same process.

Run: ``.venv/bin/python benchmarks/bench_sim.py [--repeats 3]``. Not a test: it prints a table.

For each setting (time step, controller, sole contact) it prints the best of ``--repeats`` wall times of
``replay`` (stepping, control and recording; the fall rule is switched off, so a run ends at the plan's end or when the
fallen trunk, which does not collide, sinks through the floor), its
real-time factor (simulated seconds per wall second), and its ratio to a bare loop of ``mj_step`` calls with the
same model, steps and servo commands and nothing recorded, which is the cost of MuJoCo alone. Settings are named by
their control period and plant step (the default: 1 ms control, 2 plant steps of 0.5 ms).
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import mujoco
import numpy as np

from _harness import best_of
from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot
from rungait.sim import Controller, Reference, SimOptions, build_model, reference_from_plan, replay


def bare_loop(m: mujoco.MjModel, ref: Reference, ctrl: np.ndarray, n: int, sub: int) -> None:
    """The same model and servo commands (planned torque + PD, each held over ``sub`` plant steps), with nothing
    recorded and no controller code."""
    d = mujoco.MjData(m)
    d.qpos[:] = ref.qpos0
    d.qvel[:] = ref.qvel0
    for s in range(n):
        d.ctrl[:] = ctrl[s]
        for _ in range(sub):
            mujoco.mj_step(m, d)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    robot = default_robot()
    settings = [
        ("1 / 0.5 ms, pd, 8x5 grid", SimOptions()),
        ("1 / 1 ms, pd, 8x5 grid", SimOptions(physics_substeps=1)),
        ("1 / 0.5 ms, computed-torque, 8x5 grid", SimOptions(controller=Controller.COMPUTED_TORQUE)),
        ("0.5 / 0.5 ms, pd, 8x5 grid", SimOptions(timestep=5e-4, physics_substeps=1)),
        ("1 / 0.5 ms, pd, 12x7 grid", SimOptions(sole_grid=(12, 7))),
        ("1 / 0.5 ms, pd, 4x3 grid", SimOptions(sole_grid=(4, 3))),
        ("1 / 0.5 ms, pd, box", SimOptions(sole_grid=None)),
    ]
    print(f"{'setting':<34} {'replay [s]':>10} {'RTF':>7} {'bare mj_step [s]':>17} {'replay/bare':>12}  "
          "fell at (default fall rule)")
    for name, opts in settings:
        opts = dataclasses.replace(opts, fall_height=1e-6, fall_tilt=math.pi)  # never stop early
        plan = evaluate_gaits(nominal_params(), robot, sample_rate=opts.sample_rate)
        ref = reference_from_plan(plan)
        rec = replay(ref, robot, opts)
        t_replay = best_of(lambda ref=ref, opts=opts: replay(ref, robot, opts), args.repeats, warmup=False)
        m = build_model(robot, opts)
        ctrl = ref.tau + opts.kp * ref.q + opts.kv * ref.qd
        steps = rec.t.shape[0] - 1
        t_bare = best_of(lambda m=m, ref=ref, ctrl=ctrl, steps=steps, sub=opts.physics_substeps: bare_loop(
            m, ref, ctrl, steps, sub), args.repeats)
        fell = replay(ref, robot, dataclasses.replace(opts, fall_height=0.5, fall_tilt=math.radians(45)))
        fall = f"{fell.fall_time:.3f} s" if fell.fell else "no fall"
        print(f"{name:<34} {t_replay:>10.3f} {rec.t[-1] / t_replay:>7.1f} {t_bare:>17.3f} {t_replay / t_bare:>12.2f}"
              f"  {fall}")


if __name__ == "__main__":
    main()
