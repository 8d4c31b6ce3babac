"""The report's 3D section, when a run had ``[fe3d] enabled = true``.

- :func:`threed_table`: central-tooth root stress, 2D finest level against the 3D
  mid-plane and the 3D maximum over the face width (2D columns "–" in a 3D-only run).
- :func:`fig_fillet_line`: the largest root tension of the central tooth at every
  section z across the face width (``fillet_line_3d.csv``) against the 2D value.
- the stress pictures: :func:`pipeline.report.pictures3d.render_pictures_3d`.
"""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib.lines
import numpy as np

from pipeline.fe.load_cases import COMBINED
from pipeline.layout import adjust
from pipeline.report.data import LOAD_CASE_LABELS, NOT_RUN_2D, CaseData, RunData
from pipeline.report.figures import case_colors, subplots, to_base64
from pipeline.report.fmt import Table, num
from pipeline.report.parallel import prerendered
from pipeline.report.records import RootStress3D

logger = logging.getLogger(__name__)


def cases_3d(run: RunData) -> list[CaseData]:
    return [c for c in run.ok_cases if c.record.fe3d is not None]


def load_cases_3d(cases: list[CaseData]) -> list[str]:
    """The load cases the 3D segment solved (keys of ``metrics.json`` ``fe3d.root_stress``, in
    their order; the union over ``cases``)."""
    out: dict[str, None] = {}
    for c in cases:
        out.update(dict.fromkeys(c.record.fe3d.root_stress))
    return list(out)


def has_3d(run: RunData) -> bool:
    """True if any case that ran has 3D results (``metrics.json`` ``fe3d``)."""
    return bool(cases_3d(run))


def errors_3d(run: RunData) -> list[str]:
    """One line per case whose 3D stage failed (its 2D results stand)."""
    return [
        f"{c.name}: 3D not computed: {c.record.fe3d_error}"
        for c in run.ok_cases
        if c.record.fe3d_error is not None
    ]


def finest_2d(case: CaseData, lc: str) -> float | None:
    """The 2D finest-level central-tooth root maximum to set beside the 3D one, MPa.

    None without 2D results, and when the 3D model is a user's surface whose tooth is
    not the configured one (2D ran on the configured tooth: another part).
    """
    rec = case.record
    if rec.fe3d is not None and not rec.fe3d.is_configured_segment:
        return None
    rs = rec.root_stress.get(lc)
    return None if rs is None else rs.max_tension_finest_mpa


def _plane(run: RunData) -> str:
    return f"plane {run.config.get('fe', {}).get('plane', 'stress')}"


def threed_table(run: RunData) -> Table | None:
    """Central-tooth root stress: 2D finest level against the 3D mid-plane and 3D maximum."""
    cases = cases_3d(run)
    if not cases:
        return None
    head = (
        "2D (plane stress, finest level) against the 3D segment (one mesh level, no Richardson error estimate)"
        if run.two_d
        else "The 3D segment (one mesh level, no Richardson error estimate; the 2D columns show – as the 2D "
        "analysis was not run: 3D-only run, fe3d.run_2d = false)"
    )
    t = Table(
        f"{head}: central-tooth maximum principal root stress at the mid-plane and the maximum across "
        "the face width with its axial position z (0 = mid-plane); scatter: the robust section-to-section "
        "scatter of the 3D fillet line, the noise of its one mesh level; sections more than "
        "max(5 %, 5 x scatter) off the line through their neighbours are mesh artefacts, listed below "
        "and left out.",
        [
            "case",
            "load case",
            "2D [MPa]",
            "3D mid-plane [MPa]",
            "3D / 2D [-]",
            "3D max [MPa]",
            "at z [mm]",
            "scatter [%]",
            "3D DOFs [-]",
        ],
        tid="tab-3d",
    )
    for c in cases:
        f3 = c.record.fe3d
        if not f3.is_configured_segment:
            sf = f3.surface
            t.note(
                f"{c.name}: the 3D model is the user's surface {Path(sf.path).name}, whose tooth is not the "
                f"configured one (half outlines {sf.vs_configured_tooth_um:.3g} µm apart, tolerance "
                f"{sf.tol_um:.3g} µm, or another rim): the 2D columns (configured tooth) are left out."
            )
        for lc in load_cases_3d([c]):  # the load cases its 3D segment solved
            two = finest_2d(c, lc)
            e3 = f3.root_stress[lc]
            mid = e3.mid_plane_max_tension_mpa
            t.rows.append(
                [
                    c.name,
                    LOAD_CASE_LABELS[lc],
                    num(two),
                    num(mid),
                    num(mid / two, ".3f") if mid and two else "–",
                    num(e3.max_tension_mpa),
                    num(e3.max_tension_z_mm, ".2f"),
                    num(e3.section_scatter_pct, ".1f"),
                    str(f3.dofs),
                ]
            )
            for o in e3.outlier_sections:
                t.note(
                    f"{c.name}, {LOAD_CASE_LABELS[lc]}: the section z = {o.z_mm:.2f} mm reads "
                    f"{o.s1_mpa:.1f} MPa, {o.departure_pct:+.1f} % off its neighbours: a mesh artefact "
                    f"at this 3D level, left out of the 3D maximum ({num(e3.max_tension_mpa)} MPa without it)"
                    + (
                        "; the mid-plane value is read off the line through its neighbours."
                        if e3.mid_plane_from_neighbours
                        else "."
                    )
                )
    if run.two_d:
        t.note(
            "A 3D mid-plane above the plane-stress 2D value is expected for a face width that is not thin "
            "(the free end faces are the only plane-stress-like part); see the 3D mid-plane vs 2D check in tests/validation."
        )
    else:
        t.note(f"2D and 3D / 2D columns: the 2D analysis was {NOT_RUN_2D}.")
    return t


def physics_3d(run: RunData) -> list[str]:
    """The 3D model statements of the cases (one per distinct text)."""
    return [t for t in dict.fromkeys(c.record.fe3d.physics for c in cases_3d(run)) if t]


def max_3d(case: CaseData, lc: str) -> RootStress3D | None:
    """The 3D root stress of one load case (None if the 3D segment did not solve it)."""
    return case.record.fe3d.root_stress.get(lc)


@prerendered("fig_fillet_line")
def fig_fillet_line(run: RunData) -> tuple[str, str] | None:
    """Root tension along the fillet line across the face width, per load case.

    Returns
    -------
    (str, str) or None
        Base64 PNG and its caption; None if no case has ``fillet_line_3d.csv``.
    """
    cases = [c for c in cases_3d(run) if c.fillet_3d is not None and "z_mm" in c.fillet_3d]
    if not cases:
        return None
    colors = case_colors(run)
    load_cases = load_cases_3d(cases)
    fig, axes = subplots(1, len(load_cases), figsize=(5 * len(load_cases), 4.6), sharex=True, squeeze=False)
    axes = axes[0]
    for ax, lc in zip(axes, load_cases, strict=True):
        for c in cases:
            z, s1 = c.fillet_3d["z_mm"], c.fillet_3d.get(f"{lc}_max_tension_mpa")
            if s1 is None:
                continue
            col = colors[c.name]
            ax.plot(z, s1, color=col, lw=1.5, marker="o", ms=3, label=f"{c.name} ({c.family})")
            two = finest_2d(c, lc)
            if two is not None:
                ax.axhline(two, color=col, ls="--", lw=1.0)
            bad = np.asarray(c.fillet_3d.get(f"{lc}_outlier", np.zeros(len(z))), dtype=str)
            bad = np.isin(np.char.lower(bad), ("true", "1", "1.0"))
            if bad.any():
                ax.plot(z[bad], s1[bad], marker="x", ms=10, mew=2.0, color="k", ls="none")
            good = np.flatnonzero(~bad)
            k = int(good[np.argmax(s1[good])])
            ax.plot(z[k], s1[k], marker="*", ms=14, mfc=col, mec="k", mew=0.8, ls="none")
        ax.set_title(LOAD_CASE_LABELS[lc], fontsize=10)
        ax.set_xlabel("axial position z [mm] (0 = mid-plane)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("central-tooth max principal root stress [MPa]")
    handles, labels = axes[-1].get_legend_handles_labels()
    with_2d = any(finest_2d(c, lc) is not None for c in cases for lc in load_cases)
    style = [
        matplotlib.lines.Line2D([], [], color="0.3", lw=1.5, marker="o", ms=3),
        matplotlib.lines.Line2D([], [], color="0.3", ls="--", lw=1.0),
        matplotlib.lines.Line2D([], [], color="0.3", marker="*", ms=12, mec="k", ls="none"),
        matplotlib.lines.Line2D([], [], color="k", marker="x", ms=9, mew=2.0, ls="none"),
    ]
    words = [
        "3D, largest root tension at each section",
        f"2D ({_plane(run)}, finest level)",
        "3D maximum",
        "outlier section (left out)",
    ]
    if not with_2d:  # no dashed 2D lines to explain
        del style[1], words[1]
    ncol = (len(handles) + len(words) + 1) // 2  # two rows: the case names are long
    fig.legend(handles + style, labels + words, loc="lower center", ncol=ncol, frameon=False)
    adjust(fig, left=0.8, right=0.2, bottom=1.3, top=0.4, wspace=0.6)  # legend rows below, in inches
    tops = []
    for c in cases:
        e = max_3d(c, COMBINED)
        if e is not None:
            tops.append(f"{c.name} {e.max_tension_mpa:.1f} MPa at z = {e.max_tension_z_mm:.2f} mm")
    dashed = (
        f"dashed: the 2D value of the same case ({_plane(run)}, finest mesh level)"
        if with_2d
        else f"no 2D value: the 2D analysis was {NOT_RUN_2D}"
    )
    caption = (
        "Root stress along the fillet line across the face width (fillet_line_3d.csv): at each of the "
        "3D sections z, the largest maximum principal stress [MPa] on the central tooth's root (fillet, "
        "root land and lower flank of both sides) for each load case; "
        f"{dashed}; stars: the 3D maximum; crosses: sections more than "
        "max(5 %, 5 x the line's scatter) off the line through their neighbours (single-section mesh "
        "artefacts of the one 3D level), left out of the maximum. Combined case maxima: "
        + "; ".join(tops)
        + "."
        + "".join(_side_notes(c) for c in cases)
    )
    return to_base64(fig), caption


def _side_notes(case: CaseData) -> str:
    """Where the combined maximum sits across z, if not on one side and segment throughout."""
    f = case.fillet_3d
    if "combined_side" not in f or "combined_segment" not in f:
        return ""
    where = [f"{s} {g}" for s, g in zip(f["combined_side"], f["combined_segment"], strict=True)]
    if len(set(where)) == 1:
        return ""
    counts = sorted(((where.count(w), w) for w in set(where)), reverse=True)
    listed = ", ".join(f"{w} ({n} of {len(where)} sections)" for n, w in counts)
    return f" {case.name}: the combined maximum moves across z between {listed}."


def critical_point_3d(case: CaseData, lc: str) -> np.ndarray | None:
    """(x, y, z) of the central tooth's root maximum of one load case, mm (root_stress_3d.csv)."""
    e, r = max_3d(case, lc), case.root_3d
    if r is None or e is None or f"{lc}_s1" not in r:
        return None
    at = e.max_tension_at
    sel = np.flatnonzero(
        (r["side"] == at.side)
        & (r["segment"] == at.segment)
        & (np.abs(r["z_mm"] - e.max_tension_z_mm) < 1e-6)
    )
    if not len(sel):
        return None
    # the CSV keeps 9 digits: the row whose stress and radius match the summary's maximum
    miss = np.abs(r[f"{lc}_s1"][sel] - e.max_tension_mpa) + np.abs(r["r_mm"][sel] - at.radius_mm)
    i = sel[np.argmin(miss)]
    return np.array([r["x_mm"][i], r["y_mm"][i], r["z_mm"][i]])
