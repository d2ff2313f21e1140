"""The report's comparison table and its "what this means" paragraph come from the evaluations."""

from __future__ import annotations

import re

import numpy as np
import pytest

import rungait.report_gaits as rg
from rungait.gait import nominal_params
from rungait.objectives import evaluate_gaits
from rungait.report import ReportSection, ReportTable, render_report
from rungait.report_gaits import (
    COMPARISON_HEADERS,
    comparison_rows,
    fmt,
    interpretation,
    percent_change,
    physics_verdict,
)
from rungait.workflow import critical_friction_coefficient


@pytest.fixture(scope="module")
def two_gaits():
    x = nominal_params()
    y = x.copy()
    y[3] += 0.03  # lean the trunk a little more: a different, still feasible gait
    return evaluate_gaits(x, mu=0.9), evaluate_gaits(y, mu=0.9)  # (the nominal gait needs μ ≥ 0.84)


def test_fmt_and_percent():
    assert fmt(1 / 3, 3) == "0.333"
    assert fmt(0.0125) == "0.01250"
    assert fmt(4.9876) == "4.988"
    assert fmt(123456.0) == "1.235e+05"
    assert fmt(float("inf")) == "∞"
    assert percent_change(4.0, 3.0) == "-25.0 %"
    assert percent_change(-2.0, -1.0) == "+50.0 %"
    assert percent_change(0.0, 1.0) == ""


def test_one_table_with_units_and_change(two_gaits):
    a, b = two_gaits
    rows = comparison_rows(a, b, critical_mu=critical_friction_coefficient, exceedances={"nominal": [1.32]})
    assert COMPARISON_HEADERS == ("quantity", "unit", "nominal", "optimised", "change")
    by_name = {r[0]: r for r in rows}
    assert all(len(r) == 5 for r in rows)
    lean = by_name["trunk lean θ_trunk"]
    assert lean[1] == "rad" and lean[2] == "0.1500" and lean[3] == "0.1800" and lean[4] == "+20.0 %"
    assert by_name["flight speed S_f"][1] == "m/s"
    energy = by_name["energy J_e"]
    assert energy[1] == "W"
    assert energy[4] == percent_change(float(a.objectives[0, 0]), float(b.objectives[0, 0]))
    zmp = by_name["min ZMP margin to the support edge"]
    assert zmp[1] == "mm" and float(zmp[2]) == pytest.approx(1e3 * a.min_zmp_margin[0], rel=1e-2)
    assert by_name["critical floor friction μ*"][2] == fmt(critical_friction_coefficient(a), 3)
    assert by_name["|M_z| beyond the friction limit at t"][2:4] == ["1.32", "never"]
    assert by_name["feasible"][2] == "yes"


def test_the_report_shows_the_change_of_L_G_over_each_flight(two_gaits):
    a, b = two_gaits
    table = ReportTable(rg.flight_rows(a, b), rg.FLIGHT_HEADERS, caption=rg.FLIGHT_CAPTION)  # as the pipelines build it
    html = render_report(title="t", sections=[ReportSection("Flights", tables=(table,))], settings={}, versions={},
                         seeds=[])
    rows = re.findall(r"<tr>(.*?)</tr>", html, flags=re.S)
    for name, ev in (("nominal", a), ("optimised", b)):
        flights = ev.flight_phases(0)
        mine = [r for r in rows if r.startswith(f"<td>{name}</td>")]
        assert len(flights) == len(mine) == 5  # one row per flight
        for k, (f, row) in enumerate(zip(flights, mine, strict=True), start=1):
            cells = re.findall(r"<td[^>]*>(.*?)</td>", row)
            assert cells[1] == str(k)
            lo, hi = (float(v) for v in cells[2].split("–"))
            assert (lo, hi) == (pytest.approx(f["start_s"], abs=5e-4), pytest.approx(f["end_s"], abs=5e-4))
            mean, peak = (float(v) for v in cells[3].split(" / "))
            assert mean == pytest.approx(f["force_mean_body_weights"], rel=0.05) and mean <= peak
            dl = np.array([float(v) for v in cells[5].split(" / ")])
            np.testing.assert_allclose(dl, f["momentum_change_Nms"], atol=5e-7)
            # |ΔL_G| = |∫L̇ dt| ≤ ∫|L̇| dt, and the plan nearly conserves L_G in flight
            assert np.linalg.norm(dl) <= float(cells[4]) * 1.05 and float(cells[4]) < 0.01
    first = re.findall(r"<td[^>]*>(.*?)</td>", next(r for r in rows if r.startswith("<td>nominal</td>")))
    assert first[:2] == ["nominal", "1"] and first[2] == "0.710–0.790"  # the nominal gait's first flight


def test_paragraph_follows_the_numbers(two_gaits):
    a, b = two_gaits
    text = interpretation(a, b, sample_rate=100, floor_mu=0.9, critical_mu=critical_friction_coefficient)
    assert text.startswith("The optimised gait is feasible (checked at 100 Hz)")
    assert f"{fmt(1e3 * b.checked_zmp_margin[0], 2)} mm to spare, checked between the samples" in text
    assert f"μ* = {fmt(critical_friction_coefficient(b), 3)}" in text
    assert "neither gait spins" in text
    # on a floor slipperier than both gaits' critical friction, the paragraph says that they spin
    slippery = interpretation(a, b, sample_rate=100, floor_mu=0.05, critical_mu=critical_friction_coefficient)
    assert "so on the assumed floor (μ = 0.05) both gaits spin" in slippery


def test_paragraph_says_infeasible():
    x = nominal_params()
    bad = evaluate_gaits(x, mu=0.05)  # the yaw moment beats friction on this floor: infeasible
    assert not bad.feasible[0]
    text = interpretation(bad, bad, sample_rate=100, floor_mu=0.05, critical_mu=critical_friction_coefficient)
    assert text.startswith("The optimised gait is NOT feasible at 100 Hz: it violates")
    assert "yaw_friction" in text


def test_physics_verdict_from_the_replays():
    from rungait.sim.run import replay_key

    s = {replay_key("nominal", "pd", 0.6): {"fell": False, "total_abs_foot_yaw_deg": 27.6},
         replay_key("optimised", "pd", 0.6): {"fell": False, "total_abs_foot_yaw_deg": 15.8},
         replay_key("nominal", "pd", 0.124): {"fell": True, "fall_time_s": 3.2, "total_abs_foot_yaw_deg": 124.0},
         replay_key("optimised", "pd", 0.124): {"fell": False, "total_abs_foot_yaw_deg": 72.0},
         replay_key("nominal", "wbc", 0.6): {"fell": False, "total_abs_foot_yaw_deg": 5.0,
                                             "max_abs_foot_yaw_deg": 0.93, "cop_error_rms_mm": 9.2},
         replay_key("optimised", "wbc", 0.6): {"fell": False, "total_abs_foot_yaw_deg": 4.0,
                                               "max_abs_foot_yaw_deg": 0.61, "cop_error_rms_mm": 8.6}}
    text = physics_verdict(s, [0.6, 0.124])
    assert text.startswith("In MuJoCo, open loop (planned torques + PD servos): on a floor of μ = 0.6 both gaits "
                           "stayed up")
    assert "turned 43 % less in yaw (15.8° against 27.6° in total)" in text
    assert "μ = 0.124 the nominal gait fell at 3.20 s and the optimised gait stayed up" in text
    assert ("In MuJoCo, under the whole-body controller: on a floor of μ = 0.6 both gaits stayed up; the optimised "
            "gait's feet turned 20 % less in yaw (4.00° against 5.00° in total, at most 0.61° against 0.93° in one "
            "stance), CoP 8.6 / 9.2 mm RMS from the planned ZMP.") in text
    assert physics_verdict(s, [0.6], controllers=("wbc",)).count("In MuJoCo") == 1
    assert physics_verdict({}, [0.6]) == ""


def test_physics_verdict_reads_the_keys_compare_gaits_writes():
    # the keys come from the same helper as the comparison's sims: a replay the report has must be found
    pytest.importorskip("mujoco")
    from rungait.sim.run import compare_gaits

    x = nominal_params()
    cmp = compare_gaits({"nominal": x, "optimised": x}, [0.6])
    text = physics_verdict({k: sim.summary for k, sim in cmp.sims.items()}, [0.6], ("pd",))
    assert text.startswith("In MuJoCo, open loop (planned torques + PD servos): on a floor of μ = 0.6")


def test_speed_sentence_from_table2():
    from rungait.pipelines.reproduce import aar_sentence as _aar_sentence

    md = ("Table 2 — problem `gait`\n\n| algorithm | stuck | mean NFC | AAR (mean of ratios) | AAR (ratio of means) |\n"
          "|---|---:|---:|---:|---:|\n| OBL-PSO (`oblpso`) | 0/60 | 357 | 3.93 [3.38, 4.50] | 3.10 |\n"
          "| GA (`ga`) | 0/60 | 1106 | 1 | 1 |\n")
    text = _aar_sentence(md)
    assert text.startswith("Speed: OBL-PSO (`oblpso`) reached the value to reach with an acceleration rate (AAR) "
                           "of 3.93 [3.38, 4.50] against the GA (AAR (mean of ratios)")
    assert "stuck in 0/60 runs" in text
    assert _aar_sentence(md.replace("3.93 [3.38, 4.50]", "—")) == ""
