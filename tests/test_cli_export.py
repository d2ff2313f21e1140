import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rungait.cli import app
from rungait.gait import nominal_params

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_export_trajectory_npz_and_csv(tmp_path):
    out = tmp_path / "traj.npz"
    res = runner.invoke(app, ["export", "trajectory", "--out", str(out), "--csv"])
    assert res.exit_code == 0, res.output
    d = np.load(out, allow_pickle=False)
    t = d["t"]
    assert t.shape == (321,)
    assert d["joint_names"].dtype.kind == "U" and list(d["joint_names"][:2]) == ["l_hip_yaw", "l_hip_roll"]
    for k, shape in (("q", (321, 12)), ("qd", (321, 12)), ("qdd", (321, 12)), ("base_pos", (321, 3)),
                     ("base_quat", (321, 4)), ("base_lin_vel", (321, 3)), ("base_ang_vel", (321, 3)),
                     ("base_lin_acc", (321, 3)), ("base_ang_acc", (321, 3)), ("contact", (321, 2))):
        assert d[k].shape == shape, k
    assert d["contact"].dtype == bool
    for k, shape in (("zmp", (321, 2)), ("zmp_pointmass", (321, 2)), ("yaw_moment", (321,)),
                     ("yaw_moment_pointmass", (321,)), ("friction_moment_limit", (321,)), ("tau", (321, 12)),
                     ("ground_wrench", (321, 6))):
        assert d[k].shape == shape, k
    flight = ~d["contact"].any(axis=1)
    assert np.isnan(d["zmp"][flight]).all() and np.isnan(d["yaw_moment"][flight]).all()
    assert np.isfinite(d["zmp"][d["contact"].all(axis=1)]).all()
    # standing at t = 0: the ground carries the weight
    from rungait.robot import default_robot

    r = default_robot()
    assert d["ground_wrench"][0, 2] == pytest.approx(r.total_mass * r.gravity, rel=0.05)
    np.testing.assert_allclose(d["params"], nominal_params(), rtol=0, atol=0)
    rows = (tmp_path / "traj.csv").read_text().splitlines()
    assert len(rows) == 322 and rows[0].startswith("t,base_x")
    first = np.array(rows[1].split(","), dtype=float)
    assert first.shape == (10 + 36,)
    np.testing.assert_allclose(first[10:22], d["q"][0], atol=1e-9)


def test_plot_stability_cli(tmp_path):
    res = runner.invoke(app, ["plot", "stability", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == ["fig10_yaw_moment.png", "fig8_zmp_x.png", "fig9_zmp_y.png", "zmp_top_view.png"]


def test_export_urdf_and_mjcf(tmp_path):
    out = tmp_path / "robot.urdf"
    res = runner.invoke(app, ["export", "urdf", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "<robot" in out.read_text() and "r_sole" in out.read_text()
    out = tmp_path / "robot.xml"
    res = runner.invoke(app, ["export", "mjcf", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "<mujoco" in out.read_text() and 'site name="l_sole"' in out.read_text()


@pytest.mark.parametrize(
    ("params", "needle"),
    [
        ("0.02,0.02,0.1", "need exactly 6"),
        ("0.02,0.02,0.1,0.1,0.01,0.1,0.3", "need exactly 6"),
        ("0.02,nan,0.1,0.1,0.01,0.1", "d_xe"),
        ("0.02,0.02,abc,0.1,0.01,0.1", "D_s"),
        ("0.02,0.02,0.1,0.1,0.5,0.1", "H_f = 0.5: outside"),
    ],
)
def test_bad_params_exit_2(tmp_path, params, needle):
    res = runner.invoke(app, ["export", "trajectory", "--out", str(tmp_path / "x.npz"), "--params", params])
    assert res.exit_code == 2
    assert needle in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "x.npz").exists()


def test_bad_robot_file_exit_2_in_a_real_process(tmp_path):
    bad = tmp_path / "bad.toml"
    text = (ROOT / "robots" / "paper_table1.toml").read_text()
    text = text.replace("mass = 1.38 ", "mass = -1.38 ").replace("hip_width = 0.08", "hip_width = 0.08\nfoo = 1")
    bad.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "rungait", "export", "urdf", "--robot", str(bad), "--out",
                           str(tmp_path / "r.urdf")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "trunk.mass" in proc.stderr and "foo" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_robot_missing_file_exit_2(tmp_path):
    res = runner.invoke(app, ["export", "urdf", "--robot", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "r")])
    assert res.exit_code == 2 and "does not exist" in res.output
