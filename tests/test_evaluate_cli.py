"""``rungait evaluate``: table, JSON keys, exit code 2 on bad input, infeasible gaits named."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rungait.cli import app
from rungait.objectives import constraint_names, evaluate_gaits

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()
UNREACHABLE = "0.07,0.07,0.14,0.30,0.03,0.5"


def run_json(*args: str) -> dict:
    res = runner.invoke(app, ["evaluate", "--json", *args])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_json_has_the_documented_keys_and_matches_the_api():
    d = run_json()
    assert set(d["objectives"]) == {"energy_W", "zmp_margin", "yaw_sq"}
    for k in ("max_abs_yaw_moment_Nm", "min_friction_margin_Nm", "zmp_inside_support", "feasible", "constraints",
              "flight_residual"):
        assert k in d, k
    assert isinstance(d["zmp_inside_support"], bool) and isinstance(d["feasible"], bool)
    assert list(d["constraints"]) == list(constraint_names())
    ev = evaluate_gaits(list(d["params"].values()), sample_rate=250.0)  # the CLI reports at the optimisation rate
    assert d["objectives"]["energy_W"] == pytest.approx(ev.objectives[0, 0], rel=1e-12)
    assert d["max_abs_yaw_moment_Nm"] == pytest.approx(ev.max_abs_yaw_moment[0], rel=1e-12)
    assert d["flight_residual"]["force_integral_Ns"] > 0


def test_zmp_safety_is_stated_and_can_be_the_optimisers():
    # the nominal gait at 250 Hz: 1.66 mm at the contact-edge probes, 1.40 mm in the 1 kHz estimate between two of
    # them (6.00 mm between the regular samples), so inside the support but not 5 mm inside
    plain, strict = run_json(), run_json("--zmp-safety", "5")
    assert plain["zmp_safety_m"] == 0.0 and plain["feasible"] is True
    assert strict["zmp_safety_m"] == pytest.approx(0.005) and strict["feasible"] is False
    assert strict["violated"] == ["zmp_support"]
    assert plain["checked_zmp_margin_m"] == pytest.approx(0.00140, abs=1e-5) == strict["checked_zmp_margin_m"]
    # here the contact-edge probes set the smallest margin (a probe) and the checked one (the estimate between two
    # probes; the regular samples: 6.00 mm)
    edge = plain["contact_edge_probes"]
    assert edge["count"] == 132
    assert edge["zmp_margin_between_m"] == pytest.approx(plain["checked_zmp_margin_m"], abs=1e-15)
    assert edge["min_zmp_margin_m"] == pytest.approx(0.00166, abs=1e-5)
    assert plain["min_zmp_margin_m"] == pytest.approx(edge["min_zmp_margin_m"], abs=1e-15)
    assert edge["max_yaw_excess_Nm"] < edge["yaw_excess_between_Nm"] < 0  # the nominal gait never spins
    assert 0 < edge["max_friction_ratio"] <= plain["max_friction_ratio"]
    res = runner.invoke(app, ["evaluate", "--zmp-safety", "5"])
    assert "feasible (ZMP at least 5 mm inside): no (zmp_support)" in res.stdout
    res = runner.invoke(app, ["evaluate", "--zmp-safety", "nan"])
    assert res.exit_code == 2 and "--zmp-safety = nan" in res.output and "Traceback" not in res.output


def test_unreachable_gait_is_reported_infeasible():
    d = run_json("--params", UNREACHABLE)
    assert d["feasible"] is False
    assert "ik_reach" in d["violated"] and d["constraints"]["ik_reach"] > 0


def test_table_output_names_objectives_and_constraints():
    res = runner.invoke(app, ["evaluate", "--params", UNREACHABLE])
    assert res.exit_code == 0, res.output
    for word in ("energy_W", "zmp_margin", "yaw_sq", "ik_reach", "VIOLATED", "feasible (ZMP inside): no"):
        assert word in res.stdout, word


@pytest.mark.parametrize(
    ("params", "needle"),
    [("1,2", "need exactly 6"), ("0.02,0.02,abc,0.1,0.01,0.2", "D_s"), ("0.02,0.02,0.1,0.1,0.01,9", "S_f"),
     ("0.02,0.02,0.1,nan,0.01,0.2", "theta_trunk")],
)
def test_bad_params_exit_2_naming_the_problem(params, needle):
    res = runner.invoke(app, ["evaluate", "--params", params])
    assert res.exit_code == 2
    assert needle in res.output
    assert "Traceback" not in res.output


def test_bad_robot_file_exits_2_naming_the_field(tmp_path):
    text = (ROOT / "robots" / "paper_table1.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("friction_coefficient = 0.6", "friction_coefficient = -0.6", 1))
    res = runner.invoke(app, ["evaluate", "--robot", str(bad)])
    assert res.exit_code == 2
    assert "friction_coefficient" in res.output
    missing = runner.invoke(app, ["evaluate", "--robot", str(tmp_path / "nope.toml")])
    assert missing.exit_code == 2


def test_bad_model_option_exits_2():
    res = runner.invoke(app, ["evaluate", "--friction-model", "coulomb"])
    assert res.exit_code == 2 and "friction_model" in res.output
