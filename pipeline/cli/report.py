"""``report DIR``: rebuild DIR/report.html from a finished results folder alone."""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report",
        help="rebuild the self-contained HTML report of a results folder (DIR/report.html)",
    )
    p.add_argument("folder", type=Path, help="results folder written by `run` (holds summary.json)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pipeline.cli.progress import ConsoleProgress, interactive
    from pipeline.report import build_report

    t0 = time.perf_counter()
    progress = ConsoleProgress(start_epoch_s=time.time(), show=interactive())
    out = build_report(args.folder, progress=lambda s: progress("report", s))
    print(f"report: {out} ({out.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - t0:.1f} s)")
    return 0
