"""Shared helpers to validate TOML-backed pydantic models and report every problem at once."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from .errors import ConfigError

__all__ = [
    "MAX_NFC_CAP",
    "PROBLEM_SAMPLE_RATE_CAP",
    "SAMPLE_RATE_CAP",
    "SAMPLE_RATE_MIN",
    "TRIALS_CAP",
    "WORKERS_CAP",
    "check_algorithm_settings",
    "check_problem_options",
    "check_sample_rate",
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
#: the lowest sample rate accepted anywhere (CLI options, problem options, GaitOptions) [Hz]: a gait of 3.2 s then
#: has 33 samples; below it the phases are too few samples apart to score (1e-9 Hz gave an IndexError)
SAMPLE_RATE_MIN = 10.0
#: samples per second of the gaits an optimisation evaluates in batches (problem.sample_rate) [Hz]
PROBLEM_SAMPLE_RATE_CAP = 1_000.0
#: running cycle of an optimised gait (problem option cycle_time) [s]
CYCLE_TIME_CAP = 10.0
#: periodic running cycles of an optimised gait (problem option running_cycles)
RUNNING_CYCLES_CAP = 50
#: Newton / Gauss-Newton iterations of the gait's momentum and stance-yaw solves (GaitOptions)
GAIT_ITERATIONS_CAP = 100
#: planning-grid intervals per phase (GaitOptions nodes_per_*)
GAIT_NODES_CAP = 2000
#: samples per gait of an optimisation (duration x sample rate)
PROBLEM_SAMPLES_CAP = 20_000
#: population, swarm, archive and offspring sizes of an optimiser (settings ``*_size``, ``n_*``)
POPULATION_CAP = 100_000


#: below this many samples per thread the compiled kernels (gait IK, Newton–Euler, post-processing, scores) run
#: their serial loop: waking the thread pool costs more than it saves, and with a core busy a parallel pass waits for
#: the thread that core holds. Measured by benchmarks/bench_threshold.py (2026-12-17, 2 cores, batch 40 at 100 Hz,
#: median of interleaved rounds): 256 is 8 % faster than 4096 on the idle machine (3.29 against 3.60 ms per gait) and
#: 23 % slower with one core busy (7.45 against 6.07; at batch 10 92 % slower), so 4096 stays. Results do not depend
#: on it: each sample writes only its own rows
PARALLEL_MIN_SAMPLES = 4096


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_sample_rate(rate: Any, field: str, cap: float = SAMPLE_RATE_CAP) -> str | None:
    """The problem with a sample rate (``field = value: must be ...``), or None if it is a number in
    [:data:`SAMPLE_RATE_MIN`, ``cap``] Hz."""
    if _number(rate) and SAMPLE_RATE_MIN <= rate <= cap:
        return None
    return (f"{field} = {rate!r}: must be a number in [{SAMPLE_RATE_MIN:g}, {cap:g}] Hz (a lower rate leaves too few "
            "samples per gait to score it, a higher one only costs time and memory)")


def check_problem_options(options: dict[str, Any], prefix: str = "problem_options") -> list[str]:
    """Problems with the size-setting options of an optimisation problem: sample_rate, cycle_time,
    running_cycles and the samples per gait they give (caps above); [] if fine."""
    problems = []
    rate, cycle, cycles = options.get("sample_rate"), options.get("cycle_time"), options.get("running_cycles")
    bad_rate = None if rate is None else check_sample_rate(rate, f"{prefix}.sample_rate", PROBLEM_SAMPLE_RATE_CAP)
    if bad_rate is not None:
        problems.append(bad_rate)
        rate = None
    if cycle is not None and not (_number(cycle) and 0 < cycle <= CYCLE_TIME_CAP):
        problems.append(f"{prefix}.cycle_time = {cycle!r}: must be a number in (0, {CYCLE_TIME_CAP:g}] s")
        cycle = None
    if cycles is not None and not (isinstance(cycles, int) and not isinstance(cycles, bool)
                                   and 0 <= cycles <= RUNNING_CYCLES_CAP):
        problems.append(f"{prefix}.running_cycles = {cycles!r}: must be an integer in [0, {RUNNING_CYCLES_CAP}]")
        cycles = None
    if not problems:
        r = 100.0 if rate is None else float(rate)
        c = 1.2 if cycle is None else float(cycle)
        n = 2 if cycles is None else int(cycles)
        samples = (2 * n + 4) * 0.5 * c * r
        if samples > PROBLEM_SAMPLES_CAP:
            problems.append(f"{prefix}: sample_rate x duration gives {samples:.0f} samples per gait, more than "
                            f"{PROBLEM_SAMPLES_CAP}; lower sample_rate, cycle_time or running_cycles")
    return problems


def check_algorithm_settings(settings: dict[str, Any], prefix: str = "settings") -> list[str]:
    """Problems with optimiser settings that every optimiser shares: numbers must be finite and population-like
    sizes (``*_size``, ``n_*``) at most :data:`POPULATION_CAP`; [] if fine. The optimiser checks the rest."""
    problems = []
    for k, v in settings.items():
        values = v if isinstance(v, (list, tuple)) else [v]
        if any(isinstance(x, float) and not math.isfinite(x) for x in values):
            problems.append(f"{prefix}.{k} = {v!r}: must be finite (nan and inf are not allowed)")
        elif (k.endswith("_size") or k.startswith("n_")) and isinstance(v, int) and not isinstance(v, bool) \
                and v > POPULATION_CAP:
            problems.append(f"{prefix}.{k} = {v!r}: at most {POPULATION_CAP}")
    return problems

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
    from .io import special_file

    p = Path(path)
    kind = special_file(p)
    if kind is not None:  # reading a FIFO would block forever
        raise ConfigError([f"{str(p)!r} is {kind}, not a regular file; give a TOML file"], source=str(p))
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
