import csv
import json

import pytest
from typer.testing import CliRunner

from rungait.cli import app

runner = CliRunner()

TOML = """
problem = "toy"
seed = 3
bootstrap = 200
[vtr]
reference_trials = 1
reference_max_nfc = 400
[optimizer.oblmopso]
swarm_size = 10
n_op = 3
[optimizer.ga]
pop_size = 10
n_offspring = 10
[dask]
timeout = 0.5
"""


def _snapshot(d):
    if not d.exists():
        return None
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(d.iterdir())}


@pytest.fixture()
def conf(tmp_path):
    p = tmp_path / "campaign.toml"
    p.write_text(TOML)
    return p


def _compare(conf, out, *extra):
    args = ["compare", "--config", str(conf), "--out", str(out), "--algorithms", "oblpso,ga,pso", "--trials", "3",
            "--max-nfc", "200", "--workers", "1", "--no-progress", *extra]
    return runner.invoke(app, args)


def test_compare_writes_tables_and_prints_them(tmp_path, conf):
    out = tmp_path / "camp"
    res = _compare(conf, out)
    assert res.exit_code == 0, res.output
    for f in ("table2.csv", "table2.md", "runs.jsonl", "manifest.json"):
        assert (out / f).exists(), f
    rows = list(csv.DictReader((out / "table2.csv").open()))
    assert [r["algorithm"] for r in rows] == ["oblpso", "ga", "pso"]
    assert all(int(r["runs"]) == 3 for r in rows)
    assert "| OBL-PSO (`oblpso`)" in res.output and "9 runs now" in res.output
    assert json.loads((out / "manifest.json").read_text())["config"]["max_nfc"] == 200
    res2 = _compare(conf, out, "--resume")
    assert res2.exit_code == 0, res2.output
    assert "0 runs now, 9 reused" in res2.output


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--algorithms", "oblpso,nope"], "nope"),
        (["--trials", "0"], "trials"),
        (["--workers", "0"], "workers"),
        (["--backend", "spark"], "backend"),
        (["--max-nfc", "0"], "max_nfc"),
    ],
)
def test_bad_input_exits_2_and_leaves_dir_untouched(tmp_path, conf, extra, needle):
    out = tmp_path / "camp"
    assert _compare(conf, out).exit_code == 0
    (out / "notes.txt").write_text("mine")
    before = _snapshot(out)
    res = _compare(conf, out, "--resume", *extra)
    assert res.exit_code == 2, res.output
    assert needle in res.output and "Traceback" not in res.output
    assert _snapshot(out) == before
    fresh = tmp_path / "fresh"
    res = _compare(conf, fresh, *extra)
    assert res.exit_code == 2 and needle in res.output
    assert not fresh.exists()


def test_every_problem_is_named_at_once(tmp_path, conf):
    res = _compare(conf, tmp_path / "x", "--algorithms", "nope", "--trials", "0", "--workers", "0", "--backend",
                   "spark")
    assert res.exit_code == 2
    for needle in ("nope", "trials", "workers", "backend"):
        assert needle in res.output, needle
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("address, needle", [("tcp://127.0.0.1:1", "unreachable"), ("127.0.0.1", "malformed")])
def test_unreachable_dask_scheduler_exits_2_before_touching_dir(tmp_path, conf, monkeypatch, address, needle):
    pytest.importorskip("distributed")
    out = tmp_path / "camp"
    assert _compare(conf, out).exit_code == 0
    before = _snapshot(out)
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", address)
    res = _compare(conf, out, "--resume", "--backend", "dask")
    assert res.exit_code == 2, res.output
    assert needle in res.output and address in res.output
    assert _snapshot(out) == before


def test_existing_campaign_needs_resume_and_matching_settings(tmp_path, conf):
    out = tmp_path / "camp"
    assert _compare(conf, out).exit_code == 0
    before = _snapshot(out)
    res = _compare(conf, out)
    assert res.exit_code == 2 and "--resume" in res.output
    res = _compare(conf, out, "--resume", "--seed", "4")
    assert res.exit_code == 2 and "seed" in res.output
    assert _snapshot(out) == before


def test_bad_config_file_exits_2(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('trials = 2\nproblem = "toy"\nmax_nfcs = 3\n[vtr]\nrel_tol = nan\n')
    res = runner.invoke(app, ["compare", "--config", str(p), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "max_nfcs" in res.output and "rel_tol" in res.output
    assert not (tmp_path / "o").exists()
