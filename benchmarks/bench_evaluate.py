"""Benchmark: full batched evaluation (gait generation + dynamics + objectives) against a per-sample Pinocchio loop.

Run: ``.venv/bin/python benchmarks/bench_evaluate.py [--repeats 5]``. Not a test: it prints a table.

* ``evaluate_gaits`` of the default 3.2 s procedure at 100 Hz for batches of 1, 40 and 400, timed whole and split
  into gait generation (which includes the momentum solve: the base from the CoM and the trunk from the angular
  momentum at the planning nodes) and dynamics + objectives (best of ``--repeats``).
* The reference: one gait's torques (contact wrench mapped through the stance foot's Jacobian), ground wrench,
  ZMP, M_z and joint power from a Python loop over its samples calling Pinocchio (``rnea``,
  ``computeJointJacobians``, ``computeCentroidalMomentumTimeVariation``); the q, v, a arrays are prepared outside
  the timed loop, so the loop is charged for the dynamics only.
* A second reference: a bare Python loop of Pinocchio ``rnea`` + ``computeCentroidalMomentumTimeVariation`` over
  the same gait's samples (no contact Jacobians, no ZMP), the least a per-sample loop must do.
* The planner's row split (:mod:`rungait.threads`): the full evaluation at batches 16, 24, 40 and 400 with the
  batch split into one row chunk per thread (forced, whatever the batch) and in one pass, in the same run, and
  which of the two the default takes.
* A flop floor: an operation count of the Newton–Euler kernel and the post-processing per sample, divided by
  this machine's measured dense matrix-multiply rate on all cores (the best it can do), gives the lowest time
  any implementation of the same arithmetic could reach.
"""

from __future__ import annotations

import argparse

import numba
import numpy as np

from _harness import best_of, cpu_best_of
from rungait import threads
from rungait.allocator import tune_allocator
from rungait.dynamics import analyse_motion, inverse_dynamics
from rungait.gait import generate_gaits, nominal_params, param_bounds
from rungait.objectives import evaluate_gaits, evaluate_trajectory
from rungait.robot import default_robot

SINCOS_FLOPS = 20  # a sin or a cos, counted as 20 flops


def kernel_flops_per_sample(n_bodies: int = 13, chain: int = 6) -> int:
    """Operation count of one Newton–Euler sample (see the kernel in rungait.dynamics.newton_euler)."""
    joint = 2 * SINCOS_FLOPS + 15 + 3 + 18 + 6 + 21 + 33  # sincos, offset, position, rotation, ω, ω̇, a
    body = 15 + 33 + 3 + 4 + 30 + 42 + 15 + 15 + 12  # CoM, its acc., force, R^T, Euler, R, sums, moment
    backward = 6 + 17  # wrench accumulation and joint torque, per joint
    contact = 17 * chain  # torque correction along the stance chain
    soles = 60
    post = 150  # ZMPs, yaw moments, friction bound, support polygon distance, power, flight residual
    nj = n_bodies - 1
    return nj * (joint + backward) + n_bodies * body + contact + soles + post


def measured_peak_flops(n: int = 1200) -> float:
    """Dense matrix multiply rate [flop/s] with numpy's BLAS on every core: the machine's practical peak."""
    a = np.random.default_rng(0).random((n, n))
    return 2.0 * n**3 / best_of(lambda: a @ a, 3)


def pin_states(traj):
    """Gait 0 as Pinocchio's (q, v, a) per sample (T, ·), prepared outside the timed loops."""
    rt = np.swapaxes(traj.base_rot[0], -1, -2)
    vl = np.einsum("tij,tj->ti", rt, traj.base_lin_vel[0])
    wl = np.einsum("tij,tj->ti", rt, traj.base_ang_vel[0])
    al = np.einsum("tij,tj->ti", rt, traj.base_lin_acc[0]) - np.cross(wl, vl)
    dwl = np.einsum("tij,tj->ti", rt, traj.base_ang_acc[0])
    qs = np.ascontiguousarray(np.concatenate([traj.base_pos[0], traj.base_quat[0], traj.q[0]], axis=-1))
    vs = np.ascontiguousarray(np.concatenate([vl, wl, traj.qd[0]], axis=-1))
    as_ = np.ascontiguousarray(np.concatenate([al, dwl, traj.qdd[0]], axis=-1))
    return qs, vs, as_


def pinocchio_loop(traj, robot, split_wrench):
    """Per-sample Python loop: torques with the contact wrench mapped through the stance foot's Jacobian, world
    ground wrench, centroidal momentum rate, ZMP, M_z and power, with Pinocchio. ``split_wrench`` (T, 2, 6) gives
    the double-support split (rungait's rule), so that the loop computes the same torques."""
    import pinocchio as pin

    model = pin.buildModelFromXML(robot.to_urdf(), pin.JointModelFreeFlyer())
    model.gravity.linear[:] = [0.0, 0.0, -robot.gravity]
    data = model.createData()
    qs, vs, as_ = pin_states(traj)
    qd = traj.qd[0]
    contact = traj.contact[0]
    feet = (model.getJointId("l_ankle_roll"), model.getJointId("r_ankle_roll"))
    t_n = qs.shape[0]
    out = np.empty((t_n, 4))
    tau_out = np.empty((t_n, 12))

    def run():
        for k in range(t_n):
            q, v, a = qs[k], vs[k], as_[k]
            tau = pin.rnea(model, data, q, v, a).copy()
            w = pin.XYZQUATToSE3(q[:7]).act(pin.Force(tau[:6]))
            pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
            f, n = w.linear, w.angular
            c = contact[k]
            if c[0] or c[1]:
                pin.computeJointJacobians(model, data, q)
                wv = np.concatenate([f, n])
                for s in (0, 1):
                    if c[s]:
                        jac = pin.getJointJacobian(model, data, feet[s], pin.WORLD)
                        tau -= jac.T @ (split_wrench[k, s] if c[0] and c[1] else wv)
            tau_out[k] = tau[6:]
            px, py = -n[1] / f[2], n[0] / f[2]
            out[k, 0], out[k, 1] = px, py
            out[k, 2] = n[2] - px * f[1] + py * f[0]
            out[k, 3] = float(np.abs(tau[6:] * qd[k]).sum())

    return run, out, tau_out


def bare_pinocchio_loop(traj, robot):
    """Per-sample Python loop of ``rnea`` + ``computeCentroidalMomentumTimeVariation`` only."""
    import pinocchio as pin

    model = pin.buildModelFromXML(robot.to_urdf(), pin.JointModelFreeFlyer())
    model.gravity.linear[:] = [0.0, 0.0, -robot.gravity]
    data = model.createData()
    qs, vs, as_ = pin_states(traj)

    def run():
        for k in range(qs.shape[0]):
            pin.rnea(model, data, qs[k], vs[k], as_[k])
            pin.computeCentroidalMomentumTimeVariation(model, data, qs[k], vs[k], as_[k])

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--plain-allocator", action="store_true",
                    help="leave glibc's allocator as it is (the command line tunes it: rungait.allocator)")
    args = ap.parse_args()
    tuned = False if args.plain_allocator else tune_allocator()
    robot = default_robot()
    lo, hi = param_bounds(robot)
    rng = np.random.default_rng(0)
    t_n = generate_gaits(nominal_params(robot), robot).t.size
    print(f"rungait evaluation benchmark: {t_n} samples per gait (100 Hz), numba threads = "
          f"{numba.get_num_threads()}, allocator {'tuned as the command line does' if tuned else 'as glibc left it'}")
    print(f"{'batch':>6} {'evaluate [ms/gait]':>19} {'gait gen':>10} {'dyn+obj':>10} {'kernel-only path':>17}")
    per_gait = {}
    for n in (1, 40, 400):
        x = np.vstack([nominal_params(robot), lo + (hi - lo) * rng.random((n - 1, 6))])
        reps = args.repeats if n < 400 else max(2, args.repeats // 2)
        t_all = best_of(lambda x=x: evaluate_gaits(x, robot), reps) / n
        t_gen = best_of(lambda x=x: generate_gaits(x, robot), reps) / n
        traj = generate_gaits(x, robot)
        t_dyn = best_of(lambda traj=traj: evaluate_trajectory(traj), reps) / n
        t_ana = best_of(lambda traj=traj: analyse_motion(traj, robot, traj.dt), reps) / n
        per_gait[n] = (t_all, t_gen, t_dyn, t_ana)
        print(f"{n:>6} {t_all * 1e3:>19.3f} {t_gen * 1e3:>10.3f} {t_dyn * 1e3:>10.3f} {t_ana * 1e3:>17.3f}")

    try:
        traj = generate_gaits(nominal_params(robot), robot)
        ev = evaluate_trajectory(traj)
        run, out, tau = pinocchio_loop(traj, robot, ev.dynamics.inverse.contact_wrench[0])
        t_pin = best_of(run, args.repeats)
        ok = ev.dynamics.zmp_valid[0]
        err = float(np.max(np.abs(out[ok, 2] - ev.yaw_moment[0, ok])))
        err_tau = float(np.max(np.abs(tau - ev.tau[0])) / np.max(np.abs(ev.tau[0])))
        print(f"\nPinocchio per-sample loop (rnea + contact Jacobians + centroidal + ZMP + M_z + power): "
              f"{t_pin * 1e3:.3f} ms/gait ({t_pin / t_n * 1e6:.2f} µs/sample); vs rungait: max |ΔM_z| = "
              f"{err:.1e} N·m, max relative Δτ = {err_tau:.1e}")
        t_bare = best_of(bare_pinocchio_loop(traj, robot), args.repeats)
        print(f"bare Pinocchio loop (rnea + centroidal momentum rate): {t_bare * 1e3:.3f} ms/gait")
        t_all40, _, t_dyn40, _ = per_gait[40]
        print(f"speed-up at batch 40: full evaluation {t_pin / t_all40:.2f}x the reference loop (target >= 10x), "
              f"{t_bare / t_all40:.2f}x the bare loop (target >= 4x); dynamics + objectives alone "
              f"{t_pin / t_dyn40:.1f}x")
        # the same in CPU time (the loops are single-threaded, rungait may use every thread): the work per gait,
        # which a loaded machine distorts far less than wall time
        x40 = np.vstack([nominal_params(robot), lo + (hi - lo) * rng.random((39, 6))])
        c_all = cpu_best_of(lambda: evaluate_gaits(x40, robot), args.repeats) / 40
        c_gen = cpu_best_of(lambda: generate_gaits(x40, robot), args.repeats) / 40
        c_pin = cpu_best_of(run, args.repeats)
        c_bare = cpu_best_of(bare_pinocchio_loop(traj, robot), args.repeats)
        print(f"CPU time per gait at batch 40: full evaluation {c_all * 1e3:.3f} ms (gait generation "
              f"{c_gen * 1e3:.3f} ms), reference loop {c_pin * 1e3:.3f} ms, bare loop {c_bare * 1e3:.3f} ms: "
              f"{c_pin / c_all:.2f}x the reference loop, {c_bare / c_all:.2f}x the bare loop")
    except ImportError:
        print("\npinocchio not installed: reference loop skipped")

    flops = kernel_flops_per_sample()
    peak = measured_peak_flops()
    cores = max(1, numba.get_num_threads())
    floor = flops * t_n / peak
    t_dyn400 = per_gait[400][2]
    print(f"\nflop floor: {flops} flop/sample x {t_n} samples = {flops * t_n / 1e6:.2f} Mflop/gait; "
          f"machine DGEMM rate {peak / 1e9:.1f} Gflop/s on {cores} core(s) -> floor {floor * 1e3:.3f} ms/gait "
          f"({floor * cores * 1e3:.3f} ms/gait on one core)")
    x = np.vstack([nominal_params(robot), lo + (hi - lo) * rng.random((399, 6))])
    traj = generate_gaits(x, robot)
    for nt in sorted({1, cores}):
        numba.set_num_threads(nt)
        t_k = best_of(lambda traj=traj: inverse_dynamics(traj, robot), args.repeats) / 400
        print(f"Newton-Euler kernel alone, {nt} thread(s): {t_k * 1e3:.3f} ms/gait "
              f"({t_k / t_n * 1e6:.2f} µs/sample) = {t_k / (floor * cores / nt):.1f}x the {nt}-core floor")
    numba.set_num_threads(cores)
    if cores > 1:  # the planner's row chunks on threads (rungait.threads) against one pass, in the same run
        print(f"\nthe planner's batch split into {cores} row chunks on threads (rungait.threads), against one pass "
              f"(the default splits from {threads.MIN_ROWS_PER_THREAD} rows per thread):")
        keep = threads.MIN_ROWS_PER_THREAD
        for n in (16, 24, 40, 400):
            xn = x[:n]
            reps = args.repeats if n < 400 else max(2, args.repeats // 2)
            timed = {}
            try:
                for label, rows in (("split", 1), ("one pass", 1 << 62)):
                    threads.MIN_ROWS_PER_THREAD = rows
                    timed[label] = best_of(lambda xn=xn: evaluate_gaits(xn, robot), reps) / n
            finally:
                threads.MIN_ROWS_PER_THREAD = keep
            default = "split" if len(threads.row_chunks(n, cores)) > 1 else "one pass"
            print(f"  batch {n:>3}: {timed['one pass'] * 1e3:.3f} -> {timed['split'] * 1e3:.3f} ms/gait "
                  f"({timed['one pass'] / timed['split']:.2f}x); the default: {default}")
    print(f"dynamics + objectives at batch 400: {t_dyn400 / floor:.1f}x the floor; "
          f"full evaluation: {per_gait[400][0] / floor:.1f}x (gait generation not in the flop count)")


if __name__ == "__main__":
    main()
