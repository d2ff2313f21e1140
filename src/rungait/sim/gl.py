"""Choosing MuJoCo's headless OpenGL backend (extra ``[sim]``).

MuJoCo picks its backend from ``MUJOCO_GL`` when it is first imported, so the choice is made before that: unless the
user set ``MUJOCO_GL``, :func:`rungait.sim.replay.load_mujoco` asks :func:`select_gl_backend`, which tries EGL (a GPU
driver, or Mesa's software EGL) and then OSMesa (Mesa's software rasteriser, Debian's ``libosmesa6``: no GPU
needed), each in a fresh subprocess because a failed OpenGL platform cannot be swapped out inside a process. The
renderer (:mod:`rungait.plots.render`) raises :class:`RenderUnavailable` with :func:`unavailable_message`.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Sequence

__all__ = ["GL_BACKENDS", "RenderSkipped", "RenderUnavailable", "probe_gl_backend", "select_gl_backend",
           "unavailable_message"]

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


class RenderSkipped(RuntimeWarning):
    """A rendering was skipped because MuJoCo cannot render here (the message says which file and why)."""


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
