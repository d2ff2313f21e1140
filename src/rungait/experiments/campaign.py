"""Campaigns: many seeded runs of many algorithm variants, in parallel, streamed to a resumable JSON-lines file.

- **One task is one run**: ``(algorithm, trial)``, seeded as :mod:`.seeding` says; any run can be rebuilt alone
  with :func:`rebuild_run`.
- **Parallelism**: :mod:`.backends` (loky or Dask); **records and manifest**: :mod:`.store` (the parent is the only
  writer; records are checked on resume, and a record that was edited, duplicated or made by another campaign is
  refused, naming its line; nothing is run or written then).
- Every whole-file artefact (``manifest.json``, ``vtr.json``, the tables) is written atomically.
- The VTR (:mod:`.vtr`) and the statistics (:mod:`.stats`, :mod:`.table`) have modules of their own.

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
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from ..allocator import tune_allocator
from ..errors import ConfigError
from ..io import check_output_file, package_versions, to_jsonable, write_json
from ..optim import CountingProblem, Problem, Result, minimize
from ..optim.registry import Space
from ..optim.registry import get_algorithm as get_variant
from .backends import Backend, open_backend
from .config import CampaignConfig, identity_dict
from .fitness import Fitness, ScalarizedProblem, first_column_fitness
from .problems import build_problem, get_problem
from .seeding import SEEDING, Stage, spawn_key, stage_seed
from .stats import AlgorithmStats, RunOutcome, summarize
from .store import (
    MANIFEST_FILE,
    MANIFEST_FORMAT,
    REFERENCE_FILE,
    RUNS_FILE,
    VTR_FILE,
    RunStore,
    canonical,
    read_manifest,
    task_key,
)
from .table import write_tables
from .vtr import VTRInfo, load_vtr_cache, pooled_vtr, save_vtr_cache

__all__ = [
    "CampaignOutcome",
    "CampaignPlan",
    "RunTask",
    "campaign_tasks",
    "execute_campaign",
    "execute_task",
    "outcomes_from_records",
    "prepare_campaign",
    "rebuild_run",
    "run_campaign",
]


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
        return spawn_key(self.stage, self.trial)

    @property
    def seed(self) -> int:
        return stage_seed(self.stage, self.root_seed, self.trial)


def _problem_for(task: RunTask) -> tuple[CountingProblem, Problem, Callable[[Any, Any], Any]]:
    """(inner problem with a log of every evaluated row, the problem the algorithm sees, the BFV scalarisation
    handed to minimize)."""
    inner = CountingProblem(get_problem(task.problem, task.problem_options_json))
    if get_variant(task.algorithm).space is Space.SCALAR:
        return inner, ScalarizedProblem(inner, task.fitness), first_column_fitness
    return inner, inner, task.fitness


def _run(task: RunTask) -> tuple[Result, CountingProblem]:
    variant = get_variant(task.algorithm)
    inner, problem, scal = _problem_for(task)
    algorithm = variant.build(json.loads(task.settings_json))
    res = minimize(
        problem,
        algorithm,
        max_nfc=task.max_nfc,
        seed=task.seed,
        vtr=task.vtr,
        scalarize=scal,
        stop_at_vtr=task.stop_at_vtr,
    )
    return res, inner


def rebuild_run(task: RunTask) -> Result:
    """Run one task and return the full :class:`~rungait.optim.Result` (what :func:`execute_task` summarises)."""
    return _run(task)[0]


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
    tune_allocator()  # the worker's evaluations reuse their freed arrays (rungait.allocator; results unchanged)
    res, log = _run(task)
    best_obj = None
    if res.best_x is not None:
        # the objectives of the best point as the run evaluated it (no extra evaluation outside the NFC)
        row = np.flatnonzero((log.X_log == res.best_x).all(axis=1))[0]
        best_obj = np.asarray(log.F_log[row], dtype=float)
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


# -- planning -----------------------------------------------------------------------------------------------
def _versions(cfg: CampaignConfig, needs_pymoo: bool) -> dict[str, str | None]:
    names = ["rungait", "numpy", "scipy", "joblib", "pydantic", "tqdm"]
    if cfg.backend == "dask":
        names += ["dask", "distributed"]
    if needs_pymoo:
        names += ["pymoo"]
    return package_versions(names, keep_missing=True)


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
    opts = canonical(cfg.problem_options)
    out = []
    for i in range(n):
        for a in algs:
            fam = get_variant(a).family.value
            out.append(
                RunTask(
                    stage=stage, algorithm=a, trial=i, root_seed=cfg.seed, problem=cfg.problem,
                    problem_options_json=opts, fitness=fitness, max_nfc=budget, vtr=vtr, stop_at_vtr=stop,
                    settings_json=canonical(cfg.optimizer.get(fam, {})),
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
    backend: Backend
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
    if cfg.vtr.cache is not None:  # read, and written after the reference runs: a device or a FIFO would block
        problems += check_output_file(cfg.vtr.cache, "vtr.cache")
    previous = None
    identity = identity_dict(cfg) | {"fitness_resolved": fitness.as_dict() if fitness else None}
    key = hashlib.sha256(canonical(identity).encode()).hexdigest()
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
                    previous = read_manifest(out / MANIFEST_FILE)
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
        backend = open_backend(cfg, stack)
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
        "seeding": SEEDING,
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
