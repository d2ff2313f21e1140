"""The timing harness the benchmarks share: run as scripts from this folder, they import it as ``_harness``."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

__all__ = ["best_of", "cpu_best_of"]


def best_of(fn: Callable[[], Any], repeats: int, warmup: bool = True,
            clock: Callable[[], float] = time.perf_counter) -> float:
    """The shortest wall time [s] (or ``clock`` time) of ``repeats`` calls of ``fn``, after one untimed call unless
    ``warmup`` is false (so that a numba kernel's compilation or a cache's first fill is not measured)."""
    if warmup:
        fn()
    best = math.inf
    for _ in range(repeats):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


def cpu_best_of(fn: Callable[[], Any], repeats: int, warmup: bool = True) -> float:
    """:func:`best_of` in the process's CPU time [s] (all threads): on a shared machine, the work done rather than
    the share of the cores it got."""
    return best_of(fn, repeats, warmup, clock=time.process_time)
