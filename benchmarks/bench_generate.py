"""Benchmark: ``generate_gaits`` (compiled kernels) against the numpy pipeline it replaced, in the same process.

Run: ``.venv/bin/python benchmarks/bench_generate.py [--repeats 5]``. Not a test: it prints a table.

For batches of 1, 40 and 400 gaits (the nominal gait, then random parameters inside ``param_bounds``) at the
default 481 samples, the best of ``--repeats`` wall times per gait of ``generator._reference_generate_gaits``
(numpy) and ``generate_gaits``, their ratio, and the largest absolute difference over every output array.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from rungait.gait import generate_gaits, nominal_params, param_bounds
from rungait.gait.generator import _reference_generate_gaits

FIELDS = ("base_pos", "base_rot", "base_quat", "base_lin_vel", "base_ang_vel", "base_lin_acc", "base_ang_acc", "q",
          "qd", "qdd", "contact", "sole_pos", "sole_vel", "sole_acc", "reach_violation", "knot_times", "flight_time")


def best_of(fn, repeats: int) -> float:
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    lo, hi = param_bounds()
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    generate_gaits(nominal_params())
    print(f"generate_gaits: first call {time.perf_counter() - t0:.2f} s (numba compile or cache load), "
          f"numba threads = {numba.get_num_threads()}")
    print(f"{'batch':>6} {'numpy [ms/gait]':>16} {'compiled [ms/gait]':>19} {'speed-up':>9} {'max |diff|':>11}")
    for n in (1, 40, 400):
        x = np.vstack([nominal_params(), lo + (hi - lo) * rng.random((n - 1, 6))])
        reps = args.repeats if n < 400 else max(2, args.repeats // 2)
        t_ref = best_of(lambda x=x: _reference_generate_gaits(x), reps) / n
        t_new = best_of(lambda x=x: generate_gaits(x), reps) / n
        a, b = generate_gaits(x), _reference_generate_gaits(x)
        diff = max(float(np.max(np.abs(np.asarray(getattr(a, f), float) - np.asarray(getattr(b, f), float))))
                   for f in FIELDS)
        print(f"{n:>6} {t_ref * 1e3:>16.3f} {t_new * 1e3:>19.3f} {t_ref / t_new:>8.1f}x {diff:>11.1e}")


if __name__ == "__main__":
    main()
