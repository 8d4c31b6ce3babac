"""Assemble the report: read the folder, make tables, figures and pictures, render the template.

The HTML is self-contained (inline CSS, every image a base64 PNG data URI, nothing
loaded from the network; one small inline script, which only marks on ``<body>``
whether every image decoded, for the browser test) and is written atomically to
``<folder>/report.html``; rebuilding replaces only that file.
"""

from __future__ import annotations

import logging
import time
from datetime import UTC, datetime
from pathlib import Path

import jinja2

from pipeline import artifacts
from pipeline.errors import OutputError
from pipeline.fe.load_cases import COMBINED, WAVE_GENERATOR
from pipeline.report import (
    charts,
    contact,
    engagement,
    figures,
    inputs,
    paper,
    parallel,
    tables,
    threed,
    validation,
    verdict,
)
from pipeline.report.data import LOAD_CASE_LABELS, NOT_RUN_2D, RunData, read_run
from pipeline.report.pictures import picture_plan, picture_tasks, render_pictures
from pipeline.report.pictures3d import render_pictures_3d
from pipeline.report.refs import references

logger = logging.getLogger(__name__)

VALIDATION_INTRO = (
    "All three estimates use the same nominal force per unit width, F_t = T_i / R2 (the central "
    "tooth's torque share over the pitch radius), with the form factors taken at the FE contact "
    "radius. Lewis's parabola has no stress concentration factor, so FE / Lewis > 1 is expected. "
    "ISO 6336-3 method B includes the fillet notch through Y_S, read at the point where the fillet "
    "tangent makes 30° with the tooth axis; on a thick rim with a smooth fillet a correct "
    "plane-stress FE comes out a few percent below sigma_F0 (ISO's empirical Y_S is somewhat "
    "conservative). Two things move the FE away from it: a thin rim (ISO's separate factor Y_B, "
    "shown for s_R/h_t < 1.2) and a fillet whose smallest radius lies away from the 30° point - "
    "the 30° tangent misses a sharp-corner micro-fillet such as the 2.7 µm trochoid cut by the "
    "paper CTC tool's sharp tip corner."
)


def _findings(run: RunData) -> list[str]:
    out = []
    conv = {
        c.name: c.record.root_stress[COMBINED].max_tension_mpa
        for c in run.ok_cases
        if COMBINED in c.record.root_stress and c.record.root_stress[COMBINED].max_tension_mpa is not None
    }
    if conv:
        listed = ", ".join(f"{k} {v:.1f}" for k, v in sorted(conv.items(), key=lambda kv: kv[1]))
        out.append(
            f"Combined (WG + tooth load) central-tooth root stress, converged cases: {listed} MPa "
            "(whether they rank: see the verdict's ranking below)."
        )
    out.extend(verdict.summary_lines(run))
    out.extend(contact.summary_lines(run))
    shares = {}
    for c in run.ok_cases:
        rs = c.record.root_stress
        if not {WAVE_GENERATOR, COMBINED} <= rs.keys():
            continue
        wg, comb = rs[WAVE_GENERATOR].max_tension_mpa, rs[COMBINED].max_tension_mpa
        if wg is not None and comb:
            shares[c.name] = 100 * wg / comb
    if shares:
        lead = (
            "The wave generator's ring bending is the larger part of the root stress in every case"
            if min(shares.values()) > 50
            else "Part of the root stress due to the wave generator's ring bending"
        )
        listed = ", ".join(f"{k} {v:.0f} %" for k, v in shares.items())
        out.append(f"{lead}: WG-only stress as a share of the combined value {listed}.")
    for c in run.ok_cases:
        for lc in c.record.load_cases:
            e = c.record.root_stress[lc]
            if e.max_tension_mpa is None:
                reason = e.convergence.reason
                out.append(f"{c.name}, {LOAD_CASE_LABELS[lc]}: root stress not converged ({reason}).")
    for c in run.ok_cases:
        flags = c.record.model_range_flags
        if flags:
            out.append(
                f"{c.name}: OUTSIDE THE MODEL'S RANGE (linear elastic, small strain and rotation): "
                + "; ".join(flags)
                + ". Its stresses are what the linear model gives, not what the part would see."
            )
    for c in run.cases:
        if not c.ok:
            out.append(f"{c.name}: FAILED - {c.row.get('error', 'no error message')}.")
    ks = {c.name: c.record.stiffness.central_tooth_n_per_mm_um for c in run.ok_cases if c.record.stiffness}
    ks = {k: v for k, v in ks.items() if v is not None}
    if ks:
        out.append(
            "Tooth stiffness (central tooth, load at the contact radius): "
            + ", ".join(f"{k} {v:.3g}" for k, v in ks.items())
            + " N/(mm µm)."
        )
    return out


def _findings_3d(run: RunData) -> list[str]:
    """The summary of a 3D-only run: the 3D central-tooth maxima across the face width."""
    out = [
        f"2D segment analysis {NOT_RUN_2D}: the root stresses below are the 3D segment's, on one mesh "
        "level with no refinement study (no error estimate)."
    ]
    tops = {}
    for c in threed.cases_3d(run):
        e = threed.max_3d(c, COMBINED)
        if e is not None:
            tops[c.name] = (e.max_tension_mpa, e.max_tension_z_mm)
    if tops:
        lo = min(tops, key=lambda k: tops[k][0])
        hi = max(tops, key=lambda k: tops[k][0])

        def at(name: str) -> str:
            v, z = tops[name]
            return f"{name} {v:.1f} MPa" + (f" (at z = {z:.2f} mm)" if z is not None else "")

        out.append(
            "3D combined (WG + tooth load) central-tooth root stress, maximum across the face width: "
            f"lowest {at(lo)}, highest {at(hi)}."
        )
    shares = {}
    for c in threed.cases_3d(run):
        wg, comb = threed.max_3d(c, WAVE_GENERATOR), threed.max_3d(c, COMBINED)
        if wg is not None and comb is not None and comb.max_tension_mpa:
            shares[c.name] = 100 * wg.max_tension_mpa / comb.max_tension_mpa
    if shares:
        listed = ", ".join(f"{k} {v:.0f} %" for k, v in shares.items())
        out.append(f"3D WG-only root maximum as a share of the combined one: {listed}.")
    for c in run.cases:
        if not c.ok:
            out.append(f"{c.name}: FAILED - {c.row.get('error', 'no error message')}.")
    return out


def _physics(run: RunData) -> list[dict]:
    texts: dict[str, list[str]] = {}
    for c in run.ok_cases:
        texts.setdefault(c.record.physics, []).append(c.name)
    if len(texts) == 1:
        return [{"cases": "", "text": next(iter(texts))}]
    return [{"cases": ", ".join(v), "text": k} for k, v in texts.items()]


def _stiffness_definition(run: RunData) -> str:
    for c in run.ok_cases:
        d = c.record.stiffness.definition if c.record.stiffness else None
        if d:
            return d
    return "not recorded"


STIFFNESS_COMMENT = (
    "For orientation: ISO 6336-1 gives a single (pair) stiffness c' of about 14 N/(mm µm) for solid "
    "steel spur gears, so one solid involute tooth loaded near the pitch point is roughly twice that. The "
    "tooth deflection is taken at the tooth-axis point at the contact radius, so the value depends on the "
    "load position stated above but not on the load patch (the indentation under the patch belongs to "
    "the contact). The mesh torsional stiffness adds the loaded teeth's compliances weighted by the "
    "squares of their torque shares (work-conjugate output rotation, each tooth as stiff as the central "
    "one, at the lever arm of its force line), so it lies below the teeth-in-parallel value; it should "
    "still come out well above a catalogue drive's, which adds the cup, bearing and circular-spline "
    "compliance (HFUC-32-100: K1 = 6.7e4, K2 = 1.1e5, K3 = 1.2e5 N m/rad)."
)

THIN_RING_COMMENT = (
    "The thin-ring value is the nominal bending stress of a toothless rim under the same cosine shape; "
    "the FE root stress is higher because the fillet concentrates it and the teeth stiffen the rim and "
    "shift its neutral line outward. The ratio is therefore a property of each tooth form's root: a "
    "smaller root fillet gives a larger ratio."
)


def _cycle_notes(run: RunData) -> list[str]:
    out = []
    if any(c.record.has_ring for c in run.ok_cases):
        out.append(
            "Accuracy of the cycle: teeth outside the region of interest are meshed with every size "
            "doubled; at the tracked point they read within 1.3 % of the amplitude of an all-fine ring "
            "(involute check, tests/validation/test_ring_cycle.py), so quote the cycle to about 1.5 %."
        )
    for c in run.ok_cases:
        if not c.record.has_ring:
            continue
        m = c.geometry.module_mm if c.geometry else 1.0
        rho = (c.geometry.min_fillet_radius_mm if c.geometry else None) or m
        roi = ", ".join(str(t) for t in c.record.ring_roi_teeth)
        if rho < 0.02 * m:
            out.append(
                f"{c.name}: the whole-ring mesh is fine only on the region-of-interest teeth ({roi}, around "
                f"phi = 0) and coarser elsewhere; with a {1e3 * rho:.3g} µm micro-fillet the coarse teeth "
                "under-read the root peak, which shows as the step in its curve near phi = 0. Read the cycle's "
                "maximum from the ROI teeth and its shape elsewhere with that in mind."
            )
    return out


def context(run: RunData, pictures: dict, pictures_3d: dict | None = None, *, progress=None) -> dict:
    """Everything the template shows, as plain values, tables and base64 images.

    ``pictures`` and ``pictures_3d`` are :func:`pipeline.report.pictures.render_pictures`
    and :func:`pipeline.report.pictures3d.render_pictures_3d` (None: no 3D segment).  In a
    3D-only run (:attr:`pipeline.report.data.RunData.two_d` false) the 2D parts are left
    empty and the findings are about the 3D results.  ``progress(text)`` (optional) hears
    each part as it starts (:data:`CONTEXT_PARTS`).
    """
    say = progress or (lambda _s: None)
    say(CONTEXT_PARTS[0])
    fe = run.config.get("fe", {})
    failed = [
        {"case": c.name, "error": c.row.get("error", "no error message")} for c in run.cases if not c.ok
    ]
    missing = list(run.missing) + [f"{c.name}/{m}" for c in run.cases for m in c.missing]
    clims = [(LOAD_CASE_LABELS[lc], f"{lo:g} to {hi:g} MPa") for lc, (lo, hi) in pictures["clim"].items()]
    fe3d = run.config.get("fe3d", {})
    two_d = run.two_d
    out = {
        "title": f"Flexspline tooth root stress and stiffness: {run.config.get('name', run.folder.name)}",
        "description": run.config.get("description", ""),
        "folder": str(run.folder),
        "started": run.manifest.get("start_utc", "unknown"),
        "status": _status(run.manifest),
        "built": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "version": (run.manifest.get("versions") or {}).get("harmonic-flexspline-fea", "?"),
        "failed": failed,
        "n_cases": len(run.cases),
        "missing": missing,
        "two_d": two_d,
        "not_run_2d": NOT_RUN_2D,
        "findings": _findings(run) if two_d else _findings_3d(run),
        "generator": f"{fe.get('generator', '?')} (prescribed bore shape w = w0 cos 2phi)",
        "segment_teeth": fe.get("teeth", "?"),
        "segment_teeth_3d": fe3d.get("teeth") or fe.get("teeth", "?"),
        "omitted": inputs.OMITTED if two_d else inputs.OMITTED_3D,
        "t_gear": inputs.gear_table(run),
        "t_profile_inputs": inputs.profile_table(run),
        "t_fe": inputs.fe_table(run),
        "t_geometry": inputs.geometry_table(run),
        "t_manifest": inputs.versions_table(run),
        "fig_profiles": figures.fig_profiles(run),
        "t_3d": threed.threed_table(run),
        "errors_3d": threed.errors_3d(run),
        "physics_3d": threed.physics_3d(run),
        "fig_fillet_3d": threed.fig_fillet_line(run),
        "pictures_3d": pictures_3d or {"clim": {}, "items": [], "notes": []},
        "clims_3d": [
            (LOAD_CASE_LABELS[lc], f"{lo:g} to {hi:g} MPa")
            for lc, (lo, hi) in (pictures_3d or {}).get("clim", {}).items()
        ],
        "t_engagement": engagement.engagement_table(run),
        "t_clash": engagement.clash_table(run),
        "interfering": engagement.interfering_cases(run),
        "fig_backlash": engagement.backlash_figure(run),
        "engagement_pictures": engagement.case_pictures(run),
        "validation_intro": VALIDATION_INTRO,
        "stiffness_comment": STIFFNESS_COMMENT,
        "thin_ring_comment": THIN_RING_COMMENT,
        "references": references([c.family for c in run.cases]),
    }
    if two_d:
        say(CONTEXT_PARTS[1])
    out.update(_context_2d(run, pictures, clims) if two_d else _CONTEXT_2D_ABSENT)
    say(CONTEXT_PARTS[2])
    out.update(verdict.verdict_context(run))
    say(CONTEXT_PARTS[3])
    out.update(contact.contact_context(run))
    return out


#: The parts of :func:`context` in the order ``progress`` hears them (the 2D one only
#: when the run has 2D results).
CONTEXT_PARTS = (
    "inputs, geometry, engagement",
    "2D results: root stress, ring cycle, convergence, validation",
    "fatigue verdict and ranking",
    "load sharing from contact",
)


def _status(manifest: dict) -> str:
    """The run's status as the report shows it: a report built during the run (status
    "writing report", written by this process) shows the cases' outcome, which is final
    by then; the same status read later (``report DIR``) means the run died while writing
    its report."""
    return inputs.run_status(manifest)


#: The 2D parts of :func:`context` in a 3D-only run (the template shows "not run" instead).
_CONTEXT_2D_ABSENT = {
    "physics": [],
    "t_root": None,
    "fig_bars": None,
    "clims": [],
    "pictures": [],
    "picture_notes": [],
    "fig_root": None,
    "has_ring": False,
    "fig_cycle": None,
    "t_cycle": None,
    "cycle_notes": [],
    "stiffness_definition": "not recorded",
    "t_stiffness": None,
    "t_convergence": None,
    "fig_convergence": None,
    "t_iso": None,
    "fig_validation": None,
    "validation_comments": [],
    "t_thin_ring": None,
    "t_ring_check": None,
    "magnitude_note": "",
    "t_paper": None,
    "claims": [],
}


def _context_2d(run: RunData, pictures: dict, clims: list) -> dict:
    """The parts of :func:`context` made from the 2D segment and ring results."""
    return {
        "physics": _physics(run),
        "t_root": tables.root_stress_table(run),
        "fig_bars": charts.fig_root_bars(run),
        "clims": clims,
        "pictures": pictures["items"],
        "picture_notes": pictures["notes"],
        "fig_root": figures.fig_root_profiles(run),
        "has_ring": any(c.record.has_ring for c in run.ok_cases),
        "fig_cycle": figures.fig_cycle(run),
        "t_cycle": tables.cycle_table(run),
        "cycle_notes": _cycle_notes(run),
        "stiffness_definition": _stiffness_definition(run),
        "t_stiffness": tables.stiffness_table(run),
        "t_convergence": tables.convergence_table(run),
        "fig_convergence": charts.fig_convergence(run),
        "t_iso": validation.iso_lewis_table(run),
        "fig_validation": charts.fig_validation_bars(run),
        "validation_comments": validation.iso_lewis_comments(run),
        "t_thin_ring": validation.thin_ring_table(run),
        "t_ring_check": tables.ring_check_table(run),
        "magnitude_note": paper.magnitude_note(run),
        "t_paper": paper.paper_table(run),
        "claims": paper.stress_claims(run) + paper.ratio_claims(run),
    }


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("pipeline.report", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


#: The report's figures by their drawing time on the default comparison (s, 2026-12-22):
#: the tasks are handed out longest first, so that two workers finish together.
TASK_SECONDS = {
    "fig_per_torque": 0.66,
    "fig_convergence": 0.51,
    "pictures": 0.46,  # each case's
    "fig_root_profiles": 0.45,
    "fig_cycle": 0.28,
    "fig_haigh": 0.26,
    "fig_profiles": 0.24,
    "fig_load_distribution": 0.19,
    "fig_windup": 0.18,
    "fig_teeth_in_contact": 0.18,
    "fig_validation_bars": 0.16,
    "fig_root_bars": 0.15,
    "backlash_figure": 0.10,
    "fig_fillet_line": 0.0,
}


def render_tasks(run: RunData, plan: tuple | None = None) -> list[tuple[str, object]]:
    """Every 2D figure and stress picture of the report as named tasks for
    :func:`pipeline.report.parallel.prerender`, the longest first (:data:`TASK_SECONDS`;
    they are handed out in this order).  ``plan``: the stress pictures'
    :func:`~pipeline.report.pictures.picture_plan`, if already read."""
    import functools

    figs = [engagement.backlash_figure, verdict.fig_haigh, threed.fig_fillet_line, figures.fig_profiles]
    if run.two_d:
        figs += [
            charts.fig_convergence,
            figures.fig_root_profiles,
            figures.fig_cycle,
            charts.fig_validation_bars,
            charts.fig_root_bars,
        ]
    tasks = contact.figure_tasks(run) + [(f.task_name, functools.partial(f.draw, run)) for f in figs]
    if run.two_d:
        tasks += picture_tasks(picture_plan(run) if plan is None else plan)
    return sorted(tasks, key=lambda t: -TASK_SECONDS.get(t[0].split(":")[0], 0.3))


def build_report(folder: str | Path, *, progress=None, jobs: int | None = None) -> Path:
    """Build ``<folder>/report.html`` from a finished results folder.

    Parameters
    ----------
    folder : path
        A folder written by ``run`` (``summary.json``, case folders ...).
    progress : callable, optional
        ``progress(text)`` hears each part of the build as it starts: "reading results",
        "figures and stress pictures", "3D stress pictures" (with a 3D segment), the parts
        of :func:`context` (:data:`CONTEXT_PARTS`) and "writing html".
    jobs : int, optional
        Processes rendering the figures (:mod:`pipeline.report.parallel`); default one
        per core (``HARMONIC_FEA_REPORT_JOBS``).

    Returns
    -------
    Path
        The written report.

    Raises
    ------
    pipeline.report.data.ReportInputError
        The folder is missing or incomplete.
    pipeline.errors.OutputError
        The report cannot be written.
    """
    say = progress or (lambda _s: None)
    t0 = time.perf_counter()
    say("reading results")
    run = read_run(folder)
    say("figures and stress pictures")
    plan = picture_plan(run) if run.two_d else None
    tasks = render_tasks(run, plan)
    with parallel.prerender(tasks, jobs) as workers:
        t_figures = time.perf_counter() - t0
        pictures = render_pictures(run, plan) if run.two_d else {"clim": {}, "items": [], "notes": []}
        pictures_3d, extra = None, ""
        if threed.has_3d(run):
            say("3D stress pictures")
            t1 = time.perf_counter()
            pictures_3d = render_pictures_3d(run)
            t_3d = time.perf_counter() - t1
            extra = f", 3D pictures {t_3d:.1f} s"
            logger.info("3D stress pictures rendered in %.1f s", t_3d)
        ctx = context(run, pictures, pictures_3d, progress=say)
    ctx["build_time"] = (
        f"{time.perf_counter() - t0:.1f} s (figures and 2D stress pictures {t_figures:.1f} s, "
        f"{len(tasks)} tasks on {workers} process(es){extra})"
    )
    say("writing html")
    html = _environment().get_template("report.html.j2").render(**ctx)
    total = time.perf_counter() - t0
    out = run.folder / artifacts.REPORT_HTML
    try:
        artifacts.write_text_atomic(out, html)
    except OSError as exc:
        raise OutputError(f"cannot write {out}: {exc}") from None
    logger.info("report %s written in %.1f s (figures %.1f s)", out, total, t_figures)
    return out
