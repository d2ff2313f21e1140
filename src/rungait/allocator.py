"""Keep the evaluation's temporaries on the heap: glibc's allocator thresholds for the processes that evaluate gaits.

An evaluation of a batch allocates and frees many arrays of a few MB (one row per sample and gait). glibc serves
blocks above its mmap threshold (128 kB, adapting up to 32 MB) with ``mmap`` and returns them with ``munmap`` on
free, and it trims the heap top above 128 kB; every such block is then faulted in and zeroed by the kernel page by
page on its next use. Measured on the 2-core machine (one thread, 250 Hz): about 200–270 page faults and 0.4–0.5 ms
of system time per gait at batches of 40 and 100, 7–9 % of the evaluation, which this setting removes (0 faults);
``rungait reproduce`` spends it 37 million times (docs/model.md §13).

:func:`tune_allocator` raises the mmap threshold to 64 MB, the trim threshold to 128 MB and the top pad to 16 MB with
``mallopt``, so freed blocks are reused. Results do not change (the arithmetic is the same); a process may keep up
to about 128 MB more of freed memory. The command line calls it at start, and so does every campaign task (the
worker processes). Elsewhere (not Linux, not glibc) it does nothing. ``RUNGAIT_ALLOCATOR=default`` in the
environment turns it off.
"""

from __future__ import annotations

import ctypes
import os
import sys

__all__ = ["MMAP_THRESHOLD", "TOP_PAD", "TRIM_THRESHOLD", "tune_allocator"]

MMAP_THRESHOLD = 64 << 20  # [bytes] blocks up to this size come from the heap
TRIM_THRESHOLD = 128 << 20  # [bytes] free memory kept at the heap top before it is returned to the system
TOP_PAD = 16 << 20  # [bytes] extra heap requested at each growth
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3  # glibc's mallopt parameters (malloc.h)

_state: dict[str, bool | None] = {"tuned": None}


def tune_allocator() -> bool:
    """Set the thresholds once per process; True if they are in effect (glibc on Linux, not turned off)."""
    if _state["tuned"] is not None:
        return bool(_state["tuned"])
    ok = False
    if sys.platform.startswith("linux") and os.environ.get("RUNGAIT_ALLOCATOR", "").lower() != "default":
        try:
            libc = ctypes.CDLL("libc.so.6")
            mallopt = libc.mallopt
        except (OSError, AttributeError):  # musl or another libc: leave its allocator alone
            mallopt = None
        if mallopt is not None:
            mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
            ok = all(mallopt(p, v) == 1 for p, v in ((_M_MMAP_THRESHOLD, MMAP_THRESHOLD),
                                                     (_M_TRIM_THRESHOLD, TRIM_THRESHOLD), (_M_TOP_PAD, TOP_PAD)))
    _state["tuned"] = ok
    return ok
