"""The allocator setting of rungait.allocator: it takes effect on glibc, can be turned off, and removes the page
faults of repeated evaluations (counted by the kernel, not timed) without changing a result."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

_PROBE = """
import json, resource
import numpy as np
from rungait.allocator import tune_allocator
tuned = tune_allocator()
from rungait.gait import nominal_params, param_bounds
from rungait.objectives import evaluate_gaits
from rungait.robot import default_robot
r = default_robot(); lo, hi = param_bounds(r)
rng = np.random.default_rng(3)
# batches of the sizes a campaign worker sees in turn (CMA-ES 9, the GA 100, the swarms 40)
xs = [np.vstack([nominal_params(r), lo + (hi - lo) * rng.random((n - 1, 6))]) for n in (9, 100, 40)]
evs = []
def cycle():
    evs[:] = [evaluate_gaits(x, r, sample_rate=250.0) for x in xs]
for _ in range(2):
    cycle()
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(2):
    cycle()
faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 2
print(json.dumps({"tuned": tuned, "again": tune_allocator(), "faults": faults,
                  "objectives": [e.objectives.tolist() for e in evs],
                  "constraints": [e.constraints.tolist() for e in evs]}))
"""


def _probe(**env: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True,
                         env={**os.environ, "NUMBA_NUM_THREADS": "1", **env}, timeout=600)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_tuned_allocator_removes_the_page_faults_and_changes_no_result():
    tuned = _probe()
    plain = _probe(RUNGAIT_ALLOCATOR="default")
    assert tuned["tuned"] is True and tuned["again"] is True
    assert plain["tuned"] is False and plain["again"] is False
    # by default glibc maps and unmaps the larger arrays of mixed batches: ~3·10^4 page faults per cycle of 149
    # gaits (measured 31 000 against 80 tuned)
    assert plain["faults"] > 5000
    assert tuned["faults"] < 0.05 * plain["faults"]
    assert tuned["objectives"] == plain["objectives"] and tuned["constraints"] == plain["constraints"]
