"""The value to reach (VTR): ``f* + tolerance`` from pooled long reference runs of every algorithm, cached.

- Reference runs: each of the reference algorithms (default: the campaign's algorithms) runs
  ``vtr.reference_trials`` times with ``vtr.reference_max_nfc`` evaluations (default 4 x MAX_NFC) and no VTR, from
  seeds ``SeedSequence(root, spawn_key=(REFERENCE_KEY, j))`` that no campaign run uses.
- ``f*`` is the best scalar fitness any of them found (pooled over algorithms, so no method defines the target
  alone), and ``VTR = f* + max(abs_tol, rel_tol * |f*|)`` (defaults ``rel_tol = 0.02``, ``abs_tol = 1e-9``).
- A fixed ``vtr.value`` in the config replaces all of this.
- The result is cached in ``vtr.json`` (and in ``vtr.cache`` when set) under the campaign's identity key, so a
  resumed campaign, or another one with identical run-defining settings, reuses it instead of recomputing.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io import write_json

__all__ = ["VTRInfo", "load_vtr_cache", "pooled_vtr", "save_vtr_cache"]


@dataclass(frozen=True)
class VTRInfo:
    """The value to reach and where it came from.

    Attributes:
        vtr: the value to reach (scalar fitness, dimensionless).
        f_star: best fitness over the pooled reference runs (``None`` when the VTR was fixed in the config).
        tolerance: ``vtr - f_star`` (``None`` when fixed).
        source: ``"reference"`` or ``"config"``.
        reference: per reference algorithm, the best fitness of each of its runs (``None``: nothing feasible).
    """

    vtr: float
    f_star: float | None
    tolerance: float | None
    source: str
    reference: dict[str, list[float | None]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"vtr": self.vtr, "f_star": self.f_star, "tolerance": self.tolerance, "source": self.source,
                "reference": self.reference}


def pooled_vtr(best: Mapping[str, Sequence[float | None]], rel_tol: float, abs_tol: float) -> VTRInfo:
    """VTR from the best fitness of every reference run, per algorithm; raises ConfigError if none is feasible."""
    finite = [float(v) for vs in best.values() for v in vs if v is not None and v != float("inf")]
    if not finite:
        raise ConfigError(["no VTR reference run found a feasible point: raise vtr.reference_max_nfc or set "
                           "vtr.value"], source="campaign config")
    f_star = min(finite)
    tol = max(abs_tol, rel_tol * abs(f_star))
    return VTRInfo(f_star + tol, f_star, tol, "reference", {k: list(v) for k, v in best.items()})


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-finite number {name}")


def load_vtr_cache(path: str | Path, key: str) -> tuple[VTRInfo, dict[str, Any]] | None:
    """The cached VTR at ``path`` if it exists, parses and was made for identity ``key``; else ``None``."""
    p = Path(path)
    try:
        d = json.loads(p.read_text(encoding="utf-8"), parse_constant=_reject_constant)
    except (OSError, ValueError):
        return None
    if not isinstance(d, dict) or d.get("identity_key") != key or not isinstance(d.get("vtr"), int | float):
        return None
    info = VTRInfo(float(d["vtr"]), d.get("f_star"), d.get("tolerance"), str(d.get("source", "reference")),
                   d.get("reference") or {})
    return info, d


def save_vtr_cache(path: str | Path, key: str, info: VTRInfo, extra: Mapping[str, Any] | None = None) -> Path:
    """Write the VTR document (atomically): identity key, the VTR, f*, tolerance, per-run bests and ``extra``."""
    return write_json(path, {"identity_key": key, **info.as_dict(), **dict(extra or {})})
