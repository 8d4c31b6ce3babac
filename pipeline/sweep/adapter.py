"""The one place where a sweep task calls the case runner.

``evaluate`` runs in a worker (this process, a pool process or a Dask worker): it
computes one case of one point in a temporary folder and returns the summary row,
its status and the case's files as bytes, so that only the client writes the cache
and the results folder (workers need no shared file system).

Stages: ``profile`` and ``kinematics`` call the geometry stage (and the engagement
stage) directly, the same stage functions :func:`pipeline.stages.case.run_case` calls;
``fe2d`` / ``full`` run the case as ``run`` does (:func:`pipeline.stages.run.process_case`:
:func:`~pipeline.stages.case.run_case`, then :func:`pipeline.stages.outputs.write_case` into
the task folder, then the row and metrics of :mod:`pipeline.stages.summary`), without /
with the whole ring.  :func:`_run_case` is the only call to the case runner.
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.config import CaseConfig, RunConfig
from pipeline.errors import GeometryError, PipelineError

logger = logging.getLogger(__name__)

#: Files kept with ``keep = "metrics"`` (suffixes); ``"all"`` keeps every file.
_SMALL = (".json", ".csv")


@dataclass(frozen=True)
class Task:
    """One case of one point: everything a worker needs (picklable)."""

    point: str
    case: str
    config: RunConfig  # holding this one case
    stage: str
    key: str
    keep: str = "metrics"
    blas_threads: int | None = None


def task_document(cfg: RunConfig, case: CaseConfig, stage: str) -> dict:
    """Everything that changes the numbers of ``case`` in ``cfg`` at ``stage`` (cache key input)."""
    from pipeline.sweep.cache import code_fingerprint

    return {
        "case": case.model_dump(mode="json", exclude={"name"}),
        "generation": cfg.generation.model_dump(mode="json"),
        "fe": cfg.fe.model_dump(mode="json"),
        "fe3d": cfg.fe3d.model_dump(mode="json"),
        # the fatigue verdict (material, criterion, factors) and the contact stage are in
        # the row too: a cached entry must not outlive a change of either
        "fatigue": cfg.fatigue.model_dump(mode="json"),
        "contact": cfg.contact.model_dump(mode="json"),
        "stage": stage,
        "code": code_fingerprint(),
        # which files an entry holds ([output]); left out at its default so that entries
        # stored before the table existed keep their keys
        **({"output": cfg.output.model_dump(mode="json")} if cfg.output != type(cfg.output)() else {}),
    }


def plain(value):
    """JSON-exact Python values: numpy scalars to int/float/bool, tuples to lists."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def evaluate(task: Task) -> dict:
    """Compute one task; never raises.

    Returns ``{"row", "extra", "status", "error", "cacheable", "seconds", "cpu_seconds",
    "files", "pid", "log"}`` (``cpu_seconds``: the process's CPU time over the task, every
    thread of a worker included) (``row``: the case's summary row as ``run`` writes it; ``extra``: more
    columns for the sweep table); status
    ``ok``, ``invalid`` (a GeometryError: the design cannot be built; cached, it is
    deterministic) or ``failed`` (any other error, not cached: it may be transient).
    """
    from threadpoolctl import threadpool_limits

    from pipeline.sweep.heap import task_heap

    t0, c0 = time.perf_counter(), time.process_time()
    case = task.config.cases[0]
    log = _Capture()
    with (
        log,
        tempfile.TemporaryDirectory(prefix="hfea-sweep-") as tmp,
        threadpool_limits(task.blas_threads),
        task_heap(),  # a Dask worker's fixed glibc thresholds cost 1.5x CPU: heap.py
    ):
        folder = Path(tmp) / case.name
        folder.mkdir()
        status, error, cacheable, row, extra = "ok", None, True, {}, {}
        try:
            # the caller's warning filters (pytest's "error") must not decide a task's
            # outcome: it runs as in a pool or Dask worker, its warnings go to the log
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("default")
                row, extra = plain(_compute(task, case, folder))
            for w in caught:
                log.lines.append(f"WARNING {w.category.__name__}: {w.message} ({w.filename}:{w.lineno})")
        except GeometryError as exc:
            status, error = "invalid", str(exc)
        except PipelineError as exc:
            status, error, cacheable = "failed", str(exc), False
        except Exception as exc:  # a bug in one point must not stop the sweep
            logger.error("task %s/%s crashed:\n%s", task.point, task.case, traceback.format_exc())
            status, error, cacheable = "failed", f"{type(exc).__name__}: {exc}", False
        files = _collect(folder, task.keep) if status == "ok" else {}
    return {
        "row": row,
        "extra": extra,
        "status": status,
        "error": error,
        "cacheable": cacheable,
        "seconds": time.perf_counter() - t0,
        "cpu_seconds": time.process_time() - c0,
        "files": files,
        "pid": os.getpid(),
        "log": log.lines,
    }


class _Capture(logging.Handler):
    """The task's log records as text lines (the client writes them into run.log).

    While a task runs the root logger's handlers are set aside, so a task run in
    the client's own process is not logged twice.
    """

    def __init__(self):
        super().__init__(logging.INFO)
        self.lines: list[str] = []
        self.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        self.lines.append(self.format(record))

    def __enter__(self):
        root = logging.getLogger()
        self._saved = (root.handlers[:], root.level)
        root.handlers[:] = [self]
        root.setLevel(logging.INFO)
        return self

    def __exit__(self, *exc):
        root = logging.getLogger()
        root.handlers[:], level = self._saved
        root.setLevel(level)
        return False


def _collect(folder: Path, keep: str) -> dict[str, bytes]:
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file() and (keep == "all" or f.suffix in _SMALL):
            out[f.relative_to(folder).as_posix()] = f.read_bytes()
    return out


def _compute(task: Task, case: CaseConfig, folder: Path) -> tuple[dict, dict]:
    """The case's summary row and extra columns (the geometry numbers of an FE stage,
    e.g. the undercut a constraint needs, which the run's summary row leaves out)."""
    if task.stage in ("profile", "kinematics"):
        return geometry_row(case, task.config, folder, kinematics=task.stage == "kinematics"), {}
    row = _run_case(case, task.config, folder, with_ring=task.stage == "full")
    extra = {}
    profile = folder / "profile.json"
    if profile.is_file():
        import json

        numbers = _flatten(json.loads(profile.read_text(encoding="utf-8")))
        extra = {k: v for k, v in numbers.items() if k not in row}
    return row, extra


def _run_case(case: CaseConfig, cfg: RunConfig, folder: Path, *, with_ring: bool) -> dict:
    """The case as ``run`` computes it: its files written into ``folder``, its summary row
    returned (without ``status``)."""
    from pipeline.stages.run import process_case

    def progress(name: str, stage: str) -> None:
        logger.info("%s: %s", name, stage)

    return process_case(case, cfg, folder, progress, with_ring=with_ring)


def geometry_row(case: CaseConfig, cfg: RunConfig, folder: Path, *, kinematics: bool) -> dict:
    """Geometry numbers (and with ``kinematics`` the no-load engagement) as one row.

    Columns: every scalar of the geometry stage's numbers (nested tables flattened
    with ``_``, e.g. ``undercut_lost_flank_fraction``) and, with ``kinematics``,
    ``engagement_*`` exactly as :func:`pipeline.stages.summary.summary_row` names them.
    Writes ``metrics.json`` into ``folder`` (through :mod:`pipeline.artifacts`).
    """
    from pipeline import artifacts
    from pipeline.stages.geometry import build_geometry

    g = build_geometry(case, cfg.generation)
    row: dict = {"case": case.name, "family": case.profile.family, "analyses": "geometry"}
    row.update(_flatten(g.numbers))
    metrics: dict = {"case": case.name, "geometry": g.numbers}
    if kinematics:
        from pipeline.stages.case import run_engagement

        summary = run_engagement(case, cfg, g).result.summary()
        metrics["engagement"] = summary
        row["analyses"] = "geometry+kinematics"
        row.update({f"engagement_{k}": v for k, v in summary.items() if isinstance(v, int | float | bool)})
    artifacts.write_metrics(folder, plain(metrics))
    return row


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, f"{name}_"))
        elif isinstance(v, int | float | bool | str | np.generic) or v is None:
            out[name] = v
    return out
