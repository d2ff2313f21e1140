"""Is the planned run physically possible? An independent check with Pinocchio on 1 kHz plans.

For each gait: per sample, Pinocchio's ``computeCentroidalMomentumTimeVariation`` on the exported URDF gives the
ground force the motion needs, f = ḣ_lin − m g, and L̇_G. The script prints, per gait:

* flight: the force residual ‖f‖/(m g) (mean and max over all flight samples) and ∫‖L̇_G‖dt per flight [N·m·s];
* stance: min f_z/(m g) over contact samples and max |f_xy|/f_z where f_z > 0.05 m g;
* the take-off vertical CoM speed against √(2 g H_f);
* rungait's own 1 kHz evaluation: feasible, min ZMP margin, critical friction, trunk excursion.

    python benchmarks/physics_check.py [--params d_xs,d_xe,D_s,theta,H_f,S_f ...] [--rate 1000] [--json FILE]

Without ``--params`` it checks the nominal gait. (Pinocchio is a test dependency: ``pip install -e .[test]``.)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))


def check(x: np.ndarray, rate: float) -> dict[str, object]:
    import pinocchio as pin

    from _pinocchio import pin_state
    from rungait import evaluate_gaits
    from rungait.dynamics import mask_runs
    from rungait.robot import default_robot

    rb = default_robot()
    ev = evaluate_gaits(x, rb, sample_rate=rate)
    tr = ev.trajectory
    model = pin.buildModelFromXML(rb.to_urdf(), pin.JointModelFreeFlyer())
    model.gravity.linear[:] = [0.0, 0.0, -rb.gravity]
    data = model.createData()
    mass = pin.computeTotalMass(model)
    mg = mass * rb.gravity
    n_t = tr.t.size
    f = np.empty((n_t, 3))
    ldot = np.empty((n_t, 3))
    vcom = np.empty((n_t, 3))
    for j in range(n_t):
        q, v, a = pin_state(tr, 0, j)
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        f[j] = data.dhg.linear - mass * model.gravity.linear
        ldot[j] = data.dhg.angular
        vcom[j] = data.vcom[0]
    fl = tr.flight[0]
    flights = []
    for a, b in mask_runs(fl):
        flights.append({"start_s": float(tr.t[a]), "moment_integral_Nms": float(np.linalg.norm(ldot[a:b], axis=1).sum()
                                                                                    * tr.dt),
                        "take_off_vz_mps": float(vcom[a, 2])})
    force = np.linalg.norm(f[fl], axis=1) / mg
    on = tr.contact[0].any(axis=-1)
    big = on & (f[:, 2] > 0.05 * mg)
    r = tr.base_rot[0]
    pitch = np.degrees(np.arctan2(r[:, 0, 2], r[:, 2, 2])) - math.degrees(x[3])
    yaw = np.degrees(np.arctan2(r[:, 1, 0], r[:, 0, 0]))
    roll = np.degrees(np.arctan2(r[:, 2, 1], r[:, 2, 2]))
    running = (tr.t > tr.t[-1] / 8) & (tr.t < tr.t[-1] * 7 / 8)
    return {
        "params": x.tolist(),
        "flight_force_mean_mg": float(force.mean()),
        "flight_force_max_mg": float(force.max()),
        "flights": flights,
        "v_up_needed_mps": math.sqrt(2 * rb.gravity * x[4]),
        "stance_fz_min_mg": float(f[on, 2].min() / mg),
        "stance_fz_max_mg": float(f[on, 2].max() / mg),
        "stance_friction_ratio_max": float((np.hypot(f[big, 0], f[big, 1]) / f[big, 2]).max()),
        "rungait_feasible": bool(ev.feasible[0]),
        "rungait_violated": ev.violated(0),
        "rungait_min_zmp_margin_mm": float(1e3 * ev.min_zmp_margin[0]),
        "critical_friction": float(ev.critical_friction[0]),
        "trunk_pitch_deviation_deg": [float(pitch[running].min()), float(pitch[running].max())],
        "trunk_roll_deg_max": float(np.abs(roll).max()),
        "trunk_yaw_deg_max": float(np.abs(yaw).max()),
        "energy_W": float(ev.objectives[0, 0]),
        "stance_dip_mm": float(1e3 * tr.stance_dip[0]) if tr.stance_dip is not None else None,
    }


def main() -> None:
    from rungait.gait import nominal_params, parse_params

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", nargs="*", default=None, help="gaits as d_xs,d_xe,D_s,theta,H_f,S_f")
    ap.add_argument("--rate", type=float, default=1000.0, help="sample rate [Hz]")
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = ap.parse_args()
    gaits = [parse_params(p) for p in args.params] if args.params else [nominal_params()]
    out = [check(np.asarray(x, dtype=float), args.rate) for x in gaits]
    for o in out:
        fl = o["flights"]
        print(f"params {np.round(o['params'], 5).tolist()}")
        print(f"  flight force residual: mean {o['flight_force_mean_mg']:.4f} mg, "
              f"max {o['flight_force_max_mg']:.4f} mg")
        print("  ∫‖L̇_G‖dt per flight [N·m·s]: " + ", ".join(f"{f['moment_integral_Nms']:.4f}" for f in fl))
        vz = ", ".join(f"{f['take_off_vz_mps']:.3f}" for f in fl)
        print(f"  take-off CoM v_z: {vz} m/s (√(2gH_f) = {o['v_up_needed_mps']:.3f})")
        print(f"  stance f_z: min {o['stance_fz_min_mg']:.4f} mg, max {o['stance_fz_max_mg']:.3f} mg; "
              f"max |f_xy|/f_z {o['stance_friction_ratio_max']:.3f}")
        print(f"  rungait at {args.rate:g} Hz: feasible {o['rungait_feasible']} {o['rungait_violated']}, "
              f"min ZMP margin {o['rungait_min_zmp_margin_mm']:.2f} mm, critical μ {o['critical_friction']:.3f}, "
              f"J_e {o['energy_W']:.2f} W, stance dip {o['stance_dip_mm']:.1f} mm")
        lo, hi = o["trunk_pitch_deviation_deg"]
        print(f"  trunk: pitch {lo:+.1f} … {hi:+.1f}° about θ_trunk, |roll| ≤ {o['trunk_roll_deg_max']:.1f}°, "
              f"|yaw| ≤ {o['trunk_yaw_deg_max']:.1f}°")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
