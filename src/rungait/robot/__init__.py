"""Robot model: the frozen :class:`Robot`, its TOML loader and its URDF and MJCF writers."""

from .mjcf import robot_to_mjcf
from .model import (
    JOINT_TYPES,
    SIDES,
    KinematicTree,
    Robot,
    RobotSpec,
    default_robot,
    load_robot,
    rectangle_mean_distance,
)
from .urdf import robot_to_urdf

__all__ = [
    "JOINT_TYPES",
    "SIDES",
    "KinematicTree",
    "Robot",
    "RobotSpec",
    "default_robot",
    "load_robot",
    "rectangle_mean_distance",
    "robot_to_mjcf",
    "robot_to_urdf",
]
