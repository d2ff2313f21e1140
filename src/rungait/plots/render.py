"""MuJoCo's own offscreen rendering of a replay, as a GIF (extra ``[sim]``).

Headless rendering needs an OpenGL context without a display. MuJoCo picks its backend from ``MUJOCO_GL`` when
it is first imported, so the choice is made before that: unless the user set ``MUJOCO_GL``,
:func:`rungait.sim.replay.load_mujoco` asks :func:`select_gl_backend`, which tries EGL (a GPU driver, or Mesa's
software EGL) and then OSMesa (Mesa's software rasteriser, Debian's ``libosmesa6``: no GPU needed), each in a fresh
subprocess because a failed OpenGL platform cannot be swapped out inside a process. Where neither works,
:func:`write_rendered_gif` raises :class:`RenderUnavailable` with every backend's reason, and the caller carries on
with the matplotlib stick animation.
"""

from __future__ import annotations

import io
import os
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..io import atomic_write
from .animation import gif_frame_indices

if TYPE_CHECKING:
    from ..sim.run import Simulation

__all__ = ["GL_BACKENDS", "RenderUnavailable", "probe_gl_backend", "render_frames", "select_gl_backend",
           "unavailable_message", "write_rendered_gif"]

#: Headless OpenGL backends in the order they are tried.
GL_BACKENDS = ("egl", "osmesa")

#: Renders one small frame; run in a subprocess with ``MUJOCO_GL`` set to the backend under test.
_PROBE = """
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="0.1"/></worldbody></mujoco>')
d = mujoco.MjData(m)
r = mujoco.Renderer(m, 16, 16)
try:
    mujoco.mj_forward(m, d)
    r.update_scene(d)
    assert r.render().shape == (16, 16, 3)
finally:
    r.close()
"""

#: backend -> why it failed, from the last :func:`select_gl_backend` (for the message of :class:`RenderUnavailable`)
_FAILED: dict[str, str] = {}


class RenderUnavailable(RuntimeError):
    """MuJoCo could not create an offscreen OpenGL context here."""


def probe_gl_backend(backend: str, timeout: float = 60.0) -> str | None:
    """None if MuJoCo renders a frame offscreen with ``MUJOCO_GL=backend`` (tried in a fresh Python), else why not."""
    env = dict(os.environ, MUJOCO_GL=backend)
    try:
        res = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True,
                             timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}"
    if res.returncode == 0:
        return None
    lines = [ln.strip() for ln in res.stderr.splitlines() if ln.strip()]
    return (lines[-1] if lines else f"exit code {res.returncode}")[:300]


def select_gl_backend(candidates: Sequence[str] = GL_BACKENDS,
                      probe: Callable[[str], str | None] = probe_gl_backend) -> str | None:
    """The first of ``candidates`` with which MuJoCo renders offscreen here, or None when none does (the reasons
    are kept for :class:`RenderUnavailable`)."""
    _FAILED.clear()
    for backend in candidates:
        why = probe(backend)
        if why is None:
            return backend
        _FAILED[backend] = why
    return None


def unavailable_message(backend: str, error: str) -> str:
    """What to tell the user when no offscreen context could be made with ``MUJOCO_GL=backend``."""
    tried = {**_FAILED, backend: error}
    reasons = "; ".join(f"MUJOCO_GL={b}: {why.rstrip('. ')}" for b, why in tried.items())
    return (f"MuJoCo cannot render offscreen here ({reasons}). Install a GPU driver with EGL, or "
            "Mesa's software renderer (Debian: apt-get install libosmesa6, then MUJOCO_GL=osmesa); the matplotlib "
            "stick-figure GIF is written instead")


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
