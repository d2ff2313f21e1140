"""``rungait simulate``: outputs, the comparison table, bad input and a missing [sim] extra."""

import json
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from rungait.cli import app
from rungait.gait import nominal_params
from rungait.sim.run import replay_dir

pytest.importorskip("mujoco")
runner = CliRunner()


def _has_wbc():
    try:
        import daqp  # noqa: F401
        import pinocchio  # noqa: F401
    except ImportError:
        return False
    return True


def test_slippery_floor_is_below_the_assumed_floor_when_it_can_be():
    from rungait.pipelines.simulate import slippery_floor

    assert slippery_floor({"a": 0.4, "b": 0.84}, 0.6) == 0.5  # b already spins on 0.6: test below it
    assert slippery_floor({"a": 0.3, "b": 0.5}, 0.6) == 0.4  # both hold on 0.6: halfway between them
    assert slippery_floor({"a": 0.3, "b": 0.5}) == 0.4
    assert slippery_floor({"a": 0.7, "b": 0.9}, 0.6) == 0.8  # both spin on 0.6
    assert slippery_floor({"a": 0.5, "b": 0.5}, 0.6) is None


def test_simulate_writes_json_and_npz(tmp_path):
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--no-figures"])
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "sim.json").read_text())
    arrays = np.load(tmp_path / "sim.npz", allow_pickle=False)
    assert doc["controller"] == "pd" and doc["timestep_s"] == 1e-3 and doc["sole_grid"] == [8, 5]
    assert doc["kp"] == 30.0 and doc["kv"] == 0.75 and doc["ct_frequency"] == 40.0
    # every controller's file is self-describing: the whole-body settings (defaults here) and the perturbation
    assert doc["wbc"]["com_frequency"] == 10.0 and doc["wbc"]["solver"] == "daqp" and len(doc["wbc"]) == 24
    assert doc["perturbation"]["trunk_mass_scale"] == 1.0 and doc["perturbation"]["push_force"] == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(doc["params"], nominal_params(), rtol=1e-15)
    n = arrays["t"].shape[0]
    assert doc["simulated_s"] == pytest.approx(arrays["t"][-1])
    assert arrays["qpos"].shape == (n, 19) and arrays["foot_wrench"].shape == (n, 2, 6)
    assert "real-time factor" in res.output


def test_simulate_compare_table(tmp_path):
    opt = ",".join(repr(float(v)) for v in nominal_params() * np.array([1, 1, 1, 0.5, 1, 1]))
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--compare", "--params", opt, "--no-figures"])
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "compare.json").read_text())
    assert doc["floors"][0] == 0.6
    controllers = ["pd", "wbc"] if _has_wbc() else ["pd"]
    assert len(doc["rows"]) == 2 * len(controllers) * len(doc["floors"])
    assert {r["gait"] for r in doc["rows"]} == {"nominal", "optimised"}
    assert sorted({r["controller"] for r in doc["rows"]}) == controllers  # wbc next to pd
    window = doc["common_window_s"]
    for row in doc["rows"]:
        sim = json.loads((tmp_path / replay_dir(row["gait"], row["controller"], row["floor mu"]) / "sim.json")
                         .read_text())
        assert sim["controller"] == row["controller"]
        assert row["max touchdown error [ms]"] == sim["touchdown_error_ms_max"]
        assert row["total foot yaw slip [deg]"] == sim["total_abs_foot_yaw_deg"]
        assert row["fell"] == sim["fell"]
        assert window <= sim["simulated_s"]
        if window == sim["simulated_s"]:  # the whole run is inside the window: the windowed sums are the totals
            assert row[f"foot yaw slip to {window:.2f} s [deg]"] == pytest.approx(sim["total_abs_foot_yaw_deg"],
                                                                                 rel=1e-12)
            assert row[f"peak M_z/limit to {window:.2f} s"] == pytest.approx(sim["peak_moment_over_limit"],
                                                                            rel=1e-12)
    # the flatter trunk needs less friction, so there is a floor on which the one gait spins and the other does not
    assert len(doc["floors"]) == 2
    lo, hi = sorted(doc["critical_friction_planned"].values())
    top = doc["floors"][0] if lo < doc["floors"][0] < hi else hi
    assert doc["floors"][1] == pytest.approx(0.5 * (lo + top), abs=1e-4) and lo < doc["floors"][1] < hi
    table = (tmp_path / "compare.md").read_text().splitlines()
    assert table[0].startswith("| gait | controller | floor mu |") and len(table) == 2 + len(doc["rows"])
    assert len({line.count(" | ") for line in table if not line.startswith("|---")}) == 1  # same cells per row


def test_bad_arguments_exit_2_naming_every_problem(tmp_path):
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--mu", "-1", "--sole-grid", "3y",
                              "--controller", "foo", "--torque-limit", "-2", "--kp", "-1", "--timestep", "0.0007",
                              "--physics-substeps", "0", "--params", "1,2,3"])
    assert res.exit_code == 2
    for word in ("--mu", "--sole-grid", "--controller", "--torque-limit", "--kp", "--timestep", "--physics-substeps",
                 "--params"):
        assert word in res.output, word
    assert "8 problem(s)" in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "sim.json").exists()


def test_a_huge_sole_grid_exits_2_before_anything_is_built(tmp_path):
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path), "--sole-grid", "1000x1000"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert ("--sole-grid = (1000, 1000): at most 50 points along a side and 400 per sole (this is 1000000)"
            in res.output)
    assert "1 problem(s)" in res.output
    assert not any(tmp_path.iterdir())


def test_out_must_be_a_directory_and_one_optimised_gait(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    res = runner.invoke(app, ["simulate", "--out", str(f), "--compare", "--result", str(f), "--params",
                              ",".join(repr(float(v)) for v in nominal_params())])
    assert res.exit_code == 2
    assert "is a file" in res.output and "give one of them" in res.output


def test_bad_result_file_exits_2(tmp_path):
    bad = tmp_path / "result.json"
    bad.write_text("{}")
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path / "o"), "--compare", "--result", str(bad)])
    assert res.exit_code == 2 and "result.json" in res.output


def test_without_the_sim_extra_exit_2_with_the_install_command(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` raise ImportError
    res = runner.invoke(app, ["simulate", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "pip install 'rungait[sim]'" in res.output
    assert not any(tmp_path.iterdir())


def test_cli_defaults_are_the_simulation_defaults():
    """The command keeps literal defaults (so `rungait --help` needs no numpy); they must not drift."""
    import inspect

    from rungait.commands.simulate import simulate
    from rungait.sim import SimOptions

    params = inspect.signature(simulate).parameters
    opts = SimOptions()
    for name in ("timestep", "physics_substeps", "kp", "kv", "torque_limit"):
        assert params[name].default == getattr(opts, name), name
    assert params["sole_grid"].default == "x".join(map(str, opts.sole_grid))
    assert params["controller"].default == opts.controller.value
