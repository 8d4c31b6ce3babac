"""Where tasks run: in this process, on a local process pool, or on a Dask cluster.

Every backend takes picklable tasks and a top-level function and yields
``(index, result)`` as tasks finish, so results are gathered (and cached) as they
come.  A worker that dies becomes a ``failed`` result for its task, never an
exception of the sweep.

BLAS threads: serial runs keep one thread per core; a pool of N processes gives each
cpu_count // N threads (as ``run --jobs``); Dask workers get one thread (LocalCluster
with one worker thread per process; a remote worker's thread count is its own,
so each task limits its BLAS pool to one thread through threadpoolctl).

A task in a Dask worker costs the CPU time it costs serially (measured ratio 0.96-1.02
on the small fe2d point) after two changes, both measured: (1) the nanny's
``MALLOC_TRIM_THRESHOLD_`` made a task 1.5-1.7x slower (page faults of every large
array; :mod:`pipeline.sweep.heap` undoes it for the task, on any cluster); (2) the
worker's statistical profiler (``distributed.worker.profile``, a stack sample of the
task thread every 10 ms) took another 8-11 % in the worker's other threads: it is off
in the LocalCluster this module starts, whose event-loop checks also run less often
(:data:`LOCAL_WORKER_CONFIG`).  On a cluster of your own, set the same in the workers'
Dask config (``distributed.worker.profile.enabled: false`` ..., or e.g.
``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` in their environment).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterator

logger = logging.getLogger(__name__)

SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
_BLAS_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: Dask config of the LocalCluster's workers (module docstring; measured on the small fe2d
#: point, 2 workers): no statistical profiler (8-11 % of a task's CPU time); the event
#: loop's periodic checks less often (the blocked-loop tick, 20 ms by default; the memory
#: monitor, 100 ms; the system monitor, 500 ms): the worker process's wake-ups fell from
#: ~1000 to 110-180 per task and its other threads' CPU from 0.22 to 0.05 s per 5.5 s
#: task.  A memory limit is still enforced, within a second (a task grows over seconds).
LOCAL_WORKER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}


def _died(reason: str) -> dict:
    return {
        "row": {},
        "status": "failed",
        "error": reason,
        "cacheable": False,
        "seconds": 0.0,
        "cpu_seconds": 0.0,
        "files": {},
        "pid": None,
    }


def _pid(_: int) -> int:
    return os.getpid()


class SerialBackend:
    """Tasks one after another in this process."""

    name = "serial"

    def __init__(self):
        self.workers = 1
        self.blas_threads = os.cpu_count() or 1

    def map_unordered(self, fn: Callable, tasks: list) -> Iterator[tuple[int, dict]]:
        for i, t in enumerate(tasks):
            yield i, fn(t)

    def close(self) -> None:
        pass


class PoolBackend:
    """A local pool of ``jobs`` spawned worker processes (today's ``run --jobs``); the
    processes live until :meth:`close`, so an optimisation's batches reuse them.

    A worker that dies (killed, out of memory) breaks a ``ProcessPoolExecutor``: every
    task still pending fails with it.  So the tasks left unfinished are run again on a
    new pool; the ones that had started when the pool broke (each task marks its start
    in a folder) are suspects and run one at a time in a one-worker pool first, where
    a death is that task's own: it alone is recorded ``failed``, the others finish.
    """

    name = "pool"

    def __init__(self, jobs: int):
        self.workers = jobs
        self.blas_threads = max(1, (os.cpu_count() or 1) // jobs)
        self._pool = None

    def _start(self, workers: int | None = None):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        saved = {k: os.environ.get(k) for k in _BLAS_VARS}
        os.environ.update({k: str(self.blas_threads) for k in _BLAS_VARS})  # inherited by the workers
        n = workers or self.workers
        try:
            # spawn, not fork: gmsh, VTK and the BLAS thread pools are not fork-safe
            pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"))
            # start the workers now, while the environment holds the thread counts
            list(pool.map(_pid, range(n)))
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        return pool

    def start(self) -> None:
        """Spawn the workers now (:func:`make_backend` does, as a LocalCluster starts when
        made), so the task loop's time holds the tasks, not the process start-up; a pool
        that broke is started again by :meth:`map_unordered`."""
        if self._pool is None:
            self._pool = self._start()

    def map_unordered(self, fn: Callable, tasks: list) -> Iterator[tuple[int, dict]]:
        import functools
        import tempfile
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        if not tasks:
            return
        with tempfile.TemporaryDirectory(prefix="hfea-pool-") as marks:
            run = functools.partial(_marked, fn, marks)
            todo = list(range(len(tasks)))
            try:
                while todo:
                    if self._pool is None:
                        self._pool = self._start()
                    futures = {self._pool.submit(run, i, tasks[i]): i for i in todo}
                    broken = []
                    for fut in as_completed(futures):
                        try:
                            yield futures[fut], fut.result()
                        except BrokenProcessPool:  # a worker died (out of memory, killed)
                            broken.append(futures[fut])
                    if not broken:
                        return
                    self.close()  # a broken pool cannot take more work
                    started = [i for i in broken if os.path.exists(os.path.join(marks, str(i)))]
                    logger.warning(
                        "a pool worker died; %d task(s) had started (run again one at a time), "
                        "%d not yet (run again)",
                        len(started),
                        len(broken) - len(started),
                    )
                    for i in sorted(started):
                        yield i, self._isolated(run, i, tasks[i])
                    todo = sorted(set(broken) - set(started))
            except BaseException:
                self.close()
                raise

    def _isolated(self, run: Callable, i: int, task) -> dict:
        """Task ``i`` alone in a fresh one-worker pool: a death now is its own."""
        from concurrent.futures.process import BrokenProcessPool

        pool = self._start(1)
        try:
            return pool.submit(run, i, task).result()
        except BrokenProcessPool as exc:
            return _died(f"worker process died running this task alone: {exc}")
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _marked(fn: Callable, marks: str, index: int, task):
    """``fn(task)``, with a file saying that task ``index`` started (see PoolBackend)."""
    with open(os.path.join(marks, str(index)), "w"):
        pass
    return fn(task)


class DaskBackend:
    """A ``dask.distributed`` client: ``address`` of a running scheduler, or ``"local"``
    for a LocalCluster of ``jobs`` single-threaded worker processes."""

    name = "dask"

    def __init__(self, address: str, jobs: int | None = None):
        from dask.distributed import Client, LocalCluster

        self.address = address
        self._cluster = None
        if address == "local":
            import dask

            n = jobs or os.cpu_count() or 1
            # the workers take the config as it is when their nannies are made
            with dask.config.set(LOCAL_WORKER_CONFIG):
                self._cluster = LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                )
            self.client = Client(self._cluster)
        else:
            self.client = Client(address)
        info = self.client.scheduler_info()
        self.workers = max(1, len(info.get("workers", {})))
        self.blas_threads = 1

    def map_unordered(self, fn: Callable, tasks: list) -> Iterator[tuple[int, dict]]:
        from dask.distributed import as_completed

        futures = self.client.map(fn, tasks, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                try:
                    yield index[fut.key], fut.result()
                except Exception as exc:  # KilledWorker, lost connection ...
                    yield index[fut.key], _died(f"dask task failed: {type(exc).__name__}: {exc}")
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_backend(scheduler: str | None, jobs: int | None, n_tasks: int):
    """Pick the backend: ``--scheduler`` (or ``$DASK_SCHEDULER_ADDRESS``) means Dask,
    else a local pool of ``jobs`` processes (default one per core), serial for one."""
    address = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if address:
        return DaskBackend(address, jobs)
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    jobs = max(1, min(jobs, n_tasks))
    if jobs == 1:
        return SerialBackend()
    pool = PoolBackend(jobs)
    pool.start()
    return pool
