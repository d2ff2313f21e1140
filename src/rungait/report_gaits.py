"""What the reports say about two gaits: one side-by-side table (nominal against optimised, with units and the
change in %) and a short "what this means" paragraph computed from the same evaluations.

Nothing here is hard-coded about the outcome: every sentence is chosen from the numbers (feasible or not, the
ZMP and friction margins, the critical floor friction, and the MuJoCo replay when one was run).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .gait import PARAM_NAMES, PARAM_UNITS
from .objectives import OBJECTIVES, GaitEvaluation

__all__ = ["COMPARISON_HEADERS", "FLIGHT_HEADERS", "comparison_rows", "FLIGHT_CAPTION", "flight_rows", "fmt",
           "interpretation", "percent_change", "physics_verdict"]

COMPARISON_HEADERS = ("quantity", "unit", "nominal", "optimised", "change")
FLIGHT_CAPTION = ("Each flight of the plan: what is left of the force residual and the change of the angular "
                  "momentum about the CoM, ΔL_G = ∫dL_G/dt dt (both should be zero while nothing touches the floor)")
FLIGHT_HEADERS = ("gait", "flight", "start–end [s]", "force residual mean / max [body weights]",
                  "∫‖dL_G/dt‖dt [N·m·s]", "ΔL_G x / y / z [N·m·s]")

_PARAM_LABELS = {"d_xs": "stance start offset d_xs", "d_xe": "stance end offset d_xe", "D_s": "step length D_s",
                 "theta_trunk": "trunk lean θ_trunk", "H_f": "flight height H_f", "S_f": "flight speed S_f"}


def fmt(value: float, sig: int = 4) -> str:
    """``value`` to ``sig`` significant digits, without an exponent for everyday magnitudes (1e-3 to 1e5)."""
    v = float(value)
    if not math.isfinite(v):
        return "∞" if v > 0 else ("−∞" if v < 0 else "n/a")
    if v == 0.0:
        return "0"
    mag = math.floor(math.log10(abs(v)))
    if -3 <= mag < 5:
        return f"{v:.{max(0, sig - 1 - mag)}f}"
    return f"{v:.{sig - 1}e}"


def percent_change(before: float, after: float) -> str:
    """(after − before)/|before| in % with a sign, one decimal; empty when it is undefined."""
    if not (math.isfinite(before) and math.isfinite(after)) or before == 0.0:
        return ""
    return f"{100.0 * (after - before) / abs(before):+.1f} %"


def _times(ts: Sequence[float]) -> str:
    return ", ".join(f"{t:.2f}" for t in ts) or "never"


def comparison_rows(nominal: GaitEvaluation, optimised: GaitEvaluation,
                    fitness: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                    critical_mu: Callable[[GaitEvaluation], float] | None = None,
                    exceedances: Mapping[str, Sequence[float]] | None = None) -> list[list[str]]:
    """Rows of the side-by-side table (:data:`COMPARISON_HEADERS`): parameters, objectives, the scalar fitness,
    feasibility, the stability margins and the critical floor friction, each with its unit and the change in %."""
    a, b = nominal, optimised
    rows: list[list[str]] = []

    def num(label: str, unit: str, x: float, y: float, scale: float = 1.0, sig: int = 4) -> None:
        rows.append([label, unit, fmt(scale * x, sig), fmt(scale * y, sig), percent_change(x, y)])

    for k, (name, unit) in enumerate(zip(PARAM_NAMES, PARAM_UNITS, strict=True)):
        num(_PARAM_LABELS.get(name, name), unit, a.trajectory.params[0, k], b.trajectory.params[0, k])
    for k, o in enumerate(OBJECTIVES):
        num(o.title, o.unit, a.objectives[0, k], b.objectives[0, k])
    if fitness is not None:
        num("scalar fitness (lower is better)", "-", float(fitness(a.objectives, a.constraints)[0]),
            float(fitness(b.objectives, b.constraints)[0]))
    safety = getattr(a.options, "zmp_safety", 0.0)
    if safety > 0:  # the optimiser's check, and the plain one of `rungait evaluate` (which can differ)
        rows.append([f"feasible for the optimiser (ZMP at least {1e3 * safety:g} mm inside)", "", _yes(a), _yes(b), ""])
        rows.append(["feasible, ZMP inside the support (as `rungait evaluate`)", "",
                     "yes" if a.feasible_at(0.0)[0] else "no", "yes" if b.feasible_at(0.0)[0] else "no", ""])
    else:
        rows.append(["feasible", "", _yes(a), _yes(b), ""])
    num("min ZMP margin to the support edge", "mm", a.min_zmp_margin[0], b.min_zmp_margin[0], 1e3, 3)
    num("ZMP margin, checked (between samples and at contact edges)", "mm", a.checked_zmp_margin[0],
        b.checked_zmp_margin[0], 1e3, 3)
    num("max |M_z| (yaw moment)", "N·m", a.max_abs_yaw_moment[0], b.max_abs_yaw_moment[0], 1.0, 3)
    num("min friction-moment margin", "N·m", a.min_friction_margin[0], b.min_friction_margin[0], 1.0, 3)
    if critical_mu is not None:
        num("critical floor friction μ*", "-", critical_mu(a), critical_mu(b), 1.0, 3)
    # the plan obeys Newton: what is left of the flight residual, and the friction the stance force needs
    fa, fb = a.flight_phases(0), b.flight_phases(0)
    if fa and fb:
        num("flight force residual, worst flight mean", "body weights",
            max(f["force_mean_body_weights"] for f in fa), max(f["force_mean_body_weights"] for f in fb), 1.0, 2)
        num("∫‖dL_G/dt‖dt, worst flight", "N·m·s", max(f["moment_integral_Nms"] for f in fa),
            max(f["moment_integral_Nms"] for f in fb), 1.0, 2)
    num("max |f_xy|/f_z in stance", "-", float(np.nanmax(a.friction_ratio[0])), float(np.nanmax(b.friction_ratio[0])),
        1.0, 3)
    if exceedances is not None:
        rows.append(["|M_z| beyond the friction limit at t", "s", _times(exceedances.get("nominal", [])),
                     _times(exceedances.get("optimised", [])), ""])
    return rows


def flight_rows(nominal: GaitEvaluation, optimised: GaitEvaluation) -> list[list[str]]:
    """Rows of the per-flight table (:data:`FLIGHT_HEADERS`), one per flight of each gait in time order, from
    :meth:`GaitEvaluation.flight_phases`: start and end [s], the force residual ‖m(c̈ − g)‖ mean / max [body
    weights], ∫‖L̇_G‖dt and ΔL_G = ∫L̇_G dt (x / y / z) [N·m·s]. While nothing touches the floor all of them should
    be zero: they are what is left of the plan's violation of Newton and of the conservation of L_G."""
    rows = []
    for name, ev in (("nominal", nominal), ("optimised", optimised)):
        for k, f in enumerate(ev.flight_phases(0), start=1):
            rows.append([name, str(k), f"{f['start_s']:.3f}–{f['end_s']:.3f}",
                         f"{fmt(f['force_mean_body_weights'], 2)} / {fmt(f['force_max_body_weights'], 2)}",
                         fmt(f["moment_integral_Nms"], 2),
                         " / ".join(f"{v:.6f}" for v in f["momentum_change_Nms"])])
    return rows


def _yes(ev: GaitEvaluation) -> str:
    return "yes" if bool(ev.feasible[0]) else "no (" + ", ".join(ev.violated(0)) + ")"


_CONTROLLER_WORDS = {"pd": "open loop (planned torques + PD servos)", "wbc": "under the whole-body controller",
                     "computed-torque": "with computed torque"}


def physics_verdict(summaries: Mapping[str, Mapping[str, Any]], floors: Sequence[float],
                    controllers: Sequence[str] = ("pd", "wbc")) -> str:
    """One sentence per controller on the MuJoCo replays: ``summaries`` maps the replay keys of
    :func:`rungait.sim.run.replay_key` (``"<gait> <controller> mu=<μ>"``) to a replay's summary (``fell``,
    ``fall_time_s``, ``total_abs_foot_yaw_deg``, ``max_abs_foot_yaw_deg``, ``cop_error_rms_mm``); controllers or
    floors without both gaits are left out."""
    from .sim.run import replay_key

    sentences = []
    for ctrl in controllers:
        parts = []
        for mu in floors:
            nom = summaries.get(replay_key("nominal", ctrl, mu))
            opt = summaries.get(replay_key("optimised", ctrl, mu))
            if nom is None or opt is None:
                continue

            def fell(s: Mapping[str, Any]) -> str:
                return f"fell at {s['fall_time_s']:.2f} s" if s.get("fell") else "stayed up"

            yn, yo = float(nom["total_abs_foot_yaw_deg"]), float(opt["total_abs_foot_yaw_deg"])
            if yn > 0:
                slip = (f"the optimised gait's feet turned {abs(100 * (yo - yn) / yn):.0f} % "
                        f"{'less' if yo <= yn else 'more'} in yaw ({fmt(yo, 3)}° against {fmt(yn, 3)}° in total")
            else:
                slip = f"the feet turned {fmt(yo, 3)}° (optimised) against {fmt(yn, 3)}° (nominal) in total"
            if "max_abs_foot_yaw_deg" in nom and "max_abs_foot_yaw_deg" in opt:
                slip += (f", at most {fmt(float(opt['max_abs_foot_yaw_deg']), 2)}° against "
                         f"{fmt(float(nom['max_abs_foot_yaw_deg']), 2)}° in one stance")
            slip += ")"
            if "cop_error_rms_mm" in nom and "cop_error_rms_mm" in opt:
                slip += (f", CoP {fmt(float(opt['cop_error_rms_mm']), 2)} / {fmt(float(nom['cop_error_rms_mm']), 2)}"
                         " mm RMS from the planned ZMP")
            falls = ("both gaits stayed up" if not nom.get("fell") and not opt.get("fell") else
                     f"the nominal gait {fell(nom)} and the optimised gait {fell(opt)}")
            parts.append(f"on a floor of μ = {mu:g} {falls}; {slip}")
        if parts:
            sentences.append(f"In MuJoCo, {_CONTROLLER_WORDS.get(ctrl, ctrl)}: " + "; ".join(parts) + ".")
    return " ".join(sentences)


def interpretation(nominal: GaitEvaluation, optimised: GaitEvaluation, *, sample_rate: float, floor_mu: float,
                   critical_mu: Callable[[GaitEvaluation], float], physics: str | None = None) -> str:
    """The "what this means" paragraph at the top of a report, from the two evaluations (and the MuJoCo verdict
    of :func:`physics_verdict`, or a sentence saying why there is none)."""
    a, b = nominal, optimised
    out = []
    if bool(b.feasible[0]):
        out.append(f"The optimised gait is feasible (checked at {sample_rate:g} Hz): its ZMP stays inside the "
                   f"support polygon with at least {fmt(1e3 * b.checked_zmp_margin[0], 2)} mm to spare, checked "
                   f"between the samples and at every contact edge (nominal gait: "
                   f"{fmt(1e3 * a.checked_zmp_margin[0], 2)} mm), and its yaw moment stays within the friction limit "
                   f"with at least {fmt(b.min_friction_margin[0], 2)} N·m to spare (nominal: "
                   f"{fmt(a.min_friction_margin[0], 2)} N·m).")
    else:
        out.append(f"The optimised gait is NOT feasible at {sample_rate:g} Hz: it violates "
                   f"{', '.join(b.violated(0))}; do not send it to a robot.")
    changes = [f"{o.title} {percent_change(a.objectives[0, k], b.objectives[0, k]) or 'unchanged'}"
               for k, o in enumerate(OBJECTIVES)]
    out.append("Against the nominal (domain-knowledge) gait: " + ", ".join(changes) + " (lower is better for "
               "each).")
    mu_a, mu_b = critical_mu(a), critical_mu(b)
    if math.isfinite(mu_a) and math.isfinite(mu_b):
        spins = [name for name, mu in (("nominal", mu_a), ("optimised", mu_b)) if mu > floor_mu]
        who = {0: "neither gait spins", 1: f"the {spins[0]} gait spins" if spins else "", 2: "both gaits spin"}
        where = f"so on the assumed floor (μ = {floor_mu:g}) {who[len(spins)]}"
        out.append(f"To never spin about the vertical, the optimised gait needs a floor friction coefficient of at "
                   f"least μ* = {fmt(mu_b, 3)}, the nominal gait {fmt(mu_a, 3)}, {where}.")
    if physics:
        out.append(physics)
    return " ".join(out)
