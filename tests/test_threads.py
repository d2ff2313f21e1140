"""Row chunks on threads (rungait.threads): the split planner gives the same bits as one pass, the chunks cover
the batch in order, and every compiled kernel releases the GIL (else the threads would only take turns)."""

import importlib
import multiprocessing
import os
import pkgutil
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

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


def _run(code: str, threads: int = 2) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"), NUMBA_NUM_THREADS=str(threads))
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True,
                          timeout=300)


def test_callers_with_different_chunk_counts_never_find_the_pool_shut():
    """A caller that needs more threads replaces the pool; it cannot do so between another caller's submissions
    (each submission slowed by 10 ms here to widen any gap: the old code failed this with 'cannot schedule new
    futures after shutdown')."""
    out = _run("""
        import threading, time, numba
        from concurrent.futures import ThreadPoolExecutor
        import rungait.threads as th
        orig = ThreadPoolExecutor.submit
        def slow(self, *a, **k):
            time.sleep(0.01)
            return orig(self, *a, **k)
        ThreadPoolExecutor.submit = slow
        errors, done = [], []
        def caller(k):
            numba.set_num_threads(k)
            try:
                for _ in range(4):
                    done.append(sum(r.stop - r.start for r in th.map_rows(lambda r: r, 48)))
            except Exception as e:
                errors.append(repr(e))
        for _ in range(4):
            th._forget_pool()  # the pool starts small each round
            a, b = threading.Thread(target=caller, args=(2,)), threading.Thread(target=caller, args=(4,))
            a.start(); time.sleep(0.012); b.start(); a.join(); b.join()
        print(errors, len(done), set(done))
    """, threads=4)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[0] == "[] 32 {48}", out.stdout


def test_a_thread_still_running_at_interpreter_shutdown_evaluates_inline():
    """concurrent.futures stops taking work before the interpreter joins the other threads: a batch evaluated then
    (a non-daemon thread, an atexit handler) runs as one pass instead of failing."""
    out = _run("""
        import atexit, threading, time
        import numpy as np
        from rungait.gait import nominal_params
        from rungait.gait.generator import plan_gaits
        x = np.tile(nominal_params(), (24, 1))
        ref = plan_gaits(x).base.angles
        def late():
            time.sleep(1.0)
            print("thread", np.array_equal(plan_gaits(x).base.angles, ref), flush=True)
        atexit.register(lambda: print("atexit", np.array_equal(plan_gaits(x).base.angles, ref), flush=True))
        threading.Thread(target=late).start()
    """)
    assert out.returncode == 0, out.stderr
    assert "thread True" in out.stdout and "atexit True" in out.stdout, out.stdout + out.stderr


def test_a_chunk_that_maps_again_runs_it_inline():
    def inner(rows):
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)  # as if a chunk raised its thread count
        return threads.map_rows(lambda r: (r, threading.current_thread().name), 40)

    result = []
    guard = threading.Thread(target=lambda: result.append(threads.map_rows(inner, 40)), daemon=True)
    guard.start()
    guard.join(timeout=60)
    assert not guard.is_alive(), "a chunk mapping again waited on itself"
    for part in result[0]:
        assert len(part) == 1 and part[0][0] == slice(0, 40)
