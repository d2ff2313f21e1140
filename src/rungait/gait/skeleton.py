"""World positions of the joints and sole corners, for drawing stick figures."""

from __future__ import annotations

import numpy as np

from .ik import leg_chain
from .trajectory import GaitTrajectory

__all__ = ["skeleton_points"]


def skeleton_points(traj: GaitTrajectory) -> dict[str, np.ndarray]:
    """Named points (N, T, 3) [m]: ``head`` (top of the trunk), ``pelvis``, and per side ``{s}_hip``, ``{s}_knee``,
    ``{s}_ankle``, ``{s}_heel``, ``{s}_toe`` (sole ends under the ankle)."""
    rb = traj.robot
    rot = traj.base_rot
    pelvis = traj.base_pos
    out = {
        "pelvis": pelvis,
        "head": pelvis + rot[..., :, 2] * rb.trunk_length,
    }
    x0, x1, _, _ = rb.sole_rectangle
    for k, side in enumerate(("l", "r")):
        q = traj.q[..., 6 * k : 6 * k + 6]
        _, points, foot_rot = leg_chain(q, rb.thigh_length, rb.shank_length)
        hip = pelvis + np.einsum("ntij,j->nti", rot, rb.hip_offset(side))
        out[f"{side}_hip"] = hip
        out[f"{side}_knee"] = hip + np.einsum("ntij,ntj->nti", rot, points[3])
        ankle = hip + np.einsum("ntij,ntj->nti", rot, points[4])
        out[f"{side}_ankle"] = ankle
        world_foot = rot @ foot_rot
        sole = ankle - world_foot[..., :, 2] * rb.ankle_height
        out[f"{side}_heel"] = sole + world_foot[..., :, 0] * x0
        out[f"{side}_toe"] = sole + world_foot[..., :, 0] * x1
    return out
