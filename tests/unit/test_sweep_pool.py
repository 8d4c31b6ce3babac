"""The local pool backend: a worker that dies fails its own task only; the others finish.

A ``ProcessPoolExecutor`` whose worker dies fails every pending task; before this was
handled, one killed point (out of memory, say) marked the rest of the sweep failed
(seen: 7 of 8 tasks).
"""

from __future__ import annotations

import os
import time


def _task(x: int) -> dict:
    time.sleep(0.2)  # several tasks in flight when the worker dies
    if x == 1:
        os._exit(3)  # as a kill or the out-of-memory killer would end it
    return {"status": "ok", "x": x}


def test_a_dying_worker_fails_its_task_only_and_the_others_finish():
    from pipeline.sweep.execute import PoolBackend

    b = PoolBackend(2)
    try:
        out = dict(b.map_unordered(_task, list(range(6))))
        again = dict(b.map_unordered(_task, [0, 2]))  # the backend works on after a death
    finally:
        b.close()
    assert sorted(out) == list(range(6))  # every task answered once
    assert out[1]["status"] == "failed" and "died" in out[1]["error"]
    assert all(out[i] == {"status": "ok", "x": i} for i in (0, 2, 3, 4, 5)), out
    assert again == {0: {"status": "ok", "x": 0}, 1: {"status": "ok", "x": 2}}
