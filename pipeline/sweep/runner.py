"""Points -> tasks -> cache lookups -> backend -> one row per (point, case).

The cache is read before anything is submitted and written by this process as each
result arrives, so a sweep stopped at any moment (Ctrl-C, ``kill -9``) keeps every
finished task and a rerun submits only the missing ones.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable

from pipeline.sweep.adapter import Task, evaluate, task_document
from pipeline.sweep.cache import ResultCache, canonical_key
from pipeline.sweep.spec import Point

logger = logging.getLogger(__name__)


@dataclasses.dataclass
class SweepOutcome:
    """Rows in point order and what happened: tasks computed, found in the cache, failed."""

    rows: list[dict]
    computed: int
    cached: int
    failed: int
    invalid: int
    task_seconds: float
    wall_seconds: float
    task_cpu_seconds: float = 0.0  # CPU time of the computed tasks, measured in their processes


def build_tasks(points: list[Point], stage: str, keep: str) -> tuple[list[Task], dict[str, dict]]:
    """One task per (point, case) and the canonical document of every key."""
    tasks, docs = [], {}
    for p in points:
        for case in p.config.cases:
            one = p.config.model_copy(update={"cases": [case]})
            doc = task_document(one, case, stage)
            key = canonical_key(doc)
            docs[key] = doc
            tasks.append(Task(p.id, case.name, one, stage, key, keep))
    return tasks, docs


class Progress:
    """Done / total with the time left, estimated from the tasks computed so far."""

    def __init__(self, total: int, emit: Callable[[str], None]):
        self.total, self.emit = total, emit
        self.t0 = time.perf_counter()
        self.done = self.cached = self.bad = 0
        self.computed = 0

    def update(self, task: Task, status: str, cached: bool, todo: int) -> None:
        self.done += 1
        self.cached += cached
        self.computed += not cached
        self.bad += status != "ok"
        el = time.perf_counter() - self.t0
        left = todo - self.computed
        eta = f"~{el / self.computed * left:.0f} s left" if self.computed and left else "-"
        self.emit(
            f"[{el:7.1f} s] {self.done}/{self.total} ({self.cached} cached, {self.bad} not ok) "
            f"{task.point}/{task.case}: {status}{' (cached)' if cached else ''}; {eta}"
        )


def run_tasks(
    tasks: list[Task], docs: dict[str, dict], cache: ResultCache, backend, emit: Callable[[str], None]
) -> SweepOutcome:
    """Look every task up in the cache, compute the rest on ``backend``, return the rows."""
    t0 = time.perf_counter()
    results: list[dict | None] = [None] * len(tasks)
    todo = []
    for i, t in enumerate(tasks):
        entry = cache.get(t.key)
        if entry is not None:
            results[i] = {**entry, "cached": True, "seconds": 0.0}
        else:
            todo.append(i)
    prog = Progress(len(tasks), emit)
    for i in range(len(tasks)):
        if results[i] is not None:
            prog.update(tasks[i], results[i]["status"], True, len(todo))
    sub = [dataclasses.replace(tasks[i], blas_threads=backend.blas_threads) for i in todo]
    task_seconds = task_cpu_seconds = 0.0
    for j, res in backend.map_unordered(evaluate, sub):
        i = todo[j]
        t = tasks[i]
        if res["cacheable"]:
            entry = {k: res[k] for k in ("row", "extra", "status", "error")}
            entry.update({"document": docs[t.key], "keep": t.keep})
            cache.put(t.key, entry, res.pop("files"))
        for line in res.get("log", ()):
            logger.info("%s/%s | %s", t.point, t.case, line)
        results[i] = {**res, "cached": False}
        task_seconds += res["seconds"]
        task_cpu_seconds += res.get("cpu_seconds", 0.0)
        if res["status"] != "ok":
            logger.warning("%s/%s %s: %s", t.point, t.case, res["status"], res["error"])
        prog.update(t, res["status"], False, len(todo))
    rows = [_row(t, r) for t, r in zip(tasks, results, strict=True) if r is not None]
    return SweepOutcome(
        rows=rows,
        computed=len(todo),
        cached=len(tasks) - len(todo),
        failed=sum(r["status"] == "failed" for r in rows),
        invalid=sum(r["status"] == "invalid" for r in rows),
        task_seconds=task_seconds,
        wall_seconds=time.perf_counter() - t0,
        task_cpu_seconds=task_cpu_seconds,
    )


def _row(task: Task, res: dict) -> dict:
    row = {"point": task.point, "case": task.case, "status": res["status"], "error": res["error"]}
    row["cached"] = res["cached"]
    row["cache_key"] = task.key
    row.update({k: v for k, v in res["row"].items() if k not in ("case",)})
    row.update({k: v for k, v in (res.get("extra") or {}).items() if k not in row})
    return row


def with_values(rows: list[dict], points: list[Point]) -> list[dict]:
    """Rows with the swept values as leading columns (named by path)."""
    by_id = {p.id: p.values for p in points}
    return [{"point": r["point"], "case": r["case"], **by_id[r["point"]], **r} for r in rows]
