"""Plain PSO/MOPSO: OBLMOPSO with the opposition step and the domain-knowledge start switched off (the ablation).

Everything else (velocity presets, archive, leader selection, mutation) is identical, so a difference between
:class:`PSO` and :class:`~rungait.optim.oblmopso.OBLMOPSO` on the same seed is the effect of the paper's two additions.
"""

from __future__ import annotations

from typing import Any

from .oblmopso import OBLMOPSO, OBLMOPSOSettings

__all__ = ["PSO"]


class PSO(OBLMOPSO):
    """Particle swarm with uniform random start and no opposition; other settings as in :class:`OBLMOPSO`."""

    name = "PSO"

    def __init__(self, settings: OBLMOPSOSettings | None = None, **overrides: Any) -> None:
        for key in ("opposition", "domain_init"):
            if overrides.get(key):
                raise ValueError(f"PSO is OBLMOPSO with {key}=False; use OBLMOPSO to enable it")
        overrides.update(opposition=False, domain_init=False)
        super().__init__(settings, **overrides)
