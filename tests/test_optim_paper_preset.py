"""The paper preset reproduces what the OBLMOPSO defaults gave before the general defaults.

The references were computed with ``minimize(problem, OBLMOPSO(), max_nfc=..., seed=...)`` at commit 5800936 (the
last commit whose ``OBLMOPSO()`` defaults were the paper's).

* Sphere and the constrained sphere: SHA-256 digests over the bytes of ``X``, ``F``, ``G`` and ``history_array``
  (float64, C order), in that order. Their arithmetic is + − × ÷ only, which IEEE 754 rounds the same on every CPU.
* ZDT1 and DTLZ2: the arrays themselves (``tests/data/paper_preset_fronts.npz``), compared to 1e-12 relative. Their
  digests differ between CPUs: numpy's vectorised transcendental functions (DTLZ2's cos and sin, the mutation's
  powers) round the last bit differently with AVX-512 than with AVX2. The digests recorded at 5800936 on an AVX-512
  host failed on an AVX2 host (AMD EPYC, 2026-12-17) with every F[:, 0] sum still equal; there, 5800936's defaults
  and today's preset gave the same digests as each other, and the arrays were saved from that run.
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np
import pytest

from rungait.optim import OBLMOPSO, OBLMOPSOSettings, Problem, Result, minimize
from rungait.optim.oblmopso import PAPER_SETTINGS
from rungait.optim.testproblems import DTLZ2, ZDT1, ConstrainedSphere, Sphere

# (problem, max_nfc, seed, front size, sum of F[:, 0]), measured at commit 5800936.
CAPTURED: dict[str, tuple[Problem, int, int, int, float]] = {
    "zdt1": (ZDT1(), 10000, 3, 100, 42.190176474694375),
    "dtlz2": (DTLZ2(), 3000, 5, 100, 48.48529134746241),
    "sphere": (Sphere(10), 3000, 2, 1, 1.1822881037989512),
    "csphere": (ConstrainedSphere(5), 2000, 1, 1, 0.20917642448322948),
}
DIGESTS = {
    "sphere": "7aa2fdf4a7a0473db9314062e32ed1a3d3b55c5ab0bc64b4977da97802645525",
    "csphere": "c57699f67a3081d3be81df9399f9b072a9e7485f5db9dd62837c5d2ddfa8a3d3",
}
FRONTS = Path(__file__).parent / "data" / "paper_preset_fronts.npz"


def _digest(r: Result) -> str:
    h = hashlib.sha256()
    for a in (r.X, r.F, r.G, r.history_array):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("name", sorted(DIGESTS))
def test_paper_preset_reproduces_the_old_defaults_bit_for_bit(name: str) -> None:
    problem, nfc, seed, n, f0_sum = CAPTURED[name]
    r = minimize(problem, OBLMOPSO.paper(), max_nfc=nfc, seed=seed)
    assert len(r.F) == n
    assert float(r.F[:, 0].sum()) == f0_sum
    assert _digest(r) == DIGESTS[name]


@pytest.mark.parametrize("name", ["dtlz2", "zdt1"])
def test_paper_preset_reproduces_the_old_defaults_on_transcendental_problems(name: str) -> None:
    problem, nfc, seed, n, f0_sum = CAPTURED[name]
    r = minimize(problem, OBLMOPSO.paper(), max_nfc=nfc, seed=seed)
    ref = np.load(FRONTS)
    assert len(r.F) == n and r.G.shape == (n, 0)
    assert float(r.F[:, 0].sum()) == pytest.approx(f0_sum, rel=1e-13)
    # the same particles in the same order: a last-bit difference that changed one comparison of the search would
    # move them far more than this
    np.testing.assert_allclose(r.X, ref[f"{name}_X"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r.F, ref[f"{name}_F"], rtol=1e-12, atol=1e-15)
    h, h_ref = r.history_array, ref[f"{name}_history"]
    assert h.shape == h_ref.shape
    # iteration, NFC, archive size and batch size are counts: exact; the best scalar to the same 1e-12
    np.testing.assert_array_equal(h[:, [0, 1, 3, 4]], h_ref[:, [0, 1, 3, 4]])
    np.testing.assert_allclose(h[:, 2], h_ref[:, 2], rtol=1e-12)


def test_paper_preset_names_every_setting_and_accepts_overrides() -> None:
    fields = {f.name for f in dataclasses.fields(OBLMOPSOSettings)}
    assert set(PAPER_SETTINGS) == fields
    s = OBLMOPSOSettings.paper(swarm_size=20)
    assert s.swarm_size == 20 and s.jcr == 0.7
    assert OBLMOPSO.paper(opposition=False).settings.opposition is False
