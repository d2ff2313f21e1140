"""URDF writer: trunk as the root link (to be loaded with a floating base), a fixed ``*_sole`` frame per foot."""

from __future__ import annotations

from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import numpy as np

if TYPE_CHECKING:
    from .model import Robot

__all__ = ["robot_to_urdf"]

_AXES = ("1 0 0", "0 1 0", "0 0 1")


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(_f(x) for x in v)


def _inertial(mass: float, com: np.ndarray | tuple[float, ...], inertia: np.ndarray) -> str:
    i = inertia
    return (
        f'    <inertial>\n      <origin xyz="{_vec(com)}" rpy="0 0 0"/>\n      <mass value="{_f(mass)}"/>\n'
        f'      <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" iyy="{_f(i[1, 1])}" '
        f'iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>\n    </inertial>\n'
    )


def _geometry(shape: str, size: tuple[float, ...]) -> str:
    if shape == "box":
        return f'<box size="{_vec(size)}"/>'
    if shape == "cylinder":
        return f'<cylinder radius="{_f(size[0])}" length="{_f(size[1])}"/>'
    return f'<sphere radius="{_f(size[0])}"/>'


def robot_to_urdf(robot: Robot) -> str:
    """The robot as a URDF string. Every link has an ``<inertial>``, the sole frames included (a light pad)."""
    tree = robot.tree
    shapes = robot.body_shapes()
    names = robot.body_names
    lo, hi = robot.joint_limits()
    out = [f'<?xml version="1.0"?>\n<robot name={quoteattr(robot.name)}>\n']
    for b, sh in enumerate(shapes):
        out.append(f"  <link name={quoteattr(names[b])}>\n")
        out.append(_inertial(sh["mass"], sh["com"], sh["inertia"]))
        out.append(
            f'    <visual>\n      <origin xyz="{_vec(sh["com"])}" rpy="0 0 0"/>\n'
            f"      <geometry>{_geometry(sh['shape'], sh['size'])}</geometry>\n    </visual>\n"
        )
        out.append("  </link>\n")
        if b > 0:
            j = b - 1
            out.append(
                f'  <joint name={quoteattr(robot.joint_names[j])} type="revolute">\n'
                f"    <parent link={quoteattr(names[tree.parent[b]])}/>\n    <child link={quoteattr(names[b])}/>\n"
                f'    <origin xyz="{_vec(tree.joint_origin[b])}" rpy="0 0 0"/>\n'
                f'    <axis xyz="{_AXES[tree.joint_axis[b]]}"/>\n'
                f'    <limit lower="{_f(lo[j])}" upper="{_f(hi[j])}" effort="10.0" velocity="20.0"/>\n'
                "  </joint>\n"
            )
        if "pad" in sh:
            side = names[b].split("_")[0]
            pad = sh["pad"]
            out.append(f'  <link name="{side}_sole">\n')
            out.append(_inertial(pad["mass"], (0.0, 0.0, 0.0), pad["inertia"]))
            out.append("  </link>\n")
            out.append(
                f'  <joint name="{side}_sole_joint" type="fixed">\n'
                f'    <parent link={quoteattr(names[b])}/>\n    <child link="{side}_sole"/>\n'
                f'    <origin xyz="{_vec(pad["com"])}" rpy="0 0 0"/>\n  </joint>\n'
            )
    out.append("</robot>\n")
    return "".join(out)
