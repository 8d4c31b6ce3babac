"""``profile CONFIG --out DIR``: tool profiles, generated teeth and their numbers."""

from __future__ import annotations

import argparse
import time
from datetime import UTC, datetime
from pathlib import Path

from pipeline import artifacts
from pipeline.artifacts import check_new, staged_folder
from pipeline.config import load_config


def add_parser(sub) -> None:
    p = sub.add_parser("profile", help="generate the teeth of every case and write their geometry")
    p.add_argument("config", type=Path, help="TOML config file")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="new output folder (must not exist); default results/<UTC timestamp>-<config name>-profile",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pipeline import export, plots
    from pipeline.stages.preflight import check_geometries

    cfg = load_config(args.config)
    if args.out is None:
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        args.out = Path("results") / f"{stamp}-{cfg.name}-profile"
    check_new(args.out)
    t0 = time.perf_counter()
    geoms = check_geometries(cfg)  # all errors before writing
    t_geom = time.perf_counter() - t0
    with staged_folder(args.out) as tmp:
        artifacts.copy_file(args.config, tmp / artifacts.CONFIG_COPY)
        artifacts.write_json(tmp / artifacts.RESOLVED_CONFIG, cfg.model_dump(mode="json"))
        for g in geoms:
            d = tmp / g.name
            d.mkdir()
            export.write_geometry_outputs(d, g)
        if len(geoms) > 1:
            plots.plot_overlay(
                tmp / "overlay.png",
                {g.name: g.flexspline for g in geoms},
                f"{cfg.name}: flexspline teeth overlaid (m = {cfg.cases[0].gear.module_mm:g} mm)",
            )
    print(
        f"{len(geoms)} case(s) -> {args.out}  (geometry {t_geom * 1e3:.0f} ms, total {time.perf_counter() - t0:.1f} s)"
    )
    for g in geoms:
        n = g.numbers
        print(
            f"  {g.name:20s} tip {n.get('tip_radius_mm', float('nan')):.4f}  root {n.get('root_radius_mm', float('nan')):.4f} mm"
            f"  s_pitch {n.get('thickness_pitch_mm', float('nan')):.4f} mm  Lewis Y {n.get('lewis_Y', float('nan')):.3f}"
            f"  ISO Y_Fa {n.get('iso_YFa', float('nan')):.3f}  Y_Sa {n.get('iso_YSa', float('nan')):.3f}"
        )
    return 0
