"""The record store of a campaign: ``runs.jsonl`` / ``reference.jsonl`` (one JSON line per finished run) and
``manifest.json``.

- **The parent is the only writer.** It appends one JSON line per finished run (flush + fsync), so a crash loses
  at most the runs in flight. A resume truncates a torn last line, then skips finished runs.
- **Records are checked on resume.** Each record carries its ``task_key`` (a hash of the campaign identity in
  ``manifest.json``, the stage, the algorithm and the trial) and a ``sha256`` of its own content. A record that was
  edited (hash mismatch), duplicated (a second record of the same run) or made by another campaign (task key) is
  refused, naming its line.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io import to_jsonable
from .seeding import Stage

__all__ = [
    "HASH_FIELD",
    "MANIFEST_FILE",
    "MANIFEST_FORMAT",
    "REFERENCE_FILE",
    "RUNS_FILE",
    "VTR_FILE",
    "RunStore",
    "canonical",
    "load_records",
    "read_manifest",
    "record_hash",
    "task_key",
]

MANIFEST_FORMAT = "rungait-campaign/1"
RUNS_FILE = "runs.jsonl"
REFERENCE_FILE = "reference.jsonl"
MANIFEST_FILE = "manifest.json"
VTR_FILE = "vtr.json"


def canonical(obj: Any) -> str:
    return json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def task_key(identity_key: str, stage: Stage | str, algorithm: str, trial: int) -> str:
    """The key binding a record to its campaign (the manifest's identity), stage, algorithm and trial."""
    text = canonical([identity_key, Stage(stage).value, algorithm, int(trial)])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


#: the field of a record holding the sha256 of the rest of it
HASH_FIELD = "sha256"


def record_hash(rec: dict[str, Any]) -> str:
    """sha256 of a record's canonical JSON, without its own :data:`HASH_FIELD`."""
    return hashlib.sha256(canonical({k: v for k, v in rec.items() if k != HASH_FIELD}).encode()).hexdigest()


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


def read_manifest(path: Path) -> dict[str, Any]:
    try:
        m = json.loads(path.read_text(encoding="utf-8"), parse_constant=_reject_constant)
    except (OSError, ValueError) as exc:
        raise ConfigError([f"cannot read {path}: {exc}"], source=str(path)) from None
    if not isinstance(m, dict) or m.get("format") != MANIFEST_FORMAT:
        raise ConfigError([f"{path} is not a rungait campaign manifest (format {MANIFEST_FORMAT!r})"],
                          source=str(path))
    return m


def load_records(out: str | Path, stage: Stage | str = Stage.CAMPAIGN) -> list[dict[str, Any]]:
    """The complete records of a campaign directory (``runs.jsonl``, or ``reference.jsonl`` for the reference
    stage), sorted by (algorithm, trial); a torn last line is ignored, the file is not modified."""
    name = RUNS_FILE if Stage(stage) is Stage.CAMPAIGN else REFERENCE_FILE
    recs = RunStore(Path(out) / name).read()
    return sorted(recs, key=lambda r: (r["algorithm"], r["trial"]))


