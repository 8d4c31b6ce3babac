"""Sweep throughput: serial vs local process pool vs Dask LocalCluster; cache-hit rerun; Dask overhead.

    python benchmarks/bench_sweep.py [--points 16] [--stage fe2d] [--levels 1] [--workers 2]
                                     [--backends serial,pool,dask]

A point is the small config's CTC case (m 0.5, Z_f 100) with its tool tip edge radius
swept over ``--points`` values, run at ``--stage`` (``fe2d``: the 2D segment as
``run --no-ring``, with ``--levels`` mesh levels).  Each backend gets an empty cache,
so every point is computed; then the serial sweep is rerun on its filled cache.

Printed: wall time of the task loop and of the whole command (outputs included),
speed-up against serial, the machine's load average before and after (the machine
may be shared: the numbers are only as quiet as it was), the cache-hit rerun as a
share of the first run, and Dask's overhead: cluster start, per-task overhead of
trivial tasks, and per point (worker-seconds not spent in tasks / points).
CPU seconds per point are measured inside each task's process (time.process_time over
the task, the worker's other threads included), so their ratio to serial says whether a
task costs more in a pool or Dask worker than serially, whatever the machine's load.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _config(folder: Path, n: int, stage: str, levels: int) -> Path:
    values = ", ".join(f"{0.02 + 0.06 * i / max(n - 1, 1):.4f}" for i in range(n))
    p = folder / "bench_sweep.toml"
    p.write_text(
        f'extends = "{(ROOT / "configs" / "small.toml").as_posix()}"\n[fe]\nlevels = {levels}\n'
        f'[sweep]\nstage = "{stage}"\ncases = ["ctc"]\n'
        f'[[sweep.parameters]]\npath = "cases.profile.tip_edge_radius_mm"\nvalues = [{values}]\n',
        encoding="utf-8",
    )
    return p


def _noop(x: int) -> int:
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--stage", default="fe2d")
    ap.add_argument("--levels", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--backends", default="serial,pool,dask", help="comma-separated subset")
    args = ap.parse_args()
    chosen = set(args.backends.split(","))
    if not chosen <= {"serial", "pool", "dask"}:
        ap.error(f"--backends {args.backends}: allowed serial, pool, dask")

    from pipeline.sweep.job import run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    cfg = _config(tmp, args.points, args.stage, args.levels)
    print(f"{args.points} points, stage {args.stage}, fe.levels {args.levels}; {os.cpu_count()} cores")
    print(f"load average before: {os.getloadavg()[0]:.1f}")
    rows = []
    first = {}
    for kind, label, sched, jobs in (
        ("serial", "serial", None, 1),
        ("pool", f"pool x{args.workers}", None, args.workers),
        ("dask", f"dask LocalCluster x{args.workers}", "local", args.workers),
    ):
        if kind not in chosen:
            continue
        t0 = time.perf_counter()
        res, _ = run_sweep(
            cfg,
            tmp / label.replace(" ", "_"),
            sched,
            jobs,
            tmp / f"cache-{jobs}-{sched}",
            emit=lambda s: None,
        )
        wall = time.perf_counter() - t0
        first[label] = (res, wall)
        assert res.computed == args.points and not res.failed, (label, res.failed)
        rows.append((label, res.wall_seconds, wall, res.task_seconds, res.task_cpu_seconds))
        print(
            f"{label:24s} tasks loop {res.wall_seconds:7.1f} s, command {wall:7.1f} s, "
            f"sum of task times {res.task_seconds:7.1f} s, task CPU {res.task_cpu_seconds:7.1f} s, "
            f"load {os.getloadavg()[0]:.1f}"
        )
    base, base_cpu = rows[0][1], rows[0][4]
    print(
        f"\n| backend | task loop [s] | whole command [s] | speed-up vs {rows[0][0]} (loop) | "
        f"per point [s] | CPU per point in the task [s] | CPU ratio vs {rows[0][0]} |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for label, loop, wall, _, cpu in rows:
        print(
            f"| {label} | {loop:.1f} | {wall:.1f} | {base / loop:.2f} | {loop / args.points:.2f} | "
            f"{cpu / args.points:.2f} | {cpu / base_cpu:.2f} |"
        )
    if "serial" not in chosen or "dask" not in chosen:
        print(f"load average after: {os.getloadavg()[0]:.1f}")
        shutil.rmtree(tmp, ignore_errors=True)
        return

    t0 = time.perf_counter()
    again, _ = run_sweep(cfg, tmp / "rerun", None, 1, tmp / "cache-1-None", emit=lambda s: None)
    wall = time.perf_counter() - t0
    assert again.computed == 0 and again.cached == args.points
    print(
        f"\ncache-hit rerun: {again.computed} computed, {again.cached} cached; task loop {again.wall_seconds:.2f} s "
        f"= {100 * again.wall_seconds / rows[0][1]:.2f} % of the first run's loop; whole command {wall:.1f} s "
        f"= {100 * wall / rows[0][2]:.1f} % of the first command (imports, plots and report included)"
    )

    from pipeline.sweep.execute import DaskBackend

    t0 = time.perf_counter()
    b = DaskBackend("local", args.workers)
    t_start = time.perf_counter() - t0
    list(b.map_unordered(_noop, list(range(20))))  # warm up
    n = 400
    t0 = time.perf_counter()
    list(b.map_unordered(_noop, list(range(n))))
    per_task = (time.perf_counter() - t0) / n * b.workers  # worker-seconds per trivial task
    b.close()
    res, _ = first[f"dask LocalCluster x{args.workers}"]
    idle = res.wall_seconds * args.workers - res.task_seconds
    point = res.task_seconds / args.points
    print(
        f"\nDask: LocalCluster start {t_start:.1f} s (once per sweep); trivial-task overhead "
        f"{1e3 * per_task:.1f} ms per task = {100 * per_task / point:.3f} % of a point ({point:.2f} s); "
        f"in the sweep, worker time outside tasks {idle / args.points:.2f} s per point "
        f"({100 * idle / res.task_seconds:.1f} % of task time; includes the last-point tail and imports)"
    )
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
