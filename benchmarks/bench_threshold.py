"""Benchmark: the thread-pool thresholds of the compiled kernels (``PARALLEL_MIN_SAMPLES`` and ``PARALLEL_MIN_NODES``).

Run: ``.venv/bin/python benchmarks/bench_threshold.py [--batches 1 10 40 400] [--repeats 6] [--busy]``. Not a test: it
prints a table. ``--busy`` keeps one core busy with a spinning process while it measures (a second job on the
machine).

Below a threshold's count of samples (or planning nodes) per thread a kernel runs its serial loop. The planner calls
its kernels on a few thousand nodes at a time (40 gaits × 65 flight or 48 stance nodes), so a threshold above that
leaves the planner on one thread. Each setting is timed on the same batches, interleaved round by round so that a
drift of the machine's speed falls on every setting alike; the table gives the best and the median of the rounds
(full evaluation, wall time per gait). Results do not depend on the setting (each sample writes only its own rows;
tests/test_dynamics_physics.py checks the split).
"""

from __future__ import annotations

import argparse
import importlib
import multiprocessing
import time

import numba
import numpy as np

from rungait.allocator import tune_allocator
from rungait.gait import nominal_params, param_bounds
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot

#: the modules that read the thresholds at call time
_MODULES = ("rungait.gait._kernels", "rungait.dynamics.newton_euler", "rungait.dynamics.friction",
            "rungait.dynamics._post", "rungait.objectives")
SETTINGS = ((4096, 1024), (1024, 256), (256, 64), (64, 16))


def set_thresholds(samples: int, nodes: int) -> None:
    for name in _MODULES:
        mod = importlib.import_module(name)
        if hasattr(mod, "PARALLEL_MIN_SAMPLES"):
            mod.PARALLEL_MIN_SAMPLES = samples
        if hasattr(mod, "PARALLEL_MIN_NODES"):
            mod.PARALLEL_MIN_NODES = nodes


def _spin(seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 10, 40, 400])
    ap.add_argument("--repeats", type=int, default=6)
    ap.add_argument("--busy", action="store_true", help="keep one core busy with a spinning process meanwhile")
    args = ap.parse_args()
    spinner = None
    if args.busy:
        spinner = multiprocessing.get_context("spawn").Process(target=_spin, args=(3600.0,), daemon=True)
        spinner.start()
    tune_allocator()
    robot = default_robot()
    lo, hi = param_bounds(robot)
    rng = np.random.default_rng(0)
    print(f"thread-pool thresholds, numba threads = {numba.get_num_threads()}"
          f"{', one core kept busy' if spinner else ''}: full evaluation at 100 Hz, wall time [ms/gait], best / median "
          "of the interleaved rounds")
    print(f"{'batch':>6} " + " ".join(f"{f'{s}/{n}':>16}" for s, n in SETTINGS))
    for b in args.batches:
        x = np.vstack([nominal_params(robot), lo + (hi - lo) * rng.random((b - 1, 6))])
        times: dict[tuple[int, int], list[float]] = {s: [] for s in SETTINGS}
        for s in SETTINGS:  # warm up: compile every variant, fill the caches
            set_thresholds(*s)
            evaluate_gaits(x, robot)
        rounds = args.repeats if b < 400 else max(2, args.repeats // 2)
        for _ in range(rounds):
            for s in SETTINGS:
                set_thresholds(*s)
                t0 = time.perf_counter()
                evaluate_gaits(x, robot)
                times[s].append((time.perf_counter() - t0) / b)
        print(f"{b:>6} " + " ".join(f"{min(v) * 1e3:>7.3f} / {np.median(v) * 1e3:>6.3f}" for v in times.values()))
    if spinner is not None:
        spinner.terminate()


if __name__ == "__main__":
    main()
