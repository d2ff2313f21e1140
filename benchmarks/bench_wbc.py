"""Benchmark: the whole-body controller's replay speed at 1 kHz, and its QP solved by DAQP, proxsuite and qpsolvers.

Run: ``.venv/bin/python benchmarks/bench_wbc.py [--repeats 3] [--gait nominal|PARAMS]``. Not a test: it prints tables.

1. **Replay.** ``replay`` of the planned run with ``--controller wbc`` (1 kHz control, 2 plant steps of 0.5 ms,
   8 × 5 sole grid, fall rule off so every run is the whole plan): the best of ``--repeats`` loop wall times, the
   real-time factor (simulated seconds per wall second; ≥ 1 is real time), the per-step cost split into building the
   QP (Pinocchio + numpy), solving it and the rest (MuJoCo, recording), and the one-off set-up (the plan's
   centroidal targets from Pinocchio).
2. **Solvers.** Every QP of one replay (as built at the replayed states) solved again by each candidate: DAQP
   (dense dual active set, cold start), proxsuite dense (cold: a new solver per QP; warm: one solver per contact
   configuration, ``update`` + warm start from the previous result) and qpsolvers' ``solve_qp`` front end to
   DAQP. Per solver: median and 99th-percentile time, failures, the largest constraint violation and the largest
   distance of its solution from DAQP's. TSID is not in the table: see docs/simulation.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time

import numpy as np

from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot
from rungait.sim import SimOptions, reference_from_plan, replay
from rungait.sim import wbc as wbc_module
from rungait.sim.wbc import QPProblem


def violation(p: QPProblem, x: np.ndarray) -> float:
    cx = p.C @ x
    return float(max(np.abs(p.A @ x - p.b).max(), np.max(p.lower - cx, initial=0.0), np.max(cx - p.upper, initial=0.0)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--gait", default="nominal", help="'nominal' or six comma-separated gait parameters")
    args = ap.parse_args()
    robot = default_robot()
    x = nominal_params() if args.gait == "nominal" else np.array([float(v) for v in args.gait.split(",")])
    opts = dataclasses.replace(SimOptions(controller="wbc"), fall_height=1e-6, fall_tilt=math.pi)
    ref = reference_from_plan(evaluate_gaits(x, robot, sample_rate=opts.sample_rate))

    # 1. the replay, with the time spent building and solving the QP
    build_time: list[float] = []
    orig_build = wbc_module.WholeBodyController.build

    def timed_build(self, *a, **k):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = orig_build(self, *a, **k)
        build_time.append(time.perf_counter() - t0)
        return out

    wbc_module.WholeBodyController.build = timed_build  # type: ignore[method-assign]
    best = None
    for _ in range(args.repeats):
        build_time.clear()
        t0, c0 = time.perf_counter(), time.process_time()
        rec = replay(ref, robot, opts)
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
        if best is None or rec.wall_time < best[0].wall_time:
            best = (rec, total, float(np.sum(build_time)), cpu)
    wbc_module.WholeBodyController.build = orig_build  # type: ignore[method-assign]
    assert best is not None
    rec, total, t_build, cpu = best
    steps = rec.qp_solve_times.size
    t_solve = float(rec.qp_solve_times.sum())
    print(f"replay of {rec.t[-1]:.2f} s at 1 kHz ({steps} QPs), best of {args.repeats}: loop {rec.wall_time:.3f} s, "
          f"real-time factor {rec.real_time_factor:.2f}; set-up {total - rec.wall_time:.3f} s; CPU time of set-up + "
          f"loop {cpu:.3f} s (real-time factor by CPU time {rec.t[-1] / cpu:.2f}); load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"  per step: build {1e6 * t_build / steps:.0f} us, solve {1e6 * t_solve / steps:.0f} us (median "
          f"{1e6 * np.median(rec.qp_solve_times):.0f}, p99 {1e6 * np.percentile(rec.qp_solve_times, 99):.0f}), "
          f"rest {1e6 * (rec.wall_time - t_build - t_solve) / steps:.0f} us; QP failures {rec.qp_failures}")

    # 2. the same QPs through each solver
    problems: list[QPProblem] = []
    orig_solve = wbc_module.WholeBodyController.solve

    def keep(self, prob):  # type: ignore[no-untyped-def]
        problems.append(prob)
        return orig_solve(self, prob)

    wbc_module.WholeBodyController.solve = keep  # type: ignore[method-assign]
    replay(ref, robot, opts)
    wbc_module.WholeBodyController.solve = orig_solve  # type: ignore[method-assign]
    import daqp
    import proxsuite
    import qpsolvers

    dense = proxsuite.proxqp.dense

    def run_daqp(p: QPProblem) -> np.ndarray | None:
        return wbc_module._solve_daqp(daqp, p)

    def run_prox_cold(p: QPProblem) -> np.ndarray | None:
        qp = dense.QP(p.H.shape[0], p.A.shape[0], p.C.shape[0])
        qp.settings.eps_abs = 1e-7
        qp.settings.eps_rel = 0.0
        qp.init(p.H, p.g, p.A, p.b, p.C, p.lower, p.upper)
        qp.solve()
        ok = qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        return np.array(qp.results.x) if ok else None

    warm: dict = {}

    def run_prox_warm(p: QPProblem) -> np.ndarray | None:
        qp = warm.get(p.active)
        if qp is None:
            qp = dense.QP(p.H.shape[0], p.A.shape[0], p.C.shape[0])
            qp.settings.eps_abs = 1e-7
            qp.settings.eps_rel = 0.0
            qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.init(p.H, p.g, p.A, p.b, p.C, p.lower, p.upper)
            warm[p.active] = qp
        else:
            qp.update(p.H, p.g, p.A, p.b, p.C, p.lower, p.upper)
        qp.solve()
        ok = qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        return np.array(qp.results.x) if ok else None

    def run_qpsolvers(p: QPProblem) -> np.ndarray | None:
        fin_hi, fin_lo = np.isfinite(p.upper), np.isfinite(p.lower)
        G = np.vstack([p.C[fin_hi], -p.C[fin_lo]])
        h = np.concatenate([p.upper[fin_hi], -p.lower[fin_lo]])
        return qpsolvers.solve_qp(p.H, p.g, G, h, p.A, p.b, solver="daqp")

    ref_x = [run_daqp(p) for p in problems]
    sizes = sorted({p.H.shape[0] for p in problems})
    print(f"\n{len(problems)} QPs of {sizes} variables; DAQP failed on {sum(x is None for x in ref_x)}")
    print(f"{'solver':<34} {'median [us]':>11} {'p99 [us]':>9} {'failures':>9} {'max violation':>14} "
          f"{'max |x - x_daqp|':>17}")
    for name, fn in (("daqp 0.11 (dense active set)", run_daqp), ("proxsuite 0.8 dense, cold", run_prox_cold),
                     ("proxsuite 0.8 dense, warm start", run_prox_warm), ("qpsolvers 4.13 -> daqp", run_qpsolvers)):
        times, fails, viol, dist = [], 0, 0.0, 0.0
        warm.clear()
        for p, xr in zip(problems, ref_x, strict=True):
            t0 = time.perf_counter()
            xs = fn(p)
            times.append(time.perf_counter() - t0)
            if xs is None:
                fails += 1
                continue
            viol = max(viol, violation(p, xs))
            if xr is not None:
                dist = max(dist, float(np.abs(xs - xr).max()))
        t = 1e6 * np.array(times)
        print(f"{name:<34} {np.median(t):>11.0f} {np.percentile(t, 99):>9.0f} {fails:>9d} {viol:>14.2e} {dist:>17.2e}")


if __name__ == "__main__":
    main()
