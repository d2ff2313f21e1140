"""``rungait evaluate``: score one gait (objectives, constraints, stability summary)."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

from ._common import ParamsOpt, RobotOpt, resolve_params, user_errors

__all__ = ["register"]


@user_errors
def evaluate_cmd(
    params: ParamsOpt = None,
    robot: RobotOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON object instead of a table.")] = False,
    model: Annotated[
        str, typer.Option("--model", help="'full' multibody ZMP and yaw moment, or the paper's 'pointmass'.")
    ] = "full",
    friction_model: Annotated[
        str, typer.Option("--friction-model", help="Yaw friction limit: 'rigid' (a rigid sole on its contact "
                                                          "points), 'pivot' (uniform pressure) or 'cwc'.")
    ] = "rigid",
    sample_rate: Annotated[
        float, typer.Option("--sample-rate", help="Samples per second of the evaluation \\[Hz], 10 to 10000; "
                                                  "the optimisation's and the report's rate by default.")
    ] = 250.0,
    zmp_safety: Annotated[
        float, typer.Option("--zmp-safety", help="How far inside the support the ZMP must stay for 'feasible' "
                                                 "\\[mm]: 0 (inside) by default; the optimisation asks 5 mm.")
    ] = 0.0,
) -> None:
    """Generate the gait, run the dynamics and print J_e, J_h, J_v, the constraints and the stability summary."""
    from ..compile_notice import announce_first_compile

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..config import check_sample_rate
    from ..errors import ConfigError
    from ..objectives import evaluate_gaits, evaluation_summary
    from ..robot import load_robot

    bad_rate = check_sample_rate(sample_rate, "--sample-rate")
    problems = [] if bad_rate is None else [bad_rate]
    if not (0 <= zmp_safety < 50):
        problems.append(f"--zmp-safety = {zmp_safety:g}: use a distance in [0, 50) mm")
    if problems:
        raise ConfigError(problems, source="evaluate")
    r = load_robot(robot)
    x = resolve_params(params, r)
    ev = evaluate_gaits(x, r, model=model, friction_model=friction_model, sample_rate=sample_rate,
                        zmp_safety=1e-3 * zmp_safety)
    summary = evaluation_summary(ev, detailed=True)
    if as_json:
        from ..io import to_jsonable

        typer.echo(json.dumps(to_jsonable(summary), indent=2, allow_nan=False))
        return
    typer.echo(_table(summary))


def _table(s: dict[str, Any]) -> str:
    from ..objectives import OBJECTIVES

    units = {o.name: o.unit for o in OBJECTIVES}
    lines = ["params: " + ", ".join(f"{k}={v:.4g}" for k, v in s["params"].items()),
             f"model: {s['model']} (friction: {s['friction_model']})", "", "objectives"]
    lines += [f"  {k:<24} {v:>12.6g} {units[k]}" for k, v in s["objectives"].items()]
    lines += ["", "stability",
              f"  {'max |M_z|':<24} {s['max_abs_yaw_moment_Nm']:>12.6g} N·m",
              f"  {'min friction margin':<24} {s['min_friction_margin_Nm']:>12.6g} N·m",
              f"  {'min ZMP margin':<24} {s['min_zmp_margin_m']:>12.6g} m",
              f"  {'ZMP margin, checked':<24} {s['checked_zmp_margin_m']:>12.6g} m "
              "(between samples and at the contact edges)",
              f"  {'ZMP inside support':<24} {'yes' if s['zmp_inside_support'] else 'NO':>12}",
              f"  {'flight residual':<24} {s['flight_residual']['force_integral_Ns']:>12.6g} N·s"
              f" ({s['flight_residual']['mean_body_weights']:.3g} body weights)",
              f"  {'∫|dL_G/dt| in flight':<24} {s['flight_residual']['moment_integral_Nms']:>12.6g} N·m·s",
              f"  {'critical friction':<24} {s['critical_friction']:>12.4g} (μ the gait needs)",
              "", "constraints (g <= 0 satisfied)"]
    lines += [f"  {k:<24} {v:>12.6g}  {'VIOLATED' if v > 0 else 'ok'}" for k, v in s["constraints"].items()]
    safety = f"ZMP at least {1e3 * s['zmp_safety_m']:g} mm inside" if s["zmp_safety_m"] > 0 else "ZMP inside"
    lines += ["", f"feasible ({safety}): {'yes' if s['feasible'] else 'no (' + ', '.join(s['violated']) + ')'}"]
    return "\n".join(lines)


def register(app: typer.Typer) -> None:
    app.command("evaluate")(evaluate_cmd)
