import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rungait.errors import ConfigError
from rungait.experiments import (
    RunStore,
    Stage,
    campaign_tasks,
    execute_task,
    load_campaign_config,
    load_records,
    prepare_campaign,
    rebuild_run,
    run_campaign,
    run_seed,
)

ROOT = Path(__file__).resolve().parents[1]
ALGS = ["oblpso", "ga", "pso"]
OPT = {"oblmopso": {"swarm_size": 10, "n_op": 3}, "ga": {"pop_size": 10, "n_offspring": 10}}


def _cfg(**kw):
    base = dict(problem="toy", algorithms=ALGS, trials=4, max_nfc=300, workers=2, seed=7, optimizer=OPT,
                bootstrap=200, vtr={"reference_trials": 1, "reference_max_nfc": 600})
    base.update(kw)
    return load_campaign_config(None, base)


def _records(path):
    recs = [json.loads(line) for line in Path(path).read_text().splitlines()]
    return sorted(recs, key=lambda r: (r["stage"], r["algorithm"], r["trial"]))


def test_seeds_come_from_spawned_seed_sequences_and_runs_rebuild_alone():
    s = np.random.SeedSequence(7, spawn_key=(3,)).generate_state(1, dtype=np.uint64)[0]
    assert run_seed(7, 3) == int(s >> np.uint64(1))
    assert len({run_seed(7, i) for i in range(50)}) == 50
    cfg = _cfg()
    from rungait.experiments import Fitness, ToyGaitProblem

    fit = Fitness.for_problem(ToyGaitProblem())
    tasks = campaign_tasks(cfg, fit, 0.9, Stage.CAMPAIGN)
    assert len(tasks) == 12 and [t.trial for t in tasks[:3]] == [0, 0, 0]
    t = tasks[4]
    rec = execute_task(t)
    assert rec["seed"] == run_seed(7, t.trial) and rec["spawn_key"] == [t.trial]
    res = rebuild_run(t)
    assert (res.nfc, res.nfc_to_vtr, res.best_scalar) == (rec["nfc"], rec["nfc_to_vtr"], rec["best_fitness"])
    assert execute_task(t) == rec


def test_a_record_spends_exactly_its_nfc_and_reports_its_best_points_own_objectives(monkeypatch):
    """The record's best objectives are the run's own evaluation of its best point: the problem is evaluated
    for exactly ``nfc`` rows, no extra report-only evaluation outside the count."""
    from rungait.experiments import Fitness, ToyGaitProblem

    calls: list[int] = []
    original = ToyGaitProblem.evaluate

    def counted(self, X):
        calls.append(int(np.shape(X)[0]))
        return original(self, X)

    monkeypatch.setattr(ToyGaitProblem, "evaluate", counted)
    cfg = _cfg()
    for alg in ("oblpso", "ga"):
        task = next(t for t in campaign_tasks(cfg, Fitness.for_problem(ToyGaitProblem()), 0.9, Stage.CAMPAIGN)
                    if t.algorithm == alg)
        calls.clear()
        rec = execute_task(task)
        assert sum(calls) == rec["nfc"] > 0
        F, _ = ToyGaitProblem().evaluate(np.asarray(rec["best_x"])[None, :])
        np.testing.assert_allclose(rec["best_objectives"], F[0], rtol=1e-12)


def test_runstore_repairs_a_torn_last_line(tmp_path):
    store = RunStore(tmp_path / "runs.jsonl")
    with store.appender() as append:
        append({"algorithm": "ga", "trial": 0, "nfc": 1})
        append({"algorithm": "ga", "trial": 1, "nfc": 2})
    with open(store.path, "ab") as fh:
        fh.write(b'{"algorithm": "ga", "tri')
    assert store.torn_bytes() == len(b'{"algorithm": "ga", "tri')
    assert [r["trial"] for r in store.read()] == [0, 1]
    with store.appender() as append:
        append({"algorithm": "ga", "trial": 2, "nfc": 3})
    lines = store.path.read_text().splitlines()
    assert [json.loads(x)["trial"] for x in lines] == [0, 1, 2]
    with open(store.path, "ab") as fh:
        fh.write(b"not json\n")
    with pytest.raises(ConfigError, match="line 4"):
        store.read()
    store.path.write_bytes(b"")
    with store.appender() as append:
        append({"algorithm": "ga", "trial": 3, "x": float("nan"), "y": float("inf")})
    rec = {"algorithm": "ga", "trial": 3, "x": None, "y": None}
    digest = hashlib.sha256(json.dumps(rec, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    assert store.path.read_text() == f'{{"algorithm":"ga","sha256":"{digest}","trial":3,"x":null,"y":null}}\n'


def test_campaign_files_manifest_vtr_cache_and_refusal_to_overwrite(tmp_path):
    out = tmp_path / "c"
    r1 = run_campaign(_cfg(), out, progress=False)
    names = {p.name for p in out.iterdir()}
    assert {"runs.jsonl", "reference.jsonl", "vtr.json", "manifest.json", "table2.csv", "table2.md"} <= names
    m = json.loads((out / "manifest.json").read_text())
    assert m["status"] == "complete" and m["root_seed"] == 7 and m["config"]["trials"] == 4
    assert {"python", "numpy", "scipy", "joblib"} <= set(m["versions"])
    assert "revision" in m["git"] and m["vtr"]["vtr"] == r1.vtr.vtr
    assert m["fitness"]["weights"] == pytest.approx([1 / 3] * 3)
    assert r1.vtr.f_star is not None and r1.vtr.vtr > r1.vtr.f_star
    assert len((out / "runs.jsonl").read_text().splitlines()) == 12
    assert len((out / "reference.jsonl").read_text().splitlines()) == 3
    recs = load_records(out)
    assert [(r["algorithm"], r["trial"]) for r in recs[:2]] == [("ga", 0), ("ga", 1)]
    assert len(load_records(out, "reference")) == 3
    # a second invocation without --resume refuses and writes nothing
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(ConfigError, match="--resume"):
        run_campaign(_cfg(), out, progress=False)
    # resume with everything done reuses the VTR and the runs, and rewrites identical tables
    r2 = run_campaign(_cfg(workers=1), out, resume=True, progress=False)
    assert (r2.n_new, r2.n_reused) == (0, 12) and r2.vtr == r1.vtr
    for f in ("runs.jsonl", "reference.jsonl", "vtr.json", "table2.csv", "table2.md"):
        assert (out / f).read_bytes() == before[f], f
    # extending the campaign by trials keeps the old runs
    r3 = run_campaign(_cfg(trials=5), out, resume=True, progress=False)
    assert (r3.n_new, r3.n_reused) == (3, 12)
    # resuming with a run-defining change is refused, naming the field
    with pytest.raises(ConfigError, match="max_nfc"):
        run_campaign(_cfg(max_nfc=301), out, resume=True, progress=False)


def test_fixed_vtr_skips_the_vtr_runs(tmp_path):
    r = run_campaign(_cfg(vtr={"value": 0.8}, workers=1, trials=2), tmp_path, progress=False)
    assert r.vtr.source == "config" and r.vtr.vtr == 0.8
    assert not (tmp_path / "reference.jsonl").exists()
    recs = _records(tmp_path / "runs.jsonl")
    for rec in recs:
        assert rec["vtr"] == 0.8
        if rec["reached"]:
            assert rec["best_fitness"] <= 0.8 and rec["nfc"] >= rec["nfc_to_vtr"]


_KILLED_CAMPAIGN = """
import sys
from rungait.experiments import load_campaign_config, run_campaign
cfg = load_campaign_config(None, dict(problem="toy", problem_options={"eval_delay": 0.006}, algorithms=%r,
    trials=6, max_nfc=300, workers=2, seed=11, optimizer=%r, bootstrap=200, vtr={"value": 0.9}))
run_campaign(cfg, sys.argv[1], progress=False)
"""


def test_sigkilled_campaign_resumes_to_identical_results(tmp_path):
    ref_dir, cut_dir = tmp_path / "ref", tmp_path / "cut"
    cfg = load_campaign_config(None, dict(problem="toy", problem_options={"eval_delay": 0.006}, algorithms=ALGS,
                                          trials=6, max_nfc=300, workers=2, seed=11, optimizer=OPT, bootstrap=200,
                                          vtr={"value": 0.9}))
    script = tmp_path / "camp.py"
    script.write_text(_KILLED_CAMPAIGN % (ALGS, OPT))
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, str(script), str(cut_dir)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    runs = cut_dir / "runs.jsonl"
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if runs.exists() and runs.read_bytes().count(b"\n") >= 3:
                break
            time.sleep(0.01)
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    n_done = runs.read_bytes().count(b"\n")
    assert 3 <= n_done < 18
    assert not (cut_dir / "table2.csv").exists()
    # simulate a write torn by the kill, in case the kill did not tear one itself
    with open(runs, "ab") as fh:
        fh.write(b'{"algorithm":"pso","best_fitness":0.7')
    resumed = run_campaign(cfg, cut_dir, resume=True, progress=False)
    assert resumed.n_reused == n_done and resumed.n_new == 18 - n_done
    full = run_campaign(cfg, ref_dir, progress=False)
    assert _records(cut_dir / "runs.jsonl") == _records(ref_dir / "runs.jsonl")
    assert (cut_dir / "table2.csv").read_text() == (ref_dir / "table2.csv").read_text()
    assert resumed.markdown == full.markdown
    m = json.loads((cut_dir / "manifest.json").read_text())
    assert [i["resume"] for i in m["invocations"]] == [False, True]


def test_loky_and_dask_give_identical_results(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    loky = run_campaign(_cfg(trials=3), tmp_path / "loky", progress=False)
    dask = run_campaign(_cfg(trials=3, backend="dask", dask={"processes": False}), tmp_path / "dask", progress=False)
    assert _records(tmp_path / "loky" / "runs.jsonl") == _records(tmp_path / "dask" / "runs.jsonl")
    assert _records(tmp_path / "loky" / "reference.jsonl") == _records(tmp_path / "dask" / "reference.jsonl")
    assert (tmp_path / "loky" / "table2.csv").read_text() == (tmp_path / "dask" / "table2.csv").read_text()
    assert loky.vtr == dask.vtr
    m = json.loads((tmp_path / "dask" / "manifest.json").read_text())
    assert m["backend"]["backend"] == "dask" and m["backend"]["local_cluster"] is True
    assert "distributed" in m["versions"]


def test_prepare_writes_nothing_and_checks_the_scheduler(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    out = tmp_path / "never"
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://127.0.0.1:1")
    with pytest.raises(ConfigError, match="unreachable"):
        with prepare_campaign(_cfg(backend="dask", dask={"timeout": 0.5}), out):
            pass
    assert not out.exists()
    with prepare_campaign(_cfg(), out) as plan:
        assert plan.fitness.n_obj == 3
    assert not out.exists()
