"""Row-independent batch work on threads.

Every gait of a batch is computed on its own row: no quantity mixes rows (the compiled kernels loop over rows, the
numpy glue works along the other axes). So a batch can be split into row chunks that run at the same time, and the
result is the same, bit for bit, as one pass over the whole batch (tests/test_threads.py).

Why threads: the gait planner (:func:`rungait.gait.wholebody.resolve_base`) calls many small kernels whose batches
are below the threshold where a kernel's own parallel loop pays (``rungait.config``), between stretches of numpy
glue. Each kernel releases the GIL (``nogil=True``), so while one chunk's thread runs numpy, the other's runs a
kernel. Measured by ``benchmarks/bench_evaluate.py`` (README, *Performance*).

A chunk runs with one numba thread (the setting is thread-local), so the kernels never nest thread pools. The
split is off when the caller has one numba thread (``NUMBA_NUM_THREADS=1``, or ``numba.set_num_threads(1)``, as a
campaign's worker processes do) and for batches of fewer than :data:`MIN_ROWS_PER_THREAD` rows per thread. It uses
one chunk per numba thread; it was measured on 2 cores only (with more, the glue's share of the GIL limits it).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor, wait
from typing import TypeVar

__all__ = ["MIN_ROWS_PER_THREAD", "map_rows", "row_chunks"]

T = TypeVar("T")

#: fewest rows a thread is given: below it the per-call glue, which holds the GIL, outweighs what the split saves
#: (benchmarks/bench_evaluate.py, 2026-12-17, 2 cores, full evaluation at 100 Hz: batch 16 split in two 0.97–1.01x,
#: batch 24 1.10x, batch 40 1.17–1.22x, batch 400 1.18–1.21x; with the other core busy, batch 40 0.98x)
MIN_ROWS_PER_THREAD = 12

_lock = threading.Lock()
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_in_pool = threading.local()  # .active: this thread is one of the pool's


def row_chunks(n: int, threads: int) -> list[slice]:
    """Contiguous row slices covering ``range(n)``: ``threads`` of them (fewer if the rows are few), as even as
    possible, in order."""
    k = max(1, min(threads, n // MIN_ROWS_PER_THREAD))
    edges = [i * n // k for i in range(k + 1)]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def _submit(run: Callable[[slice], T], chunks: list[slice]) -> list[Future[T]] | None:
    """Submit every chunk to the process's pool (grown to ``len(chunks)`` threads if smaller: the old pool finishes
    what it holds), all under the lock, so that no other caller can replace the pool in between. None if the pool
    takes no work (the interpreter is shutting down: ``concurrent.futures`` stops its pools before it joins the
    other threads, or an ``atexit`` handler runs); then nothing was submitted."""
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size < len(chunks):
            if _pool is not None:
                _pool.shutdown(wait=False)
            _pool = ThreadPoolExecutor(max_workers=len(chunks), thread_name_prefix="rungait-rows")
            _pool_size = len(chunks)
        futures: list[Future[T]] = []
        try:
            for rows in chunks:
                futures.append(_pool.submit(run, rows))
        except RuntimeError:  # cannot schedule new futures after (interpreter) shutdown
            for f in futures:
                f.cancel()
            wait(futures)
            return None
        return futures


def _forget_pool() -> None:
    """In a forked child the parent's pool threads do not exist: start over."""
    global _pool, _pool_size, _lock
    _pool, _pool_size, _lock = None, 0, threading.Lock()


os.register_at_fork(after_in_child=_forget_pool)


def map_rows(fn: Callable[[slice], T], n: int) -> list[T]:
    """``fn`` on row chunks of a batch of ``n`` rows (:func:`row_chunks` for the caller's numba thread count), on
    threads of one numba thread each; the results in row order. ``fn`` must compute each row on its own. An
    exception in a chunk is raised here, after every chunk has finished (the first chunk's in row order).

    Runs inline, as one chunk, inside a pool thread (a chunk that raised its numba thread count and mapped again
    would otherwise wait on itself) and when the pool takes no work (at interpreter shutdown)."""
    import numba

    chunks = row_chunks(n, numba.get_num_threads())
    if len(chunks) == 1 or getattr(_in_pool, "active", False):
        return [fn(slice(0, n))]

    def run(rows: slice) -> T:
        _in_pool.active = True
        numba.set_num_threads(1)
        return fn(rows)

    futures = _submit(run, chunks)
    if futures is None:
        return [fn(slice(0, n))]
    wait(futures)
    return [f.result() for f in futures]
