"""Row chunks on threads (rungait.threads): the split planner gives the same bits as one pass, the chunks cover
the batch in order, and every compiled kernel releases the GIL (else the threads would only take turns)."""

import importlib
import multiprocessing
import pkgutil
import threading

import numba
import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import rungait
from rungait import threads
from rungait.gait import nominal_params, param_bounds
from rungait.gait.com import plan_com
from rungait.gait.generator import plan_gaits
from rungait.gait.params import as_param_batch
from rungait.gait.timeline import GaitOptions, plan_timeline
from rungait.robot import default_robot

ROBOT = default_robot()


def _batch(n: int) -> np.ndarray:
    lo, hi = param_bounds(ROBOT)
    return np.vstack([nominal_params(ROBOT), lo + (hi - lo) * np.random.default_rng(3).random((n - 1, 6))])


@pytest.mark.parametrize(("n", "k", "sizes"), [(1, 2, [1]), (23, 2, [23]), (24, 2, [12, 12]), (41, 2, [20, 21]),
                                               (41, 4, [13, 14, 14]), (100, 8, [12, 13] * 4), (40, 1, [40])])
def test_row_chunks_cover_the_batch_in_order(n, k, sizes):
    chunks = threads.row_chunks(n, k)
    assert [c.stop - c.start for c in chunks] == sizes
    assert chunks[0].start == 0 and chunks[-1].stop == n
    assert all(a.stop == b.start for a, b in zip(chunks[:-1], chunks[1:], strict=True))


def test_map_rows_runs_chunks_on_one_numba_thread_each_and_keeps_the_order():
    seen = threads.map_rows(lambda rows: (rows, threading.current_thread().name, numba.get_num_threads()), 40)
    if numba.get_num_threads() == 1:
        assert [s[0] for s in seen] == [slice(0, 40)] and seen[0][1] == threading.current_thread().name
        return
    assert [s[0] for s in seen] == threads.row_chunks(40, numba.get_num_threads())
    assert all(name.startswith("rungait-rows") and one == 1 for _, name, one in seen)
    assert numba.get_num_threads() > 1  # the caller's setting is its own


def test_map_rows_is_inline_with_one_numba_thread():
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        seen = threads.map_rows(lambda rows: (rows, threading.current_thread().name), 400)
    finally:
        numba.set_num_threads(before)
    assert seen == [(slice(0, 400), threading.current_thread().name)]


def test_an_exception_in_a_chunk_reaches_the_caller():
    def fail(rows):
        if rows.start > 0 or numba.get_num_threads() == 1:
            raise ValueError(f"rows {rows.start}:{rows.stop}")
        return rows

    with pytest.raises(ValueError, match="rows"):
        threads.map_rows(fail, 40)


def _child(queue):
    queue.put([c.stop - c.start for c in threads.map_rows(lambda rows: rows, 40)])


def test_a_forked_child_gets_a_pool_of_its_own():
    threads.map_rows(lambda rows: rows, 40)  # the parent's pool exists
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_child, args=(queue,))
    child.start()
    child.join(timeout=120)
    assert child.exitcode == 0, "the child hung or failed on the parent's pool threads"
    assert sum(queue.get(timeout=5)) == 40


def test_the_split_planner_gives_the_bits_of_one_pass():
    x = _batch(24)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = plan_gaits(x, ROBOT)
    finally:
        numba.set_num_threads(before)
    split = plan_gaits(x, ROBOT)
    for f in ("nodes", "pos", "angles", "breaks"):
        np.testing.assert_array_equal(getattr(split.base, f), getattr(one.base, f))
    a, b = one.sample(), split.sample()
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.base_ang_acc, b.base_ang_acc)
    assert np.isfinite(a.q[0]).all() and np.abs(a.q[0]).max() > 0.1  # a real gait, not zeros


def test_the_rows_of_a_timeline_and_a_com_plan_are_those_of_the_rows_alone():
    opts = GaitOptions()
    x = as_param_batch(_batch(10), opts.step_time, ROBOT)
    tl = plan_timeline(x, ROBOT, opts)
    com = plan_com(x, ROBOT, opts, tl)
    rows = slice(3, 7)
    tl_r, com_r = plan_timeline(x[rows], ROBOT, opts), plan_com(x[rows], ROBOT, opts, tl.rows(rows))
    part = tl.rows(rows)
    for f in ("bounds", "kind", "stance_foot", "flight_time", "stance_time"):
        np.testing.assert_array_equal(getattr(part, f), getattr(tl_r, f))
    for mine, alone in zip(part.contacts, tl_r.contacts, strict=True):
        for c, d in zip(mine, alone, strict=True):
            np.testing.assert_array_equal(np.stack([c.start, c.end, c.x]), np.stack([d.start, d.end, d.x]))
    for f in ("bounds", "coef", "landing_offset", "takeoff_offset", "step_mismatch", "stance_dip"):
        np.testing.assert_array_equal(getattr(com.rows(rows), f), getattr(com_r, f))


def test_every_compiled_kernel_releases_the_gil():
    kernels = {}
    for info in pkgutil.walk_packages(rungait.__path__, "rungait."):
        if info.name.startswith(("rungait.cli", "rungait.commands", "rungait.__main__")):
            continue
        mod = importlib.import_module(info.name)
        kernels.update({f"{info.name}.{k}": bool(v.targetoptions.get("nogil")) for k, v in vars(mod).items()
                        if isinstance(v, CPUDispatcher) and v.__module__ == info.name})
    assert len(kernels) >= 60  # the walk found the kernels (68 in 11 modules on 2026-12-17)
    assert [k for k, nogil in kernels.items() if not nogil] == []


def test_callers_on_threads_of_their_own_share_the_pool_and_get_their_own_bits():
    """Two callers at once (a threaded Dask worker, a user's thread pool): their chunks queue on one pool, nothing
    waits on itself, and each gets what it gets alone."""
    from concurrent.futures import ThreadPoolExecutor

    xa, xb = _batch(24), _batch(30)[::-1].copy()
    alone = [plan_gaits(x, ROBOT).base.angles for x in (xa, xb)]
    with ThreadPoolExecutor(2) as callers:
        both = list(callers.map(lambda x: plan_gaits(x, ROBOT).base.angles, (xa, xb)))
    for a, b in zip(alone, both, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.abs(alone[0]).max() > 0.01  # real trunk angles
