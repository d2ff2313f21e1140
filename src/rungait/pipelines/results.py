"""What a ``result.json`` of ``rungait optimize`` / ``rungait run`` holds about its robot, and reading its optimised
gait back (``rungait simulate --compare --result FILE``)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..config import validate_model
from ..errors import ConfigError
from ..gait import PARAM_NAMES, PARAM_UNITS, param_bounds
from ..io import special_file
from ..robot import Robot

__all__ = ["read_result_gait", "robot_from_record", "robot_record"]


def _spec_hash(spec_json: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(spec_json, sort_keys=True, separators=(",", ":"),
                                     allow_nan=False).encode()).hexdigest()


def robot_record(robot: Robot) -> dict[str, Any]:
    """The robot as ``result.json`` stores it: its whole content (``spec``), the sha256 of that content, its name
    and the file it was loaded from (for information only; the content is what counts)."""
    spec = robot.spec.model_dump(mode="json")
    return {"name": robot.name, "source": robot.source, "sha256": _spec_hash(spec), "spec": spec}


def robot_from_record(rec: Any) -> Robot:
    """The robot of a :func:`robot_record`, validated as a robot file is; its sha256 must match its content.

    Raises:
        ConfigError: no robot record, an invalid one, or a content that does not match its hash.
    """
    from ..robot.model import RobotSpec

    if not isinstance(rec, dict) or not isinstance(rec.get("spec"), dict) or not isinstance(rec.get("sha256"), str):
        raise ConfigError(["robot: missing (the file was written by an older rungait, which kept only a relative "
                           "path; re-run 'rungait optimize' to record the robot)"], source="result.json")
    spec = validate_model(RobotSpec, rec["spec"], source="result.json robot")
    if _spec_hash(spec.model_dump(mode="json")) != rec["sha256"]:
        raise ConfigError(["robot.spec: does not match robot.sha256 (the robot was edited after the run)"],
                          source="result.json")
    return Robot(spec=spec, source=str(rec.get("source", "<result.json>")))


def read_result_gait(result: str | Path, robot: Robot | None = None) -> tuple[np.ndarray, Robot]:
    """The best-compromise gait (6,) of ``result.json`` and the robot it was made with.

    The parameters must be finite and inside the robot's bounds. The robot is the one the result stores (its
    content, checked against its sha256); an explicit ``robot`` must have the same content.

    Raises:
        ConfigError: every problem found, each naming ``--result``.
    """
    flag = f"--result = {str(result)!r}"
    kind = special_file(result)
    if kind is not None:  # reading a FIFO would block forever
        raise ConfigError([f"{flag}: is {kind}, not a regular file; pass the result.json that 'rungait optimize' or "
                           "'rungait run' wrote"], source="simulate")
    try:
        doc = json.loads(Path(result).read_bytes().decode("utf-8"))
        params = doc["best_compromise"]["params"]
        values = [params[n] for n in PARAM_NAMES]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError([f"{flag}: not a result.json of 'rungait optimize' or 'rungait run' "
                           f"({type(exc).__name__}: {exc}); pass the file that command wrote"],
                          source="simulate") from None
    try:
        stored = robot_from_record(doc.get("robot"))
    except ConfigError as exc:
        raise ConfigError([f"{flag}: {p}" for p in exc.problems], source="simulate") from None
    if robot is not None and robot_record(robot)["sha256"] != robot_record(stored)["sha256"]:
        raise ConfigError([f"{flag}: was made with the robot {stored.name!r} ({stored.source}), whose content "
                           f"differs from --robot {robot.source!r}; drop --robot to use the result's robot, or pass "
                           "the same robot file"], source="simulate")
    problems = []
    lo, hi = param_bounds(stored)
    x = np.zeros(6)
    for k, (name, v) in enumerate(zip(PARAM_NAMES, values, strict=True)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            problems.append(f"{flag}: best_compromise.params.{name} = {v!r}: must be a finite number")
        elif not lo[k] <= v <= hi[k]:
            problems.append(f"{flag}: best_compromise.params.{name} = {v!r}: outside the physical bounds "
                            f"[{lo[k]:.4g}, {hi[k]:.4g}] {PARAM_UNITS[k]}")
        else:
            x[k] = float(v)
    if problems:
        raise ConfigError(problems, source="simulate")
    return x, stored
