import json

import numpy as np
import pytest
from typer.testing import CliRunner

from rungait.cli import app

runner = CliRunner()


def _config(tmp_path, text):
    p = tmp_path / "opt.toml"
    p.write_text(text)
    return p


def test_optimize_writes_result_front_and_figures(tmp_path):
    # 48 evaluations: the plumbing, not the 5 mm ZMP safety margin of a real run. Seed 4: its front holds a gait
    # that is also feasible at 1 kHz (with seeds 1–3 the 48 evaluations find none)
    cfg = _config(tmp_path, "[problem]\nsample_rate = 25.0\nzmp_safety = 0.0\n"
                            "[settings]\nswarm_size = 12\narchive_size = 12\n")
    out = tmp_path / "run"
    res = runner.invoke(app, ["optimize", "--config", str(cfg), "--algorithm", "oblmopso", "--seed", "4",
                              "--max-nfc", "48", "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "gaits of the front at 1000 Hz before choosing one" in res.output  # no silent pause
    doc = json.loads((out / "result.json").read_text())
    assert doc["nfc"] == 48 and doc["seed"] == 4 and doc["algorithm"] == "oblmopso"
    assert doc["history"]["nfc"][-1] == 48
    best = doc["best_compromise"]
    assert set(best["objectives"]) == {"energy_W", "zmp_margin", "yaw_sq"}
    assert best["feasible"] is True and doc["found_feasible"] is True
    assert doc["settings"]["problem"]["sample_rate"] == 25.0
    assert "numpy" in doc["versions"]
    front = np.load(out / "front.npz", allow_pickle=False)
    assert front["params"].shape[1] == 6 and front["objectives"].shape == (front["params"].shape[0], 3)
    np.testing.assert_allclose(front["objectives"], doc["front"]["objectives"])
    assert (out / "pareto_front.png").stat().st_size > 10_000
    assert (out / "convergence.png").stat().st_size > 10_000


def test_same_seed_same_result(tmp_path):
    cfg = _config(tmp_path, "[problem]\nsample_rate = 25.0\n[settings]\nswarm_size = 10\n")
    docs = []
    for k in range(2):
        out = tmp_path / f"r{k}"
        res = runner.invoke(app, ["optimize", "--config", str(cfg), "--max-nfc", "30", "--seed", "5", "--out",
                                  str(out), "--no-progress"])
        assert res.exit_code == 0, res.output
        docs.append(json.loads((out / "result.json").read_text()))
    assert docs[0]["front"] == docs[1]["front"] and docs[0]["history"] == docs[1]["history"]


def test_scalar_ga_run(tmp_path):
    cfg = _config(tmp_path, "[problem]\nsample_rate = 25.0\n[settings]\npop_size = 10\n")
    out = tmp_path / "ga"
    res = runner.invoke(app, ["optimize", "--config", str(cfg), "--algorithm", "ga", "--max-nfc", "30",
                              "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    assert json.loads((out / "result.json").read_text())["nfc"] == 30


@pytest.mark.parametrize(
    ("text", "args", "needles"),
    [
        ("algorithm = 'sgd'\nmax_nfc = 0\n", [], ["algorithm", "max_nfc"]),
        ("[problem]\nsample_rat = 25.0\n", [], ["sample_rat"]),
        ("[problem]\nsample_rate = nan\n", [], ["sample_rate"]),
        ("", ["--algorithm", "adam"], ["adam"]),
        ("[settings]\nswarm_sise = 3\n", [], ["swarm_sise"]),
    ],
)
def test_bad_config_exit_2(tmp_path, text, args, needles):
    cfg = _config(tmp_path, text)
    out = tmp_path / "bad"
    res = runner.invoke(app, ["optimize", "--config", str(cfg), "--out", str(out), "--no-progress", *args])
    assert res.exit_code == 2, res.output
    for n in needles:
        assert n in res.output
    assert "Traceback" not in res.output
    assert not out.exists()


@pytest.mark.parametrize(("old", "new"), [("oblpso", "oblmopso"), ("pso", "mopso")])
def test_a_renamed_algorithm_exits_2_with_its_new_name(tmp_path, old, new):
    res = runner.invoke(app, ["optimize", "--algorithm", old, "--max-nfc", "10", "--out", str(tmp_path / "o"),
                              "--no-progress"])
    assert res.exit_code == 2
    assert f"renamed to {new!r}" in res.output and not (tmp_path / "o").exists()


def test_a_renamed_algorithm_in_a_config_is_a_config_error(tmp_path):
    from rungait.errors import ConfigError
    from rungait.workflow import load_optimize_config

    with pytest.raises(ConfigError, match="renamed to 'oblmopso'"):
        load_optimize_config(_config(tmp_path, 'algorithm = "oblpso"\n'), {})
