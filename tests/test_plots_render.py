"""MuJoCo's offscreen rendering of a replay (EGL), run in fresh processes so that MUJOCO_GL takes effect."""

import json
import os
import subprocess
import sys

import pytest
from PIL import Image

from rungait.plots.animation import gif_frame_indices

pytest.importorskip("mujoco")

PROBE = "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); mujoco.Renderer(m, 8, 8).close()"


def _run(args, gl):
    env = dict(os.environ, MUJOCO_GL=gl)
    return subprocess.run([sys.executable, "-m", "rungait", *args], capture_output=True, text=True, env=env,
                          timeout=300)


def _egl_works():
    env = dict(os.environ, MUJOCO_GL="egl")
    return subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, timeout=120).returncode == 0


@pytest.mark.skipif(not _egl_works(), reason="no EGL offscreen context on this machine")
def test_render_writes_a_gif_of_the_replay(tmp_path):
    res = _run(["simulate", "--out", str(tmp_path), "--no-figures", "--render"], "egl")
    assert res.returncode == 0, res.stderr
    doc = json.loads((tmp_path / "sim.json").read_text())
    gif = Image.open(tmp_path / "sim_render.gif")
    n = round(doc["simulated_s"] / doc["timestep_s"]) + 1
    assert gif.size == (400, 300)
    assert gif.n_frames == len(gif_frame_indices(n, doc["timestep_s"]))
    first = gif.convert("RGB").tobytes()
    gif.seek(gif.n_frames // 2)
    assert gif.convert("RGB").tobytes() != first  # the robot moves
    assert not (tmp_path / "sim_run.gif").exists()  # --no-figures: only what was asked for


def test_without_an_opengl_context_the_rest_is_still_written(tmp_path):
    """GLFW needs a display; without one MuJoCo imports but cannot render."""
    if os.environ.get("DISPLAY"):
        pytest.skip("a display is available, so GLFW may render")
    res = _run(["simulate", "--out", str(tmp_path), "--no-figures", "--render"], "glfw")
    assert res.returncode == 0, res.stderr
    assert "sim_render.gif not written" in res.stderr and "MUJOCO_GL=glfw" in res.stderr
    # once, as a plain line: the warning category (not its text) marks it
    assert res.stderr.count("warning: sim_render.gif not written") == 1 and "RenderSkipped" not in res.stderr
    assert (tmp_path / "sim.json").exists() and (tmp_path / "sim.npz").exists()
    assert not (tmp_path / "sim_render.gif").exists()


def test_a_backend_that_breaks_the_import_exits_2(tmp_path):
    env = dict(os.environ, MUJOCO_GL="osmesa")
    if subprocess.run([sys.executable, "-c", "import mujoco"], env=env, capture_output=True).returncode == 0:
        pytest.skip("OSMesa is installed here")
    res = _run(["simulate", "--out", str(tmp_path)], "osmesa")
    assert res.returncode == 2
    assert "MUJOCO_GL=osmesa" in res.stderr and "Traceback" not in res.stderr
    assert not any(tmp_path.iterdir())


# Without a vendor library libglvnd finds no EGL driver: EGL fails here the way it does on a machine without one.
_NO_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"}


def _run_auto(args, extra_env):
    """The CLI with MUJOCO_GL unset, so that rungait chooses the backend."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")} | extra_env
    return subprocess.run([sys.executable, "-m", "rungait", *args], capture_output=True, text=True, env=env,
                          timeout=300)


def test_select_tries_egl_then_osmesa():
    from rungait.plots import render

    tried = []

    def probe(backend):
        tried.append(backend)
        return None if backend == "osmesa" else "no EGL device"

    assert render.select_gl_backend(probe=probe) == "osmesa"
    assert tried == ["egl", "osmesa"]
    assert render.select_gl_backend(probe=lambda b: f"{b} broken") is None
    msg = render.unavailable_message("egl", "no context")
    assert "MUJOCO_GL=egl: no context" in msg and "MUJOCO_GL=osmesa: osmesa broken" in msg
    assert "libosmesa6" in msg and "stick-figure GIF" in msg


def test_osmesa_renders_when_egl_is_missing(tmp_path):
    from rungait.plots.render import probe_gl_backend

    if probe_gl_backend("osmesa") is not None:
        pytest.skip("no OSMesa here (Debian: apt-get install libosmesa6)")
    # rendering is on by default: no --render needed
    res = _run_auto(["simulate", "--out", str(tmp_path), "--no-figures"], _NO_EGL)
    assert res.returncode == 0, res.stderr
    gif = Image.open(tmp_path / "sim_render.gif")
    assert gif.size == (400, 300) and gif.n_frames > 50
    assert "not written" not in res.stderr


def test_neither_backend_says_so_and_keeps_the_stick_figure(tmp_path):
    # PYOPENGL_PLATFORM=egl makes MuJoCo's OSMesa context refuse to load, and EGL has no driver
    res = _run_auto(["simulate", "--out", str(tmp_path)], _NO_EGL | {"PYOPENGL_PLATFORM": "egl"})
    assert res.returncode == 0, res.stderr
    assert "sim_render.gif not written" in res.stderr
    assert "MUJOCO_GL=egl" in res.stderr and "MUJOCO_GL=osmesa" in res.stderr and "libosmesa6" in res.stderr
    assert not (tmp_path / "sim_render.gif").exists()
    assert Image.open(tmp_path / "sim_run.gif").n_frames > 50  # the matplotlib stick figure


def test_mujoco_imported_with_glfw_and_no_display_does_not_abort(tmp_path):
    """Something imported mujoco before MUJOCO_GL was chosen: GLFW would abort the process; rungait refuses."""
    script = (
        "import warnings, mujoco\n"
        "from rungait.gait import nominal_params\n"
        "from rungait.sim import SimOptions\n"
        "from rungait.pipelines.simulate import write_simulation\n"
        "from rungait.sim.run import simulate_gait\n"
        "sim = simulate_gait(nominal_params(), None, SimOptions())\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        f"    paths = write_simulation(sim, {str(tmp_path)!r}, figures=False, render=True)\n"
        "print('|'.join(str(x.message) for x in w))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "sim_render.gif not written" in res.stdout and "GLFW backend" in res.stdout
    assert (tmp_path / "sim.json").exists() and not (tmp_path / "sim_render.gif").exists()
