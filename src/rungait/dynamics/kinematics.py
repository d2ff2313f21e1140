"""Batched forward kinematics of the body tree: body poses, sole frames and the centre of mass.

The tree is the robot's :class:`~rungait.robot.KinematicTree`: every joint is revolute about a body axis
(x, y or z) and every joint origin is a pure translation in the parent frame, so a body's rotation is its parent's
times one elementary rotation. This module's recursion, :func:`tree_poses_block`, works on blocks of configurations
(structure of arrays); it is inlined into the planner's whole-body CoM and base solve (:mod:`rungait.gait._kernels`),
whose IK loops around it run as SIMD instructions, and called by :func:`forward_kinematics` for callers that want
every body's pose (plots, tests). The Newton–Euler kernel of :mod:`rungait.dynamics.newton_euler` carries the same
recursion with velocities and accelerations (its position step adds R_p·o_b as one term, which it also needs for
the accelerations).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..robot import Robot

__all__ = ["TreeArrays", "BodyPoses", "tree_arrays", "tree_poses_block", "forward_kinematics",
           "SOLE_SIDES"]

SOLE_SIDES = ("l", "r")


class TreeArrays(NamedTuple):
    """The robot flattened into the contiguous, read-only arrays the numba kernels take: one argument (numba types
    a named tuple of arrays), built once per :class:`~rungait.robot.Robot` by :func:`tree_arrays`.

    Attributes:
        parent, axis: (B,) int64 parent index (-1 root) and joint axis 0/1/2 (-1 root).
        origin: (B, 3) joint origin in the parent frame [m].
        mass: (B,) [kg]. com: (B, 3) body-frame CoM [m]. inertia: (B, 3, 3) about the CoM, body axes [kg·m²].
        foot: (2,) int64 body index of the left and right foot.
        chain: (2, B) bool, ``chain[s, b]``: body b lies on the path from the root (excluded) to foot s, i.e.
            joint b-1 carries a wrench applied to that foot.
        sole_offset: (3,) sole-frame origin in the foot frame [m]. sole_center: (3,) sole centre in the sole
            frame [m]. gravity: g [m/s²], pointing along -z. total_mass: Σ mass [kg].
    """

    parent: np.ndarray
    axis: np.ndarray
    origin: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    foot: np.ndarray
    chain: np.ndarray
    sole_offset: np.ndarray
    sole_center: np.ndarray
    gravity: float
    total_mass: float


_TREES: weakref.WeakKeyDictionary[Robot, TreeArrays] = weakref.WeakKeyDictionary()


def _frozen(x: np.ndarray | list[float], dtype: type) -> np.ndarray:
    out: np.ndarray = np.array(x, dtype=dtype, order="C")  # a copy: the robot's own arrays stay untouched
    out.flags.writeable = False
    return out


def tree_arrays(robot: Robot) -> TreeArrays:
    """Pack ``robot.tree`` for the kernels (checks that parents precede children, which the recursions need).
    Built once per robot (the robot is immutable) and cached; the arrays are read-only."""
    cached = _TREES.get(robot)
    if cached is not None:
        return cached
    t = robot.tree
    parent = np.ascontiguousarray(t.parent, dtype=np.int64)
    if np.any(parent[1:] >= np.arange(1, parent.size)) or parent[0] != -1:
        raise ConfigError(["kinematic tree: every parent must come before its children, with the root first"],
                          source=robot.source)
    names = robot.body_names
    foot = np.array([names.index(f"{s}_foot") for s in SOLE_SIDES], dtype=np.int64)
    chain = np.zeros((2, parent.size), dtype=np.bool_)
    for s, b in enumerate(foot):
        while b > 0:
            chain[s, b] = True
            b = parent[b]
    mass = _frozen(t.mass, np.float64)
    out = TreeArrays(
        parent=_frozen(parent, np.int64),
        axis=_frozen(t.joint_axis, np.int64),
        origin=_frozen(t.joint_origin, np.float64),
        mass=mass,
        com=_frozen(t.com, np.float64),
        inertia=_frozen(t.inertia, np.float64),
        foot=_frozen(foot, np.int64),
        chain=_frozen(chain, np.bool_),
        sole_offset=_frozen([0.0, 0.0, -robot.ankle_height], np.float64),
        sole_center=_frozen(robot.sole_center, np.float64),
        gravity=float(robot.gravity),
        total_mass=float(mass.sum()),
    )
    _TREES[robot] = out
    return out


@dataclass(frozen=True, eq=False)
class BodyPoses:
    """World poses of every body, for samples of shape ``S`` (e.g. ``(N, T)``).

    Attributes:
        rot: (*S, B, 3, 3) world-from-body rotation. pos: (*S, B, 3) body-frame origin [m].
        com: (*S, B, 3) body CoM [m]. total_com: (*S, 3) whole-robot CoM [m].
        sole_pos: (*S, 2, 3) ``*_sole`` frame origin [m]. sole_rot: (*S, 2, 3, 3) its rotation.
        sole_center: (*S, 2, 3) sole centre (world) [m].
    """

    rot: np.ndarray
    pos: np.ndarray
    com: np.ndarray
    total_com: np.ndarray
    sole_pos: np.ndarray
    sole_rot: np.ndarray
    sole_center: np.ndarray


@njit(cache=True, nogil=True, inline="always")
def tree_poses_block(tree, n, cq, sq, rot, pos):  # pragma: no cover - numba
    """The tree recursion every compiled caller shares, for a block of ``n`` configurations at once, structure of
    arrays: from the root's rotation
    ``rot[0]`` (9, ·) (row-major) and origin ``pos[0]`` (3, ·), every body's rotation ``rot`` (B, 9, ·) and origin
    ``pos`` (B, 3, ·), world frame, for joint angles given by their cosines ``cq`` and sines ``sq`` (B − 1, ·) (the
    leg IK gives them without trigonometry): R_b = R_p·Rot_k(q), p_b = p_p + R_p·o_b, with the block's
    configurations in the innermost loop. The compiler keeps this loop scalar (it declines it for the run-time
    overlap checks between a body's and its parent's rows); the callers' loops around it vectorise."""
    parent, axis, origin = tree.parent, tree.axis, tree.origin
    for b in range(1, parent.shape[0]):
        pp = parent[b]
        k = axis[b]
        ci = (k + 1) % 3
        cj = (k + 2) % 3
        o0, o1, o2 = origin[b, 0], origin[b, 1], origin[b, 2]
        for j in range(n):
            c = cq[b - 1, j]
            s = sq[b - 1, j]
            for r in range(3):
                pos[b, r, j] = pos[pp, r, j] + rot[pp, 3 * r, j] * o0 + rot[pp, 3 * r + 1, j] * o1 + rot[
                    pp, 3 * r + 2, j] * o2
                ri = rot[pp, 3 * r + ci, j]
                rj = rot[pp, 3 * r + cj, j]
                rot[b, 3 * r + k, j] = rot[pp, 3 * r + k, j]
                rot[b, 3 * r + ci, j] = c * ri + s * rj
                rot[b, 3 * r + cj, j] = -s * ri + c * rj


#: configurations per block of :func:`tree_poses_block`'s callers here
FK_BLOCK = 16


@njit(cache=True, nogil=True)
def _fk_kernel(tree, base_pos, base_rot, q, rot, pos, cpos):  # pragma: no cover - numba
    m_samples = q.shape[0]
    nb = tree.parent.shape[0]
    com = tree.com
    cq, sq = np.empty((nb - 1, FK_BLOCK)), np.empty((nb - 1, FK_BLOCK))
    r_blk, p_blk = np.empty((nb, 9, FK_BLOCK)), np.empty((nb, 3, FK_BLOCK))
    for i0 in range(0, m_samples, FK_BLOCK):
        n = min(FK_BLOCK, m_samples - i0)
        for j in range(n):
            i = i0 + j
            for r in range(3):
                p_blk[0, r, j] = base_pos[i, r]
                for c in range(3):
                    r_blk[0, 3 * r + c, j] = base_rot[i, r, c]
            for b in range(nb - 1):
                cq[b, j] = np.cos(q[i, b])
                sq[b, j] = np.sin(q[i, b])
        tree_poses_block(tree, n, cq, sq, r_blk, p_blk)
        for j in range(n):
            i = i0 + j
            for b in range(nb):
                for r in range(3):
                    pos[i, b, r] = p_blk[b, r, j]
                    for c in range(3):
                        rot[i, b, r, c] = r_blk[b, 3 * r + c, j]
                    cpos[i, b, r] = (p_blk[b, r, j] + r_blk[b, 3 * r, j] * com[b, 0]
                                     + r_blk[b, 3 * r + 1, j] * com[b, 1] + r_blk[b, 3 * r + 2, j] * com[b, 2])


def forward_kinematics(robot: Robot, base_pos: np.ndarray, base_rot: np.ndarray, q: np.ndarray) -> BodyPoses:
    """Body poses for a batch of configurations.

    Args:
        base_pos: (*S, 3) base origin [m]. base_rot: (*S, 3, 3) world-from-base rotation.
        q: (*S, 12) joint angles in URDF order [rad].

    Raises:
        ConfigError: naming each array whose shape is not the one above (the same samples ``S`` in all three).
    """
    tree = tree_arrays(robot)
    nb = tree.parent.size
    base_pos, base_rot, q = np.asarray(base_pos), np.asarray(base_rot), np.asarray(q)
    shape = q.shape[:-1]
    # the kernel indexes every array sample by sample: check the shapes first (a wrong one is a ConfigError, never a
    # read past an array's end)
    if q.ndim < 1:
        raise ConfigError([f"q: shape {q.shape}, need (..., {nb - 1}): the joint angles of each sample"],
                          source="forward_kinematics")
    want = {"base_pos": (base_pos, (*shape, 3)), "base_rot": (base_rot, (*shape, 3, 3)), "q": (q, (*shape, nb - 1))}
    problems = [f"{name}: shape {a.shape}, need {need} (the same samples in every array; q with {nb - 1} joints)"
                for name, (a, need) in want.items() if a.shape != need]
    if problems:
        raise ConfigError(problems, source="forward_kinematics")
    m = int(np.prod(shape)) if shape else 1
    bp = np.ascontiguousarray(base_pos, dtype=np.float64).reshape(m, 3)
    br = np.ascontiguousarray(base_rot, dtype=np.float64).reshape(m, 3, 3)
    qq = np.ascontiguousarray(q, dtype=np.float64).reshape(m, nb - 1)
    rot = np.empty((m, nb, 3, 3))
    pos = np.empty((m, nb, 3))
    cpos = np.empty((m, nb, 3))
    _fk_kernel(tree, bp, br, qq, rot, pos, cpos)
    total_com = np.einsum("b,mbk->mk", tree.mass, cpos) / tree.total_mass
    frot = rot[:, tree.foot]
    sole_pos = pos[:, tree.foot] + frot @ tree.sole_offset
    sole_center = sole_pos + frot @ tree.sole_center
    return BodyPoses(
        rot=rot.reshape(*shape, nb, 3, 3),
        pos=pos.reshape(*shape, nb, 3),
        com=cpos.reshape(*shape, nb, 3),
        total_com=total_com.reshape(*shape, 3),
        sole_pos=sole_pos.reshape(*shape, 2, 3),
        sole_rot=frot.reshape(*shape, 2, 3, 3),
        sole_center=sole_center.reshape(*shape, 2, 3),
    )
