"""Shared helpers to validate TOML-backed pydantic models and report every problem at once."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from .errors import ConfigError

__all__ = [
    "MAX_NFC_CAP",
    "PROBLEM_SAMPLE_RATE_CAP",
    "SAMPLE_RATE_CAP",
    "TRIALS_CAP",
    "WORKERS_CAP",
    "format_validation_error",
    "load_toml",
    "validate_model",
]

# Upper limits of the sizes a user can ask for (README, "Limits"). Each is checked before any work and exits 2
# when exceeded, so that a typo cannot run for days or allocate gigabytes.
#: evaluations per optimisation run (--max-nfc): about 20 min of gait evaluations at 50 Hz
MAX_NFC_CAP = 1_000_000
#: runs per algorithm of a campaign (--trials)
TRIALS_CAP = 1000
#: parallel workers of a campaign (--workers); the count actually used is also capped by the runs to do
WORKERS_CAP = 256
#: samples per second of one exported gait (export trajectory --sample-rate) [Hz]
SAMPLE_RATE_CAP = 10_000.0
#: samples per second of the gaits an optimisation evaluates in batches (problem.sample_rate) [Hz]
PROBLEM_SAMPLE_RATE_CAP = 1_000.0

M = TypeVar("M", bound=BaseModel)

_FIXES = {
    "extra_forbidden": "remove it or check its spelling",
    "greater_than": "use a larger value",
    "greater_than_equal": "use a larger value",
    "less_than": "use a smaller value",
    "less_than_equal": "use a smaller value",
    "finite_number": "use a finite number (nan and inf are not allowed)",
    "missing": "add it",
    "float_parsing": "use a number",
    "float_type": "use a number; true/false and quoted strings are not numbers",
    "string_type": "use a quoted string",
    "dict_type": "use a table",
    "tuple_type": "use an array",
    "list_type": "use an array",
    "int_parsing": "use an integer",
    "int_type": "use an integer",
}


def format_validation_error(err: ValidationError) -> list[str]:
    """One line per pydantic error: ``field = value: problem (fix)``."""
    lines = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "<root>"
        value = e.get("input")
        fix = _FIXES.get(e["type"], "")
        msg = e["msg"].removeprefix("Value error, ")
        shown = "" if e["type"] == "missing" else f" = {value!r}"
        lines.append(f"{loc}{shown}: {msg}" + (f" ({fix})" if fix else ""))
    return lines


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning I/O and syntax errors into :class:`ConfigError`."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError([f"file {str(p)!r} does not exist (check the path)"], source=str(p)) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"not valid TOML: {exc} (fix the syntax)"], source=str(p)) from None
    except UnicodeDecodeError as exc:
        raise ConfigError([f"not UTF-8 text: undecodable byte(s) at offset {exc.start} (save the file as UTF-8)"],
                          source=str(p)) from None
    except IsADirectoryError:
        raise ConfigError([f"{str(p)!r} is a directory; give a TOML file"], source=str(p)) from None
    except OSError as exc:
        raise ConfigError([f"cannot read {str(p)!r}: {exc}"], source=str(p)) from None


def validate_model(model: type[M], data: dict[str, Any], source: str) -> M:
    """Validate ``data`` against ``model``; every problem is reported in one :class:`ConfigError`."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err), source=source) from None
