"""Named algorithm variants for campaigns: the paper's OBL-PSO, its ablations, and the baselines.

A variant is a family (which optimiser class), fixed settings that define the variant (e.g. ``opposition=False``),
and the space it searches in:

- ``scalar``: the algorithm minimises the scalar fitness directly (:class:`~.fitness.ScalarizedProblem`, the
  constraints kept as constraints). This is how the paper's Table 2 compares OBL-PSO and the GA: both stop when the
  best fitness value reaches the VTR.
- ``pareto``: the algorithm sees the three objectives (NSGA-II, OBL-MOPSO); BFV is the scalar fitness of the best
  point it has evaluated so far. Such an algorithm does not aim at the weighted sum, so its NFC to VTR says how fast
  a Pareto search happens to pass the VTR, not how good it is.

Family-wide settings from the campaign config (e.g. ``[optimizer.oblmopso] swarm_size = 40``) apply to every
variant of that family, so that ablations differ from ``oblpso`` only in what defines them; a variant's own fixed
settings win over the config.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType
from typing import Any

from ..optim import GA, OBLMOPSO, Algorithm, OBLMOPSOSettings

__all__ = ["FAMILIES", "VARIANTS", "Family", "Space", "Variant", "get_variant", "variant_names"]


class Space(StrEnum):
    """What the algorithm optimises: the scalar fitness, or the objective vector (BFV is still the scalar)."""

    SCALAR = "scalar"
    PARETO = "pareto"


class Family(StrEnum):
    """The optimiser class behind a variant; the key of ``[optimizer.<family>]`` in the campaign config."""

    OBLMOPSO = "oblmopso"
    GA = "ga"
    PYMOO_GA = "pymoo-ga"
    PYMOO_NSGA2 = "pymoo-nsga2"
    PYMOO_CMAES = "pymoo-cmaes"


FAMILIES = tuple(f.value for f in Family)
_PYMOO = {Family.PYMOO_GA, Family.PYMOO_NSGA2, Family.PYMOO_CMAES}


@dataclass(frozen=True)
class Variant:
    """One row of Table 2.

    Attributes:
        name: registry key, used on the command line and in ``runs.jsonl``.
        label: human-readable name for tables.
        family: optimiser class.
        space: what it optimises, see :class:`Space`.
        fixed: settings that define the variant; they override the config's family settings.
        description: what the variant changes relative to ``oblpso`` or where it comes from.
    """

    name: str
    label: str
    family: Family
    space: Space
    fixed: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""

    @property
    def needs_pymoo(self) -> bool:
        return self.family in _PYMOO

    def settings(self, family_settings: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The settings passed to the optimiser: the family settings from the config, then the fixed ones."""
        out = dict(family_settings or {})
        out.update(self.fixed)
        return out

    def build(self, family_settings: Mapping[str, Any] | None = None) -> Algorithm:
        """A fresh optimiser instance; bad settings raise ``TypeError``/``ValueError`` (the caller names them)."""
        kw = self.settings(family_settings)
        if self.family is Family.OBLMOPSO:
            return OBLMOPSO(OBLMOPSOSettings.paper(), **kw)  # the paper's preset: Table 2 keeps its numbers
        if self.family is Family.GA:
            return GA(**kw)
        from ..optim import PymooCMAES, PymooGA, PymooNSGA2

        cls = {Family.PYMOO_GA: PymooGA, Family.PYMOO_NSGA2: PymooNSGA2, Family.PYMOO_CMAES: PymooCMAES}[self.family]
        return cls(**kw)  # type: ignore[abstract]

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "label": self.label,
            "family": self.family.value,
            "space": self.space.value,
            "fixed": dict(self.fixed),
            "description": self.description,
        }


_S, _P = Space.SCALAR, Space.PARETO
_O = Family.OBLMOPSO
_ALL = [
    Variant("oblpso", "OBL-PSO", _O, _S, {}, "the paper's method: domain-knowledge start + opposition, with the "
            "OBLMOPSOSettings defaults (so it equals one of the four explicit opposition variants below)"),
    Variant("oblpso-noobl", "OBL-PSO w/o OBL", _O, _S, {"opposition": False},
            "ablation: no opposition step (domain-knowledge start kept)"),
    Variant("oblpso-nodk", "OBL-PSO w/o DK init", _O, _S, {"domain_init": False},
            "ablation: uniform random start (opposition kept)"),
    Variant("oblpso-paper", "OBL-PSO (replace, static)", _O, _S,
            {"opposition_mode": "replace", "opposition_bounds": "static"},
            "opposition exactly as the paper's Algorithm 1: the worst particles jump to a + b - x in the box"),
    Variant("oblpso-select", "OBL-PSO (select, static)", _O, _S,
            {"opposition_mode": "select", "opposition_bounds": "static"},
            "opposition mode variant: best N of swarm and opposites survive, opposites in the problem box"),
    Variant("oblpso-dynamic", "OBL-PSO (replace, dynamic)", _O, _S,
            {"opposition_mode": "replace", "opposition_bounds": "dynamic"},
            "opposition mode variant: worst particles replaced, opposites in the swarm's min/max box (ODE)"),
    Variant("oblpso-ode", "OBL-PSO (select, dynamic)", _O, _S,
            {"opposition_mode": "select", "opposition_bounds": "dynamic"},
            "opposition mode variant: ODE-style, best N of swarm and opposites survive, opposites in the swarm's box"),
    Variant("pso", "PSO", _O, _S, {"opposition": False, "domain_init": False},
            "plain PSO: no opposition, uniform random start"),
    Variant("oblmopso", "OBL-MOPSO (Pareto)", _O, _P, {},
            "the multi-objective form on (J_e, J_h, J_v); BFV = best scalar fitness evaluated"),
    Variant("ga", "GA", Family.GA, _S, {}, "rungait's real-coded elitist GA (SBX, PM, tournament): the baseline"),
    Variant("pymoo-ga", "pymoo GA", Family.PYMOO_GA, _S, {}, "pymoo's single-objective GA (needs pymoo)"),
    Variant("nsga2", "NSGA-II (Pareto)", Family.PYMOO_NSGA2, _P, {}, "pymoo's NSGA-II on the 3 objectives"),
    Variant("cmaes", "CMA-ES", Family.PYMOO_CMAES, _S, {}, "pymoo's CMA-ES (needs pymoo)"),
]

VARIANTS: Mapping[str, Variant] = MappingProxyType({v.name: v for v in _ALL})


def variant_names() -> list[str]:
    """Registered variant names, in table order."""
    return list(VARIANTS)


def get_variant(name: str) -> Variant:
    try:
        return VARIANTS[name]
    except KeyError:
        raise KeyError(f"unknown algorithm {name!r} (choose from {', '.join(VARIANTS)})") from None
