"""MuJoCo's own offscreen rendering of a replay, as a GIF (extra ``[sim]``).

Headless rendering needs an OpenGL context without a display. MuJoCo picks its backend from ``MUJOCO_GL`` when
it is first imported; :func:`rungait.sim.replay.load_mujoco` sets it to ``egl`` unless the user chose one, and on
this project's machine EGL works. Where no backend works, :func:`write_rendered_gif` raises
:class:`RenderUnavailable` and the caller carries on with the matplotlib stick animation.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..io import atomic_write
from .animation import gif_frame_indices

if TYPE_CHECKING:
    from ..sim.run import Simulation

__all__ = ["RenderUnavailable", "render_frames", "write_rendered_gif"]


class RenderUnavailable(RuntimeError):
    """MuJoCo could not create an offscreen OpenGL context here."""


def render_frames(sim: Simulation, frames: np.ndarray, width: int = 480, height: int = 360) -> list[np.ndarray]:
    """RGB images (height, width, 3) of the record's samples ``frames``, seen from the side by a camera that
    follows the trunk.

    Raises:
        RenderUnavailable: no OpenGL context (the message says which ``MUJOCO_GL`` was tried).
    """
    import os

    from ..sim.replay import build_model, load_mujoco

    mujoco = load_mujoco()
    model = build_model(sim.robot, sim.options)
    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # MuJoCo raises several types (FatalError, AttributeError) for a missing GL
        backend = os.environ.get("MUJOCO_GL", "default")
        raise RenderUnavailable(f"no offscreen OpenGL context with MUJOCO_GL={backend} "
                                f"({type(exc).__name__}: {exc})") from None
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body("trunk").id
    camera.distance = 1.0
    camera.azimuth = 90.0  # looking along -y: x (forward) runs left to right
    camera.elevation = -10.0
    images = []
    try:
        for k in frames:
            data.qpos[:] = sim.record.qpos[int(k)]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            images.append(renderer.render().copy())
    finally:
        renderer.close()
    return images


def write_rendered_gif(sim: Simulation, path: str | Path, fps: float = 20, max_frames: int = 100,
                       width: int = 400, height: int = 300) -> Path:
    """Write the MuJoCo-rendered replay as a GIF at ``fps`` (frames: :func:`gif_frame_indices`), with the time
    in the corner. Raises :class:`RenderUnavailable` where MuJoCo cannot render."""
    from PIL import Image, ImageDraw

    t = sim.record.t
    frames = gif_frame_indices(int(t.shape[0]), sim.record.timestep, fps, max_frames)
    images: list[Any] = []
    for k, rgb in zip(frames, render_frames(sim, frames, width, height), strict=True):
        img = Image.fromarray(rgb)
        ImageDraw.Draw(img).text((8, 6), f"t = {t[k]:.3f} s", fill=(255, 255, 255))
        images.append(img.convert("P", palette=Image.Palette.ADAPTIVE, colors=64))
    duration = max(20, int(round(1000.0 / fps)))

    def write(fh: Any) -> None:
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0)
        fh.write(buf.getvalue())

    return atomic_write(path, write)
