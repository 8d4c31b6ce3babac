"""The report's parallel rendering: kept results, forked workers, the serial fallback."""

from __future__ import annotations

import os
import threading

import pytest

from pipeline.report import parallel


@parallel.prerendered("square")
def _square(x):
    return ("drawn", x * x, os.getpid())


def test_a_marked_function_draws_outside_a_prerender_block():
    assert _square(3)[:2] == ("drawn", 9)


@pytest.mark.parametrize("jobs", [1, 2])
def test_kept_results_are_returned_once_then_drawn_again(jobs):
    tasks = [("square", lambda: ("kept", 16, os.getpid())), ("other", lambda: 5)]
    with parallel.prerender(tasks, jobs) as workers:
        first = _square(4)
        assert first[:2] == ("kept", 16)
        # forked workers did the drawing (when this process may fork), else this one
        forked = jobs > 1 and parallel.can_fork()
        assert (first[2] != os.getpid()) == forked and workers == (2 if forked else 1)
        assert _square(4)[:2] == ("drawn", 16)  # taken once
        assert parallel.take("other", lambda: None) == 5
    assert _square(2)[:2] == ("drawn", 4)  # nothing kept after the block


def test_results_keep_the_task_order_and_equal_the_serial_ones():
    tasks = [(f"t{i}", (lambda i=i: i * i)) for i in range(7)]
    assert (
        parallel.run_tasks(tasks, 2)[0]
        == parallel.run_tasks(tasks, 1)[0]
        == {f"t{i}": i * i for i in range(7)}
    )


def test_an_error_in_a_task_reaches_the_caller():
    def bad():
        raise RuntimeError("no figure")

    with pytest.raises(RuntimeError, match="no figure"):
        parallel.run_tasks([("ok", lambda: 1), ("bad", bad)], 2)


def test_repeated_task_names_are_refused():
    with pytest.raises(ValueError, match="repeat"):
        with parallel.prerender([("a", lambda: 1), ("a", lambda: 2)], 1):
            pass


def test_no_fork_while_another_thread_runs():
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert not parallel.can_fork()
        pids, workers = parallel.run_tasks([("a", os.getpid), ("b", os.getpid)], 2)
        assert set(pids.values()) == {os.getpid()} and workers == 1  # ran here, one after the other
    finally:
        stop.set()
        t.join()


def test_jobs_from_the_environment(monkeypatch):
    monkeypatch.setenv(parallel.JOBS_ENV, "1")
    assert parallel.default_jobs() == 1
    monkeypatch.setenv(parallel.JOBS_ENV, "many")
    assert parallel.default_jobs() == (os.cpu_count() or 1)
