"""A task in the sweep's Dask LocalCluster worker runs as it runs serially.

Two measured causes of a 1.5-1.7x slower task in a worker (pipeline/sweep/execute.py's
docstring): the nanny's fixed glibc trim threshold and the worker's statistical
profiler.  Checked here in a real worker, by state and by counted page faults (not by
time): the worker has the sweep's config (profiler off), and under :func:`pipeline.sweep.heap.task_heap` a worker
thread reuses freed 1 MiB blocks, while without it nearly every page faults again.
"""

from __future__ import annotations

import sys

import pytest

ROUNDS_PAGES = 300 * 256  # 300 rounds of a 1 MiB array = 256 pages of 4 KiB each


def _worker_state() -> dict:
    import os

    import dask

    from pipeline.sweep.execute import LOCAL_WORKER_CONFIG

    return {
        "config": {k: dask.config.get(k) for k in LOCAL_WORKER_CONFIG},
        "trim_env": os.environ.get("MALLOC_TRIM_THRESHOLD_"),
    }


def _faults(with_heap: bool) -> int:
    import resource

    import numpy as np

    from pipeline.sweep.heap import task_heap

    def churn() -> int:
        np.ones(1 << 17).sum()
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(300):
            a = np.ones(1 << 17)  # 1 MiB, every page written
            del a
        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

    if with_heap:
        with task_heap():
            return churn()
    return churn()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc tunables")
def test_local_cluster_worker_has_no_profiler_and_the_task_heap_holds_in_its_thread():
    from pipeline.sweep.execute import LOCAL_WORKER_CONFIG, DaskBackend

    assert LOCAL_WORKER_CONFIG["distributed.worker.profile.enabled"] is False
    b = DaskBackend("local", 1)
    try:
        (state,) = b.client.run(_worker_state).values()
        # the worker runs with the sweep's config (no profiler, slower event-loop checks)
        assert state["config"] == LOCAL_WORKER_CONFIG
        # Dask still sets the variable (so the worker releases memory between tasks) ...
        assert state["trim_env"] is not None
        bare = b.client.submit(_faults, False, pure=False).result()
        fixed = b.client.submit(_faults, True, pure=False).result()
    finally:
        b.close()
    # ... which, in a task thread without the fix, faults most pages of every round (> half)
    assert bare > 0.5 * ROUNDS_PAGES, (bare, fixed)
    # with the fix under 5 % of them (0 measured)
    assert fixed < 0.05 * ROUNDS_PAGES, (bare, fixed)
