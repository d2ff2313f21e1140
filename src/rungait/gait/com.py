"""Whole-body centre of mass from the base pose and the joint angles (batched numpy)."""

from __future__ import annotations

import numpy as np

from ..robot import Robot
from .ik import leg_link_frames

__all__ = ["com_offset"]


def com_offset(robot: Robot, base_rot: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Vector from the base origin to the whole-body CoM, world axes (…, 3) [m], for base rotations (…, 3, 3) and
    joint angles (…, 12)."""
    tree = robot.tree
    acc = tree.mass[0] * tree.com[0] * np.ones(q.shape[:-1] + (1,))
    for k, side in enumerate(("l", "r")):
        rots, origins = leg_link_frames(q[..., 6 * k : 6 * k + 6], robot.thigh_length, robot.shank_length)
        hip = robot.hip_offset(side)
        for j in range(6):
            b = 1 + 6 * k + j
            acc = acc + tree.mass[b] * (hip + origins[j] + np.einsum("...ij,j->...i", rots[j], tree.com[b]))
    return np.einsum("...ij,...j->...i", base_rot, acc / tree.mass.sum())
