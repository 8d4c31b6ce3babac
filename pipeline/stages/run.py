"""The comparison run: every case of a config through :func:`pipeline.stages.case.run_case`,
``jobs`` at a time in worker processes.

Per case: compute (stages as values), write its files through :mod:`pipeline.artifacts`
(in the case's worker, from the solution in memory), build its summary row and
metrics (:mod:`pipeline.stages.summary`).  A failing case is recorded with its error;
the others run.  Input problems (:class:`~pipeline.errors.PipelineError`) are one line;
only an unexpected exception is logged with its traceback.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
import traceback
from pathlib import Path

from pipeline import artifacts
from pipeline.config import CaseConfig, RunConfig
from pipeline.errors import PipelineError
from pipeline.stages.case import run_case
from pipeline.stages.outputs import write_case
from pipeline.stages.summary import case_metrics, summary_row

logger = logging.getLogger(__name__)


def process_case(case: CaseConfig, cfg: RunConfig, folder: Path, progress, *, with_ring: bool) -> dict:
    """Run one case, write its folder and return its summary row (without ``status``)."""
    t0 = time.perf_counter()
    result = run_case(case, cfg, with_ring=with_ring, progress=progress)
    out = cfg.output
    files = write_case(
        folder, result, pictures_3d=cfg.fe3d.pictures, fields=out.fields, compression=out.compression
    )
    times = {**result.stage_times_s, **files}
    wall = time.perf_counter() - t0
    times["other.case"] = max(wall - sum(times.values()), 0.0)
    row = summary_row(result, stage_times_s=times, wall_time_total_s=wall)
    artifacts.write_metrics(folder, case_metrics(result, stage_times_s=times, wall_time_s=wall))
    return row


def _case_row(case: CaseConfig, cfg: RunConfig, folder: Path, progress, with_ring: bool) -> dict:
    """One case's summary row; a failing case becomes a row with its error."""
    try:
        row = {"status": "ok", **process_case(case, cfg, folder, progress, with_ring=with_ring)}
        progress(case.name, "done")
        return row
    except PipelineError as exc:
        progress(case.name, f"FAILED: {exc}")
        return {"case": case.name, "family": case.profile.family, "status": "failed", "error": str(exc)}
    except Exception as exc:  # a bug must not take the other cases down
        logger.error("case %s crashed:\n%s", case.name, traceback.format_exc())
        progress(case.name, f"FAILED: {type(exc).__name__}: {exc}")
        return {
            "case": case.name,
            "family": case.profile.family,
            "status": "failed",
            "error": f"{type(exc).__name__}: {exc}",
        }


def default_jobs(cfg: RunConfig) -> int:
    """Cases run at once by default: one per core, one at a time with the 3D model
    (its memory check assumes it has the machine to itself)."""
    if cfg.fe3d.enabled:
        return 1
    return max(1, min(len(cfg.cases), os.cpu_count() or 1))


def run_all(cfg: RunConfig, folder: Path, progress, *, with_ring: bool = True, jobs: int = 1) -> list[dict]:
    """Run every case (``jobs`` at a time in worker processes); rows in config order.

    ``progress(case_name, stage)`` reports each stage; with ``jobs`` > 1 it is sent to
    the workers, so it must be picklable (a module-level function or an instance of a
    module-level class, e.g. :class:`pipeline.cli.progress.ConsoleProgress`); a case
    that finishes reports the stage ``done``.

    With ``jobs`` > 1 each worker gets cpu_count // jobs BLAS threads, so the cases'
    direct solvers do not oversubscribe the cores; once fewer cases than workers are
    left, a running case takes the idle workers' cores at its next stage
    (:func:`_rebalance_threads`).  The numbers do not depend on it beyond round-off (the
    thread count changes the summation order; each case is computed as in a serial run).
    """
    artifacts.make_case_folders(folder, [case.name for case in cfg.cases])
    jobs = max(1, min(jobs, len(cfg.cases)))
    if jobs == 1:
        return [_case_row(case, cfg, folder / case.name, progress, with_ring) for case in cfg.cases]
    return _run_parallel(cfg, folder, progress, with_ring, jobs)


_BLAS_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _run_parallel(cfg: RunConfig, folder: Path, progress, with_ring: bool, jobs: int) -> list[dict]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    threads = str(max(1, (os.cpu_count() or 1) // jobs))
    saved = {k: os.environ.get(k) for k in _BLAS_THREAD_VARS}
    os.environ.update({k: threads for k in _BLAS_THREAD_VARS})  # inherited by the spawned workers
    rows: list[dict | None] = [None] * len(cfg.cases)
    try:
        # spawn, not fork: gmsh, VTK and the BLAS thread pools are not fork-safe
        ctx = multiprocessing.get_context("spawn")
        busy = ctx.Value("i", 0)  # workers inside a case (shared at spawn, so by initargs)
        pool = ProcessPoolExecutor(
            max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(), busy)
        )
        try:
            with _sigint_ignored():  # inherited through exec: the workers never see Ctrl-C
                futures = {
                    pool.submit(_worker, i, cfg, str(folder), with_ring, progress): i
                    for i in range(len(cfg.cases))
                }
            for fut, i in futures.items():
                case = cfg.cases[i]
                try:
                    rows[i] = fut.result()
                except BrokenProcessPool as exc:  # a worker died (e.g. out of memory)
                    progress(case.name, f"FAILED: worker process died ({exc})")
                    rows[i] = {
                        "case": case.name,
                        "family": case.profile.family,
                        "status": "failed",
                        "error": f"worker process died: {exc}",
                    }
        except BaseException:  # Ctrl-C / SIGTERM in the parent: no queued case may start
            _stop_pool(pool)
            raise
        pool.shutdown(wait=True)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return [r for r in rows if r is not None]


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the workers are started (they are spawned by ``submit``), so a
    Ctrl-C during a worker's start-up cannot print its traceback; the parent restores its
    handler at once and ends the workers itself.  Main thread only (signal's rule)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _stop_pool(pool) -> None:
    """Cancel the queued cases and end the workers now (a case already handed to a
    worker's queue cannot be cancelled: only ending the worker stops it)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # shutdown forgets them
    for proc in procs:
        if proc.is_alive():
            proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + 10
    for proc in procs:
        # join can return while the killed child is not yet reaped (its sentinel closes
        # just before it becomes a zombie): wait until it is, within the deadline
        while proc.is_alive() and time.monotonic() < deadline:
            proc.join(timeout=0.1)


#: Seconds between the worker's checks that its parent still lives (the fallback where
#: PR_SET_PDEATHSIG is not available).
PARENT_POLL_S = 1.0


#: The run's count of workers inside a case (a ``multiprocessing.Value`` set by
#: :func:`_worker_init`; None outside a worker).
_BUSY = None
_THREADS = None  # this worker's BLAS thread count as last set


def _rebalance_threads() -> int:
    """BLAS / MKL threads of this worker: cpu_count // (workers inside a case), at least 1.

    Called at the start of each stage of a case (through its progress hook): while every
    worker is busy each keeps its share; when the queue has run dry and other workers idle,
    the cases still running take their cores (the direct solvers, the dense inverse and the
    Schur complement of contact scale to both cores here).  Returns the thread count.
    """
    from threadpoolctl import threadpool_limits

    global _THREADS
    n_busy = max(1, int(_BUSY.value)) if _BUSY is not None else 1
    n = max(1, (os.cpu_count() or 1) // n_busy)
    if n != _THREADS:
        threadpool_limits(limits=n)  # global until the next change (no context: kept)
        logger.info("BLAS threads: %d (%d case(s) running)", n, n_busy)
        _THREADS = n
    return n


class _RebalancingProgress:
    """A worker's progress hook: rebalances the BLAS threads, then reports the stage."""

    def __init__(self, progress) -> None:
        self.progress = progress

    def __call__(self, case_name: str, stage: str) -> None:
        _rebalance_threads()
        self.progress(case_name, stage)


def _worker_init(parent_pid: int, busy=None) -> None:
    """Worker start: die with the parent, leave Ctrl-C to the parent; ``busy``: the run's
    shared count of workers inside a case (:func:`_rebalance_threads`).

    On Linux the kernel sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG);
    everywhere a daemon thread also polls the parent pid.  SIGINT is ignored: the parent
    gets it too and ends the workers itself (so a queued case never starts after Ctrl-C).
    """
    import signal
    import sys
    import threading

    global _BUSY
    _BUSY = busy
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            PR_SET_PDEATHSIG = 1
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the thread remains
            pass
    if os.getppid() != parent_pid:  # the parent died before the prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent_pid:
                os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _worker(index: int, cfg: RunConfig, folder: str, with_ring: bool, progress) -> dict:
    """One case in a worker process: logs to the run's run.log, reports through ``progress``."""
    case = cfg.cases[index]
    root = logging.getLogger()
    if not any(isinstance(h, logging.FileHandler) for h in root.handlers):
        handler = artifacts.log_handler(Path(folder) / artifacts.RUN_LOG, mode="a")
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        root.addHandler(handler)
        root.setLevel(logging.INFO)
    with _counted_busy():
        hook = progress if _BUSY is None else _RebalancingProgress(progress)
        return _case_row(case, cfg, Path(folder) / case.name, hook, with_ring)


@contextlib.contextmanager
def _counted_busy():
    """This worker counted in the run's busy workers while inside (no-op outside a run's pool)."""
    if _BUSY is None:
        yield
        return
    with _BUSY.get_lock():
        _BUSY.value += 1
    try:
        yield
    finally:
        with _BUSY.get_lock():
            _BUSY.value -= 1
