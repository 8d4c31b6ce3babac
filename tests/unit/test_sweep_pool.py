"""The local pool backend: a worker that dies fails its own task only; the others finish.

A ``ProcessPoolExecutor`` whose worker dies fails every pending task; before this was
handled, one killed point (out of memory, say) marked the rest of the sweep failed
(seen: 7 of 8 tasks).

The scenario runs in a fresh interpreter: inside the test process (after the rest of
the suite, on a loaded machine) the broken pool's teardown once ended the whole pytest
run with SIGPIPE (exit 141) in CI; a child process keeps that from taking the suite
with it and shows what happened if it recurs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_CHILD = r"""
import json, os, sys, time
sys.path.insert(0, os.environ["HFEA_TEST_DIR"])
from test_sweep_pool import _task
from pipeline.sweep.execute import PoolBackend

if __name__ == "__main__":
    b = PoolBackend(2)
    try:
        out = dict(b.map_unordered(_task, list(range(6))))
        again = dict(b.map_unordered(_task, [0, 2]))  # the backend works on after a death
    finally:
        b.close()
    print(json.dumps({"out": {str(k): v for k, v in out.items()}, "again": {str(k): v for k, v in again.items()}}))
"""


def _task(x: int) -> dict:
    import time

    time.sleep(0.2)  # several tasks in flight when the worker dies
    if x == 1:
        os._exit(3)  # as a kill or the out-of-memory killer would end it
    return {"status": "ok", "x": x}


def test_a_dying_worker_fails_its_task_only_and_the_others_finish(tmp_path):
    script = tmp_path / "pool_child.py"
    script.write_text(_CHILD)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HFEA_TEST_DIR": str(Path(__file__).parent)}
    p = subprocess.run(
        [sys.executable, str(script)], env=env, cwd=ROOT, capture_output=True, text=True, timeout=180
    )
    assert p.returncode == 0, (p.returncode, p.stderr[-2000:])
    r = json.loads(p.stdout.strip().splitlines()[-1])
    out = {int(k): v for k, v in r["out"].items()}
    again = {int(k): v for k, v in r["again"].items()}
    assert sorted(out) == list(range(6))  # every task answered once
    assert out[1]["status"] == "failed" and "died" in out[1]["error"]
    assert all(out[i] == {"status": "ok", "x": i} for i in (0, 2, 3, 4, 5)), out
    assert again == {0: {"status": "ok", "x": 0}, 1: {"status": "ok", "x": 2}}
