"""The timing harness the benchmarks share: run as scripts from this folder, they import it as ``_harness``."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

__all__ = ["best_of"]


def best_of(fn: Callable[[], Any], repeats: int, warmup: bool = True) -> float:
    """The shortest wall time [s] of ``repeats`` calls of ``fn``, after one untimed call unless ``warmup`` is false
    (so that a numba kernel's compilation or a cache's first fill is not measured)."""
    if warmup:
        fn()
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
