"""MuJoCo replay of planned gaits (extra ``[sim]``): falls, foot slip, CoP against the planned ZMP, yaw moment
against the friction limit. See ``docs/simulation.md``."""

from .options import Controller, SimOptions
from .replay import Reference, SimRecord, build_model, load_mujoco, reference_from_plan, replay, standing_reference

__all__ = [
    "Controller",
    "Reference",
    "SimOptions",
    "SimRecord",
    "build_model",
    "load_mujoco",
    "reference_from_plan",
    "replay",
    "standing_reference",
]
