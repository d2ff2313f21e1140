"""Campaigns: many seeded runs of many algorithm variants, in parallel, streamed to a resumable JSON-lines file.

- **One task is one run**: ``(algorithm, trial)``. Run ``i`` of every algorithm is seeded from
  ``SeedSequence(root, spawn_key=(i,))`` (common random numbers, so runs pair by trial index), and any run can be
  rebuilt alone with :func:`rebuild_run`. Reference runs for the VTR use ``spawn_key=(REFERENCE_KEY, j)``, a
  different branch of the same root.
- **Parallelism** is joblib's ``Parallel(return_as="generator_unordered")``: loky by default, or Dask
  (``joblib.parallel_config(backend="dask")`` on a ``distributed.Client``: ``$DASK_SCHEDULER_ADDRESS`` or
  ``[dask] address`` when set, else a LocalCluster on 127.0.0.1). The task code is the same for both.
- **The parent is the only writer.** It appends one JSON line per finished run to ``runs.jsonl`` (flush + fsync),
  so a crash loses at most the runs in flight. ``resume`` truncates a torn last line, then skips finished runs.
- **Records are checked on resume.** Each record carries its ``task_key`` (a hash of the campaign identity in
  ``manifest.json``, the stage, the algorithm and the trial) and a ``sha256`` of its own content. A record that was
  edited (hash mismatch), duplicated (a second record of the same run) or made by another campaign (task key) is
  refused, naming its line; nothing is run or written then.
- Every whole-file artefact (``manifest.json``, ``vtr.json``, the tables) is written atomically.

Use :func:`run_campaign` (what ``rungait compare`` calls), or :func:`prepare_campaign` to validate everything
(including the Dask connection) before anything in the output directory is touched.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import to_jsonable, write_json
from ..optim import Problem, Result, minimize
from ..optim.registry import Space
from ..optim.registry import get_algorithm as get_variant
from .config import CampaignConfig, identity_dict
from .fitness import Fitness, ScalarizedProblem, first_column_fitness
from .problems import build_problem, get_problem
from .stats import AlgorithmStats, RunOutcome, summarize
from .table import write_tables
from .vtr import VTRInfo, load_vtr_cache, pooled_vtr, save_vtr_cache

__all__ = [
    "MANIFEST_FORMAT",
    "REFERENCE_KEY",
    "CampaignOutcome",
    "CampaignPlan",
    "RunStore",
    "RunTask",
    "Stage",
    "campaign_tasks",
    "execute_campaign",
    "execute_task",
    "load_records",
    "outcomes_from_records",
    "prepare_campaign",
    "rebuild_run",
    "record_hash",
    "reference_seed",
    "run_campaign",
    "run_seed",
    "task_key",
]

MANIFEST_FORMAT = "rungait-campaign/1"
# Spawn-key prefix of the VTR reference runs; campaign runs use 1-element keys (i,), so the two never coincide.
REFERENCE_KEY = 2**31 - 1

RUNS_FILE = "runs.jsonl"
REFERENCE_FILE = "reference.jsonl"
MANIFEST_FILE = "manifest.json"
VTR_FILE = "vtr.json"


class Stage(StrEnum):
    """Which part of a campaign a run belongs to."""

    REFERENCE = "reference"
    CAMPAIGN = "campaign"


def _seed_from(ss: np.random.SeedSequence) -> int:
    # minimize() takes a non-negative int and builds SeedSequence(int) from it: 63 bits of the spawned state.
    return int(ss.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def run_seed(root: int, trial: int) -> int:
    """The ``minimize`` seed of campaign trial ``trial``: from ``SeedSequence(root, spawn_key=(trial,))``."""
    return _seed_from(np.random.SeedSequence(root, spawn_key=(trial,)))


def reference_seed(root: int, index: int) -> int:
    """The seed of VTR reference run ``index``: from ``SeedSequence(root, spawn_key=(REFERENCE_KEY, index))``."""
    return _seed_from(np.random.SeedSequence(root, spawn_key=(REFERENCE_KEY, index)))


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run; small and plain, so it ships cheaply to any backend.

    Attributes:
        stage: campaign run or VTR reference run.
        algorithm: variant name.
        trial: trial index ``i`` (reference runs: their index ``j``).
        root_seed: the campaign's root seed.
        problem, problem_options_json: problem registry name and canonical JSON of its options.
        fitness: the scalar fitness (weights and scales fixed).
        max_nfc: evaluation budget.
        vtr: value to reach, ``None`` for reference runs (they spend the whole budget).
        stop_at_vtr: stop after the batch that reached the VTR.
        settings_json: canonical JSON of the family settings from the config.
    """

    stage: Stage
    algorithm: str
    trial: int
    root_seed: int
    problem: str
    problem_options_json: str
    fitness: Fitness
    max_nfc: int
    vtr: float | None
    stop_at_vtr: bool
    settings_json: str = "{}"

    @property
    def key(self) -> tuple[str, int]:
        return (self.algorithm, self.trial)

    @property
    def spawn_key(self) -> tuple[int, ...]:
        return (self.trial,) if self.stage is Stage.CAMPAIGN else (REFERENCE_KEY, self.trial)

    @property
    def seed(self) -> int:
        f = run_seed if self.stage is Stage.CAMPAIGN else reference_seed
        return f(self.root_seed, self.trial)


def _canonical(obj: Any) -> str:
    return json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def _problem_for(task: RunTask) -> tuple[Problem, Problem, Callable[[Any, Any], Any]]:
    """(inner problem, the problem the algorithm sees, the BFV scalarisation handed to minimize)."""
    inner = get_problem(task.problem, task.problem_options_json)
    if get_variant(task.algorithm).space is Space.SCALAR:
        return inner, ScalarizedProblem(inner, task.fitness), first_column_fitness
    return inner, inner, task.fitness


def rebuild_run(task: RunTask) -> Result:
    """Run one task and return the full :class:`~rungait.optim.Result` (what :func:`execute_task` summarises)."""
    variant = get_variant(task.algorithm)
    _, problem, scal = _problem_for(task)
    algorithm = variant.build(json.loads(task.settings_json))
    return minimize(
        problem,
        algorithm,
        max_nfc=task.max_nfc,
        seed=task.seed,
        vtr=task.vtr,
        scalarize=scal,
        stop_at_vtr=task.stop_at_vtr,
    )


def _improvements(res: Result) -> tuple[list[int], list[float | None]]:
    # The best-so-far curve is a step function: its steps (and the last round) describe it exactly.
    nfc: list[int] = []
    best: list[float | None] = []
    last = None
    for h in res.history:
        if last is None or h.best_scalar < last:
            nfc.append(int(h.nfc))
            best.append(float(h.best_scalar) if np.isfinite(h.best_scalar) else None)
            last = h.best_scalar
    if res.history and (not nfc or nfc[-1] != res.history[-1].nfc):
        h = res.history[-1]
        nfc.append(int(h.nfc))
        best.append(float(h.best_scalar) if np.isfinite(h.best_scalar) else None)
    return nfc, best


def execute_task(task: RunTask) -> dict[str, Any]:
    """Run one task in a worker and return its JSON-able record (a line of ``runs.jsonl``).

    The record is a pure function of the task: no timings, host names or dates, so that a resumed or
    differently-parallelised campaign writes the very same records.
    """
    res = rebuild_run(task)
    inner, _, _ = _problem_for(task)
    best_obj = None
    if res.best_x is not None:
        # One extra evaluation, for the report only (not part of the run, not counted in its NFC).
        F, _ = inner.evaluate(res.best_x[None, :])
        best_obj = np.asarray(F, dtype=float).reshape(-1)
    h_nfc, h_best = _improvements(res)
    return to_jsonable(
        {
            "stage": task.stage.value,
            "algorithm": task.algorithm,
            "trial": task.trial,
            "root_seed": task.root_seed,
            "spawn_key": list(task.spawn_key),
            "seed": task.seed,
            "max_nfc": task.max_nfc,
            "vtr": task.vtr,
            "status": res.status.value,
            "nfc": res.nfc,
            "nfc_to_vtr": res.nfc_to_vtr,
            "reached": res.nfc_to_vtr is not None,
            "best_fitness": res.best_scalar,
            "best_x": res.best_x,
            "best_objectives": best_obj,
            "n_nonfinite": res.n_nonfinite,
            "history_nfc": h_nfc,
            "history_best": h_best,
        }
    )


# -- the JSON-lines store -------------------------------------------------------------------------------------
def task_key(identity_key: str, stage: Stage | str, algorithm: str, trial: int) -> str:
    """The key binding a record to its campaign (the manifest's identity), stage, algorithm and trial."""
    text = _canonical([identity_key, Stage(stage).value, algorithm, int(trial)])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


#: the field of a record holding the sha256 of the rest of it
HASH_FIELD = "sha256"


def record_hash(rec: dict[str, Any]) -> str:
    """sha256 of a record's canonical JSON, without its own :data:`HASH_FIELD`."""
    return hashlib.sha256(_canonical({k: v for k, v in rec.items() if k != HASH_FIELD}).encode()).hexdigest()


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-finite number {name} (JSON has no NaN/Infinity)")


class RunStore:
    """An append-only JSON-lines file of run records, written by one process only.

    A line is complete only with its newline: a crash mid-write leaves a "torn" last line without one, which
    :meth:`read` ignores and :meth:`repair` truncates before anything is appended after it.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def _data(self) -> bytes:
        try:
            return self.path.read_bytes()
        except FileNotFoundError:
            return b""

    def torn_bytes(self) -> int:
        """Length of the torn tail (bytes after the last newline)."""
        data = self._data()
        return len(data) - (data.rfind(b"\n") + 1)

    def read(self) -> list[dict[str, Any]]:
        """Every complete record; a malformed, edited or duplicated line raises :class:`ConfigError` naming it."""
        return [rec for _, rec in self.read_numbered()]

    def read_numbered(self) -> list[tuple[int, dict[str, Any]]]:
        """``(line number, record)`` of every complete record, checked: each line is a JSON run record, its
        ``sha256`` matches its content, and no run (stage, algorithm, trial) appears twice."""
        data = self._data()
        complete = data[: data.rfind(b"\n") + 1]
        out = []
        problems: list[str] = []
        seen: dict[tuple[Any, str, int], int] = {}
        fix = "(the file is damaged or was edited; move it away to start afresh)"
        for no, raw in enumerate(complete.splitlines(), start=1):
            if not raw.strip():
                continue
            try:
                rec = json.loads(raw, parse_constant=_reject_constant)
                if not isinstance(rec, dict) or not isinstance(rec.get("algorithm"), str) or not isinstance(
                    rec.get("trial"), int
                ) or isinstance(rec.get("trial"), bool):
                    raise ValueError("not a run record (needs 'algorithm' and 'trial')")
            except ValueError as exc:
                problems.append(f"line {no}: {exc} {fix}")
                continue
            digest = rec.get(HASH_FIELD)
            if not isinstance(digest, str):
                problems.append(f"line {no}: the record of ({rec['algorithm']!r}, {rec['trial']}) has no "
                                f"{HASH_FIELD} (not written by this version of rungait) {fix}")
                continue
            if digest != record_hash(rec):
                problems.append(f"line {no}: the record of ({rec['algorithm']!r}, {rec['trial']}) was edited: its "
                                f"{HASH_FIELD} does not match its content {fix}")
                continue
            run = (rec.get("stage"), rec["algorithm"], rec["trial"])
            if run in seen:
                problems.append(f"line {no}: duplicates the record of ({rec['algorithm']!r}, {rec['trial']}) on "
                                f"line {seen[run]} {fix}")
                continue
            seen[run] = no
            out.append((no, rec))
        if problems:
            raise ConfigError(problems, source=str(self.path))
        return out

    def check_campaign(self, identity_key: str) -> list[str]:
        """Problems with the records for the campaign of ``identity_key``: damaged, edited or duplicated lines,
        and records whose ``task_key`` was not made by this campaign (another manifest)."""
        try:
            numbered = self.read_numbered()
        except ConfigError as exc:
            return list(exc.problems)
        problems = []
        for no, rec in numbered:
            try:
                want = task_key(identity_key, rec.get("stage", ""), rec["algorithm"], rec["trial"])
            except ValueError:
                want = None
            if rec.get("task_key") != want:
                problems.append(f"line {no}: the record of ({rec['algorithm']!r}, {rec['trial']}) was not produced "
                                "by the campaign of this manifest (its task_key does not match); move the file "
                                "away or use the campaign's own directory")
        return problems

    def repair(self) -> int:
        """Truncate a torn last line; returns the number of bytes removed."""
        n = self.torn_bytes()
        if n:
            size = self.path.stat().st_size
            with self.path.open("r+b") as fh:
                fh.truncate(size - n)
                fh.flush()
                os.fsync(fh.fileno())
        return n

    @contextlib.contextmanager
    def appender(self) -> Iterator[Callable[[dict[str, Any]], None]]:
        """A function appending one record as one line, flushed and fsynced before it returns."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.repair():
            pass  # The torn record's run is simply not in the done set and is run again.
        with self.path.open("ab") as fh:

            def append(rec: dict[str, Any]) -> None:
                rec = to_jsonable(rec)
                rec[HASH_FIELD] = record_hash(rec)
                line = json.dumps(rec, allow_nan=False, sort_keys=True, separators=(",", ":"))
                fh.write(line.encode("utf-8") + b"\n")
                fh.flush()
                os.fsync(fh.fileno())

            yield append


# -- backends -----------------------------------------------------------------------------------------------
@dataclass
class _Backend:
    """An open joblib backend (and, for Dask, its client and maybe a local cluster)."""

    name: str
    workers: int
    stack: contextlib.ExitStack
    client: Any = None
    description: dict[str, Any] = field(default_factory=dict)

    def imap_unordered(self, fn: Callable[[RunTask], dict[str, Any]], tasks: list[RunTask]) -> Iterator[Any]:
        from joblib import Parallel, delayed, parallel_config

        if not tasks:
            return iter(())
        if self.name == "dask":
            # joblib's Dask backend refuses inner_max_num_threads; start remote workers with --nthreads 1 and
            # OMP_NUM_THREADS=1 instead (see docs/experiments.md).
            ctx = parallel_config(backend="dask", n_jobs=-1, client=self.client)
        else:
            n = min(self.workers, len(tasks))
            ctx = parallel_config(backend="loky", n_jobs=n, inner_max_num_threads=1)

        def gen() -> Iterator[Any]:
            with ctx:
                yield from Parallel(return_as="generator_unordered")(delayed(fn)(t) for t in tasks)

        return gen()


def _open_backend(cfg: CampaignConfig, stack: contextlib.ExitStack) -> _Backend:
    if cfg.backend == "loky":
        return _Backend("loky", cfg.workers, stack, description={"backend": "loky", "workers": cfg.workers})
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError(
            ["backend = 'dask' needs dask[distributed] (pip install 'rungait[dask]')"], source="campaign config"
        ) from None
    address = cfg.dask.address or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    if address:
        from distributed.comm.addressing import get_address_host_port, parse_address
        from distributed.comm.registry import get_backend

        try:
            # A malformed address is refused before a Client exists: a half-built Client hangs at exit.
            get_backend(parse_address(address)[0])
            get_address_host_port(address)
        except ValueError as exc:
            raise ConfigError([f"dask scheduler address {address!r} is malformed: {exc} (use tcp://host:port)"],
                              source="campaign config") from None
        try:
            client = Client(address, timeout=cfg.dask.timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(
                [f"dask scheduler {address!r} is unreachable: {exc} (check the address, or unset "
                 "DASK_SCHEDULER_ADDRESS to use a local cluster)"],
                source="campaign config",
            ) from None
        stack.callback(client.close)
        try:
            # a scheduler without workers accepts the tasks and never runs them: check before anything is written
            client.wait_for_workers(1, timeout=cfg.dask.timeout)
        except (OSError, TimeoutError) as exc:
            raise ConfigError(
                [f"dask scheduler {address!r} has no workers (none joined within dask.timeout = "
                 f"{cfg.dask.timeout:g} s: {type(exc).__name__}); start workers with 'dask worker {address} "
                 "--nthreads 1', or unset DASK_SCHEDULER_ADDRESS to use a local cluster"],
                source="campaign config",
            ) from None
        desc = {"backend": "dask", "scheduler": address, "local_cluster": False}
    else:
        kw: dict[str, Any] = {"host": "127.0.0.1"} if cfg.dask.processes else {}
        cluster = LocalCluster(
            n_workers=cfg.workers,
            threads_per_worker=1,
            processes=cfg.dask.processes,
            dashboard_address=None,
            **kw,
        )
        stack.callback(cluster.close)
        client = Client(cluster, set_as_default=False)
        stack.callback(client.close)
        desc = {"backend": "dask", "scheduler": cluster.scheduler_address, "local_cluster": True,
                "workers": cfg.workers, "processes": cfg.dask.processes}
    return _Backend("dask", cfg.workers, stack, client=client, description=desc)


# -- planning -----------------------------------------------------------------------------------------------
def _versions(cfg: CampaignConfig, needs_pymoo: bool) -> dict[str, str | None]:
    from importlib import metadata

    names = ["rungait", "numpy", "scipy", "joblib", "pydantic", "tqdm"]
    if cfg.backend == "dask":
        names += ["dask", "distributed"]
    if needs_pymoo:
        names += ["pymoo"]
    out: dict[str, str | None] = {"python": platform.python_version()}
    for n in names:
        try:
            out[n] = metadata.version(n)
        except metadata.PackageNotFoundError:
            out[n] = None
    return out


def _git_revision() -> dict[str, Any]:
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return {"revision": None, "dirty": None}
        st = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                            capture_output=True, text=True, timeout=10)
        return {"revision": rev.stdout.strip(), "dirty": bool(st.stdout.strip()) if st.returncode == 0 else None}
    except (OSError, subprocess.SubprocessError):
        return {"revision": None, "dirty": None}


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def campaign_tasks(cfg: CampaignConfig, fitness: Fitness, vtr: float | None, stage: Stage) -> list[RunTask]:
    """Every task of a stage, trial-major (so a partial campaign covers all algorithms evenly)."""
    if stage is Stage.CAMPAIGN:
        algs, n, budget, stop = cfg.algorithms, cfg.trials, cfg.max_nfc, cfg.stop_at_vtr
    else:
        algs, n, budget, stop = cfg.reference_algorithms, cfg.vtr.reference_trials, cfg.reference_max_nfc, False
    opts = _canonical(cfg.problem_options)
    out = []
    for i in range(n):
        for a in algs:
            fam = get_variant(a).family.value
            out.append(
                RunTask(
                    stage=stage, algorithm=a, trial=i, root_seed=cfg.seed, problem=cfg.problem,
                    problem_options_json=opts, fitness=fitness, max_nfc=budget, vtr=vtr, stop_at_vtr=stop,
                    settings_json=_canonical(cfg.optimizer.get(fam, {})),
                )
            )
    return out


@dataclass
class CampaignPlan:
    """A validated campaign, with its backend open; nothing in ``out`` has been written yet.

    Attributes:
        cfg: the config.
        out: output directory.
        resume: continue the campaign already in ``out``.
        fitness: the resolved scalar fitness.
        identity: the settings every run depends on, and ``identity_key`` its hash.
        previous_manifest: the manifest found in ``out`` (resume), or ``None``.
    """

    cfg: CampaignConfig
    out: Path
    resume: bool
    fitness: Fitness
    identity: dict[str, Any]
    identity_key: str
    previous_manifest: dict[str, Any] | None
    backend: _Backend
    needs_pymoo: bool


def _resolve_fitness(cfg: CampaignConfig, problem: Problem) -> Fitness:
    weights = cfg.fitness.weights
    problems = []
    if weights is not None and len(weights) != problem.n_obj:
        problems.append(f"fitness.weights has {len(weights)} entries but problem {cfg.problem!r} has "
                        f"{problem.n_obj} objectives")
    if cfg.fitness.scales is not None and len(cfg.fitness.scales) != problem.n_obj:
        problems.append(f"fitness.scales has {len(cfg.fitness.scales)} entries but problem {cfg.problem!r} has "
                        f"{problem.n_obj} objectives")
    if problems:
        raise ConfigError(problems, source="campaign config")
    names = tuple(getattr(problem, "objective_names", ()) or ())
    if len(names) != problem.n_obj:
        names = ()
    return Fitness.for_problem(problem, weights, cfg.fitness.scales, names)


def _read_manifest(path: Path) -> dict[str, Any]:
    try:
        m = json.loads(path.read_text(encoding="utf-8"), parse_constant=_reject_constant)
    except (OSError, ValueError) as exc:
        raise ConfigError([f"cannot read {path}: {exc}"], source=str(path)) from None
    if not isinstance(m, dict) or m.get("format") != MANIFEST_FORMAT:
        raise ConfigError([f"{path} is not a rungait campaign manifest (format {MANIFEST_FORMAT!r})"],
                          source=str(path))
    return m


def _diff(a: Any, b: Any, prefix: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _diff(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [f"{prefix.rstrip('.')}: the campaign in the directory has {a!r}, now {b!r}"]


@contextlib.contextmanager
def prepare_campaign(cfg: CampaignConfig, out: str | Path, *, resume: bool = False) -> Iterator[CampaignPlan]:
    """Validate everything a campaign needs and open its backend; nothing in ``out`` is written.

    Raises :class:`ConfigError` with every problem found: unknown or unbuildable algorithm settings, a missing
    optional dependency, a problem that does not build, a fitness that does not fit it, an output directory that
    already holds a campaign (without ``resume``) or a different one (with ``resume``), an unreachable scheduler.
    """
    out = Path(out)
    problems: list[str] = []
    names = list(dict.fromkeys([*cfg.algorithms, *cfg.reference_algorithms]))
    variants = [get_variant(n) for n in names]
    needs_pymoo = any(v.needs_pymoo for v in variants)
    pymoo_missing = False
    if needs_pymoo:
        try:
            import pymoo  # noqa: F401
        except ImportError:
            pymoo_missing = True
            problems.append(
                f"algorithm(s) {', '.join(v.name for v in variants if v.needs_pymoo)} need pymoo, which is not "
                "installed (pip install 'rungait[baselines]', or leave them out of --algorithms)"
            )
    if needs_pymoo and cfg.backend == "dask" and not cfg.dask.processes and cfg.workers > 1:
        problems.append("dask.processes = false runs tasks as threads of one process, and the pymoo adapters swap "
                        "numpy's global RNG: use processes = true or workers = 1")
    for v in variants:
        if v.needs_pymoo and pymoo_missing:
            continue
        try:
            v.build(cfg.optimizer.get(v.family.value, {}))
        except (TypeError, ValueError) as exc:
            problems.append(f"optimizer.{v.family.value} (algorithm {v.name!r}): {exc}")
    fitness: Fitness | None = None
    try:
        problem = build_problem(cfg.problem, cfg.problem_options)
        fitness = _resolve_fitness(cfg, problem)
    except ConfigError as exc:
        problems += exc.problems
    except ValueError as exc:
        problems.append(f"fitness: {exc}")
    previous = None
    identity = identity_dict(cfg) | {"fitness_resolved": fitness.as_dict() if fitness else None}
    key = hashlib.sha256(_canonical(identity).encode()).hexdigest()
    if out.exists() and not out.is_dir():
        problems.append(f"--out {str(out)!r} exists and is not a directory")
    elif out.is_dir():
        has = [f for f in (RUNS_FILE, MANIFEST_FILE, REFERENCE_FILE, VTR_FILE) if (out / f).exists()]
        if has and not resume:
            problems.append(f"{str(out)!r} already holds a campaign ({', '.join(has)}): pass --resume to continue "
                            "it, or choose another --out")
        elif has and resume:
            if not (out / MANIFEST_FILE).exists():
                problems.append(f"{str(out)!r} has {', '.join(has)} but no {MANIFEST_FILE}: cannot check that it is "
                                "the same campaign")
            else:
                try:
                    previous = _read_manifest(out / MANIFEST_FILE)
                    if fitness is not None:
                        problems += [f"resume: {d}" for d in _diff(previous.get("identity"), identity)]
                except ConfigError as exc:
                    problems += exc.problems
            for f in (RUNS_FILE, REFERENCE_FILE):
                problems += [f"{f}: {p}" for p in RunStore(out / f).check_campaign(key)]
    if problems:
        raise ConfigError(problems, source="campaign config")
    assert fitness is not None
    with contextlib.ExitStack() as stack:
        backend = _open_backend(cfg, stack)
        yield CampaignPlan(cfg, out, resume, fitness, identity, key, previous, backend, needs_pymoo)


# -- execution ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CampaignOutcome:
    """What :func:`run_campaign` produced.

    Attributes:
        out: the output directory.
        vtr: the value to reach.
        stats: one :class:`AlgorithmStats` per algorithm, in config order.
        n_new: runs executed now; ``n_reused``: runs found finished in ``runs.jsonl`` (resume).
        markdown: Table 2 as Markdown (also in ``table2.md``).
        wall_s: wall time of this invocation [s].
    """

    out: Path
    vtr: VTRInfo
    stats: list[AlgorithmStats]
    n_new: int
    n_reused: int
    markdown: str
    wall_s: float


def _run_stage(plan: CampaignPlan, store: RunStore, tasks: list[RunTask], desc: str, progress: bool) -> tuple[
    list[dict[str, Any]], int, int
]:
    """Run the tasks not yet in ``store``; returns (records of ``tasks``, newly run, reused)."""
    from tqdm import tqdm

    bad = store.check_campaign(plan.identity_key)
    if bad:
        raise ConfigError(bad, source=str(store.path))
    done = {(r["algorithm"], r["trial"]): r for r in store.read() if r.get("stage") == tasks[0].stage.value} \
        if tasks else {}
    for t in tasks:
        r = done.get(t.key)
        if r is not None and (r.get("vtr") != t.vtr or r.get("max_nfc") != t.max_nfc or r.get("seed") != t.seed):
            raise ConfigError([f"{store.path.name}: the record of {t.key} was made with vtr={r.get('vtr')!r}, "
                               f"max_nfc={r.get('max_nfc')!r}, seed={r.get('seed')!r}; this campaign needs "
                               f"vtr={t.vtr!r}, max_nfc={t.max_nfc}, seed={t.seed}"], source=str(store.path))
    pending = [t for t in tasks if t.key not in done]
    records = {t.key: done[t.key] for t in tasks if t.key in done}
    bar = tqdm(total=len(tasks), initial=len(tasks) - len(pending), desc=desc, unit="run", disable=not progress,
               file=sys.stderr, dynamic_ncols=True, mininterval=0.5)
    try:
        with store.appender() as append:
            for rec in plan.backend.imap_unordered(execute_task, pending):
                rec = rec | {"task_key": task_key(plan.identity_key, rec["stage"], rec["algorithm"], rec["trial"])}
                append(rec)
                records[(rec["algorithm"], rec["trial"])] = rec
                bar.update(1)
    finally:
        bar.close()
    return [records[t.key] for t in tasks], len(pending), len(tasks) - len(pending)


def _compute_vtr(plan: CampaignPlan, progress: bool) -> VTRInfo:
    cfg = plan.cfg
    if cfg.vtr.value is not None:
        return VTRInfo(float(cfg.vtr.value), None, None, "config")
    caches = [plan.out / VTR_FILE] + ([Path(cfg.vtr.cache)] if cfg.vtr.cache else [])
    for c in caches:
        hit = load_vtr_cache(c, plan.identity_key)
        if hit is not None:
            for c2 in caches:
                if load_vtr_cache(c2, plan.identity_key) is None:
                    write_json(c2, hit[1])
            return hit[0]
    tasks = campaign_tasks(cfg, plan.fitness, None, Stage.REFERENCE)
    recs, _, _ = _run_stage(plan, RunStore(plan.out / REFERENCE_FILE), tasks, "VTR reference runs", progress)
    per: dict[str, list[float | None]] = {a: [] for a in cfg.reference_algorithms}
    for r in recs:
        per[r["algorithm"]].append(r.get("best_fitness"))
    info = pooled_vtr(per, cfg.vtr.rel_tol, cfg.vtr.abs_tol)
    extra = {"rel_tol": cfg.vtr.rel_tol, "abs_tol": cfg.vtr.abs_tol, "reference_algorithms": cfg.reference_algorithms,
             "reference_trials": cfg.vtr.reference_trials, "reference_max_nfc": cfg.reference_max_nfc,
             "fitness": plan.fitness.as_dict()}
    for c in caches:
        save_vtr_cache(c, plan.identity_key, info, extra)
    return info


def load_records(out: str | Path, stage: Stage | str = Stage.CAMPAIGN) -> list[dict[str, Any]]:
    """The complete records of a campaign directory (``runs.jsonl``, or ``reference.jsonl`` for the reference
    stage), sorted by (algorithm, trial); a torn last line is ignored, the file is not modified."""
    name = RUNS_FILE if Stage(stage) is Stage.CAMPAIGN else REFERENCE_FILE
    recs = RunStore(Path(out) / name).read()
    return sorted(recs, key=lambda r: (r["algorithm"], r["trial"]))


def outcomes_from_records(records: Iterable[dict[str, Any]]) -> list[RunOutcome]:
    """The per-run numbers the statistics need, from ``runs.jsonl`` records."""
    out = []
    for r in records:
        bf = r.get("best_fitness")
        out.append(RunOutcome(algorithm=r["algorithm"], trial=int(r["trial"]), nfc=int(r["nfc"]),
                              nfc_to_vtr=None if r.get("nfc_to_vtr") is None else int(r["nfc_to_vtr"]),
                              best_fitness=float("inf") if bf is None else float(bf)))
    return out


def _manifest(plan: CampaignPlan, status: str, vtr: VTRInfo | None, extra: dict[str, Any]) -> dict[str, Any]:
    cfg = plan.cfg
    prev = plan.previous_manifest or {}
    variants = {}
    for n in dict.fromkeys([*cfg.algorithms, *cfg.reference_algorithms]):
        v = get_variant(n)
        variants[n] = v.as_dict() | {"settings": v.settings(cfg.optimizer.get(v.family.value, {}))}
    return {
        "format": MANIFEST_FORMAT,
        "status": status,
        "created": prev.get("created", _now()),
        "updated": _now(),
        "identity_key": plan.identity_key,
        "identity": plan.identity,
        "config": cfg.model_dump(mode="json"),
        "root_seed": cfg.seed,
        "seeding": "run i of every algorithm: minimize(seed=s_i), s_i = first 63 bits of "
                   "SeedSequence(root_seed, spawn_key=(i,)).generate_state(1, uint64); reference run j: "
                   f"spawn_key=({REFERENCE_KEY}, j)",
        "fitness": plan.fitness.as_dict(),
        "vtr": None if vtr is None else vtr.as_dict(),
        "variants": variants,
        "versions": _versions(cfg, plan.needs_pymoo),
        "git": _git_revision(),
        "backend": plan.backend.description,
        "host": {"platform": platform.platform(), "cpu_count": os.cpu_count()},
        "invocations": [*prev.get("invocations", []), {"started": _now(), "resume": plan.resume}],
        **extra,
    }


def run_campaign(
    cfg: CampaignConfig, out: str | Path, *, resume: bool = False, progress: bool = True
) -> CampaignOutcome:
    """Validate, then run (or resume) a whole campaign and write its tables; see the module docstring.

    Files in ``out``: ``manifest.json``, ``reference.jsonl`` and ``vtr.json`` (unless the VTR is fixed),
    ``runs.jsonl``, ``table2.csv``, ``table2.md``.
    """
    t0 = time.perf_counter()
    with prepare_campaign(cfg, out, resume=resume) as plan:
        return execute_campaign(plan, progress=progress, t0=t0)


def execute_campaign(plan: CampaignPlan, *, progress: bool = True, t0: float | None = None) -> CampaignOutcome:
    """Run a prepared campaign (this is where ``out`` is first written)."""
    t0 = time.perf_counter() if t0 is None else t0
    cfg = plan.cfg
    plan.out.mkdir(parents=True, exist_ok=True)
    manifest = _manifest(plan, "running", None, {})
    write_json(plan.out / MANIFEST_FILE, manifest)
    vtr = _compute_vtr(plan, progress)
    manifest["vtr"] = vtr.as_dict()
    write_json(plan.out / MANIFEST_FILE, manifest)
    tasks = campaign_tasks(cfg, plan.fitness, vtr.vtr, Stage.CAMPAIGN)
    records, n_new, n_reused = _run_stage(plan, RunStore(plan.out / RUNS_FILE), tasks, "campaign", progress)
    stats = summarize(
        outcomes_from_records(records),
        cfg.algorithms,
        trials=cfg.trials,
        baseline=cfg.baseline,
        reference=cfg.reference,
        n_boot=cfg.bootstrap,
        seed=cfg.seed,
    )
    labels = {a: get_variant(a).label for a in cfg.algorithms}
    meta = {"vtr": vtr.vtr, "f_star": vtr.f_star, "max_nfc": cfg.max_nfc, "trials": cfg.trials,
            "baseline": cfg.baseline, "reference": cfg.reference, "problem": cfg.problem, "seed": cfg.seed}
    md = write_tables(plan.out, stats, labels, meta)
    wall = time.perf_counter() - t0
    manifest["status"] = "complete"
    manifest["updated"] = _now()
    manifest["last_invocation"] = {"wall_s": wall, "runs_executed": n_new, "runs_reused": n_reused}
    write_json(plan.out / MANIFEST_FILE, manifest)
    return CampaignOutcome(plan.out, vtr, stats, n_new, n_reused, md, wall)
