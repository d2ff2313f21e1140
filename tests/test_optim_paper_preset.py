"""The paper preset reproduces, bit for bit, what the OBLMOPSO defaults gave before the general defaults.

The digests were computed at commit 5800936 (the last commit whose ``OBLMOPSO()`` defaults were the paper's) with
``minimize(problem, OBLMOPSO(), max_nfc=..., seed=...)``: SHA-256 over the bytes of ``X``, ``F``, ``G`` and
``history_array`` (float64, C order), in that order.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest

from rungait.optim import OBLMOPSO, OBLMOPSOSettings, Problem, Result, minimize
from rungait.optim.oblmopso import PAPER_SETTINGS
from rungait.optim.testproblems import DTLZ2, ZDT1, ConstrainedSphere, Sphere

# (problem, max_nfc, seed, front size, sum of F[:, 0]) and the digest, measured at commit 5800936.
CAPTURED: dict[str, tuple[Problem, int, int, int, float]] = {
    "zdt1": (ZDT1(), 10000, 3, 100, 42.190176474694375),
    "dtlz2": (DTLZ2(), 3000, 5, 100, 48.48529134746241),
    "sphere": (Sphere(10), 3000, 2, 1, 1.1822881037989512),
    "csphere": (ConstrainedSphere(5), 2000, 1, 1, 0.20917642448322948),
}
DIGESTS = {
    "zdt1": "2d509fcfc7cc17f983cf97e80bcea62f78bf6d042d3b40d422323a8cf338e4fa",
    "dtlz2": "cc3f120425289a069ca34141205e90c271a5b8eb1d726c3e3ce8963c008db80c",
    "sphere": "7aa2fdf4a7a0473db9314062e32ed1a3d3b55c5ab0bc64b4977da97802645525",
    "csphere": "c57699f67a3081d3be81df9399f9b072a9e7485f5db9dd62837c5d2ddfa8a3d3",
}


def _digest(r: Result) -> str:
    h = hashlib.sha256()
    for a in (r.X, r.F, r.G, r.history_array):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("name", sorted(CAPTURED))
def test_paper_preset_reproduces_the_old_defaults_bit_for_bit(name: str) -> None:
    problem, nfc, seed, n, f0_sum = CAPTURED[name]
    r = minimize(problem, OBLMOPSO.paper(), max_nfc=nfc, seed=seed)
    assert len(r.F) == n
    assert float(r.F[:, 0].sum()) == f0_sum
    assert _digest(r) == DIGESTS[name]


def test_paper_preset_names_every_setting_and_accepts_overrides() -> None:
    fields = {f.name for f in dataclasses.fields(OBLMOPSOSettings)}
    assert set(PAPER_SETTINGS) == fields
    s = OBLMOPSOSettings.paper(swarm_size=20)
    assert s.swarm_size == 20 and s.jcr == 0.7
    assert OBLMOPSO.paper(opposition=False).settings.opposition is False
