"""World positions of the joints and sole corners, for drawing stick figures (from the one compiled forward
kinematics of the body tree, :func:`rungait.dynamics.kinematics.forward_kinematics`)."""

from __future__ import annotations

import numpy as np

from ..dynamics.kinematics import forward_kinematics
from .trajectory import GaitTrajectory

__all__ = ["skeleton_points"]


def skeleton_points(traj: GaitTrajectory) -> dict[str, np.ndarray]:
    """Named points (N, T, 3) [m]: ``head`` (top of the trunk), ``pelvis``, and per side ``{s}_hip``, ``{s}_knee``,
    ``{s}_ankle`` (the joint centres: the origins of the hip-yaw link, the shank and the ankle-pitch link),
    ``{s}_heel``, ``{s}_toe`` (the sole's ends on its centre line)."""
    rb = traj.robot
    poses = forward_kinematics(rb, traj.base_pos, traj.base_rot, traj.q)
    body = {name: b for b, name in enumerate(rb.body_names)}
    pelvis = traj.base_pos
    out = {
        "pelvis": pelvis,
        "head": pelvis + traj.base_rot[..., :, 2] * rb.trunk_length,
    }
    x0, x1, _, _ = rb.sole_rectangle
    for k, side in enumerate(("l", "r")):
        out[f"{side}_hip"] = poses.pos[..., body[f"{side}_hip_yaw_link"], :]
        out[f"{side}_knee"] = poses.pos[..., body[f"{side}_shank"], :]
        out[f"{side}_ankle"] = poses.pos[..., body[f"{side}_ankle_pitch_link"], :]
        sole, sole_x = poses.sole_pos[..., k, :], poses.sole_rot[..., k, :, 0]
        out[f"{side}_heel"] = sole + sole_x * x0
        out[f"{side}_toe"] = sole + sole_x * x1
    return out
