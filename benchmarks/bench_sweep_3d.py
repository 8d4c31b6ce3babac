"""3D sweep points: measured cost per point (wall, CPU, peak RSS, cache entry) and a paper
estimate of a large 3D sweep on a cluster.

    python benchmarks/bench_sweep_3d.py [--points 1] [--teeth 1] [--size-factor 4 ...]
        [--face-width 3 10 ...] [--keep metrics] [--dask] [--sweep-points 1000] [--nodes 50]
        [--extrapolate-dofs 7.43e5 2.0e6]

Measured on this machine (2026-12-22, shared: load 4-6; see the report for the table):
``--face-width 3 6 --size-factor 4 --dask --extrapolate-dofs 7.43e5 2.0e6`` (the 743k-DOF\npoint is b = 10 mm, measured on its own: a check of the extrapolation).

A point is ``configs/small.toml``'s CTC case (m 0.5, Z_f 100) in 3D only
(``fe3d.run_2d = false``: the 3D segment, no 2D segment, no ring) with its tool tip edge
radius swept, computed through the sweep's own task (``pipeline.sweep.adapter.evaluate``,
the function a pool or Dask worker runs).  Each point runs in a fresh child process, so
its peak RSS (``ru_maxrss``) is its own; the child reports its wall time, its CPU time
(user + sys, imports included) and the task's own wall and CPU time, the DOFs, and the
size of the cache entry it stored (sizes: every face width with every size factor).
``--dask`` runs the smallest size's last point again on a one-worker LocalCluster of the sweep's backend: the task's CPU time there against the serial one,
and the client-side time not spent in the task (Dask's overhead for a 3D point).

The estimate: workers per node = min(cores, floor(usable memory / peak RSS)), rounds =
ceil(points / (nodes x workers)), sweep wall = rounds x per-point time + Dask's
overhead; per-point time is the measured task CPU time (the quiet-machine wall time of
a one-thread task; on a loaded machine the wall time is not), and, with
``--extrapolate-dofs``, a point of that size scaled from the measured points by the
power law t ~ DOFs^p (p fitted to the measured sizes when there are two or more, else
``--time-exponent``) and memory linear in DOFs (through the smallest and largest size).  Every assumption is printed beside the
numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: node shapes of the estimate: this machine's shape and a large compute node
NODES = (("2 cores / 24 GB (this machine's shape)", 2, 24.0), ("32 cores / 128 GB", 32, 128.0))
#: memory kept back per node for the OS, the Dask nanny/worker processes and page cache
RESERVE_GB = 2.0


def _config(folder: Path, values: list[float], args) -> Path:
    vals = ", ".join(f"{v:.4f}" for v in values)
    p = folder / "bench_sweep_3d.toml"
    p.write_text(
        f'extends = "{(ROOT / "configs" / "small.toml").as_posix()}"\n'
        f"[fe]\nlevels = 1\nface_width_mm = {args.face_width}\n"
        f"[fe3d]\nenabled = true\nrun_2d = false\nteeth = {args.teeth}\n"
        f'size_factor = {args.size_factor}\npictures = false\nsolver = "{args.solver}"\n'
        f'[sweep]\nstage = "fe2d"\ncases = ["ctc"]\nkeep = "{args.keep}"\n'
        f'[[sweep.parameters]]\npath = "cases.profile.tip_edge_radius_mm"\nvalues = [{vals}]\n',
        encoding="utf-8",
    )
    return p


def _tasks(cfg: Path, blas_threads: int):
    import dataclasses

    from pipeline.sweep.job import prepare
    from pipeline.sweep.runner import build_tasks

    _, spec, points = prepare(cfg)
    tasks, docs = build_tasks(points, spec.stage, spec.keep)
    return [dataclasses.replace(t, blas_threads=blas_threads) for t in tasks], docs


def child(cfg: Path, index: int, cache_dir: Path) -> None:
    """One point in this (fresh) process; prints one JSON line."""
    t0 = time.perf_counter()
    from pipeline.sweep.adapter import evaluate
    from pipeline.sweep.cache import ResultCache

    tasks, docs = _tasks(cfg, 1)  # one BLAS thread: one task per core, as on a worker
    t = tasks[index]
    res = evaluate(t)
    cache = ResultCache(cache_dir)
    cache.root.mkdir(parents=True, exist_ok=True)
    files = res.pop("files")
    entry = {k: res[k] for k in ("row", "extra", "status", "error")}
    entry.update({"document": docs[t.key], "keep": t.keep})
    if res["cacheable"]:
        cache.put(t.key, entry, files)
    entry_bytes = sum(f.stat().st_size for f in cache.path(t.key).rglob("*") if f.is_file())
    ru = resource.getrusage(resource.RUSAGE_SELF)
    print(
        json.dumps(
            {
                "point": t.point,
                "status": res["status"],
                "error": res["error"],
                "dofs": res["row"].get("fe3d_dofs"),
                "solver": res["row"].get("fe3d_solver"),
                "iterations": res["row"].get("fe3d_iterations"),
                "root_mpa": res["row"].get("fe3d_combined_mid_plane_max_tension_mpa"),
                "task_wall_s": res["seconds"],
                "task_cpu_s": res["cpu_seconds"],
                "process_wall_s": time.perf_counter() - t0,
                "process_cpu_s": ru.ru_utime + ru.ru_stime,
                "peak_rss_gb": ru.ru_maxrss / 1024**2,
                "result_bytes": sum(len(b) for b in files.values()),
                "cache_entry_bytes": entry_bytes,
                "load": os.getloadavg()[0],
            }
        )
    )


def dask_point(cfg: Path, index: int) -> dict:
    """The point twice on a one-worker LocalCluster of the sweep's backend (the second
    run warm: the worker's imports are paid by the first)."""
    from pipeline.sweep.adapter import evaluate
    from pipeline.sweep.execute import DaskBackend

    t0 = time.perf_counter()
    b = DaskBackend("local", 1)
    start = time.perf_counter() - t0
    try:
        tasks, _ = _tasks(cfg, b.blas_threads)
        out = []
        for _ in range(2):
            t1 = time.perf_counter()
            ((_, res),) = list(b.map_unordered(evaluate, [tasks[index]]))
            out.append((time.perf_counter() - t1, res))
    finally:
        b.close()
    return {
        "status": [r["status"] for _, r in out],
        "cluster_start_s": start,
        "loop_s": [loop for loop, _ in out],
        "task_wall_s": [r["seconds"] for _, r in out],
        "task_cpu_s": [r["cpu_seconds"] for _, r in out],
    }


def _fit(xs: list[float], ys: list[float], default: float) -> float:
    if len(set(xs)) < 2:
        return default
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly, strict=True)) / sum((a - mx) ** 2 for a in lx)


def estimate(
    label: str, t_point_s: float, rss_gb: float, n_points: int, n_nodes: int, overhead_s: float
) -> None:
    print(f"\n{label}: {t_point_s:.0f} s CPU per point, {rss_gb:.2f} GB peak RSS per point")
    print(
        "| node | workers per node (cores / memory) | concurrent points | rounds | sweep wall | core-hours |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for name, cores, mem in NODES:
        by_mem = int((mem - RESERVE_GB) // rss_gb)
        w = max(0, min(cores, by_mem))
        if w == 0:
            print(f"| {name} | 0 (one point needs {rss_gb:.1f} GB) | - | - | - | - |")
            continue
        conc = n_nodes * w
        rounds = math.ceil(n_points / conc)
        wall = rounds * (t_point_s + overhead_s)
        print(
            f"| {name} | {w} ({cores} / {by_mem}) | {conc} | {rounds} | {wall / 3600:.2f} h "
            f"({wall:.0f} s) | {n_points * t_point_s / 3600:.1f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1, help="points (tip radii) per size")
    ap.add_argument("--teeth", type=int, default=1)
    ap.add_argument("--size-factor", type=float, nargs="+", default=[4.0])
    ap.add_argument("--face-width", type=float, nargs="+", default=[3.0], help="mm; sizes = all pairs")
    ap.add_argument("--keep", choices=("metrics", "all"), default="metrics")
    ap.add_argument(
        "--solver",
        choices=("auto", "amg", "direct"),
        default="auto",
        help="fe3d.solver (auto: direct up to 250k DOFs; a size fit wants one solver: amg)",
    )
    ap.add_argument("--dask", action="store_true", help="the smallest size again on a 1-worker LocalCluster")
    ap.add_argument("--sweep-points", type=int, default=1000)
    ap.add_argument("--nodes", type=int, default=50)
    ap.add_argument("--extrapolate-dofs", type=float, nargs="+", default=[])
    ap.add_argument("--time-exponent", type=float, default=1.0, help="t ~ DOFs^p if not fitted")
    ap.add_argument("--child", nargs=3, metavar=("CONFIG", "INDEX", "CACHE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(Path(args.child[0]), int(args.child[1]), Path(args.child[2]))
        return

    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-3d-"))
    values = [0.02 + 0.06 * i / max(args.points - 1, 1) for i in range(args.points)]
    print(
        f"3D-only points: small.toml CTC, m 0.5, Z_f 100, fe3d.teeth {args.teeth}, face width "
        f"{args.face_width} mm, size_factor {args.size_factor}, solver {args.solver}, keep {args.keep}; "
        f"{os.cpu_count()} cores; "
        f"load before {os.getloadavg()[0]:.1f}"
    )
    runs = []
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cfgs = {}
    for fw in args.face_width:
        for sf in args.size_factor:
            a = argparse.Namespace(**{**vars(args), "size_factor": sf, "face_width": fw})
            folder = tmp / f"b{fw:g}-sf{sf:g}"
            folder.mkdir()
            cfg = cfgs[fw, sf] = _config(folder, values, a)
            for i in range(args.points):
                out = subprocess.run(
                    [sys.executable, __file__, "--child", str(cfg), str(i), str(folder / "cache")],
                    env=env,
                    capture_output=True,
                    text=True,
                    check=False,
                )
                if out.returncode != 0:
                    print(out.stderr[-3000:])
                    raise SystemExit(f"child failed (face width {fw}, size_factor {sf}, point {i})")
                r = json.loads(out.stdout.strip().splitlines()[-1])
                r["size"] = (fw, sf)
                runs.append(r)
                print(
                    f"b {fw:g} mm, size_factor {sf:g} {r['point']}: {r['status']}, {r['dofs']} DOFs "
                    f"({r['solver']}, {r['iterations']} its), root {r['root_mpa']} MPa; task "
                    f"{r['task_wall_s']:.1f} s wall / {r['task_cpu_s']:.1f} s CPU; process "
                    f"{r['process_wall_s']:.1f} s wall / {r['process_cpu_s']:.1f} s CPU; peak RSS "
                    f"{r['peak_rss_gb']:.2f} GB; result {r['result_bytes'] / 1e6:.2f} MB, cache entry "
                    f"{r['cache_entry_bytes'] / 1e6:.2f} MB; load {r['load']:.1f}",
                    flush=True,
                )
                if r["status"] != "ok":
                    raise SystemExit(f"point failed: {r['error']}")

    print(
        "\n| face width [mm] | size_factor | point | DOFs | task wall [s] | task CPU [s] | "
        "process CPU [s] | peak RSS [GB] | cache entry [MB] | load |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        fw, sf = r["size"]
        print(
            f"| {fw:g} | {sf:g} | {r['point']} | {r['dofs']} | {r['task_wall_s']:.1f} | "
            f"{r['task_cpu_s']:.1f} | {r['process_cpu_s']:.1f} | {r['peak_rss_gb']:.2f} | "
            f"{r['cache_entry_bytes'] / 1e6:.2f} | {r['load']:.1f} |"
        )

    # per size: the mean over its points (the tip radius barely moves the mesh); by DOFs
    keys = ("dofs", "task_cpu_s", "peak_rss_gb", "cache_entry_bytes")
    by = {}
    for r in runs:
        by.setdefault(r["size"], []).append(r)
    sizes = sorted(by, key=lambda k: by[k][0]["dofs"])
    by = {k: {q: sum(r[q] for r in by[k]) / len(by[k]) for q in keys} for k in sizes}
    smallest, largest = by[sizes[0]], by[sizes[-1]]

    overhead = 0.01  # s per task: bench_sweep.py's trivial-task figure (7-16 ms), replaced by --dask
    if args.dask:
        d = dask_point(cfgs[sizes[0]], args.points - 1)
        ser = [r for r in runs if r["size"] == sizes[0]][-1]
        overhead = max(d["loop_s"][1] - d["task_wall_s"][1], 0.0)  # warm: per point
        print(
            f"\nDask (1-worker LocalCluster, the sweep's backend), size {sizes[0]}: start "
            f"{d['cluster_start_s']:.1f} s; the point twice: task {d['task_wall_s'][0]:.1f} / "
            f"{d['task_wall_s'][1]:.1f} s wall, {d['task_cpu_s'][0]:.1f} / {d['task_cpu_s'][1]:.1f} s CPU "
            f"(serial child, cold: {ser['task_cpu_s']:.1f} s CPU; ratio cold {d['task_cpu_s'][0] / ser['task_cpu_s']:.2f}, "
            f"warm {d['task_cpu_s'][1] / ser['task_cpu_s']:.2f}); client loop {d['loop_s'][0]:.1f} / "
            f"{d['loop_s'][1]:.1f} s: {d['loop_s'][0] - d['task_wall_s'][0]:.2f} / {overhead:.2f} s outside the "
            f"task (first: the worker unpickles the task, importing the package; then "
            f"{100 * overhead / d['task_wall_s'][1]:.2f} % of the task)"
        )

    print(
        f"\nAssumptions: one task per core, one BLAS thread (the sweep's Dask workers); per-point time = "
        f"task CPU time measured here (the wall time of a one-thread task on an idle core; memory-"
        f"bandwidth contention of many tasks on one node NOT measured: 2 tasks on this 2-core node "
        f"scaled 1.85-1.96x in bench_sweep.py's pool); {RESERVE_GB:g} GB per node kept for the OS "
        f"and Dask; Dask overhead {overhead:.2f} s per point; the cluster start and imports (once per "
        f"worker, ~2 s) left out; a cache hit costs ~0 (bench_sweep.py: 0.01 % of a computed point); "
        f"{args.sweep_points} points on {args.nodes} nodes; keep = {args.keep}: "
        f"{largest['cache_entry_bytes'] * args.sweep_points / 1e9:.2f} GB of cache for the sweep at the "
        f"largest measured size."
    )
    for k in sizes:
        b = by[k]
        estimate(
            f"Measured point, face width {k[0]:g} mm, size_factor {k[1]:g} ({b['dofs']:.0f} DOFs)",
            b["task_cpu_s"],
            b["peak_rss_gb"],
            args.sweep_points,
            args.nodes,
            overhead,
        )
    for target in args.extrapolate_dofs:
        xs = [by[k]["dofs"] for k in sizes]
        p_t = _fit(xs, [by[k]["task_cpu_s"] for k in sizes], args.time_exponent)
        ratio = target / largest["dofs"]
        t = largest["task_cpu_s"] * ratio**p_t
        if len(sizes) > 1:  # RSS = a + b DOFs through the smallest and the largest size
            slope = (largest["peak_rss_gb"] - smallest["peak_rss_gb"]) / (largest["dofs"] - smallest["dofs"])
            mem_rule = (
                f"RSS {largest['peak_rss_gb'] - slope * largest['dofs']:.2f} GB + {slope * 1e6:.2f} GB "
                f"per M DOFs"
            )
        else:
            slope = largest["peak_rss_gb"] / largest["dofs"]
            mem_rule = "RSS proportional to DOFs"
        m = largest["peak_rss_gb"] + slope * (target - largest["dofs"])
        estimate(
            f"Extrapolated point of {target:.3g} DOFs (t ~ DOFs^{p_t:.2f}, {mem_rule}, "
            f"from {largest['dofs']:.0f} DOFs; NOT measured)",
            t,
            m,
            args.sweep_points,
            args.nodes,
            overhead,
        )
    print(f"\nload average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
