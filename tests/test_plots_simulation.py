import subprocess
import sys

import numpy as np
import pytest
from PIL import Image, ImageSequence

pytest.importorskip("mujoco")

from rungait.gait import nominal_params  # noqa: E402
from rungait.plots._mpl import pyplot  # noqa: E402
from rungait.plots.animation import gif_frame_indices  # noqa: E402
from rungait.plots.simulation import (  # noqa: E402
    _cop_vs_zmp_figure,
    _foot_yaw_figure,
    _trunk_path_figure,
    plot_simulation,
    simulated_trajectory,
    simulation_series,
)
from rungait.sim.run import simulate_gait  # noqa: E402


def _rotation_wxyz(quat):
    """Rotation matrices (…, 3, 3) of unit quaternions (…, 4) stored ``w x y z`` (MuJoCo's order)."""
    w, x, y, z = np.moveaxis(np.asarray(quat, float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
NAMES = ["sim_trunk_path.png", "sim_cop_vs_zmp.png", "sim_foot_yaw.png", "sim_run.gif"]


@pytest.fixture(scope="module")
def sim():
    return simulate_gait(nominal_params())  # the open-loop nominal replay falls at about 2.9 s


@pytest.fixture(scope="module")
def written(sim, tmp_path_factory):
    out = tmp_path_factory.mktemp("sim_plots")
    return out, plot_simulation(sim, out)


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return np.asarray(line.get_xydata(), float)


def test_writes_four_valid_images(written):
    out, paths = written
    assert [p.name for p in paths] == NAMES
    assert all(p.parent == out and p.is_file() for p in paths)
    assert not list(out.glob(".*.tmp"))  # atomic writes left no temporary file
    for p in paths[:3]:
        assert p.read_bytes()[:8] == PNG_MAGIC
        with Image.open(p) as im:
            assert im.format == "PNG"
            assert im.size[0] == 8 * 130 and im.size[1] > 600  # 8 in wide at savefig.dpi = 130
    assert paths[3].read_bytes()[:6] == b"GIF89a"
    with Image.open(paths[3]) as im:
        assert im.format == "GIF" and im.size[0] == 320 and im.size[1] > 100


def test_gif_has_one_frame_per_rule_sample_of_the_record(sim, written):
    _, paths = written
    k = sim.record.t.shape[0]
    with Image.open(paths[3]) as im:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
    assert len(frames) == len(gif_frame_indices(k, sim.record.timestep))
    assert not np.array_equal(frames[0], frames[-1])


def test_trunk_path_figure_plots_the_record_and_the_plan(sim):
    r, ref = sim.record, sim.reference
    k = r.t.shape[0]
    plt = pyplot()
    fig = _trunk_path_figure(sim)
    try:
        side, top = fig.axes
        np.testing.assert_array_equal(_line(side, "simulated"), r.qpos[:, [0, 2]])
        np.testing.assert_array_equal(_line(top, "simulated"), r.qpos[:, [0, 1]])
        np.testing.assert_array_equal(_line(side, "planned"), ref.base_pos[:k][:, [0, 2]])
        fall = [ln for ln in side.get_lines() if str(ln.get_label()).startswith("fall")]
        if r.fell:
            assert len(fall) == 1
            np.testing.assert_array_equal(fall[0].get_xydata(), r.qpos[-1:, [0, 2]])
        else:
            assert not fall
    finally:
        plt.close(fig)


def test_cop_and_foot_yaw_figures_plot_the_measurements(sim):
    m, r = sim.measurements, sim.record
    plt = pyplot()
    fig = _cop_vs_zmp_figure(sim)
    try:
        for axis, ax in enumerate(fig.axes):
            name = "xy"[axis]
            np.testing.assert_array_equal(_line(ax, f"measured {name}-CoP"), np.c_[r.t, m.cop[:, axis]])
            np.testing.assert_array_equal(_line(ax, f"planned {name}-ZMP"), np.c_[r.t, m.planned_zmp[:, axis]])
    finally:
        plt.close(fig)
    fig = _foot_yaw_figure(sim)
    try:
        ax_yaw, ax_ratio = fig.axes
        yaw = _line(ax_yaw, "left foot yaw")[:, 1]
        np.testing.assert_allclose(yaw, np.degrees(m.foot_yaw[:, 0] - m.foot_yaw[0, 0]))
        assert yaw[0] == 0.0
        ratio = _line(ax_ratio, "right foot")[:, 1]
        np.testing.assert_array_equal(ratio, np.abs(m.foot_moment[:, 1]) / m.foot_limit[:, 1])
        assert np.array_equal(np.isnan(ratio), ~m.contact[:, 1])  # NaN exactly in the air
        assert np.array_equal(_line(ax_ratio, "limit")[:, 1], [1.0, 1.0])
    finally:
        plt.close(fig)
    flight = simulation_series(sim)["plan_flight"]
    assert flight.any() and not flight.all()  # the figure shades something, not everything


def test_simulated_trajectory_carries_the_record(sim):
    r, m = sim.record, sim.measurements
    plan = sim.plan.trajectory
    k = r.t.shape[0]
    tr = simulated_trajectory(sim)
    assert tr.n == 1 and tr.t.shape == (k,)
    np.testing.assert_array_equal(tr.t, r.t)
    np.testing.assert_array_equal(tr.base_pos[0], r.qpos[:, :3])
    np.testing.assert_array_equal(tr.q[0], r.qpos[:, 7:])
    np.testing.assert_array_equal(tr.contact[0], m.contact)
    np.testing.assert_array_equal(tr.base_quat[0, :, 3], r.qpos[:, 3])  # w last in x y z w
    np.testing.assert_allclose(tr.base_rot[0], _rotation_wxyz(r.qpos[:, 3:7]), atol=1e-12)
    np.testing.assert_array_equal(tr.qdd, plan.qdd[:, :k])  # not recorded: the plan's, cut to K samples
    np.testing.assert_array_equal(tr.knot_times, plan.knot_times)  # knots are not per-sample
    for name in ("base_lin_acc", "sole_vel", "reach_violation", "sole_pos", "base_ang_vel"):
        assert getattr(tr, name).shape[:2] == (1, k), name


def test_quaternion_helper_matches_known_rotation():
    half = np.radians(30.0)  # 60 deg about z
    rot = _rotation_wxyz(np.array([np.cos(half), 0.0, 0.0, np.sin(half)]))
    c, s = np.cos(2 * half), np.sin(2 * half)
    np.testing.assert_allclose(rot, [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)


def test_importing_the_module_does_not_import_matplotlib():
    code = "import sys, rungait.plots.simulation; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
