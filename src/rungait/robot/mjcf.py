"""MJCF writer: the same tree as the URDF, with a free joint on the trunk, hinge joints with their ranges, box
soles that can touch the floor and a ``*_sole`` site under each ankle."""

from __future__ import annotations

from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

if TYPE_CHECKING:
    from .model import Robot

__all__ = ["robot_to_mjcf"]

_AXES = ("1 0 0", "0 1 0", "0 0 1")


def _v(values: object) -> str:
    return " ".join(repr(float(x)) for x in values)  # type: ignore[attr-defined]


def robot_to_mjcf(robot: Robot) -> str:
    """The robot as an MJCF string (MuJoCo ≥ 3). Body inertials are the internal model's (the sole pad merged
    into the foot), so masses and CoMs match the URDF as Pinocchio loads it."""
    tree = robot.tree
    names = robot.body_names
    lo, hi = robot.joint_limits()
    shapes = robot.body_shapes()
    x0, x1, y0, y1 = robot.sole_rectangle
    children: dict[int, list[int]] = {b: [] for b in range(tree.n_bodies)}
    for b in range(1, tree.n_bodies):
        children[int(tree.parent[b])].append(b)

    def inertial(b: int) -> str:
        i = tree.inertia[b]
        full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
        return f'<inertial pos="{_v(tree.com[b])}" mass="{float(tree.mass[b])!r}" fullinertia="{_v(full)}"/>'

    def geom(b: int) -> str:
        sh = shapes[b]
        pos = _v(sh["com"])
        if sh["shape"] == "box":
            half = _v([0.5 * s for s in sh["size"]])
            return f'<geom type="box" size="{half}" pos="{pos}" contype="0" conaffinity="0" group="1"/>'
        if sh["shape"] == "cylinder":
            r, h = sh["size"]
            return (f'<geom type="cylinder" size="{r!r} {0.5 * h!r}" pos="{pos}" contype="0" conaffinity="0" '
                    'group="1"/>')
        return f'<geom type="sphere" size="{sh["size"][0]!r}" pos="{pos}" contype="0" conaffinity="0" group="1"/>'

    def body(b: int, indent: str) -> str:
        out = [f"{indent}<body name={quoteattr(names[b])} pos=\"{_v(tree.joint_origin[b])}\">"]
        out.append(f"{indent}  {inertial(b)}")
        if b == 0:
            out.append(f'{indent}  <freejoint name="root"/>')
        else:
            j = b - 1
            out.append(f'{indent}  <joint name={quoteattr(robot.joint_names[j])} type="hinge" '
                       f'axis="{_AXES[tree.joint_axis[b]]}" range="{_v([lo[j], hi[j]])}" limited="true"/>')
        out.append(f"{indent}  {geom(b)}")
        if names[b].endswith("_foot"):
            side = names[b].split("_")[0]
            z = -robot.ankle_height
            sole = _v([0.5 * (x0 + x1), 0.5 * (y0 + y1), z + 0.002])
            half = _v([0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.002])
            out.append(f'{indent}  <geom name="{side}_sole_geom" type="box" size="{half}" pos="{sole}" mass="0" '
                       f'friction="{robot.mu!r} 0.005 0.0001" condim="6"/>')
            out.append(f'{indent}  <site name="{side}_sole" pos="0 0 {z!r}"/>')
        for c in children[b]:
            out.append(body(c, indent + "  "))
        out.append(f"{indent}</body>")
        return "\n".join(out)

    return (
        f"<mujoco model={quoteattr(robot.name)}>\n"
        '  <compiler angle="radian" inertiafromgeom="false"/>\n'
        f'  <option gravity="0 0 {-robot.gravity!r}"/>\n'
        "  <worldbody>\n"
        '    <geom name="floor" type="plane" size="5 5 0.1"/>\n'
        f"{body(0, '    ')}\n"
        "  </worldbody>\n"
        "</mujoco>\n"
    )
