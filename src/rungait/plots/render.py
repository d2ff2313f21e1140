"""MuJoCo's own offscreen rendering of a replay, as a GIF (extra ``[sim]``).

Headless rendering needs an OpenGL context without a display. MuJoCo picks its backend from ``MUJOCO_GL`` when
it is first imported, so the choice is made before that: unless the user set ``MUJOCO_GL``,
:func:`rungait.sim.replay.load_mujoco` asks :func:`rungait.sim.gl.select_gl_backend`, which tries EGL (a GPU
driver, or Mesa's software EGL) and then OSMesa (Mesa's software rasteriser, Debian's ``libosmesa6``: no GPU
needed), each in a fresh subprocess because a failed OpenGL platform cannot be swapped out inside a process. Where
neither works, :func:`write_rendered_gif` raises :class:`RenderUnavailable` with every backend's reason, and the
caller carries on with the matplotlib stick animation.
"""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..io import atomic_write
from ..sim.gl import GL_BACKENDS, RenderUnavailable, probe_gl_backend, select_gl_backend, unavailable_message
from .animation import gif_frame_indices

if TYPE_CHECKING:
    from ..sim.run import Simulation

__all__ = ["GL_BACKENDS", "RenderUnavailable", "probe_gl_backend", "render_frames", "select_gl_backend",
           "unavailable_message", "write_rendered_gif"]


def _check_headless_context() -> None:
    """Refuse, rather than crash, when MuJoCo was already imported with GLFW and there is no display: GLFW then
    aborts the whole process (this happens when something imported ``mujoco`` before ``MUJOCO_GL`` was chosen)."""
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:
        return
    cls = getattr(gl_context, "GLContext", None)
    if cls is None or not getattr(cls, "__module__", "").startswith("mujoco.glfw"):
        return
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or sys.platform == "darwin":
        return
    raise RenderUnavailable(unavailable_message(
        "glfw", "MuJoCo was imported with the GLFW backend before MUJOCO_GL was set, and GLFW needs a display; "
                "set MUJOCO_GL=egl or MUJOCO_GL=osmesa before the first import of mujoco"))


def render_frames(sim: Simulation, frames: np.ndarray, width: int = 480, height: int = 360) -> list[np.ndarray]:
    """RGB images (height, width, 3) of the record's samples ``frames``, seen from the side by a camera that
    follows the trunk.

    Raises:
        RenderUnavailable: no OpenGL context (the message says which ``MUJOCO_GL`` was tried).
    """
    from ..sim.replay import build_model, load_mujoco

    mujoco = load_mujoco()
    _check_headless_context()
    model = build_model(sim.robot, sim.options)
    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # MuJoCo raises several types (FatalError, AttributeError) for a missing GL
        backend = os.environ.get("MUJOCO_GL", "default")
        raise RenderUnavailable(unavailable_message(backend, f"{type(exc).__name__}: {exc}")) from None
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
