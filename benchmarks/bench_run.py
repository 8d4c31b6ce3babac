"""Wall time of a comparison run split by stage, checked against the stage budgets.

    python benchmarks/bench_run.py                       # configs/compare.toml (contact on: 3.5 min on 2 quiet cores)
    python benchmarks/bench_run.py configs/small.toml --no-ring

Runs ``python -m pipeline run CONFIG --out <tmp>`` in a fresh interpreter (so import
time counts, as for a user), then prints the manifest's ``stage_times_s`` grouped by
part, each part's share of the wall time, and the share of assembly + solve (what
:mod:`pipeline.timing` counts as solver work).  The results folder is deleted
afterwards unless ``--keep`` is given.

Budgets (issue 11, quiet 2-core machine, ``configs/compare.toml`` with the default jobs):
main job at most 30 s wall, report build at most 4 s, engagement at most 0.5 s per
case, a case's outputs (geometry, engagement, segment and ring files) at most 1 s,
and no level's meshing above its solve.  Each is printed with its measured value;
on a busy machine the wall times are not the budgets' basis (see ``uptime``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", nargs="?", default="configs/compare.toml", type=Path)
    parser.add_argument("--no-ring", action="store_true")
    parser.add_argument("--keep", action="store_true", help="keep the results folder")
    parser.add_argument("--jobs", type=int, default=None, help="passed to run (default: run's default)")
    args = parser.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="bench_run_"))
    out = tmp / "run"
    cmd = [sys.executable, "-m", "pipeline", "run", str(args.config), "--out", str(out)]
    cmd += ["--no-ring"] if args.no_ring else []
    cmd += ["--jobs", str(args.jobs)] if args.jobs else []
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall_process = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        print(proc.stdout[-2000:], proc.stderr[-2000:])
        return proc.returncode
    manifest = json.loads((out / "manifest.json").read_text())
    stages, tb = manifest["stage_times_s"], manifest["time_breakdown"]
    wall = tb["wall_s"]
    basis = wall if tb["jobs"] == 1 else tb["work_s"]
    print(
        f"{args.config}: process {wall_process:.1f} s (incl. interpreter and imports), run {wall:.1f} s "
        f"with {tb['jobs']} job(s), summed stage times {tb['work_s']:.1f} s; shares of the {tb['share_of']}\n"
    )
    print(f"{'stage':34s} {'s':>7s} {'share':>7s}")
    for part in sorted(tb["parts_s"], key=lambda p: -tb["parts_s"][p]):
        print(f"{part:34s} {tb['parts_s'][part]:7.2f} {100 * tb['parts_s'][part] / basis:6.1f}%")
        for key, v in sorted(stages.items(), key=lambda kv: -kv[1]):
            if key.split(".")[0] == part:
                print(f"  {key:32s} {v:7.2f} {100 * v / basis:6.1f}%")
    if tb["untimed_s"] is not None:
        print(f"{'untimed':34s} {tb['untimed_s']:7.2f} {100 * tb['untimed_s'] / basis:6.1f}%")
    print(
        f"\nassembly + solve {tb['assembly_solve_s']:.2f} s = {100 * tb['assembly_solve_share']:.1f} % of the "
        f"{tb['share_of']}; "
        f"overhead {100 * tb['overhead_share']:.1f} %"
    )
    _print_budgets(out, manifest)
    if args.keep:
        print(f"results kept in {out}")
    else:
        shutil.rmtree(tmp)
    return 0


def _print_budgets(out: Path, manifest: dict) -> None:
    """Each budget with its measured value (per case: the worst case)."""
    metrics = [json.loads(p.read_text()) for p in sorted(out.glob("*/metrics.json"))]
    stages = [m.get("stage_times_s", {}) for m in metrics]
    eng = max((s.get("engagement.analysis", 0.0) for s in stages), default=0.0)
    outs = max(
        (
            s.get("geometry.outputs", 0.0)
            + s.get("engagement.outputs", 0.0)
            + sum(v for k, v in s.items() if k.startswith("outputs."))
            for s in stages
        ),
        default=0.0,
    )
    worst = None  # (mesh - solve, case, level) of the level with the largest excess
    for m in metrics:
        for i, lv in enumerate(m.get("levels", [])):
            t = lv["timings_s"]
            excess = t["mesh_s"] - (t["assembly_s"] + t["factor_solve_s"])
            if worst is None or excess > worst[0]:
                worst = (excess, m["case"], i + 1)
    rows = [
        ("main job wall [s]", manifest["wall_time_s"], 30.0),
        ("report build [s]", manifest["stage_times_s"].get("report.build", 0.0), 4.0),
        ("engagement per case, worst [s]", eng, 0.5),
        ("outputs per case, worst [s]", outs, 1.0),
    ]
    print("\nbudget                               measured   budget")
    for name, v, b in rows:
        print(f"{name:36s} {v:8.2f} {b:8.2f}  {'ok' if v <= b else 'OVER'}")
    if worst is not None:
        ok = "ok" if worst[0] <= 0 else "OVER"
        print(
            f"{'mesh - (assembly + solve), worst level':36s} {worst[0]:8.2f} {0.0:8.2f}  {ok} ({worst[1]} level {worst[2]})"
        )


if __name__ == "__main__":
    raise SystemExit(main())
