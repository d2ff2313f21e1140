"""Seeding of a campaign: run ``i`` of every algorithm is seeded from ``SeedSequence(root, spawn_key=(i,))`` (common
random numbers, so runs pair by trial index); VTR reference run ``j`` from ``spawn_key=(REFERENCE_KEY, j)``, a
different branch of the same root."""

from __future__ import annotations

from enum import StrEnum

import numpy as np

__all__ = ["REFERENCE_KEY", "SEEDING", "Stage", "reference_seed", "run_seed", "spawn_key", "stage_seed"]

# Spawn-key prefix of the VTR reference runs; campaign runs use 1-element keys (i,), so the two never coincide.
REFERENCE_KEY = 2**31 - 1

#: how the seeds are made, as the manifest states it
SEEDING = ("run i of every algorithm: minimize(seed=s_i), s_i = first 63 bits of "
           "SeedSequence(root_seed, spawn_key=(i,)).generate_state(1, uint64); reference run j: "
           f"spawn_key=({REFERENCE_KEY}, j)")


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


def spawn_key(stage: Stage, trial: int) -> tuple[int, ...]:
    """The spawn key of run ``trial`` of ``stage``: ``(trial,)``, or ``(REFERENCE_KEY, trial)`` for the reference."""
    return (trial,) if stage is Stage.CAMPAIGN else (REFERENCE_KEY, trial)


def stage_seed(stage: Stage, root: int, trial: int) -> int:
    """The ``minimize`` seed of run ``trial`` of ``stage`` (:func:`run_seed` or :func:`reference_seed`)."""
    return (run_seed if stage is Stage.CAMPAIGN else reference_seed)(root, trial)
