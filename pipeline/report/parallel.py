"""The report's figures rendered on every core before the page is assembled.

Rendering a matplotlib figure to PNG is single-threaded Python (0.1-0.5 s a figure, about
30 of them in the default comparison's report), so the report build used one core of
two.  :func:`prerender` runs a list of named rendering tasks in forked worker processes
(each inherits the parent's memory, the run read back included, so only a task's index
goes to it and its PNG string comes back) and keeps the results; a function marked
:func:`prerendered` returns its kept result when it is called during the build instead of
drawing again.  Outside a :func:`prerender` block (tests, other callers) the marked
functions draw as usual.

Forking is used only where it is safe: a platform with ``fork`` and a process with no
other thread (a fork copies locks that another thread may hold); otherwise, or with
``jobs = 1`` (``HARMONIC_FEA_REPORT_JOBS=1``), the tasks run in this process, one after
the other, with the same results (tests/unit/test_report_parallel.py compares the two).
"""

from __future__ import annotations

import functools
import logging
import multiprocessing
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

logger = logging.getLogger(__name__)

#: the kept results of the running :func:`prerender` block, by task name
_KEPT: dict[str, object] = {}
#: the tasks of the running :func:`prerender` block (read by the forked workers)
_TASKS: list[tuple[str, Callable[[], object]]] = []

JOBS_ENV = "HARMONIC_FEA_REPORT_JOBS"


def take(name: str, draw: Callable[[], object]) -> object:
    """The result kept under ``name`` (once), or ``draw()``."""
    if name in _KEPT:
        return _KEPT.pop(name)
    return draw()


def prerendered(name: str) -> Callable:
    """Mark a rendering function: during :func:`prerender` a call returns the result kept
    under ``name`` (once; a second call draws again), otherwise it draws."""

    def mark(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            return take(name, lambda: fn(*args, **kwargs))

        wrapper.task_name = name
        wrapper.draw = fn
        return wrapper

    return mark


def _run_task(i: int) -> object:
    return _TASKS[i][1]()


def default_jobs() -> int:
    """Workers for the build: ``HARMONIC_FEA_REPORT_JOBS`` if set, else one per core."""
    env = os.environ.get(JOBS_ENV, "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            logger.warning("%s=%r is not a whole number; using one job per core", JOBS_ENV, env)
    return os.cpu_count() or 1


def can_fork() -> bool:
    """Whether forking workers is safe here (see the module docstring)."""
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


def run_tasks(
    tasks: list[tuple[str, Callable[[], object]]], jobs: int | None = None
) -> tuple[dict[str, object], int]:
    """(every task's result by name, the processes that ran them): in forked workers when
    there are several tasks and jobs and :func:`can_fork`, else here in order.  An
    exception in a task is raised here."""
    global _TASKS
    n = min(len(tasks), default_jobs() if jobs is None else max(1, jobs))
    if n <= 1 or not can_fork():
        return {name: fn() for name, fn in tasks}, 1
    from concurrent.futures import ProcessPoolExecutor

    _TASKS = list(tasks)
    try:
        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork")) as pool:
            results = list(pool.map(_run_task, range(len(tasks))))
    finally:
        _TASKS = []
    return {name: r for (name, _), r in zip(tasks, results, strict=True)}, n


@contextmanager
def prerender(tasks: list[tuple[str, Callable[[], object]]], jobs: int | None = None) -> Iterator[int]:
    """Render ``tasks`` (see :func:`run_tasks`) and keep the results for the
    :func:`prerendered` functions called inside the block (dropped at its end); yields
    the number of processes that rendered them."""
    names = [name for name, _ in tasks]
    if len(set(names)) != len(names):
        raise ValueError(f"prerender: task names repeat: {names}")
    _KEPT.clear()
    results, workers = run_tasks(tasks, jobs)
    _KEPT.update(results)
    try:
        yield workers
    finally:
        _KEPT.clear()
