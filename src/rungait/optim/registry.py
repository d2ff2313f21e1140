"""The one algorithm registry: a name maps to a factory and its settings schema (in the style of qpsolvers'
``solvers/__init__.py``). ``rungait optimize``, ``rungait compare`` and the campaign configs all read it.

An entry is an :class:`AlgorithmSpec`:

- its **name** says what the algorithm is: ``oblmopso`` is the multi-objective OBL-MOPSO (it searches the Pareto
  front), ``oblpso`` the single-objective OBL-PSO (it minimises the scalar fitness), ``oblpso-*`` its ablations;
- its **family** is the optimiser class behind it, and the key of ``[optimizer.<family>]`` in a campaign config;
- its **space** says what the algorithm sees: the scalar fitness (:attr:`Space.SCALAR`) or the objective vector
  (:attr:`Space.PARETO`);
- its **settings schema** is the dataclass whose fields the family accepts (``None``: the keyword arguments of a
  pymoo algorithm), and ``fixed`` the settings that define the entry (e.g. ``opposition=False``).

A name that used to mean something else is in :data:`RENAMED`: :func:`get_algorithm` refuses it with the new name
(a ``ValueError``; the config layer turns it into a :class:`~rungait.errors.ConfigError`, the CLI into exit 2).

To add an optimiser: write ``optim/<name>.py`` (an :class:`~rungait.optim.base.Algorithm`) and add one entry to
:data:`_ENTRIES` below.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType
from typing import Any

from .base import Algorithm

__all__ = [
    "ALGORITHMS",
    "FAMILIES",
    "RENAMED",
    "AlgorithmSpec",
    "Family",
    "Space",
    "algorithm_names",
    "build_algorithm",
    "get_algorithm",
]


class Space(StrEnum):
    """What the algorithm optimises: the scalar fitness, or the objective vector (BFV is still the scalar)."""

    SCALAR = "scalar"
    PARETO = "pareto"


class Family(StrEnum):
    """The optimiser class behind an entry; the key of ``[optimizer.<family>]`` in the campaign config."""

    OBLMOPSO = "oblmopso"
    GA = "ga"
    PYMOO_GA = "pymoo-ga"
    PYMOO_NSGA2 = "pymoo-nsga2"
    PYMOO_CMAES = "pymoo-cmaes"


FAMILIES = tuple(f.value for f in Family)
_PYMOO = {Family.PYMOO_GA, Family.PYMOO_NSGA2, Family.PYMOO_CMAES}


def _oblmopso(**kw: Any) -> Algorithm:
    from .oblmopso import OBLMOPSO, OBLMOPSOSettings

    return OBLMOPSO(OBLMOPSOSettings.paper(), **kw)  # the paper's preset: Table 2 keeps its numbers


def _pso(**kw: Any) -> Algorithm:
    from .oblmopso import OBLMOPSOSettings
    from .pso import PSO

    return PSO(OBLMOPSOSettings.paper(), **kw)


def _ga(**kw: Any) -> Algorithm:
    from .ga import GA

    return GA(**kw)


def _pymoo(cls_name: str) -> Callable[..., Algorithm]:
    def build(**kw: Any) -> Algorithm:
        from . import pymoo_adapters

        return getattr(pymoo_adapters, cls_name)(**kw)  # type: ignore[no-any-return]

    return build


def _schema(family: Family) -> type | None:
    if family is Family.OBLMOPSO:
        from .oblmopso import OBLMOPSOSettings

        return OBLMOPSOSettings
    if family is Family.GA:
        from .ga import GASettings

        return GASettings
    return None  # a pymoo algorithm's own keyword arguments


@dataclass(frozen=True)
class AlgorithmSpec:
    """One registered algorithm.

    Attributes:
        name: registry key, used on the command line, in configs and in ``runs.jsonl``.
        label: human-readable name for tables.
        family: optimiser class (see :class:`Family`).
        space: what it optimises, see :class:`Space`.
        factory: ``factory(**settings)`` builds a fresh optimiser.
        fixed: settings that define the entry; they override the family settings of a config.
        description: what the entry changes relative to ``oblpso`` or where it comes from.
    """

    name: str
    label: str
    family: Family
    space: Space
    factory: Callable[..., Algorithm] = field(repr=False, compare=False)
    fixed: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""

    @property
    def needs_pymoo(self) -> bool:
        return self.family in _PYMOO

    @property
    def pareto(self) -> bool:
        """True when the algorithm searches the Pareto front (it sees the objective vector)."""
        return self.space is Space.PARETO

    @property
    def settings_schema(self) -> type | None:
        """The settings dataclass of the family (its fields are the accepted settings), or None for pymoo's."""
        return _schema(self.family)

    def settings(self, family_settings: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The settings passed to the optimiser: the family settings from the config, then the fixed ones."""
        out = dict(family_settings or {})
        out.update(self.fixed)
        return out

    def build(self, family_settings: Mapping[str, Any] | None = None) -> Algorithm:
        """A fresh optimiser; bad settings raise ``TypeError``/``ValueError``, a missing pymoo ``ImportError``."""
        return self.factory(**self.settings(family_settings))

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
_ENTRIES = [
    AlgorithmSpec("oblpso", "OBL-PSO", _O, _S, _oblmopso, {},
                  "the paper's method on the scalar fitness: domain-knowledge start + opposition, with the "
                  "OBLMOPSOSettings defaults (so it equals one of the four explicit opposition variants below)"),
    AlgorithmSpec("oblpso-noobl", "OBL-PSO w/o OBL", _O, _S, _oblmopso, {"opposition": False},
                  "ablation: no opposition step (domain-knowledge start kept)"),
    AlgorithmSpec("oblpso-nodk", "OBL-PSO w/o DK init", _O, _S, _oblmopso, {"domain_init": False},
                  "ablation: uniform random start (opposition kept)"),
    *(AlgorithmSpec(f"oblpso-{key}", f"OBL-PSO ({mode}, {bounds})", _O, _S, _oblmopso,
                    {"opposition_mode": mode, "opposition_bounds": bounds}, text)
      for key, mode, bounds, text in (
          ("paper", "replace", "static",
           "opposition exactly as the paper's Algorithm 1: the worst particles jump to a + b - x in the box"),
          ("select", "select", "static",
           "opposition mode variant: best N of swarm and opposites survive, opposites in the problem box"),
          ("dynamic", "replace", "dynamic",
           "opposition mode variant: worst particles replaced, opposites in the swarm's min/max box (ODE)"),
          ("ode", "select", "dynamic",
           "opposition mode variant: ODE-style, best N of swarm and opposites survive, opposites in the "
           "swarm's box"),
      )),
    AlgorithmSpec("pso", "PSO", _O, _S, _oblmopso, {"opposition": False, "domain_init": False},
                  "plain PSO on the scalar fitness: no opposition, uniform random start"),
    AlgorithmSpec("oblmopso", "OBL-MOPSO (Pareto)", _O, _P, _oblmopso, {},
                  "the multi-objective form on (J_e, J_h, J_v); BFV = best scalar fitness evaluated"),
    AlgorithmSpec("mopso", "MOPSO (Pareto)", _O, _P, _pso, {},
                  "plain multi-objective PSO (rungait.optim.PSO): OBL-MOPSO without opposition and with a uniform "
                  "random start"),
    AlgorithmSpec("ga", "GA", Family.GA, _S, _ga, {},
                  "rungait's real-coded elitist GA (SBX, PM, tournament): the baseline"),
    AlgorithmSpec("pymoo-ga", "pymoo GA", Family.PYMOO_GA, _S, _pymoo("PymooGA"), {},
                  "pymoo's single-objective GA (needs pymoo)"),
    AlgorithmSpec("nsga2", "NSGA-II (Pareto)", Family.PYMOO_NSGA2, _P, _pymoo("PymooNSGA2"), {},
                  "pymoo's NSGA-II on the 3 objectives"),
    AlgorithmSpec("cmaes", "CMA-ES", Family.PYMOO_CMAES, _S, _pymoo("PymooCMAES"), {},
                  "pymoo's CMA-ES (needs pymoo)"),
    AlgorithmSpec("cmaes-ipop", "CMA-ES (IPOP)", Family.PYMOO_CMAES, _S, _pymoo("PymooCMAES"),
                  {"restarts": 9, "incpopsize": 2},
                  "pymoo's CMA-ES restarted with a doubled population (IPOP, up to 9 restarts) when it stops before "
                  "the budget, instead of ending the run (needs pymoo)"),
]

#: name -> :class:`AlgorithmSpec`, in table order
ALGORITHMS: Mapping[str, AlgorithmSpec] = MappingProxyType({a.name: a for a in _ENTRIES})

#: (where, old name) -> new name, for the names whose meaning changed when the two registries became one.
#: ``optimize`` used to call the multi-objective algorithms ``oblpso`` and ``pso``; those names now mean the
#: single-objective ones everywhere.
RENAMED: Mapping[tuple[str, str], str] = MappingProxyType({
    ("optimize", "oblpso"): "oblmopso",
    ("optimize", "pso"): "mopso",
})


def algorithm_names(where: str | None = None) -> list[str]:
    """Registered algorithm names, in table order (without those ``where`` refuses as renamed)."""
    return [n for n in ALGORITHMS if (where, n) not in RENAMED]


def renamed_message(old: str, new: str, where: str) -> str:
    """Why ``old`` is refused: its meaning changed, and ``new`` is the name of what it meant in ``where``."""
    return (f"algorithm {old!r} was renamed to {new!r} for '{where}': {old!r} now names the single-objective "
            f"{ALGORITHMS[old].label}, and the multi-objective algorithm it meant there is {new!r} "
            f"({ALGORITHMS[new].label})")


def get_algorithm(name: str, where: str | None = None) -> AlgorithmSpec:
    """The entry of ``name``.

    ``where`` (e.g. ``"optimize"``) names the caller whose old names are checked in :data:`RENAMED`.

    Raises:
        KeyError: an unknown name. ValueError: a name whose meaning changed for ``where`` (names the new one).
    """
    if where is not None and (where, name) in RENAMED:
        raise ValueError(renamed_message(name, RENAMED[where, name], where))
    try:
        return ALGORITHMS[name]
    except KeyError:
        raise KeyError(f"unknown algorithm {name!r} (choose from {', '.join(ALGORITHMS)})") from None


def build_algorithm(name: str, settings: Mapping[str, Any] | None = None) -> Algorithm:
    """A fresh optimiser of the entry ``name`` with the family ``settings`` (see :meth:`AlgorithmSpec.build`)."""
    return get_algorithm(name).build(settings)
