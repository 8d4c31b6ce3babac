"""A whole sweep: config -> validated points -> tasks on a backend -> results folder.

The results folder (new, never overwritten) holds ``config.toml`` (as given),
``points.json`` (every point's swept values and resolved config), ``table.csv`` /
``table.parquet``, ``response_<parameter>.png``, ``scatter_matrix.png`` (more than
two parameters), ``sweep.html``, ``run.log`` and ``manifest.json`` (status written
last: ``completed``, ``completed_with_failures`` or ``interrupted``).  The case files
live in the cache; ``cache_key`` in the table names each one's folder.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

from pipeline import artifacts
from pipeline.artifacts import create_run_folder, write_json_atomic
from pipeline.sweep.cache import ResultCache, cache_root
from pipeline.sweep.spec import build_points, parse_spec, read_sweep_config

logger = logging.getLogger(__name__)


def prepare(config: Path):
    """Read and validate the config and its ``[sweep]`` table; every point validated."""
    raw, raw_sweep = read_sweep_config(config)
    spec = parse_spec(raw_sweep, config)
    points = build_points(raw, spec, config)
    return raw, spec, points


def run_sweep(
    config: Path,
    out: Path | None = None,
    scheduler: str | None = None,
    jobs: int | None = None,
    cache_dir: Path | None = None,
    emit: Callable[[str], None] = print,
):
    """Run the sweep of ``config``; returns ``(outcome, out_folder)``.

    Raises ConfigError (bad config or point, before anything is written) or
    OutputError (the folder exists).
    """
    from pipeline.sweep.execute import make_backend
    from pipeline.sweep.runner import build_tasks, run_tasks, with_values

    _, spec, points = prepare(config)
    name = points[0].config.name
    start = datetime.now(UTC)
    out = out or Path("results") / f"{start.strftime('%Y%m%dT%H%M%SZ')}-sweep-{name}"
    create_run_folder(out)
    cache = ResultCache(cache_root(cache_dir))
    cache.root.mkdir(parents=True, exist_ok=True)
    cache.clean_tmp()
    artifacts.copy_file(config, out / artifacts.CONFIG_COPY)
    points_doc = [
        {"id": p.id, "values": p.values, "config": p.config.model_dump(mode="json")} for p in points
    ]
    write_json_atomic(out / "points.json", {"points": points_doc})
    handler = artifacts.log_handler(out / artifacts.RUN_LOG)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(min(root.level, logging.INFO))
    log = logging.getLogger("pipeline.sweep")

    def emit_log(line: str) -> None:
        emit(line)
        log.info(line)

    tasks, docs = build_tasks(points, spec.stage, spec.keep)
    manifest = {
        "config": str(config),
        "name": name,
        "description": points[0].config.description,
        "start_utc": start.isoformat(),
        "status": "running",
        "points": len(points),
        "tasks": len(tasks),
        "stage": spec.stage,
        "cache": str(cache.root.resolve()),
    }
    write_json_atomic(out / "manifest.json", manifest)
    backend = None
    t0 = time.perf_counter()
    try:
        from pipeline.sweep.execute import SCHEDULER_ENV

        local = not (scheduler or os.environ.get(SCHEDULER_ENV))
        if jobs is None and local and any(p.config.fe3d.enabled for p in points):
            jobs = 1  # as run: the 3D memory check assumes it has the machine to itself
        missing = sum(not (cache.path(t.key) / "entry.json").is_file() for t in tasks)
        if missing:
            backend = make_backend(scheduler, jobs, missing)
        else:  # all cached: no pool or cluster to start
            from pipeline.sweep.execute import SerialBackend

            backend = SerialBackend()
        manifest.update(
            {"backend": backend.name, "workers": backend.workers, "blas_threads": backend.blas_threads}
        )
        emit_log(
            f"sweep {name}: {len(points)} points x {len(points[0].config.cases)} cases = {len(tasks)} tasks, "
            f"stage {spec.stage}, backend {backend.name} ({backend.workers} workers), cache {cache.root}"
        )
        outcome = run_tasks(tasks, docs, cache, backend, emit_log)
        rows = with_values(outcome.rows, points)
        manifest.update(
            {
                "computed": outcome.computed,
                "cached": outcome.cached,
                "invalid": outcome.invalid,
                "failed": outcome.failed,
                "task_seconds": outcome.task_seconds,
                "task_cpu_seconds": outcome.task_cpu_seconds,
                "wall_seconds": outcome.wall_seconds,
                "cache_stores": cache.stores,
            }
        )
        write_outputs(out, spec, rows, manifest)
        manifest["status"] = "completed" if not outcome.failed else "completed_with_failures"
        outcome.rows = rows
        return outcome, out
    except BaseException as exc:
        manifest["status"] = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
        manifest["error"] = f"{type(exc).__name__}: {exc}"
        raise
    finally:
        if backend is not None:
            backend.close()
        manifest["end_utc"] = datetime.now(UTC).isoformat()
        manifest["wall_time_s"] = time.perf_counter() - t0
        write_json_atomic(out / "manifest.json", manifest)
        root.removeHandler(handler)
        handler.close()


def write_outputs(out: Path, spec, rows: list[dict], meta: dict) -> None:
    """Table, plots and the report page."""
    from pipeline.sweep.outputs import (
        plot_parallel_coordinates,
        plot_responses,
        plot_scatter_matrix,
        write_table,
    )
    from pipeline.sweep.report import build_sweep_report

    write_table(rows, out)
    params = [p.path for p in spec.parameters]
    figures = [
        (
            p,
            f"Responses against {name}"
            + (" (the other parameters vary too)" if len(params) > 1 else "")
            + ".",
        )
        for p, name in zip(plot_responses(rows, params, out), params, strict=False)
    ]
    sm = plot_scatter_matrix(rows, params, out)
    if sm is not None:
        figures.append((sm, "Scatter matrix of the swept parameters, coloured by the first response."))
    pc = plot_parallel_coordinates(rows, params, out)
    if pc is not None:
        figures.append(
            (
                pc,
                "Parallel coordinates: one line per design through the swept parameters and the "
                "responses, each axis from its own minimum (bottom) to maximum (top), coloured by "
                "the first response.",
            )
        )
    try:
        build_sweep_report(out, spec, rows, figures, meta)
    except Exception as exc:  # the table stands
        logger.exception("sweep report failed")
        meta["report_error"] = f"{type(exc).__name__}: {exc}"
