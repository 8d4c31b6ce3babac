"""pipeline.sweep.heap: a task under a fixed glibc trim threshold (as Dask's nanny sets it)
allocates large arrays as an untouched process does, and the process's thresholds come back.

Counted, not timed: minor page faults of allocating and freeing 1 MiB arrays.  With
``MALLOC_TRIM_THRESHOLD_`` set, glibc's mmap threshold stays at 128 KiB, so each 1 MiB
array is a new mapping whose 256 pages fault in again (about 256 faults a round); with
the task settings the freed block is reused (a few faults in all).  The bounds below sit
far from both (reason beside each), so the tests fail only if the mechanism does.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

_CHILD = r"""
import json, resource
import numpy as np
from pipeline.sweep.heap import task_heap

def faults(rounds=300, nbytes=1 << 20):
    np.ones(nbytes // 8).sum()  # first touch outside the count
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(rounds):
        a = np.ones(nbytes // 8)  # written: every page touched
        del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

before = faults()
with task_heap() as changed:
    inside = faults()
after = faults()
print(json.dumps({"changed": changed, "before": before, "inside": inside, "after": after}))
"""

ROUNDS_PAGES = 300 * 256  # 300 rounds of a 1 MiB array = 256 pages of 4 KiB each


def _child(env_extra: dict[str, str]) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    env.update(env_extra)
    env["PYTHONPATH"] = str(ROOT)
    out = subprocess.run(
        [sys.executable, "-c", _CHILD],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc tunables")
def test_fixed_trim_threshold_is_lifted_for_the_task_and_restored_after():
    r = _child({"MALLOC_TRIM_THRESHOLD_": "65536"})
    assert r["changed"] is True
    # the condition the fix is for: nearly every page of every round faults (> half of them)
    assert r["before"] > 0.5 * ROUNDS_PAGES, r
    # inside the task the block is reused: under 5 % of the pages fault (a handful in practice)
    assert r["inside"] < 0.05 * ROUNDS_PAGES, r
    # the process's own setting is back after the task (Dask's memory release): faults again
    assert r["after"] > 0.5 * ROUNDS_PAGES, r


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc tunables")
def test_an_untouched_process_is_left_alone():
    r = _child({})
    assert r["changed"] is False
    # glibc's dynamic threshold already reuses the block: under 5 % of the pages everywhere
    assert max(r["before"], r["inside"], r["after"]) < 0.05 * ROUNDS_PAGES, r
