"""The report's verdict section: material, fatigue and yield factors per profile, the
Haigh diagram, the ranking with its uncertainty and a "why" per profile.

Reads ``metrics.json`` ``fatigue`` of each case (:mod:`pipeline.fatigue.stage`) and the
summary rows (:mod:`pipeline.fatigue.compare`); one data function, :func:`verdict_context`,
feeds the template block ``verdict.html.j2``.
"""

from __future__ import annotations

from pipeline.fatigue import criteria
from pipeline.fatigue.compare import rankings, why
from pipeline.fatigue.ranking import NO_RANKING
from pipeline.fatigue.verdict import LOAD_STATE_NAMES
from pipeline.layout import adjust
from pipeline.report.data import RunData
from pipeline.report.figures import DPI, case_colors, subplots, to_base64
from pipeline.report.fmt import Table, num
from pipeline.report.parallel import prerendered
from pipeline.report.records import FatigueFactors, FatigueRecord, Material

NOT_CONVERGED = "not converged"


def _fatigue(run: RunData) -> dict[str, FatigueRecord]:
    return {c.name: c.record.fatigue for c in run.ok_cases if c.record.fatigue is not None}


def material_table(run: RunData) -> Table | None:
    """Material, its source and condition, and the endurance-limit factors (one row per distinct material)."""
    fat = _fatigue(run)
    if not fat:
        return None
    t = Table(
        "Material and modified endurance limit S_e = k_a k_b k_c k_d k_e k_f S_e' (Marin). The strengths "
        "are the named standard's minimum values for the stated condition.",
        [
            "material",
            "condition",
            "source",
            "E [MPa]",
            "S_ut [MPa]",
            "S_y [MPa]",
            "S_e' [MPa]",
            "k_a surface",
            "k_b size",
            "k_c load",
            "k_d temp.",
            "k_e reliab.",
            "k_f peening",
            "S_e [MPa]",
        ],
        tid="tab-material",
    )
    seen = set()
    for v in fat.values():
        m, f = v.material, v.endurance_factors
        key = (m.designation, round(v.endurance_limit_mpa, 6))
        if key in seen:
            continue
        seen.add(key)
        t.rows.append(
            [
                m.designation,
                m.condition,
                _source_cell(t, m),
                num(m.youngs_modulus_mpa, ".0f"),
                num(m.ultimate_strength_mpa, ".0f"),
                num(m.yield_strength_mpa, ".0f"),
                f"{num(m.endurance_limit_mpa, '.0f')} {t.note(m.endurance_basis)}",
                num(f.surface_ka, ".3f"),
                num(f.size_kb, ".3f"),
                num(f.load_kc, ".2f"),
                num(f.temperature_kd, ".2f"),
                num(f.reliability_ke, ".3f"),
                num(f.miscellaneous_kf, ".2f"),
                num(v.endurance_limit_mpa, ".0f"),
            ]
        )
    t.note(
        "k_a: Shigley Table 6-2 for the configured finish; k_b: equivalent diameter 0.808 sqrt(s b) of the rim "
        "section s x b (1 below the fit's 2.79 mm); k_c = 1 in bending; k_d = 1 at room temperature; k_e = 1 - "
        "0.08 z for the configured reliability; k_f: shot peening, a tested value (1 = no benefit claimed)."
    )
    return t


def _source_cell(t: Table, m: Material):
    """The source, marked when its strengths were not checked against a copy of it."""
    check = m.verification
    if not check:
        return m.source
    if not check.startswith("NOT verified"):
        return f"{m.source} {t.note(check)}"
    return {"text": f"{m.source} (strengths NOT verified {t.note(check)})", "cls": "nc"}


def _factor(f: FatigueFactors) -> str:
    return f"{f.fatigue_safety:.2f} ± {num(f.fatigue_safety_error, '.2f')}"


def verdict_table(run: RunData) -> Table | None:
    """Per profile: safety factors by the three criteria, yield, critical tooth and angle."""
    fat = _fatigue(run)
    if not fat:
        return None
    crit = next(iter(fat.values())).criterion
    t = Table(
        f"Fatigue (rated torque) and yield (peak torque) safety factors of the tooth root, critical point of the "
        f"whole ring. Chosen criterion: {criteria.CRITERION_NAMES[crit]}; ± is the factor's error from the "
        "stresses' error (mesh level against the Richardson extrapolation, plus the ring cycle's 1.5 % of its "
        "amplitude).",
        [
            "case",
            f"n fatigue, {criteria.CRITERION_NAMES[crit]} [-]",
            "n Goodman [-]",
            "n Gerber [-]",
            "n ASME elliptic [-]",
            "n yield, peak [-]",
            "critical tooth (side)",
            "phi at max [deg]",
            "sigma_a [MPa]",
            "sigma_m [MPa]",
            "n fatigue, no load [-]",
            "n fatigue, peak [-]",
        ],
        tid="tab-verdict",
    )
    for c in run.cases:
        if not c.ok:
            t.rows.append([c.name, {"text": "failed", "cls": "fail"}, *[""] * 11])
            continue
        v = c.record.fatigue
        if v is None or not v.ok:
            reason = "not run" if v is None else (v.reason or v.status)
            cls = "nc" if v is not None and v.status == "not converged" else ""
            t.rows.append(
                [
                    c.name,
                    {"text": f"{v.status if v else 'not run'} {t.note(reason)}", "cls": cls},
                    *[""] * 11,
                ]
            )
            continue
        f = v.factors
        bc, cr, st = f.fatigue_safety_by_criterion, f.critical, f.states
        i = f.state_index()
        t.rows.append(
            [
                c.name,
                {"text": _factor(f), "cls": "fail" if f.fatigue_safety < 1 else ""},
                num(bc["goodman"], ".2f"),
                num(bc["gerber"], ".2f"),
                num(bc["asme_elliptic"], ".2f"),
                {"text": num(f.yield_safety, ".2f"), "cls": "fail" if f.yield_safety < 1 else ""},
                f"{cr.tooth} ({cr.side})",
                num(cr.phi_deg, ".1f"),
                num(cr.alternating_mpa, ".0f"),
                num(cr.mean_mpa, ".0f"),
                num(st["no_load"].fatigue_safety[crit][i], ".2f") if "no_load" in st else "–",
                num(st["peak"].fatigue_safety[crit][i], ".2f") if "peak" in st else "–",
            ]
        )
        for n in f.notes:
            t.note(f"{c.name}: {n}")
    return t


@prerendered("fig_haigh")
def fig_haigh(run: RunData) -> str | None:
    """Haigh diagram: the chosen criterion's line, Langer's yield line and every profile's critical point."""
    fat = {k: v.factors for k, v in _fatigue(run).items() if v.ok}
    if not fat:
        return None
    v0 = next(v for v in _fatigue(run).values() if v.ok)
    se, su, sy, crit = (
        v0.endurance_limit_mpa,
        v0.factors.ultimate_strength_mpa,
        v0.factors.yield_strength_mpa,
        v0.criterion,
    )
    colors = case_colors(run)
    fig, ax = subplots(figsize=(10.0, 5.6), dpi=DPI)
    sm, sa = criteria.criterion_line(crit, se, su, sy)
    ax.plot(sm, sa, "k-", lw=1.6, label=f"{criteria.CRITERION_NAMES[crit]} (n = 1)")
    lm, la = criteria.langer_line(sy)
    ax.plot(lm, la, color="0.45", ls="--", lw=1.2, label="Langer yield (n = 1)")
    contact = {
        c.name: c.record.fatigue_contact.factors
        for c in run.ok_cases
        if c.name in fat and c.record.fatigue_contact is not None and c.record.fatigue_contact.status == "ok"
    }
    mmin = min(
        0.0,
        *(min(v.states["rated"].mean_mpa) for v in fat.values()),
        *(v.critical.mean_mpa for v in contact.values()),
    )
    ax.plot([mmin, 0.0], [se, se], "k-", lw=1.6)  # compressive mean: S_e governs
    for k, (name, v) in enumerate(fat.items()):
        cr = v.critical
        ms = max(11 - 2 * k, 4)  # shrinking markers: profiles that coincide stay visible
        ax.plot(cr.mean_mpa, cr.alternating_mpa, "o", ms=ms, color=colors[name], label=f"{name}, rated")
        st = v.states
        i = v.state_index()
        if "peak" in st:
            ax.plot(
                st["peak"].mean_mpa[i],
                st["peak"].alternating_mpa[i],
                "^",
                ms=6,
                mfc="none",
                color=colors[name],
            )
        if "no_load" in st:
            ax.plot(
                st["no_load"].mean_mpa[i],
                st["no_load"].alternating_mpa[i],
                "s",
                ms=5,
                mfc="none",
                color=colors[name],
            )
    # the contact verdict's critical point (fixed root point, rated torque) beside the kinematic one
    for name, v in contact.items():
        cr = v.critical
        ax.plot(cr.mean_mpa, cr.alternating_mpa, "D", ms=7, color=colors[name], mfc="white", mew=1.6)
    ax.plot([], [], "k^", mfc="none", label="peak torque")
    ax.plot([], [], "ks", mfc="none", label="no load (WG only)")
    if contact:
        ax.plot([], [], "kD", mfc="white", mew=1.6, label="from contact, rated")
    ax.set_xlim(mmin - 0.05 * su, 1.02 * su)
    top = max(v.critical.alternating_mpa for v in (*fat.values(), *contact.values()))
    ax.set_ylim(0, 1.1 * max(sy, top))
    ax.set_xlabel("mean stress sigma_m [MPa]")
    ax.set_ylabel("alternating stress sigma_a [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right", framealpha=0.9)
    adjust(fig, left=0.75, right=0.2, bottom=0.6, top=0.2)  # fixed margins in inches, no tight_layout
    return to_base64(fig)


def ranking_table(run: RunData) -> tuple[Table, list[str]] | tuple[None, list[str]]:
    """Rank (value ± error) per quantity and profile, and the one-line verdict per quantity."""
    rows = [c.row for c in run.cases]
    if sum(c.ok for c in run.cases) < 2:
        return None, []
    rks = rankings(rows)
    t = Table(
        "Ranking with its uncertainty: a profile ranks ahead of another only when the difference exceeds the "
        "sum of their error estimates; otherwise they share a rank (=) and the pair has no ranking. Cells: "
        "rank, value ± error.",
        ["quantity", *[c.name for c in run.cases], "verdict"],
        tid="tab-ranking",
    )
    for rk in rks:
        spec = ".3f" if "backlash" in rk.quantity else ".4g"  # backlash near 0: fixed decimals
        cells = []
        for e in rk.entries:
            if e.value is None:
                cells.append({"text": "not ranked", "cls": "nc"})
            else:
                cells.append(f"{rk.label(e.name)}: {e.value:{spec}} ± {e.error:.2g}")
        t.rows.append([f"{rk.quantity} ({rk.better} is better)", *cells, rk.sentence().split(": ", 1)[1]])
    t.note(
        "Errors: root stress, Richardson estimate over the mesh levels; fatigue factor, from the stresses' "
        "error; tooth stiffness, Richardson estimate of the central tooth's stiffness; wind-up stiffness, that "
        "relative error combined with the contact method's 1 % (its agreement with an independent CalculiX "
        "contact solution); backlash, twice the outline "
        "accuracy 1e-4 m against the cut-blank construction. 'not ranked': failed, not converged or no error "
        "estimate."
    )
    return t, [rk.sentence() for rk in rks]


def summary_lines(run: RunData) -> list[str]:
    """Verdict lines for the report's summary: factors per profile and the rankings."""
    out = []
    fat = _fatigue(run)
    parts = []
    for name, v in fat.items():
        if v.ok:
            f, cr = v.factors, v.factors.critical
            parts.append(
                f"{name} {_factor(f)} (yield {f.yield_safety:.2f}; tooth {cr.tooth}, {cr.side} root, "
                f"phi {cr.phi_deg:.0f}°)"
            )
        else:
            parts.append(f"{name} {v.status}" + (f" ({v.reason})" if v.reason else ""))
    if parts:
        crit = criteria.CRITERION_NAMES[next(iter(fat.values())).criterion]
        out.append(
            f"Fatigue safety factor ({crit}, rated torque; yield at peak torque): " + ", ".join(parts) + "."
        )
    _t, sentences = ranking_table(run)
    out.extend(f"Ranking - {s}." for s in sentences)
    for c in run.ok_cases:
        out.extend(f"{c.name}: {w}." for w in c.record.mesh_warnings)
    return out


def verdict_context(run: RunData) -> dict:
    """Everything ``verdict.html.j2`` shows."""
    t_rank, sentences = ranking_table(run)
    fat = _fatigue(run)
    v0 = next(iter(fat.values()), None)
    return {
        "verdict_present": bool(fat),
        "t_material": material_table(run),
        "t_verdict": verdict_table(run),
        "fig_haigh": fig_haigh(run),
        "t_ranking": t_rank,
        "ranking_sentences": sentences,
        "no_ranking_word": NO_RANKING,
        "why": [{"case": c.name, "text": why(c.row, [d.row for d in run.cases])} for c in run.cases],
        "verdict_basis": v0.basis if v0 else "",
        "verdict_life": (
            f"{v0.life_hours:g} h at {v0.input_speed_rpm:g} r/min input: "
            f"{2 * 60 * v0.life_hours * v0.input_speed_rpm:.3g} root stress cycles (two per wave-generator "
            "turn), far beyond the S-N knee (about 1e6), so the endurance limit governs"
            if v0
            else ""
        ),
        "verdict_torques": (
            f"rated {v0.rated_torque_nm:g} N m (fe.torque_nm), peak {v0.peak_torque_nm:g} N m "
            f"(fatigue.peak_torque_factor = {v0.peak_torque_factor:g}); states: "
            + ", ".join(LOAD_STATE_NAMES.values())
            if v0
            else ""
        ),
    }
