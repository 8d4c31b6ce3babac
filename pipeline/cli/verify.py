"""``verify``: run the verification cases and print them like a verification manual."""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline import artifacts


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="run the FE verification cases (analytic and published references)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="skip the whole-ring comparison and run the CalculiX check on the coarsest mesh only (about a minute)",
    )
    p.add_argument("--html", type=Path, metavar="FILE", help="also write the table as an HTML page")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pipeline.errors import OutputError
    from pipeline.verification.calculix import calculix_section
    from pipeline.verification.check import format_checks, format_checks_html
    from pipeline.verification.flexspline import run_all_checks

    html_path = args.html
    if html_path is not None and (html_path.is_dir() or not html_path.parent.is_dir()):
        raise OutputError(f"--html {html_path}: not a file in an existing folder")
    checks = run_all_checks(quick=args.quick)
    ccx_checks, skipped = calculix_section(quick=args.quick)
    checks += ccx_checks
    scope = "quick: whole-ring comparison skipped, CalculiX on level 0 only" if args.quick else "full"
    title = f"FE verification cases ({scope}); plane stress, vector P2 triangles, E 206000 MPa, nu 0.3"
    print(title)
    print("error = (computed - reference) / |reference| unless marked abs\n")
    print(format_checks(checks, skipped))
    if html_path is not None:
        artifacts.write_text(html_path, format_checks_html(checks, skipped, title))
    return 0 if all(c.passed for c in checks) else 1
