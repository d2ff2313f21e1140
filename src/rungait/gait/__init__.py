"""Gait generation: parameters and bounds, the running timeline, batched splines, leg IK and the generator."""

from ._kernels import leg_ik_rates
from .generator import generate_gaits
from .ik import leg_ik
from .params import PARAM_NAMES, PARAM_UNITS, as_param_batch, nominal_params, param_bounds, parse_params
from .spline import ClampedQuinticSpline
from .timeline import GaitOptions, Timeline, plan_timeline
from .trajectory import GaitTrajectory

__all__ = [
    "PARAM_NAMES",
    "PARAM_UNITS",
    "ClampedQuinticSpline",
    "GaitOptions",
    "GaitTrajectory",
    "Timeline",
    "as_param_batch",
    "generate_gaits",
    "leg_ik",
    "leg_ik_rates",
    "nominal_params",
    "param_bounds",
    "parse_params",
    "plan_timeline",
]
