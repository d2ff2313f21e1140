"""``rungait plot gait|stability``."""

from __future__ import annotations

import typer

from ._common import ForceOpt, OutDirOpt, ParamsOpt, RobotOpt, fail_on, resolve_params, user_errors

__all__ = ["register"]

plot_app = typer.Typer(help="Draw the paper's figures for one gait.", no_args_is_help=True)


@plot_app.command("gait")
@user_errors
def plot_gait_cmd(out: OutDirOpt, params: ParamsOpt = None, robot: RobotOpt = None, force: ForceOpt = False) -> None:
    """Fig. 5 (3D stick figure), Fig. 6 (sagittal view) and Fig. 7 (hip and ankle angles) as PNGs in OUT."""
    from ..compile_notice import announce_first_compile

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..gait import generate_gaits
    from ..pipelines.output import check_job_output, job_directory
    from ..plots.gait import plot_gait
    from ..robot import load_robot

    fail_on(check_job_output(out, "plot-gait", force), "plot gait")
    r = load_robot(robot)
    traj = generate_gaits(resolve_params(params, r), r)
    with job_directory(out, "plot-gait", force) as stage:
        paths = [out / p.relative_to(stage) for p in plot_gait(traj, stage)]
    for p in paths:
        typer.echo(f"wrote {p}")


@plot_app.command("stability")
@user_errors
def plot_stability_cmd(out: OutDirOpt, params: ParamsOpt = None, robot: RobotOpt = None,
                       force: ForceOpt = False) -> None:
    """Fig. 8 (x-ZMP with bounds), Fig. 9 (y-ZMP), Fig. 10 (yaw moment vs ± friction limit) and a top view."""
    from ..compile_notice import announce_first_compile

    announce_first_compile()  # a cold cache compiles the kernels first: say so
    from ..objectives import evaluate_gaits
    from ..pipelines.output import check_job_output, job_directory
    from ..plots.stability import plot_stability
    from ..robot import load_robot

    fail_on(check_job_output(out, "plot-stability", force), "plot stability")
    r = load_robot(robot)
    ev = evaluate_gaits(resolve_params(params, r), r)
    with job_directory(out, "plot-stability", force) as stage:
        paths = [out / p.relative_to(stage) for p in plot_stability(ev, stage)]
    for p in paths:
        typer.echo(f"wrote {p}")


def register(app: typer.Typer) -> None:
    app.add_typer(plot_app, name="plot")
