"""Benchmark: the numpy leg IK + joint rates (``leg_ik`` then ``leg_rates``) against the compiled ``leg_ik_rates``.

Run: ``.venv/bin/python benchmarks/bench_leg_kernel.py [--gaits 100] [--repeats 5]``. Not a test: it prints a table.

The inputs are the real ones: ``generate_gaits`` is run once on the nominal gait plus random gaits within the
parameter bounds, and the arguments of its final ``leg_ik`` / ``leg_rates`` calls (the (N, T, 2) leg-samples) are
recorded. Both implementations then run on exactly those arrays in this process, after a warm-up call (which
also loads or compiles the numba kernel), best of ``--repeats``. The kernel is timed with all numba threads and
with one, and the largest deviation from numpy is printed. Wall-clock and process CPU time are both reported.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

import rungait.gait.generator as generator
from rungait.gait import generate_gaits, nominal_params, param_bounds
from rungait.gait._kernels import leg_ik_rates
from rungait.gait.ik import leg_ik, leg_rates
from rungait.robot import default_robot


def recorded_leg_inputs(n_gaits: int, seed: int = 0) -> dict[str, Any]:
    """ankle, foot_rot, twist, twist_rate (N, T, 2, …) and the link lengths, as ``generate_gaits`` passes them."""
    robot = default_robot()
    lo, hi = param_bounds(robot)
    rng = np.random.default_rng(seed)
    x = np.vstack([nominal_params(robot), lo + (hi - lo) * rng.random((n_gaits - 1, 6))])
    calls: dict[str, Any] = {}
    orig_ik, orig_rates = generator.leg_ik, generator.leg_rates

    def spy_ik(ankle: np.ndarray, foot_rot: np.ndarray, thigh: float, shank: float) -> Any:
        calls["ik"] = (ankle, foot_rot, thigh, shank)  # the last call is the one feeding leg_rates
        return orig_ik(ankle, foot_rot, thigh, shank)

    def spy_rates(q: np.ndarray, twist: np.ndarray, twist_rate: np.ndarray, thigh: float, shank: float) -> Any:
        calls["rates"] = (twist, twist_rate)
        return orig_rates(q, twist, twist_rate, thigh, shank)

    generator.leg_ik, generator.leg_rates = spy_ik, spy_rates  # type: ignore[assignment]
    try:
        generate_gaits(x, robot)
    finally:
        generator.leg_ik, generator.leg_rates = orig_ik, orig_rates
    ankle, foot_rot, thigh, shank = calls["ik"]
    twist, twist_rate = calls["rates"]
    return {"ankle": ankle, "foot_rot": foot_rot, "twist": twist, "twist_rate": twist_rate,
            "thigh": thigh, "shank": shank}


def numpy_path(d: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    ik = leg_ik(d["ankle"], d["foot_rot"], d["thigh"], d["shank"])
    qd, qdd = leg_rates(ik.q, d["twist"], d["twist_rate"], d["thigh"], d["shank"])
    return ik.q, qd, qdd, ik.reach_violation


def kernel_path(d: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return leg_ik_rates(d["ankle"], d["foot_rot"], d["twist"], d["twist_rate"], d["thigh"], d["shank"])


def best_of(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Best wall-clock and best process CPU time [s] (all threads) of ``repeats`` calls, after a warm-up call."""
    fn()  # warm-up: caches, thread pool, numba compilation or cache load
    wall, cpu = np.inf, np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gaits", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    d = recorded_leg_inputs(args.gaits)
    shape = d["ankle"].shape[:-1]
    m = int(np.prod(shape))
    print(f"leg-samples: {shape} = {m}; numba threads: {numba.get_num_threads()}")

    t_np = best_of(lambda: numpy_path(d), args.repeats)
    t_k = best_of(lambda: kernel_path(d), args.repeats)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        t_k1 = best_of(lambda: kernel_path(d), args.repeats)
    finally:
        numba.set_num_threads(threads)

    ref, out = numpy_path(d), kernel_path(d)
    # per sample, normwise: max_j |Δx_j| / max(1, max_j |x_j|). Componentwise is meaningless for the small entries of
    # the huge q̈ on the reach shell, where J is ill-conditioned (cond ≈ 1e4) and both solves are only cond·ε-accurate.
    dev = [float(np.max(np.abs(o - r).reshape(m, -1).max(-1) / np.maximum(1.0, np.abs(r).reshape(m, -1).max(-1))))
           for o, r in zip(out, ref, strict=True)]
    on_shell = float(np.mean(ref[3] > 0))

    # CPU time too: on a shared machine the wall-clock ratio moves with the load, the CPU-time ratio much less
    print(f"{'implementation':<34}{'wall [ms]':>11}{'per sample [µs]':>17}{'speed-up':>10}{'CPU [ms]':>10}"
          f"{'CPU speed-up':>14}")
    for name, (w, c) in (("numpy leg_ik + leg_rates", t_np), (f"leg_ik_rates, {threads} threads", t_k),
                         ("leg_ik_rates, 1 thread", t_k1)):
        print(f"{name:<34}{1e3 * w:>11.2f}{1e6 * w / m:>17.3f}{t_np[0] / w:>9.1f}×"
              f"{1e3 * c:>10.2f}{t_np[1] / c:>13.1f}×")
    print("max per-sample |kernel − numpy|∞ / max(1, |numpy|∞): q {:.1e}, qd {:.1e}, qdd {:.1e}, "
          "reach_violation {:.1e}".format(*dev))
    print(f"leg-samples projected onto the reach shell: {100 * on_shell:.1f} %")


if __name__ == "__main__":
    main()
