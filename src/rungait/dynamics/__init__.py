"""Dynamics of the planned motion: batched Newton–Euler, contact split, ZMP, yaw moment, friction limit,
support polygon and flight residual. Layers: robot → dynamics → gait → objectives (the gait planner calls the
Newton–Euler kernels for its momentum solve); nothing here imports gait, objectives, optim, experiments, plots or
the CLI (an import contract in ``pyproject.toml`` checks it). See ``docs/model.md`` (part II) for the physics."""

from ._post import PARALLEL_MIN_SAMPLES, series_sum
from .analysis import GaitDynamics, analyse_motion
from .contact import FlightResidual, double_support_share, mask_runs
from .friction import (
    DEFAULT_FRICTION_MODEL,
    FRICTION_MODELS,
    FrictionBounds,
    cwc_yaw_bounds,
    friction_moment_limit,
    pivot_radius,
)
from .kinematics import BodyPoses, TreeArrays, forward_kinematics, tree_arrays
from .newton_euler import InverseDynamics, MotionLike, inverse_dynamics
from .support import SupportPolygon, signed_distance, support_polygon
from .zmp import FZ_MIN_FRACTION

__all__ = [
    "DEFAULT_FRICTION_MODEL",
    "FRICTION_MODELS",
    "FZ_MIN_FRACTION",
    "BodyPoses",
    "FlightResidual",
    "FrictionBounds",
    "GaitDynamics",
    "InverseDynamics",
    "MotionLike",
    "PARALLEL_MIN_SAMPLES",
    "SupportPolygon",
    "TreeArrays",
    "analyse_motion",
    "cwc_yaw_bounds",
    "double_support_share",
    "forward_kinematics",
    "mask_runs",
    "friction_moment_limit",
    "inverse_dynamics",
    "pivot_radius",
    "series_sum",
    "signed_distance",
    "support_polygon",
    "tree_arrays",
]
