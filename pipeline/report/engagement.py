"""Engagement section of the report: teeth in mesh, backlash and interference side by side."""

from __future__ import annotations

import base64

from pipeline import artifacts
from pipeline.kinematics.summary import INTERFERENCE_EPS_MM
from pipeline.layout import adjust
from pipeline.report.data import RunData
from pipeline.report.figures import case_colors, subplots, to_base64
from pipeline.report.fmt import Table, num
from pipeline.report.parallel import prerendered


def engagement_table(run: RunData) -> Table | None:
    """One row per case from its engagement.json (None when no case has one)."""
    cases = [c for c in run.cases if c.engagement]
    if not cases:
        return None
    t = Table(
        "Engagement at WG angle 0 (rigid kinematics: the FS teeth ride the deformed neutral line, "
        "CS fixed; no tooth or rim compliance). Engaged: clearance below the tolerance on either flank, "
        "whole ring (both zones). Contact ratio: see the definition below the table.",
        [
            "case",
            "tolerance [µm]",
            "teeth engaged [-]",
            "engaged share of Z_f [%]",
            "of which interfering [-]",
            "engaged angle range [deg]",
            "max interference depth [µm]",
            "where (phi [deg], FS / CS segment)",
            "backlash at phi 10 / 20 / 30 deg [µm]",
            "teeth engaged per flank and zone, kinematic (drive) [-]",
            "C_r by the paper's definition [-]",
            "paper's C_r [-]",
        ],
        tid="tab-engagement",
    )
    for c in cases:
        e = c.engagement
        bl = e.backlash_by_phi_mm
        rng = e.engaged_tooth_angles_deg or (None, None)
        where = (
            f"{num(e.interference_phi_deg, '.1f')}, {e.interference_fs_segment} / {e.interference_cs_segment}"
            if e.interference
            else "none"
        )
        t.rows.append(
            [
                c.name,
                num(1e3 * e.tolerance_mm, ".1f"),
                str(e.teeth_engaged),
                num(100 * e.teeth_engaged_fraction, ".0f"),
                str(e.teeth_interfering),
                f"{num(rng[0], '.1f')} to {num(rng[1], '.1f')}",
                num(1e3 * e.interference_depth_mm, ".1f") if e.interference else "0",
                where,
                " / ".join(num(1e3 * bl[k], ".1f") if k in bl else "–" for k in ("10", "20", "30")),
                num(e.contact_ratio_drive, ".1f"),
                num(c.record.contact_ratio if c.record is not None else None, ".2f"),
                num(e.contact_ratio_paper_claim, ".1f"),
            ]
        )
    definition = cases[0].engagement.contact_ratio_definition
    if definition:
        t.note(
            f"Teeth engaged per flank and zone (kinematic): {definition}. It is not the paper's contact ratio: "
            "the paper defines C_r = (L_a + L_i + L_b) / p_b, the path of contact of the tooth form in rigid "
            "gearing over the base pitch, computed by that definition in the next column (docs/theory.md "
            "section 7)."
        )
    if any(c.engagement.interference for c in cases):
        t.note(
            "Interference in the rigid model means the nominal geometry overlaps at w0 = m: the elastic rim and "
            "teeth take it up in the real drive (tip relief or a smaller w0 would remove it); it is reported, "
            "never ignored."
        )
    return t


def _ranges(pairs, fmt: str, scale: float = 1.0) -> str:
    return ", ".join(f"{num(scale * a, fmt)} to {num(scale * b, fmt)}" for a, b in pairs) or "none"


def interfering_cases(run: RunData) -> list[tuple[str, float]]:
    """(case, deepest no-load interference of a ring tooth at WG angle 0 [mm]) of each
    case whose pair interferes at no load (rigid kinematics, design w0)."""
    out = []
    for c in run.cases:
        depth = c.engagement.interference_max_per_tooth_mm if c.engagement is not None else None
        if depth is not None and depth > INTERFERENCE_EPS_MM:
            out.append((c.name, float(depth)))
    return out


def clash_table(run: RunData) -> Table | None:
    """No-load interference and the clash-free w0 range per case (None when no case has them)."""
    cases = [c for c in run.cases if c.engagement is not None]
    if not cases:
        return None
    t = Table(
        "No-load interference and the clash-free range of the WG deflection (rigid kinematics). "
        "Interference: the deepest overlap of a ring tooth with the circular spline at WG angle 0 and "
        "the design w0; clash-free: the deflection coefficients kappa = w0 / (m n) at which one tooth's "
        "whole path (phi = -90 to 90 deg) keeps a clearance >= 0 (scanned with fe.clash_scan).",
        [
            "case",
            "CS generation",
            "design kappa [-]",
            "teeth interfering [-]",
            "max interference at no load [µm]",
            "clash-free kappa [-]",
            "clash-free w0 [mm]",
            "clash-free and engaging kappa [-]",
        ],
        tid="tab-clash",
    )
    for c in cases:
        e = c.engagement
        depth = e.interference_per_tooth_mm
        mn = e.module_mm * (e.z_circular - e.z_flexspline) / 2
        scan = e.clash
        t.rows.append(
            [
                c.name,
                c.geometry.cs_generation if c.geometry else "rack",
                num(e.w0_mm / mn, ".3g") if mn > 0 else "–",
                str(sum(d > INTERFERENCE_EPS_MM for d in depth)),
                num(1e3 * e.interference_max_per_tooth_mm, ".1f"),
                _ranges(scan.clash_free_kappa, ".3f") if scan else "not scanned",
                _ranges(scan.clash_free_w0_mm, ".4f") if scan else "not scanned",
                _ranges(scan.clash_free_engaging_kappa, ".3f") if scan else "not scanned",
            ]
        )
    definition = next((c.engagement.clash.clash_scan_definition for c in cases if c.engagement.clash), None)
    if definition:
        t.note(f"Clash scan: {definition}; a range ending at the scan limit may extend beyond it.")
    return t


@prerendered("backlash_figure")
def backlash_figure(run: RunData) -> str | None:
    """Backlash against the tooth angle from the major axis, all cases on one plot."""
    cases = [c for c in run.cases if c.engagement and c.engagement.backlash_by_phi_mm]
    if not cases:
        return None
    colors = case_colors(run)
    # as wide as the full-width figures' 15 in at 80 % page width, so its fonts match theirs
    fig, ax = subplots(figsize=(12.0, 4.2))
    markers, styles = "osD^vP*X", ("-", "--", "-.", ":")
    for k, c in enumerate(cases):
        bl = c.engagement.backlash_by_phi_mm
        phi = sorted(float(k) for k in bl)
        # equal curves (two CTC tools differing only in the tip radius) stay visible:
        # each case has its own marker and dash pattern, earlier ones drawn larger
        ax.plot(
            phi,
            [1e3 * bl[f"{p:g}"] for p in phi],
            marker=markers[k % len(markers)],
            ls=styles[k % len(styles)],
            ms=9 - 1.5 * (k % 4),
            mfc="none" if k % 2 else colors[c.name],
            color=colors[c.name],
            label=c.name,
        )
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("tooth angle from the WG major axis [deg]")
    ax.set_ylabel("backlash [µm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    adjust(fig, left=0.75, right=0.15, bottom=0.55, top=0.15)
    return to_base64(fig)


def case_pictures(run: RunData) -> list[tuple[str, str]]:
    """(base64 PNG, caption) of each case's trajectory plot written by the kinematics stage."""
    out = []
    for c in run.cases:
        png = c.folder / artifacts.TRAJECTORY_PNG
        if png.is_file():
            out.append(
                (
                    base64.b64encode(png.read_bytes()).decode("ascii"),
                    f"{c.name}: path of the flexspline tooth through the circular-spline tooth space over "
                    "half a WG revolution (ring kinematics and rack approximation).",
                )
            )
    return out
