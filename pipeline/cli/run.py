"""``run CONFIG [--out DIR]``: the comparison run (geometry, 2D FE, ring, estimates)."""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from pipeline import artifacts
from pipeline.cli.progress import ConsoleProgress, interactive
from pipeline.config import load_config
from pipeline.errors import ConfigError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "run", help="run every case of a config: geometry, 2D FE, ring, estimates, fatigue verdict, report"
    )
    p.add_argument("config", type=Path, help="TOML config file")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="new results folder (must not exist); default results/<UTC timestamp>-<config name>",
    )
    p.add_argument("--no-ring", action="store_true", help="skip the whole-ring model (no stress cycle)")
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress display (it is shown on stderr only on a terminal; the run log has it always)",
    )
    p.add_argument(
        "--no-contact",
        action="store_true",
        help="skip the load sharing from contact even when [contact] enabled = true (recorded in resolved_config.json)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="cases run at once in worker processes (default: one per core, 1 with [fe3d] enabled)",
    )
    p.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="take finished cases from / store them in this result cache (shared with sweep; "
        "default $HARMONIC_FEA_CACHE if set, else no cache)",
    )
    p.set_defaults(func=run)


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version(), "platform": platform.platform()}
    for pkg in (
        "harmonic-flexspline-fea",
        "numpy",
        "scipy",
        "gmsh",
        "scikit-fem",
        "meshio",
        "shapely",
        "pydantic",
        "matplotlib",
        "pyvista",
    ):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def run(args: argparse.Namespace) -> int:
    from pipeline.stages.case import analyses_of
    from pipeline.stages.preflight import check_run
    from pipeline.stages.run import default_jobs, run_all

    cfg = load_config(args.config)
    if getattr(args, "no_contact", False) and cfg.contact.enabled:
        cfg = cfg.model_copy(update={"contact": cfg.contact.model_copy(update={"enabled": False})})
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError(f"--jobs: {args.jobs} is not allowed; give a whole number >= 1")
    artifacts.check_new(args.out) if args.out is not None else None
    check_run(cfg)  # every case's geometry, loads and mesh size: exit 2 before anything is written
    start = datetime.now(UTC)
    out = args.out or Path("results") / f"{start.strftime('%Y%m%dT%H%M%SZ')}-{cfg.name}"
    artifacts.create_run_folder(out)
    manifest = {
        "config": str(args.config),
        "name": cfg.name,
        "start_utc": start.isoformat(),
        "status": "running",
        "pid": os.getpid(),  # who writes this manifest (a report can tell a live run from a dead one)
        "versions": _versions(),
        "command": sys.argv,
        "contact": "on"
        if cfg.contact.enabled
        else ("off (--no-contact)" if getattr(args, "no_contact", False) else "off"),
    }
    artifacts.write_manifest(out, manifest)
    artifacts.write_run_inputs(out, args.config, cfg.model_dump(mode="json"))
    handler = artifacts.log_handler(out / artifacts.RUN_LOG)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(min(root.level, logging.INFO))
    t0 = time.perf_counter()

    progress = ConsoleProgress(
        time.time(),
        folder=out,
        cases=tuple(c.name for c in cfg.cases),
        jobs=args.jobs if args.jobs is not None else 1,
        with_ring=not args.no_ring,
        show=interactive() and not getattr(args, "quiet", False),
        with_contact=cfg.contact.enabled and "2d" in analyses_of(cfg),  # contact runs with 2D only
        contact_torques_nm=tuple(cfg.contact.torques_nm),
    )
    try:
        jobs = args.jobs if args.jobs is not None else default_jobs(cfg)
        manifest["jobs"] = jobs
        progress.jobs = jobs
        cache = getattr(args, "cache", None) or os.environ.get("HARMONIC_FEA_CACHE")
        if cache:  # cases through the content-addressed cache shared with `sweep`
            from pipeline.sweep.cached_run import run_all_cached

            rows = run_all_cached(
                cfg, out, progress, with_ring=not args.no_ring, jobs=jobs, cache_dir=Path(cache)
            )
        else:
            rows = run_all(
                cfg,
                out,
                progress,
                with_ring=not args.no_ring,
                jobs=jobs,
            )
        from pipeline.fatigue.compare import ranking_dict

        artifacts.write_summary(out, rows, ranking=ranking_dict(rows))
        from pipeline.report import build_report

        failed = [r["case"] for r in rows if r.get("status") != "ok"]
        # what the report reads: the cases' outcome and times (status stays provisional
        # until the end, so a crash while reporting cannot leave "completed" behind)
        manifest["status"] = "writing report"
        manifest["cases_status"] = "completed" if not failed else "completed_with_failures"
        manifest["failed_cases"] = failed
        manifest["cases_wall_time_s"] = time.perf_counter() - t0
        manifest["stage_times_s"] = _stage_times(out, rows, 0.0)
        artifacts.write_manifest(out, manifest)
        progress("all", "report")
        t_rep = time.perf_counter()
        try:
            build_report(out, progress=lambda s: progress("all", f"report: {s}"))
        except Exception as exc:  # the results stand; `report DIR` can rebuild it later
            manifest["report_error"] = f"{type(exc).__name__}: {exc}"
            logging.getLogger("pipeline.run").exception("report failed")
            print(f"warning: report not written ({exc}); rebuild with `python -m pipeline report {out}`")
        manifest["stage_times_s"] = _stage_times(out, rows, time.perf_counter() - t_rep)
        manifest["status"] = manifest.pop("cases_status")
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP (pipeline.cli.main.Terminated)
        manifest["status"] = "interrupted"
        manifest["error"] = f"interrupted by {str(exc) or 'SIGINT'}"
        manifest.pop("cases_status", None)
        raise
    except BaseException as exc:
        manifest["status"] = "failed"
        manifest["error"] = f"{type(exc).__name__}: {exc}"
        manifest.pop("cases_status", None)
        raise
    finally:
        manifest["end_utc"] = datetime.now(UTC).isoformat()
        manifest["wall_time_s"] = time.perf_counter() - t0
        if "stage_times_s" in manifest:
            from pipeline.timing import breakdown

            manifest["time_breakdown"] = breakdown(
                manifest["stage_times_s"], manifest["wall_time_s"], manifest.get("jobs", 1)
            )
        root.removeHandler(handler)
        handler.close()
        artifacts.write_manifest(out, manifest)
    _print_summary(rows, out, manifest.get("time_breakdown"))
    return 0 if not failed else 1


def _stage_times(out: Path, rows: list[dict], t_report: float) -> dict[str, float]:
    """Stage times of every case (from its metrics.json) summed, plus the report."""
    from pipeline.timing import merge

    parts = []
    for r in rows:
        path = out / r["case"] / artifacts.METRICS
        if r.get("status") == "ok" and path.is_file():
            parts.append(json.loads(path.read_text(encoding="utf-8")).get("stage_times_s", {}))
    return {**merge(parts), "report.build": t_report}


def _print_summary(rows: list[dict], out: Path, times: dict | None = None) -> None:
    from pipeline.fatigue.compare import rankings
    from pipeline.summary_table import NOT_CONVERGED, cell, format_table

    print(f"\nresults: {out}")
    header = [
        "case",
        "status",
        "WG [MPa]",
        "tooth [MPa]",
        "combined [MPa]",
        "FE/ISO",
        "k [N/(mm µm)]",
        "fatigue n",
        "yield n",
        "crit. tooth",
    ]
    body = []
    for r in rows:
        if r.get("status") != "ok":
            body.append([r["case"], "FAILED", r.get("error", ""), *[""] * (len(header) - 3)])
            continue
        three_d = "combined_max_tension_mpa" not in r  # 3D only: the 3D maxima across the face width
        pre = "fe3d_" if three_d else ""
        nf = cell(r, "fatigue_safety", 3)
        if r.get("fatigue_safety") is not None:
            nf += f" ± {r['fatigue_safety_error']:.2g}"
        body.append(
            [
                r["case"],
                "ok (3D)" if three_d else "ok",
                cell(r, f"{pre}wave_generator_max_tension_mpa", 4),
                cell(r, f"{pre}tooth_load_max_tension_mpa", 4),
                cell(r, f"{pre}combined_max_tension_mpa", 4),
                cell(r, "fe_over_iso", 3),
                cell(r, "tooth_stiffness_n_per_mm_um", 3),
                nf or "-",
                cell(r, "yield_safety", 3) or "-",
                (f"{r['critical_tooth']} ({r['critical_side']})" if "critical_tooth" in r else "-"),
            ]
        )
    for line in format_table(header, body, right=set(range(2, len(header)))):
        print(line)
    print(
        f"(root stress = max principal on the central tooth's root; {NOT_CONVERGED} = not converged, see "
        "metrics.json; fatigue n: the chosen criterion at the rated torque, ± its error; yield n at the peak torque)"
    )
    if any(r.get("status") == "ok" and "combined_max_tension_mpa" not in r for r in rows):
        print(
            "(ok (3D): 3D-only run, fe3d.run_2d = false: the 3D segment's maxima across the face width; no 2D)"
        )
    contact_rows = [r for r in rows if r.get("status") == "ok" and "contact_status" in r]
    if contact_rows:
        print("\nload sharing from contact at the rated torque (kinematic model beside it):")
        head = [
            "case",
            "teeth drive/coast",
            "peak force [N]",
            "root stress [MPa]",
            "kin. [MPa]",
            "wind-up [N m/rad]",
            "fatigue n",
            "crit. tooth",
        ]
        body = []
        for r in contact_rows:
            if r["contact_status"] != "ok":
                body.append([r["case"], "FAILED", *[""] * (len(head) - 2)])
                continue
            nfc = cell(r, "contact_fatigue_safety", 3)
            if (
                r.get("contact_fatigue_safety") is not None
                and r.get("contact_fatigue_safety_error") is not None
            ):
                nfc += f" ± {r['contact_fatigue_safety_error']:.2g}"
            body.append(
                [
                    r["case"],
                    f"{r.get('contact_teeth_drive', '-')}/{r.get('contact_teeth_coast', '-')}",
                    cell(r, "contact_peak_tooth_force_n", 4),
                    cell(r, "contact_max_root_stress_mpa", 4),
                    cell(r, "kinematic_max_root_stress_mpa", 4),
                    cell(r, "contact_windup_mesh_rim_stiffness_n_m_per_rad", 3),
                    nfc or "-",
                    (
                        f"{r['contact_critical_tooth']} ({r['contact_critical_side']})"
                        if r.get("contact_critical_tooth") is not None
                        else "-"
                    ),
                ]
            )
        for line in format_table(head, body, right=set(range(2, len(head)))):
            print(line)
        print(
            "(fatigue n from contact: the worst fixed root point's factor over the ring's cycle; crit. tooth: "
            "the tooth holding that point's maximum, its root side)"
        )
        for r in contact_rows:
            if r["contact_status"] != "ok":
                print(
                    f"contact failed: {r['case']}: {r.get('contact_error', '')} (its kinematic results stand)"
                )
    for r in rows:
        if r.get("mesh_warnings"):
            print(f"warning: {r['case']}: {r['mesh_warnings']}")
        if str(r.get("model_range", "")).startswith("OUTSIDE"):
            print(f"warning: {r['case']}: results {r['model_range']}")
        if r.get("fillet_resolved") is False:
            print(
                f"warning: {r['case']}: the root fillet is not resolved on every mesh level (see metrics.json levels)"
            )
        if r.get("cycle_resolved") is False:
            print(
                f'warning: {r["case"]}: ring stress cycle unresolved (coarse teeth do not resolve the fillet; [fe] ring_coarse_fillet = "resolve")'
            )
    if sum(r.get("status") == "ok" for r in rows) > 1:
        for rk in rankings(rows):
            print(f"ranking: {rk.sentence()}")
    if times:
        parts = ", ".join(f"{k} {v:.1f}" for k, v in sorted(times["parts_s"].items(), key=lambda kv: -kv[1]))
        print(
            f"wall {times['wall_s']:.1f} s with {times['jobs']} job(s); work {times['work_s']:.1f} s, of which "
            f"assembly + solve {times['assembly_solve_s']:.1f} s ({100 * times['assembly_solve_share']:.0f} % of "
            f"the {times['share_of']}); by part [s]: {parts} (manifest.json: stage_times_s)"
        )
