"""Bad inputs and faults: each must exit 2 (CLI) or raise ValueError (library), name the problem, never print a
traceback, never crash the interpreter and never change existing results (issue 12)."""

import errno
import json
import os
import re
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rungait.cli import app
from rungait.errors import ConfigError, ParamsError
from rungait.gait.params import check_param_domain
from rungait.io import atomic_directory, check_output_dir, check_output_file

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "src" / "rungait" / "data" / "paper_table1.toml"
runner = CliRunner()


def _python(code: str, *args: str, timeout: float = 180) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args], capture_output=True, text=True,
                          env=env, timeout=timeout)


def _assert_user_error(res, *needles: str) -> None:
    out = res.output if hasattr(res, "output") else res.stdout + res.stderr
    code = res.exit_code if hasattr(res, "exit_code") else res.returncode
    assert code == 2, out
    assert "Traceback" not in out, out
    for n in needles:
        assert n in out, (n, out)


# -- 1. the library boundary and the compiled kernels ---------------------------------------------------------
_KERNEL_FUZZ = """
import math, numpy as np, rungait
from rungait.errors import ConfigError, ParamsError
from rungait.robot import Robot, default_robot
from rungait.robot.model import RobotSpec

x0 = rungait.nominal_params()
bad = []
for k, v in [(0, np.nan), (5, np.inf), (2, -np.inf), (4, -0.015), (4, 0.0), (4, 1e-300), (4, 5e-324), (4, 0.5),
             (4, 1e300), (2, 0.0), (2, -0.1), (3, 3.0), (3, -math.pi / 2)]:
    x = x0.copy(); x[k] = v; bad.append(x)
names = []
for x in bad:
    for fn in (rungait.generate_gaits, rungait.evaluate_gaits):
        try:
            fn(np.vstack([x0, x]))
        except ParamsError as exc:
            assert isinstance(exc, ValueError)
            names.append(exc.problems[0].split(" ")[0])
        else:
            raise SystemExit(f"accepted {x}")
# a robot with an absurd gravity, built around the file validation: the boundary still refuses to plan
spec = default_robot().spec
for g in (1e30, 1e-30, float("nan"), -9.81):
    rb = Robot(spec=RobotSpec.model_construct(**{**dict(spec), "gravity": g}))
    try:
        rungait.evaluate_gaits(x0, rb)
    except ConfigError as exc:
        assert isinstance(exc, ValueError)
        names.append(exc.problems[0].split(" ")[0])
    else:
        raise SystemExit(f"accepted gravity {g}")
# a trajectory edited by hand: wrong shapes are refused; non-finite poses or rates are scored infeasible
import dataclasses
from rungait.objectives import EvaluationOptions, evaluate_trajectory
FLOOR = EvaluationOptions(mu=0.9)  # the nominal gait's yaw moment needs mu >= 0.84 (rigid sole)
tr = rungait.generate_gaits(x0[None].repeat(2, 0))
for field in ("base_pos", "base_rot", "base_quat", "q", "sole_pos", "qd", "qdd", "base_lin_acc"):
    for step, value in ((1, np.nan), (7, np.nan), (1, 1e300), (3, -np.inf)):
        a = getattr(tr, field).copy(); a[1].reshape(-1)[::step] = value
        ev = evaluate_trajectory(dataclasses.replace(tr, **{field: a}), FLOOR)
        assert ev.feasible.tolist() == [True, False] and np.isfinite(ev.objectives).all(), (field, ev.feasible)
for bad in (dict(q=tr.q[:, :, :10]), dict(t=tr.t * np.nan), dict(contact=tr.contact.astype(float))):
    try:
        evaluate_trajectory(dataclasses.replace(tr, **bad))
    except ParamsError as exc:
        names.append(exc.problems[0].split(":")[0])
    else:
        raise SystemExit(f"accepted {list(bad)}")
a = tr.qdd.copy(); a[1] = np.nan
ev = evaluate_trajectory(dataclasses.replace(tr, qdd=a), FLOOR)
assert ev.feasible.tolist() == [True, False], ev.feasible
# finite extremes inside the domain are planned and scored, never crash
ext = np.array([[1e300, -1e300, 1e300, 1.5, 0.015, -1e300], [0, 0, 1e-300, -1.5, 1.3e-6, 0],
                [-1e6, 1e6, 1e6, 0.0, 0.15, 1e6], [5e-324, 5e-324, 5e-324, 5e-324, 0.003, 5e-324]])
ev = rungait.evaluate_gaits(ext)
assert ev.objectives.shape == (4, 3) and np.isfinite(ev.objectives).all() and not ev.feasible[:3].any()
print(" ".join(names))
"""


def test_compiled_kernels_refuse_or_survive_every_bad_input_without_crashing():
    res = _python(_KERNEL_FUZZ)
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    names = res.stdout.split()
    assert names[:6] == ["d_xs", "d_xs", "S_f", "S_f", "D_s", "D_s"]
    assert names.count("H_f") == 12 and names.count("theta_trunk") == 4 and names.count("D_s") == 6
    assert names[-7:] == ["gravity"] * 4 + ["q", "t", "contact"]


def test_check_param_domain_names_parameter_row_and_value():
    x = np.array([[0.03, 0.03, 0.1, 0.1, 0.015, 0.16], [0.03, 0.03, 0.1, 0.1, 0.4, 0.16]])
    with pytest.raises(ParamsError, match=r"H_f \(row 1\) = 0.4: gives a flight of .* 0.54 s"):
        check_param_domain(x, 0.6, 9.81)
    check_param_domain(x[:1], 0.6, 9.81)  # the nominal-like row is fine
    with pytest.raises(ValueError, match="step_time"):
        check_param_domain(x[:1], float("nan"), 9.81)


def test_cli_params_with_nan_exits_2_naming_it():
    res = runner.invoke(app, ["evaluate", "--params", "0.03,0.03,0.1,0.1,nan,0.16"])
    _assert_user_error(res, "H_f", "finite")


# -- 2. robot and config files --------------------------------------------------------------------------------
@pytest.mark.parametrize(("old", "new", "needle"), [
    ("gravity = 9.81", "gravity = true", "gravity = True"),
    ("gravity = 9.81", "gravity = 1e6", "gravity = 1000000.0"),
    ("gravity = 9.81", 'gravity = "9.81"', "gravity = '9.81'"),
    ("mass = 1.38", "mass = 1e-12", "trunk.mass"),
    ("length = 0.14 ", "length = 1e-9 ", "thigh.length"),
    ("radius = 0.02", "radius = 1e200", "thigh.radius"),
    ("knee = [0.05, 2.3]", "knee = [0.05, 1e300]", "joint_limits.knee"),
    ("friction_coefficient = 0.6", "friction_coefficient = false", "friction_coefficient"),
    ("gravity = 9.81", "gravity = 0.6", "longer than 0.9 x the"),
])
def test_bad_robot_values_exit_2_with_the_key(tmp_path, old, new, needle):
    text = ROBOT.read_text()
    assert old in text
    bad = tmp_path / "robot.toml"
    bad.write_text(text.replace(old, new, 1))
    _assert_user_error(runner.invoke(app, ["evaluate", "--robot", str(bad)]), needle)


def test_undecodable_robot_and_config_files_exit_2(tmp_path):
    bad = tmp_path / "robot.toml"
    bad.write_bytes(ROBOT.read_bytes()[:100] + b"\xff\xfe\x80" + ROBOT.read_bytes()[100:])
    _assert_user_error(runner.invoke(app, ["evaluate", "--robot", str(bad)]), "not UTF-8", "offset 100")
    cfg = tmp_path / "opt.toml"
    cfg.write_bytes(b"seed = 1\n\xc3\x28 = 2\n")
    _assert_user_error(runner.invoke(app, ["optimize", "--config", str(cfg), "--out", str(tmp_path / "o")]),
                       "not UTF-8")
    assert not (tmp_path / "o").exists()
    _assert_user_error(runner.invoke(app, ["evaluate", "--robot", str(tmp_path)]), "is a directory")


@pytest.mark.parametrize(("text", "needle"), [
    ("[problem]\nsample_rate = 0\n", "problem.sample_rate = 0"),
    ("[problem]\nsample_rate = 1e9\n", "problem.sample_rate = 1000000000.0"),
    ("[problem]\nflight_tolerance = nan\n", "problem.flight_tolerance"),
    ("[problem]\nmomentum_tolerance = -0.005\n", "problem.momentum_tolerance"),
    ("[problem]\ncone_fz_min_fraction = 1.5\n", "problem.cone_fz_min_fraction"),
    ("max_nfc = true\n", "max_nfc = True"),
    ("[fitness]\nweights = [1, 1]\n", "fitness.weights"),
    ("[fitness]\nweights = [0, 0, 0]\n", "not all 0"),
    ("[settings]\nswarm_size = 1000000000\n", "settings.swarm_size = 1000000000: at most 100000"),
    ("[settings]\nw = nan\n", "settings.w = nan"),
])
def test_degenerate_config_values_exit_2(tmp_path, text, needle):
    cfg = tmp_path / "opt.toml"
    cfg.write_text(text)
    out = tmp_path / "o"
    _assert_user_error(runner.invoke(app, ["optimize", "--config", str(cfg), "--out", str(out)]), needle)
    assert not out.exists()


@pytest.mark.parametrize(("options", "needle"), [
    ({"cycle_time": 1e6}, "cycle_time = 1000000.0: must be a number in (0, 10] s"),
    ({"running_cycles": 10**5}, "running_cycles = 100000"),
    ({"sample_rate": 1000, "cycle_time": 10}, "40000 samples per gait"),
    ({"sample_rate": True}, "sample_rate = True"),
])
def test_campaign_problem_sizes_are_capped(options, needle):
    from rungait.experiments import load_campaign_config

    with pytest.raises(ConfigError, match=re.escape(needle)):
        load_campaign_config(None, {"problem_options": options})


def test_gait_problem_whose_box_leaves_the_domain_is_refused_up_front():
    from rungait.problems import gait_problem

    with pytest.raises(ConfigError, match=r"search box .* leaves the planner's domain at a 0.15 s step"):
        gait_problem(cycle_time=0.3)


def test_out_that_holds_the_current_directory_is_never_replaced(tmp_path, monkeypatch):
    (tmp_path / "keep.txt").write_text("x")
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["optimize", "--out", ".", "--force", "--max-nfc", "10", "--no-progress"])
    _assert_user_error(res, "current directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


# -- 3. output paths -------------------------------------------------------------------------------------------
def test_output_paths_are_checked_before_the_work(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("keep me")
    a_dir = tmp_path / "a_dir"
    a_dir.mkdir()
    assert check_output_dir(a_file) and "is a file" in check_output_dir(a_file)[0]
    assert check_output_file(a_dir) and "is a directory" in check_output_file(a_dir)[0]
    assert "cannot be created" in check_output_file(a_file / "x" / "robot.urdf")[0]
    assert check_output_dir(tmp_path / "new" / "deep") == [] and not (tmp_path / "new").exists()
    _assert_user_error(runner.invoke(app, ["export", "urdf", "--out", str(a_dir)]), "is a directory")
    _assert_user_error(runner.invoke(app, ["plot", "gait", "--out", str(a_file)]), "is a file")
    _assert_user_error(runner.invoke(app, ["export", "trajectory", "--out", str(a_file / "t.npz")]),
                       "cannot be created")
    _assert_user_error(runner.invoke(app, ["compare", "--problem", "toy", "--out", str(a_file)]), "is a file")
    _assert_user_error(runner.invoke(app, ["run", "--out", str(a_file), "--no-progress"]), "is a file")
    assert a_file.read_text() == "keep me" and list(a_dir.iterdir()) == []


def test_atomic_directory_leaves_old_or_new_never_a_mix(tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "a.txt").write_text("old")
    (out / "nested").mkdir()
    (out / "nested" / "manifest.json").write_text("{}")
    with pytest.raises(OSError, match="No space"):
        with atomic_directory(out, "optimize") as stage:
            (stage / "a.txt").write_text("new")
            raise OSError(errno.ENOSPC, "No space left on device", str(stage / "b.txt"))
    assert (out / "a.txt").read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["res"]
    with atomic_directory(out, "optimize", keep=lambda e: e.name == "nested") as stage:
        (stage / "b.txt").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == [".rungait-job.json", "b.txt", "nested"]
    assert (out / "nested" / "manifest.json").read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


_FAST = "[problem]\nsample_rate = 20.0\n[settings]\nswarm_size = 8\narchive_size = 8\n"


def test_optimize_full_disk_and_foreign_directory_leave_old_results(tmp_path, monkeypatch):
    cfg = tmp_path / "opt.toml"
    cfg.write_text(_FAST)
    out = tmp_path / "opt"
    args = ["optimize", "--config", str(cfg), "--max-nfc", "16", "--out", str(out), "--no-progress"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "result.json" in before and ".rungait-job.json" in before

    import rungait.pipelines.optimize as wf

    def full(path, **arrays):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(wf, "write_npz", full)
    res = runner.invoke(app, [*args[:-1], "--seed", "3", "--no-progress"])
    _assert_user_error(res, "No space left on device", "front.npz", "ENOSPC")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["opt", "opt.toml"]
    monkeypatch.undo()

    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    fargs = ["optimize", "--config", str(cfg), "--max-nfc", "16", "--out", str(foreign), "--no-progress"]
    _assert_user_error(runner.invoke(app, fargs), "not empty", "notes.txt", "--force")
    assert (foreign / "notes.txt").read_text() == "mine"
    assert runner.invoke(app, [*fargs, "--force"]).exit_code == 0
    assert not (foreign / "notes.txt").exists() and (foreign / "result.json").exists()


def test_permission_and_read_only_errors_exit_2_with_path(tmp_path, monkeypatch):
    import rungait.io as rio

    def denied(src, dst):
        raise PermissionError(errno.EROFS, "Read-only file system", str(dst))

    monkeypatch.setattr(rio.os, "replace", denied)
    res = runner.invoke(app, ["export", "urdf", "--out", str(tmp_path / "r.urdf")])
    _assert_user_error(res, "r.urdf", "Read-only file system", "EROFS")
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# -- 4. campaign records ----------------------------------------------------------------------------------------
def _campaign(tmp_path, name, seed=7):
    out = tmp_path / name
    args = ["compare", "--problem", "toy", "--algorithms", "pso", "--trials", "3", "--max-nfc", "100",
            "--workers", "1", "--seed", str(seed), "--out", str(out), "--no-progress"]
    return out, args


@pytest.fixture(scope="module")
def campaign_dirs(tmp_path_factory):
    base = tmp_path_factory.mktemp("camps")
    made = {}
    for name, seed in (("a", 7), ("b", 8)):
        out, args = _campaign(base, name, seed)
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.output
        made[name] = (out, args)
    return made


def test_resume_rejects_edited_duplicated_and_foreign_records(campaign_dirs, tmp_path):
    import shutil

    (src, args), (other, _) = campaign_dirs["a"], campaign_dirs["b"]
    lines = (src / "runs.jsonl").read_text().splitlines(keepends=True)
    rec = json.loads(lines[1])
    assert rec["sha256"] and rec["task_key"]
    foreign_line = (other / "runs.jsonl").read_text().splitlines(keepends=True)[0]
    edited = json.loads(lines[1])
    edited["best_fitness"] = -1.0
    cases = {
        "dup": (lines + [lines[0]], f"line {len(lines) + 1}: duplicates"),
        "edit": ([lines[0], json.dumps(edited, sort_keys=True) + "\n", *lines[2:]], "line 2: the record of"),
        "foreign": ([foreign_line, *lines[1:]], "line 1: the record of"),
    }
    for name, (content, needle) in cases.items():
        d = tmp_path / name
        shutil.copytree(src, d)
        (d / "runs.jsonl").write_text("".join(content))
        before = {p.name: p.read_bytes() for p in d.iterdir()}
        res = runner.invoke(app, [*[a if a != str(src) else str(d) for a in args], "--resume"])
        _assert_user_error(res, needle, {"dup": "duplicates", "edit": "was edited",
                                         "foreign": "not produced by the campaign"}[name])
        assert {p.name: p.read_bytes() for p in d.iterdir()} == before


# -- 5. limits ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args", [
    ["optimize", "--max-nfc", "1000000000"],
    ["run", "--max-nfc", "1000001", "--no-progress"],
    ["compare", "--problem", "toy", "--trials", "100000000"],
    ["compare", "--problem", "toy", "--workers", "100000"],
    ["compare", "--problem", "toy", "--max-nfc", "10000000000"],
    ["reproduce", "--trials", "5000"],
    ["export", "trajectory", "--sample-rate", "1e7"],
    ["export", "trajectory", "--sample-rate", "nan"],
])
def test_limits_exit_2_before_any_work(tmp_path, args):
    out = tmp_path / ("o.npz" if "trajectory" in args else "o")
    res = runner.invoke(app, [*args, "--out", str(out)])
    flag = next(a for a in args if a.startswith("--") and a not in ("--problem", "--no-progress"))
    _assert_user_error(res, flag if flag == "--sample-rate" else flag[2:].replace("-", "_") + " = ")
    assert "less than or equal" in res.output or "must be a number in [10, 10000] Hz" in res.output
    assert not out.exists()


# -- 6. simulate --result ----------------------------------------------------------------------------------------
def _result_json(tmp_path, params=None, robot_override=None):
    from rungait.gait import PARAM_NAMES, nominal_params
    from rungait.pipelines.results import robot_record
    from rungait.robot import default_robot

    x = nominal_params() if params is None else params
    rec = robot_record(default_robot())
    if robot_override:
        rec["spec"]["trunk"]["mass"] = robot_override
    doc = {"best_compromise": {"params": dict(zip(PARAM_NAMES, list(x), strict=True))}, "robot": rec}
    p = tmp_path / "result.json"
    p.write_text(json.dumps(doc))  # NaN is written as the bare word NaN, which Python's json reads back
    return p


def test_simulate_result_checks_params_and_robot(tmp_path):
    pytest.importorskip("mujoco")
    out = str(tmp_path / "sim")
    x = np.array([0.03, 0.03, 0.1, 0.1, 0.5, 0.16])
    res = runner.invoke(app, ["simulate", "--compare", "--result", str(_result_json(tmp_path, x)), "--out", out])
    _assert_user_error(res, "best_compromise.params.H_f = 0.5", "outside the physical bounds")
    x[0] = np.nan
    res = runner.invoke(app, ["simulate", "--compare", "--result", str(_result_json(tmp_path, x)), "--out", out])
    _assert_user_error(res, "params.d_xs = nan", "finite")
    res = runner.invoke(app, ["simulate", "--compare", "--result", str(_result_json(tmp_path, robot_override=2.0)),
                              "--out", out])
    _assert_user_error(res, "does not match robot.sha256")
    other = tmp_path / "other.toml"
    other.write_text(ROBOT.read_text().replace("mass = 1.38", "mass = 1.5", 1))
    res = runner.invoke(app, ["simulate", "--compare", "--result", str(_result_json(tmp_path)), "--robot",
                              str(other), "--out", out])
    _assert_user_error(res, "content differs")
    doc = json.loads((tmp_path / "result.json").read_text())
    del doc["robot"]
    (tmp_path / "result.json").write_text(json.dumps(doc))
    res = runner.invoke(app, ["simulate", "--compare", "--result", str(tmp_path / "result.json"), "--out", out])
    _assert_user_error(res, "robot: missing")
    assert not (tmp_path / "sim").exists()


def test_result_json_stores_the_robot_content(tmp_path):
    from rungait.pipelines.results import robot_from_record, robot_record
    from rungait.robot import default_robot

    rec = json.loads(json.dumps(robot_record(default_robot())))
    rb = robot_from_record(rec)
    assert rb.spec == default_robot().spec and len(rec["sha256"]) == 64
    rec["spec"]["gravity"] = 3.71  # a valid robot (Mars), but not the one the hash was made of
    with pytest.raises(ConfigError, match="does not match"):
        robot_from_record(rec)


# -- 7. Dask ----------------------------------------------------------------------------------------------------------
def test_dask_scheduler_without_workers_is_refused_before_writing(tmp_path):
    distributed = pytest.importorskip("distributed")
    from rungait.experiments import load_campaign_config, run_campaign

    with distributed.LocalCluster(n_workers=0, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
        cfg = load_campaign_config(None, dict(problem="toy", algorithms=["pso"], trials=1, max_nfc=50,
                                              backend="dask", vtr={"value": 0.5},
                                              dask={"address": cluster.scheduler_address, "timeout": 5.0}))
        # 5 s: long enough to connect on a loaded machine (1 s timed out at load 6), and the wait for workers
        # then fails after the same 5 s
        with pytest.raises(ConfigError, match="has no workers"):
            run_campaign(cfg, tmp_path / "camp", progress=False)
    assert not (tmp_path / "camp").exists()


# -- 8. Ctrl-C --------------------------------------------------------------------------------------------------------
def test_late_ctrl_c_exits_130_without_traceback(tmp_path):
    res = _python("""
        import atexit, os, signal, sys, time
        atexit.register(lambda: (os.kill(os.getpid(), signal.SIGINT), time.sleep(5)))
        sys.argv = ["rungait", "export", "urdf", "--out", sys.argv[1]]
        from rungait.cli import main
        main()
    """, str(tmp_path / "r.urdf"))
    assert res.returncode == 130, res.stderr
    assert "Traceback" not in res.stderr and "interrupted" in res.stderr
    assert (tmp_path / "r.urdf").read_text().startswith("<?xml")


_SLOW_WRITE = """
import signal, sys, time
import rungait.io as rio
from rungait.cli import _terminate

def slow(fh):
    fh.write(b"x" * 100_000)
    fh.flush()
    print("writing", flush=True)
    time.sleep(60)

signal.signal(signal.SIGTERM, _terminate)
try:
    rio.atomic_write(sys.argv[1], slow)
except KeyboardInterrupt:
    sys.exit(130)
"""


def test_sigterm_during_a_write_removes_the_temporary_file(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_WRITE, str(tmp_path / "big.npz")], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == b"writing"
    assert len(list(tmp_path.iterdir())) == 1  # the temporary file exists while it is written
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=30) == 130
    assert list(tmp_path.iterdir()) == []


# -- review of issue 12: optimiser settings, special files, unnamed OS errors, in-place outputs, rates, shapes ------
@pytest.mark.parametrize(("name", "settings", "needle"), [
    ("oblmopso", {"mutation_eta": -1}, "mutation_eta = -1: must be a finite number >= 0"),
    ("oblpso", {"recombination_eta": -1.0}, "recombination_eta = -1.0: must be a finite number >= 0"),
    ("ga", {"eta_c": -1}, "eta_c = -1: must be a finite number >= 0"),
    ("ga", {"eta_m": -1}, "eta_m = -1: must be a finite number >= 0"),
    ("ga", {"pop_size": 40.5}, "pop_size = 40.5: must be an integer >= 2"),
    ("ga", {"prob_c": 1.5}, "prob_c = 1.5: must be a probability in [0, 1]"),
    ("oblpso", {"swarm_size": 0}, "swarm_size = 0: must be an integer >= 2"),
    ("oblpso", {"archive_truncation": "best"}, "archive_truncation = 'best': must be 'auto'"),
    ("oblpso", {"c1": [1.0, float("inf")]}, "c1 = (1.0, inf): must be a finite number or a range"),
    ("oblpso", {"jcr": "0.5"}, "jcr = '0.5': must be a number"),
    ("oblpso", {"velocity": "fast"}, "velocity = 'fast': must be one of 'auto', 'smpso', 'clerc_kennedy'"),
    ("oblpso", {"domain_init": "no"}, "domain_init = 'no': must be true or false"),
    ("oblpso", {"domain_init": "no", "swarm_size": "40"}, "domain_init = 'no': must be true or false; swarm_size = "
     "'40': must be an integer >= 2"),
    ("pymoo-ga", {"pop_size": 0}, "pop_size = 0: must be an integer >= 2"),
    ("nsga2", {"n_offsprings": -3}, "n_offsprings = -3: must be an integer >= 1"),
    ("cmaes", {"sigma": 0.0}, "sigma = 0.0: must be a finite number > 0"),
])
def test_degenerate_optimiser_settings_are_refused_when_built(name, settings, needle):
    from rungait.optim.registry import build_algorithm

    with pytest.raises(ValueError, match=re.escape(needle)):
        build_algorithm(name, settings)


def test_negative_distribution_index_is_refused_by_the_operators():
    from rungait.optim.operators import polynomial_mutation, sbx_crossover

    rng = np.random.default_rng(0)
    x, lo, hi = np.full((2, 3), 0.5), np.zeros(3), np.ones(3)
    with pytest.raises(ValueError, match=re.escape("eta = -1.0: must be a finite number >= 0")):
        polynomial_mutation(x, lo, hi, rng, eta=-1.0)
    with pytest.raises(ValueError, match=re.escape("eta = nan: must be a finite number >= 0")):
        sbx_crossover(x, x, lo, hi, rng, eta=float("nan"))
    assert polynomial_mutation(x, lo, hi, rng, eta=0.0).shape == (2, 3)


def test_bad_settings_exit_2_before_optimize_or_compare_write_anything(tmp_path):
    cfg = tmp_path / "opt.toml"
    cfg.write_text("[settings]\nmutation_eta = -1\n")
    out = tmp_path / "o"
    res = runner.invoke(app, ["optimize", "--config", str(cfg), "--out", str(out), "--no-progress"])
    _assert_user_error(res, "settings", "mutation_eta = -1: must be a finite number >= 0")
    assert not out.exists()
    camp = tmp_path / "c.toml"
    camp.write_text('algorithms = ["oblpso", "ga"]\ntrials = 1\nmax_nfc = 20\nproblem = "toy"\n[vtr]\nvalue = 0.5\n'
                    "[optimizer.oblmopso]\nmutation_eta = -1\n[optimizer.ga]\neta_m = -1\n")
    res = runner.invoke(app, ["compare", "--config", str(camp), "--out", str(out), "--no-progress"])
    _assert_user_error(res, "optimizer.oblmopso", "mutation_eta = -1", "optimizer.ga", "eta_m = -1")
    assert not out.exists()  # no manifest.json, no directory


def test_fifo_output_is_refused_before_any_work_and_left_alone(tmp_path):
    import stat

    from rungait.io import atomic_write

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for args in (["export", "urdf"], ["export", "mjcf"], ["export", "trajectory"], ["plot", "gait"],
                 ["optimize", "--no-progress"], ["compare", "--problem", "toy"]):
        res = runner.invoke(app, [*args, "--out", str(fifo)])
        _assert_user_error(res, f"--out = {str(fifo)!r}: is a FIFO (named pipe), not a regular file or directory")
    os.mkfifo(tmp_path / "t.csv")
    res = runner.invoke(app, ["export", "trajectory", "--csv", "--out", str(tmp_path / "t.npz")])
    _assert_user_error(res, "--csv file = ", "t.csv", "is a FIFO")
    with pytest.raises(ConfigError, match="is a FIFO"):
        atomic_write(fifo, lambda fh: fh.write(b"x"))
    # read as an input, a FIFO would block forever
    _assert_user_error(runner.invoke(app, ["evaluate", "--robot", str(fifo)]), "is a FIFO (named pipe)")
    from rungait.pipelines.results import read_result_gait

    with pytest.raises(ConfigError, match=re.escape(f"--result = {str(fifo)!r}: is a FIFO (named pipe)")):
        read_result_gait(fifo)
    camp = tmp_path / "c.toml"
    camp.write_text(f'algorithms = ["pso"]\ntrials = 1\nproblem = "toy"\n[vtr]\ncache = "{fifo}"\n')
    res = runner.invoke(app, ["compare", "--config", str(camp), "--out", str(tmp_path / "c")])
    _assert_user_error(res, f"vtr.cache = {str(fifo)!r}: is a FIFO")
    camp.unlink()
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and stat.S_ISFIFO(os.stat(tmp_path / "t.csv").st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe", "t.csv"]


def test_a_full_disk_error_without_a_file_name_names_the_target(tmp_path, monkeypatch):
    import rungait.io as rio

    out = tmp_path / "r.urdf"
    out.write_text("old")

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")  # as from write(2): no file name

    monkeypatch.setattr(rio.os, "fsync", full)
    res = runner.invoke(app, ["export", "urdf", "--out", str(out)])
    monkeypatch.undo()
    _assert_user_error(res, f"cannot read or write {out}: No space left on device (ENOSPC)")
    assert "<unknown path>" not in res.output
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["r.urdf"]
    with pytest.raises(OSError) as exc:
        with atomic_directory(tmp_path / "res", "run"):
            raise OSError(errno.ENOSPC, "No space left on device")
    assert exc.value.filename == str((tmp_path / "res").absolute())


@pytest.fixture
def fake_render(monkeypatch):
    """MuJoCo's offscreen rendering replaced by a tiny sim_render.gif (it needs EGL or OSMesa and takes seconds)."""
    import rungait.pipelines.simulate as ps
    from rungait.io import write_text

    monkeypatch.setattr(ps, "render_simulation", lambda sim, out_dir: [write_text(Path(out_dir) / "sim_render.gif",
                                                                                  "GIF89a")])


def test_simulate_replaces_its_directory_as_a_whole(tmp_path, monkeypatch, fake_render):
    pytest.importorskip("mujoco")
    out = tmp_path / "sim"
    assert runner.invoke(app, ["simulate", "--out", str(out), "--no-figures"]).exit_code == 0
    assert (out / "sim_render.gif").exists()
    res = runner.invoke(app, ["simulate", "--out", str(out), "--no-figures", "--no-render", "--mu", "0.7"])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == [".rungait-job.json", "sim.json", "sim.npz"]  # no stale GIF
    assert json.loads((out / "sim.json").read_text())["mu"] == 0.7
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    import rungait.pipelines.simulate as ps

    def full(path, **arrays):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(ps, "write_npz", full)
    res = runner.invoke(app, ["simulate", "--out", str(out), "--no-figures", "--no-render"])
    _assert_user_error(res, str(out.absolute()), "No space left on device")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the old results, untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim"]  # no staging directory left
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    _assert_user_error(runner.invoke(app, ["simulate", "--out", str(foreign)]), "not empty", "notes.txt",
                       "'rungait simulate'", "--force")
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]


def test_plot_replaces_its_directory_as_a_whole(tmp_path):
    out = tmp_path / "figs"
    assert runner.invoke(app, ["plot", "stability", "--out", str(out)]).exit_code == 0
    _assert_user_error(runner.invoke(app, ["plot", "gait", "--out", str(out)]), "'rungait plot gait'", "--force")
    assert runner.invoke(app, ["plot", "gait", "--out", str(out), "--force"]).exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == [".rungait-job.json", "fig5_gait_3d.png", "fig6_sagittal.png",
                                                     "fig7_joint_angles.png"]


def test_reproduce_replaces_report_and_figures_as_a_whole_and_keeps_the_campaign(tmp_path, monkeypatch):
    import types

    import rungait.pipelines.reproduce as pr
    from rungait.experiments import load_campaign_config
    from rungait.io import write_text

    out = tmp_path / "repro"
    (out / "campaign").mkdir(parents=True)
    (out / "campaign" / "manifest.json").write_text("{}")
    (out / "campaign" / "runs.jsonl").write_text("run 1\n")
    (out / "report.html").write_text("old report")
    (out / "figures").mkdir()
    (out / "figures" / "fig10_slippery_floor.png").write_text("old figure")
    (out / ".rungait-job.json").write_text('{"job": "reproduce"}')
    cfg = load_campaign_config(None, {"problem": "toy", "trials": 1})
    monkeypatch.setattr(pr, "run_campaign", lambda *a, **k: types.SimpleNamespace(vtr=None))
    monkeypatch.setattr(pr, "load_records", lambda path: [])

    def write(stage, out, *args):
        (stage / "figures").mkdir()
        (stage / "figures" / "convergence.png").write_text("new figure")
        report = write_text(stage / "report.html", "new report")
        return pr.ReproduceOutcome(out, report, "", 0.0, {}, {}, 0.6, {})

    def fail(stage, out, *args):
        (stage / "report.html").write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pr, "_write_reproduction", fail)
    with pytest.raises(OSError, match="No space"):
        pr.reproduce(out, cfg, log=lambda m: None)
    assert (out / "report.html").read_text() == "old report"
    assert (out / "figures" / "fig10_slippery_floor.png").read_text() == "old figure"
    monkeypatch.setattr(pr, "_write_reproduction", write)
    res = pr.reproduce(out, cfg, log=lambda m: None)
    assert res.report == out / "report.html" and res.report.read_text() == "new report"
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["convergence.png"]  # no stale figure
    assert (out / "campaign" / "runs.jsonl").read_text() == "run 1\n"  # the resumable campaign is kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["repro"]
    foreign = tmp_path / "other"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty and was not written by 'rungait reproduce'"):
        pr.reproduce(foreign, cfg, log=lambda m: None)


@pytest.mark.parametrize("args", [
    ["evaluate", "--sample-rate", "1e-9"],
    ["evaluate", "--sample-rate", "9.5"],
    ["export", "trajectory", "--out", "OUT/t.npz", "--sample-rate", "1e-9"],
])
def test_sample_rates_below_10_hz_exit_2(tmp_path, args):
    args = [a.replace("OUT", str(tmp_path)) for a in args]
    res = runner.invoke(app, args)
    _assert_user_error(res, f"--sample-rate = {float(args[-1])!r}: must be a number in [10, 10000] Hz")
    assert list(tmp_path.iterdir()) == []


def test_sample_rate_below_10_hz_is_refused_in_configs_and_the_library(tmp_path):
    from rungait.config import SAMPLE_RATE_MIN, check_problem_options
    from rungait.gait import GaitOptions, generate_gaits, nominal_params

    assert SAMPLE_RATE_MIN == 10.0
    assert check_problem_options({"sample_rate": 1e-9}) == [
        "problem_options.sample_rate = 1e-09: must be a number in [10, 1000] Hz (a lower rate leaves too few samples "
        "per gait to score it, a higher one only costs time and memory)"]
    with pytest.raises(ConfigError, match=re.escape("sample_rate = 9.99: must be >= 10 Hz")):
        GaitOptions(sample_rate=9.99)
    with pytest.raises(ConfigError, match=re.escape("sample_rate = 1e-09: must be >= 10 Hz")):
        generate_gaits(nominal_params(), sample_rate=1e-9)
    tr = generate_gaits(nominal_params(), sample_rate=10.0)  # the limit itself is allowed
    assert tr.t.shape[0] == int(round(tr.t[-1] * 10)) + 1
    cfg = tmp_path / "opt.toml"
    cfg.write_text("[problem]\nsample_rate = 1e-9\n")
    res = runner.invoke(app, ["optimize", "--config", str(cfg), "--out", str(tmp_path / "o")])
    _assert_user_error(res, "problem.sample_rate = 1e-09", "greater than or equal to 10")
    camp = tmp_path / "c.toml"
    camp.write_text('algorithms = ["oblpso"]\ntrials = 1\n[problem_options]\nsample_rate = 1e-9\n')
    res = runner.invoke(app, ["compare", "--config", str(camp), "--out", str(tmp_path / "c")])
    _assert_user_error(res, "sample_rate = 1e-09: must be a number in [10, 1000] Hz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml", "opt.toml"]


def test_empty_batches_bad_dt_and_mismatched_samples_raise_value_errors():
    import dataclasses

    import rungait
    from rungait.dynamics.analysis import analyse_motion

    for fn in (rungait.generate_gaits, rungait.evaluate_gaits):
        with pytest.raises(ValueError, match=re.escape("params have shape (0, 6); need (6,) or (N, 6) with N >= 1")):
            fn(np.zeros((0, 6)))
    with pytest.raises(ValueError, match=re.escape("robot = 1.0: must be a rungait Robot")):
        rungait.generate_gaits(rungait.nominal_params(), 1.0)
    with pytest.raises(ValueError, match=re.escape("sample_hz: unknown gait option (use one of cycle_time,")):
        rungait.generate_gaits(rungait.nominal_params(), sample_hz=50.0)
    tr = rungait.generate_gaits(rungait.nominal_params(), sample_rate=50.0)
    n_t = tr.t.shape[0]
    with pytest.raises(ValueError, match=re.escape("robot = None: must be a rungait Robot")):
        analyse_motion(tr, None, tr.dt)
    for dt in (float("nan"), float("inf"), -0.02):
        with pytest.raises(ValueError, match=re.escape(f"dt = {dt!r}: must be the finite sample period >= 0")):
            analyse_motion(tr, tr.robot, dt)
    short = dataclasses.replace(tr, contact=tr.contact[:, :-3])
    with pytest.raises(ValueError, match=re.escape(f"contact: shape (1, {n_t - 3}, 2), but q has (1, {n_t}, 12); "
                                                   f"need (1, {n_t}, 2)")):
        analyse_motion(short, tr.robot, tr.dt)
    empty = dataclasses.replace(tr, **{k: getattr(tr, k)[:, :0] for k in (
        "base_pos", "base_rot", "base_ang_vel", "base_lin_acc", "base_ang_acc", "q", "qd", "qdd", "contact")})
    with pytest.raises(ValueError, match=re.escape("q: shape (1, 0, 12); need at least one gait and one sample")):
        analyse_motion(empty, tr.robot, tr.dt)


_NONFINITE_POSES = """
import dataclasses, numpy as np, rungait
from rungait.dynamics import analyse_motion
from rungait.dynamics.support import support_polygon
tr = rungait.generate_gaits(rungait.nominal_params())
for name, value in [("q", np.nan), ("q", np.inf), ("base_pos", np.nan), ("base_rot", -np.inf), ("base_rot", 1e200)]:
    bad = np.full_like(getattr(tr, name), value)
    dyn = analyse_motion(dataclasses.replace(tr, **{name: bad}), tr.robot, tr.dt)
    assert not np.isfinite(dyn.zmp_margin).any(), name
    assert (dyn.support.count <= 8).all() and (dyn.support.count == 0).any(), name
poly = support_polygon(np.full((4, 2, 3), np.nan), np.broadcast_to(np.eye(3), (4, 2, 3, 3)),
                       np.ones((4, 2), dtype=bool), tr.robot.sole_rectangle)
assert (poly.count == 0).all()
print("clean")
"""


def test_nonfinite_poses_never_overrun_the_support_polygon_kernel():
    # a whole gait of nan or inf poses made the convex hull's comparisons never pop, so it wrote past its 8 corners
    # and corrupted the heap (exit 134); now such a sample has no polygon and its margin is nan
    res = _python(_NONFINITE_POSES, timeout=600)
    assert res.returncode == 0 and res.stdout.strip() == "clean", res.stdout + res.stderr


@pytest.mark.parametrize("params", [np.array([0.035, 0.04, 0.1, 0.15, 0.012, 0.25]) + 0j,
                                    [0.035, 0.04, 0.1, 0.15, 0.012, 0.25 + 1e-3j]])
def test_complex_params_are_refused_not_silently_made_real(params):
    import rungait

    with pytest.raises(ParamsError, match="params are complex numbers"):
        rungait.generate_gaits(params)
    with pytest.raises(ParamsError, match="params are not numbers"):
        rungait.evaluate_gaits([[1.0, 2.0], [3.0]])
