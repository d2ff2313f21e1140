"""Batched forward kinematics of the body tree: body poses, sole frames and the centre of mass.

The tree is the robot's :class:`~rungait.robot.KinematicTree`: every joint is revolute about a body axis
(x, y or z) and every joint origin is a pure translation in the parent frame, so a body's rotation is its parent's
times one elementary rotation. The same recursion is inlined (with velocities and accelerations) in the
Newton–Euler kernel of :mod:`rungait.dynamics.newton_euler`; this module is the position-only version, for
callers that want every body's pose (plots, tests) rather than wrenches.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..robot import Robot

__all__ = ["TreeArrays", "BodyPoses", "tree_arrays", "tree_poses", "tree_poses_cs", "forward_kinematics",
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
def _tree_link(tree, b, cq, sq, rot, pos):  # pragma: no cover - numba
    """Body b's rotation and origin from its parent's, for the cosine ``cq`` and sine ``sq`` of its joint angle."""
    pp = tree.parent[b]
    k = tree.axis[b]
    origin = tree.origin
    ci = (k + 1) % 3
    cj = (k + 2) % 3
    for r in range(3):
        pos[b, r] = (pos[pp, r] + rot[pp, r, 0] * origin[b, 0] + rot[pp, r, 1] * origin[b, 1]
                     + rot[pp, r, 2] * origin[b, 2])
        ri = rot[pp, r, ci]
        rj = rot[pp, r, cj]
        rot[b, r, k] = rot[pp, r, k]
        rot[b, r, ci] = cq * ri + sq * rj
        rot[b, r, cj] = -sq * ri + cq * rj


@njit(cache=True, nogil=True, inline="always")
def _tree_root(base_pos, base_rot, rot, pos):  # pragma: no cover - numba
    for r in range(3):
        pos[0, r] = base_pos[r]
        for c in range(3):
            rot[0, r, c] = base_rot[r, c]


@njit(cache=True, nogil=True, inline="always")
def tree_poses(tree, base_pos, base_rot, q, rot, pos):  # pragma: no cover - numba
    """One configuration's body rotations ``rot`` (B, 3, 3) and origins ``pos`` (B, 3), world frame, from the base
    pose (3,), (3, 3) and the joint angles ``q`` (B − 1,): the tree recursion every compiled caller shares
    (inlined into them: a call passing arrays costs reference counting on each)."""
    _tree_root(base_pos, base_rot, rot, pos)
    for b in range(1, tree.parent.shape[0]):
        _tree_link(tree, b, np.cos(q[b - 1]), np.sin(q[b - 1]), rot, pos)


@njit(cache=True, nogil=True, inline="always")
def tree_poses_cs(tree, base_pos, base_rot, cq, sq, rot, pos):  # pragma: no cover - numba
    """:func:`tree_poses` for joint angles given by their cosines ``cq`` and sines ``sq`` (B − 1,): a caller that
    has them without trigonometry (the leg IK) saves two transcendental calls per joint."""
    _tree_root(base_pos, base_rot, rot, pos)
    for b in range(1, tree.parent.shape[0]):
        _tree_link(tree, b, cq[b - 1], sq[b - 1], rot, pos)


@njit(cache=True, nogil=True)
def _fk_kernel(tree, base_pos, base_rot, q, rot, pos, cpos):  # pragma: no cover - numba
    m_samples = q.shape[0]
    nb = tree.parent.shape[0]
    com = tree.com
    for i in range(m_samples):
        tree_poses(tree, base_pos[i], base_rot[i], q[i], rot[i], pos[i])
        for b in range(nb):
            for r in range(3):
                cpos[i, b, r] = (pos[i, b, r] + rot[i, b, r, 0] * com[b, 0] + rot[i, b, r, 1] * com[b, 1]
                                 + rot[i, b, r, 2] * com[b, 2])


def forward_kinematics(robot: Robot, base_pos: np.ndarray, base_rot: np.ndarray, q: np.ndarray) -> BodyPoses:
    """Body poses for a batch of configurations.

    Args:
        base_pos: (*S, 3) base origin [m]. base_rot: (*S, 3, 3) world-from-base rotation.
        q: (*S, 12) joint angles in URDF order [rad].
    """
    tree = tree_arrays(robot)
    shape = q.shape[:-1]
    m = int(np.prod(shape)) if shape else 1
    nb = tree.parent.size
    bp = np.ascontiguousarray(base_pos, dtype=np.float64).reshape(m, 3)
    br = np.ascontiguousarray(base_rot, dtype=np.float64).reshape(m, 3, 3)
    qq = np.ascontiguousarray(q, dtype=np.float64).reshape(m, -1)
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
