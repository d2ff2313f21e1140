"""Benchmark: where the evaluation's work goes. How many whole-body evaluations each stage of one gait's evaluation
makes, what each costs on one thread, and what that implies for the speed targets of ``bench_evaluate.py``.

Run: ``.venv/bin/python benchmarks/work_census.py [--batch 40] [--repeats 5]``. Not a test: it prints a table.

The planner (:mod:`rungait.gait.wholebody`) and the evaluation call three compiled kernels on whole batches:

* leg motion (:func:`rungait.gait._kernels.leg_motion`): both legs' IK, Jacobian, q̇ and q̈ at one instant;
* Newton–Euler (:func:`rungait.dynamics.inverse_dynamics`): the tree's wrenches and torques at one instant;
* the base solve (:func:`rungait.gait._kernels.solve_base_nodes`): chord-Newton on the whole-body CoM, one leg IK
  pair and the tree's forward kinematics per CoM evaluation.

Each call is counted by the stage it was made from (the momentum loop, the stance-yaw loop, the base solve, the
regular samples, the contact-edge probes). Each kernel's cost per item is timed on one thread on a captured call of
the same batch; the remainder of the measured one-thread evaluation is everything else (splines, friction bounds,
the objectives' reductions, numpy glue).
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from typing import Any

import numba
import numpy as np

import rungait.dynamics.analysis as analysis
import rungait.gait.wholebody as wholebody
from _harness import best_of
from bench_evaluate import bare_pinocchio_loop
from rungait.allocator import tune_allocator
from rungait.gait import generate_gaits, nominal_params, param_bounds
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot

STAGES = ("momentum loop", "stance-yaw loop", "base solve", "regular samples", "contact-edge probes")


def _stage() -> str:
    """The stage of the evaluation the current kernel call was made from, read off the call stack."""
    names = []
    f = sys._getframe(2)
    while f is not None:
        names.append(f.f_code.co_name)
        f = f.f_back
    if "edge_check" in names:
        return "contact-edge probes"
    if "_stance_yaw" in names:
        return "stance-yaw loop"
    if "solve_base" in names:
        return "base solve"
    if "_resolve_base" in names:
        return "momentum loop"
    return "regular samples"


class Census:
    """Counts of kernel items per stage, and one captured call of each kernel to time."""

    def __init__(self) -> None:
        self.items: dict[tuple[str, str], int] = defaultdict(int)
        self.captured: dict[str, tuple[Any, tuple, dict, int]] = {}

    def wrap(self, module: Any, name: str, kernel: str, count: Any) -> None:
        fn = getattr(module, name)

        def counted(*args: Any, **kwargs: Any) -> Any:
            n = count(*args, **kwargs)
            self.items[(_stage(), kernel)] += n
            if n > self.captured.get(kernel, (None, (), {}, 0))[3]:  # keep the largest call, to time
                self.captured[kernel] = (fn, args, kwargs, n)
            return fn(*args, **kwargs)

        setattr(module, name, counted)


def _samples(base: Any, *_: Any, **__: Any) -> int:
    return int(np.prod(np.shape(base[0])[:-1]))


def _ne_samples(motion: Any, *_: Any, **kw: Any) -> int:
    q = motion.q if kw.get("cos_sin") is None else kw["cos_sin"][0]
    return int(np.prod(np.shape(q)[:-1]))


def _com_evaluations(target: Any, rot: Any, sole: Any, guess: Any, iterations: int, leg: Any, tree: Any,
                     inv: Any = None) -> int:
    nodes = int(np.prod(np.shape(target)[:-1]))
    return nodes * (int(iterations) + (3 if inv is None else 0))  # a fresh Jacobian: three more CoM evaluations


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    tune_allocator()
    robot = default_robot()
    lo, hi = param_bounds(robot)
    n = args.batch
    x = np.vstack([nominal_params(robot), lo + (hi - lo) * np.random.default_rng(0).random((n - 1, 6))])
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    evaluate_gaits(x, robot)  # compile and warm up
    t_eval = best_of(lambda: evaluate_gaits(x, robot), args.repeats) / n
    t_samples = generate_gaits(x, robot).t.size

    census = Census()
    census.wrap(wholebody, "leg_motion", "leg motion", _samples)
    census.wrap(wholebody, "inverse_dynamics", "Newton-Euler", _ne_samples)
    census.wrap(analysis, "inverse_dynamics", "Newton-Euler", _ne_samples)
    census.wrap(wholebody, "solve_base_nodes", "CoM evaluation", _com_evaluations)
    # (the regular samples' and the probes' leg motion goes through wholebody.joint_motion, which calls the same name)
    evaluate_gaits(x, robot)
    per_item = {}
    for kernel, (fn, a, kw, items) in census.captured.items():
        per_item[kernel] = best_of(lambda fn=fn, a=a, kw=kw: fn(*a, **kw), args.repeats) / items

    print(f"work census: batch {n}, {t_samples} regular samples per gait (100 Hz), one thread; kernel cost per "
          "item timed on the largest captured call")
    kernels = ("leg motion", "Newton-Euler", "CoM evaluation")
    print(f"{'stage':<22}" + "".join(f"{k + ' /gait':>22}" for k in kernels) + f"{'CPU [ms/gait]':>16}")
    total_kernel = 0.0
    stage_cost = {}
    for st in STAGES:
        counts = [census.items.get((st, k), 0) / n for k in kernels]
        cost = sum(c * per_item.get(k, 0.0) for c, k in zip(counts, kernels, strict=True))
        total_kernel += cost
        stage_cost[st] = cost
        print(f"{st:<22}" + "".join(f"{c:>22.0f}" for c in counts) + f"{cost * 1e3:>16.3f}")
    print(f"{'per item [µs]':<22}" + "".join(f"{per_item.get(k, 0.0) * 1e6:>22.3f}" for k in kernels))
    print(f"kernels {total_kernel * 1e3:.3f} ms of the measured {t_eval * 1e3:.3f} ms per gait on one thread; the "
          f"other {(t_eval - total_kernel) * 1e3:.3f} ms: splines, friction bounds, objectives, numpy glue")
    wb = sum(census.items.get((st, "Newton-Euler"), 0) for st in STAGES) / n
    print(f"whole-body dynamics evaluations per gait: {wb:.0f}, {wb / t_samples:.1f} per regular sample")

    try:
        traj = generate_gaits(nominal_params(robot), robot)
        t_bare = best_of(bare_pinocchio_loop(traj, robot), args.repeats)
    except ImportError:
        print("pinocchio not installed: the bare loop is not timed")
        return
    # the regular samples alone, their leg motion and Newton-Euler only, spread over every thread without loss
    floor = t_samples * (per_item["leg motion"] + per_item["Newton-Euler"]) / threads
    print(f"bare Pinocchio loop (rnea + centroidal momentum rate, one thread): {t_bare * 1e3:.3f} ms/gait; the "
          f"4x target leaves {t_bare / 4 * 1e3:.3f} ms/gait for the whole evaluation on {threads} threads")
    print(f"the regular samples' leg motion and Newton-Euler alone, on {threads} threads without loss: "
          f"{floor * 1e3:.3f} ms/gait = {t_bare / floor:.2f}x the bare loop, before any planning, probe or objective")
    planner = sum(stage_cost[st] for st in STAGES[:3]) / threads
    other = (t_eval - total_kernel) / threads
    print(f"the planner's kernels (momentum, stance yaw, base solve) on {threads} threads without loss: "
          f"{planner * 1e3:.3f} ms/gait; everything else outside the kernels, were it parallel too: "
          f"{other * 1e3:.3f} ms/gait")
    numba.set_num_threads(threads)


if __name__ == "__main__":
    main()
