"""Validation section: FE against Lewis, ISO 6336-3 method B and thin-ring theory.

Why differences are expected (docs/theory.md section 5): Lewis's parabola has no stress
concentration at the fillet, so FE / Lewis > 1; ISO's sigma_F0 is the like-for-like
estimate (a correct plane-stress FE comes out a few percent below it on a thick rim),
but it leaves out the rim (factor Y_B, applied separately for s_R / h_t < 1.2) and reads
the fillet radius at its 30 deg tangent only, so a sharp-corner micro-fillet elsewhere in
the root (the paper CTC tool's 2.7 um trochoid) is invisible to it.
"""

from __future__ import annotations

import math

from pipeline.fe.load_cases import TOOTH_LOAD, WAVE_GENERATOR
from pipeline.report.data import CaseData, RunData
from pipeline.report.fmt import Table, failed_cell, num
from pipeline.report.inputs import case_config, rim_thickness_mm, w0_mm
from pipeline.report.tables import case_stress


def rim_factor(s_r_mm: float | None, h_t_mm: float | None) -> float | None:
    """ISO 6336-3 rim thickness factor Y_B for external gears, [-].

    Parameters
    ----------
    s_r_mm, h_t_mm : float
        Rim thickness below the root and tooth height, mm.

    Returns
    -------
    float or None
        ``1.6 ln(2.242 h_t / s_R)`` for ``0.5 < s_R/h_t < 1.2``, 1 above; None below 0.5
        (outside the standard's range) or without data.
    """
    if not s_r_mm or not h_t_mm:
        return None
    ratio = s_r_mm / h_t_mm
    if ratio >= 1.2:
        return 1.0
    if ratio <= 0.5:
        return None
    return 1.6 * math.log(2.242 / ratio)


def _fe_tooth(case: CaseData) -> float | None:
    return case.record.root_stress[TOOTH_LOAD].max_tension_mpa if case.ok else None


def iso_lewis_table(run: RunData) -> Table:
    """FE tooth-load root stress against Lewis and ISO 6336-3 sigma_F0 per case."""
    t = Table(
        "FE tooth-load root stress (central tooth) against Lewis and ISO 6336-3 method B, all with "
        "the same nominal force F_t = T_i / R2 per unit width and the load at the FE contact radius. "
        "Y_B: ISO rim thickness factor from s_R / h_t (not part of sigma_F0).",
        [
            "case",
            "F_t/b [N/mm]",
            "FE tooth load [MPa]",
            "Lewis Y [-]",
            "Lewis F_t/(b m Y) [MPa]",
            "ISO Y_F [-]",
            "ISO Y_S [-]",
            "ISO sigma_F0 [MPa]",
            "FE/Lewis [-]",
            "FE/ISO [-]",
            "s_R/h_t [-]",
            "Y_B [-]",
            "FE/(ISO Y_B) [-]",
            "FE at ISO 30° point, drive [MPa]",
            "FE at 30° point / ISO [-]",
        ],
        tid="tab-iso-lewis",
    )
    for case in run.cases:
        if not case.ok:
            t.rows.append([case.name, failed_cell(t, case.row), *(["–"] * 13)])
            continue
        r, est = case.row, case.record.estimates
        s_r, h_t = rim_thickness_mm(run, case), case.geometry.tooth_height_mm if case.geometry else None
        yb = rim_factor(s_r, h_t)
        fe = _fe_tooth(case)
        iso = est.iso_sigma_F0_mpa
        iso30 = (case.record.root_stress[TOOTH_LOAD].iso30_point_mpa or {}).get("drive")
        t.rows.append(
            [
                case.name,
                num(est.ft_per_width_n_per_mm, ".4g"),
                case_stress(t, case, TOOTH_LOAD),
                num(est.lewis_Y_at_contact, ".4g"),
                num(est.lewis_stress_mpa, ".1f"),
                num(est.iso_YF_at_contact, ".4g"),
                num(est.iso_YS_at_contact, ".4g") + ("" if est.iso_qs_in_range else " (q_s out of range)"),
                num(iso, ".1f"),
                num(r.get("fe_over_lewis"), ".3f")
                if fe is not None
                else {"text": "not converged", "cls": "nc"},
                num(r.get("fe_over_iso"), ".3f")
                if fe is not None
                else {"text": "not converged", "cls": "nc"},
                num(s_r / h_t if s_r and h_t else None, ".2f"),
                num(yb, ".3f") if yb is not None else "outside range",
                num(fe / (iso * yb), ".3f") if fe is not None and iso and yb else "–",
                num(iso30, ".1f"),
                num(iso30 / iso if iso30 is not None and iso else None, ".3f"),
            ]
        )
    return t


def _iso_reasons(run: RunData, case: CaseData) -> list[str]:
    """Why FE/ISO leaves the thick-rim, smooth-fillet band for one case (sentences)."""
    p, est = case.geometry, case.record.estimates
    fe = _fe_tooth(case)
    out = []
    tooth = case.record.root_stress[TOOTH_LOAD]
    at = tooth.max_tension_at
    iso30 = (tooth.iso30_point_mpa or {}).get("drive")
    rho_min, rho_f = (p.min_fillet_radius_mm, p.iso_rhoF_mm) if p else (None, None)
    m = p.module_mm if p else 1.0
    if rho_min and rho_f and rho_min < 0.5 * rho_f:
        what = (
            "that sharp-corner micro-fillet (as with the paper CTC tool's 2.7 µm trochoid)"
            if rho_min < 0.05 * m
            else "the concentration of this tighter fillet, which lies away from its 30° point"
        )
        out.append(
            f"the fillet's smallest radius ({1e3 * rho_min:.3g} µm, {p.min_fillet_segment}) is well below "
            f"ISO's rho_F = {1e3 * rho_f:.3g} µm read at the 30° tangent, and the FE maximum sits where the "
            f"surface normal makes {num(at.normal_angle_deg, '.0f')}° with the tooth axis (60° at ISO's "
            f"30° tangent point): ISO's Y_S does not see {what}"
        )
    if iso30 is not None and est.iso_sigma_F0_mpa:
        out.append(
            f"at ISO's own critical point the FE gives {iso30:.1f} MPa, {iso30 / est.iso_sigma_F0_mpa:.2f} "
            "times sigma_F0"
        )
    s_r, h_t = rim_thickness_mm(run, case), p.tooth_height_mm if p else None
    yb = rim_factor(s_r, h_t)
    if yb is not None and yb > 1.0:
        out.append(
            f"the rim is thin (s_R/h_t = {s_r / h_t:.2f} < 1.2), which sigma_F0 leaves out; ISO's separate "
            f"rim factor Y_B = {yb:.2f} gives FE/(sigma_F0 Y_B) = {fe / (est.iso_sigma_F0_mpa * yb):.2f} "
            "(an empirical, conservative correction)"
        )
    elif yb is None and s_r and h_t:
        out.append(f"the rim is very thin (s_R/h_t = {s_r / h_t:.2f}, below the range of ISO's Y_B)")
    if not est.iso_qs_in_range:
        out.append(
            f"the notch parameter q_s = {num(p.iso_qs if p else None, '.2f')} (tip load) is outside ISO's "
            "1 <= q_s < 8, where Y_S is extrapolated"
        )
    return out


def iso_lewis_comments(run: RunData) -> list[str]:
    """One paragraph per case saying why FE differs from Lewis and ISO by what it does."""
    out = []
    for case in run.cases:
        if not case.ok:
            out.append(f"{case.name}: failed ({case.row.get('error', 'no message')}); no comparison.")
            continue
        fe, r = _fe_tooth(case), case.row
        if fe is None:
            conv = case.record.root_stress[TOOTH_LOAD].convergence
            lv = conv.levels
            rising = len(lv) >= 2 and lv[-1] > lv[-2] * 1.05
            why = (
                "A stress that keeps rising by several percent per refinement marks a re-entrant corner "
                "in the root, which neither Lewis nor ISO can represent."
                if rising
                else "The levels are still changing; more refinement is needed before a number can be given."
            )
            out.append(
                f"{case.name}: the FE tooth-load root stress did not converge ({conv.reason}), so no "
                f"FE/Lewis or FE/ISO ratio is given. {why}"
            )
            continue
        fl = r.get("fe_over_lewis") or float("nan")
        text = f"{case.name}: FE/Lewis = {fl:.2f}" + (
            ", above 1 as expected (Lewis's parabola has no stress concentration factor)."
            if fl > 1
            else ", not above 1, unusual for a notched root: check the Lewis load line."
        )
        fi = r.get("fe_over_iso") or float("nan")
        if 0.85 <= fi <= 1.02:
            text += (
                f" FE/ISO = {fi:.2f}, within the band expected for a smooth fillet on a thick rim (a correct "
                "plane-stress FE sits a few percent below sigma_F0, ISO's empirical Y_S being somewhat "
                "conservative)."
            )
        else:
            reasons = _iso_reasons(run, case)
            text += (
                f" FE/ISO = {fi:.2f}, outside the 0.85-1.02 band expected for a smooth fillet on a thick rim"
            )
            text += (
                (". Reasons: " + "; ".join(f"({i + 1}) {x}" for i, x in enumerate(reasons)) + ".")
                if reasons
                else "."
            )
        out.append(text)
    return out


def thin_ring_table(run: RunData) -> Table:
    """WG-only FE root stress against the thin-ring rim-face bending stress (DOMAIN 4)."""
    t = Table(
        "Wave-generator part against thin-ring theory: sigma_b = 3 E s w0 cos(2 phi) / (2 r_m^2) on the "
        "faces of a toothless rim of thickness s (plane stress; / (1 - nu^2) for plane strain), r_m = "
        "r_root - s/2. The FE root stress includes the fillet's concentration, so the ratio is an "
        "effective stress concentration factor of the toothed rim.",
        [
            "case",
            "s [mm]",
            "r_m [mm]",
            "w0 [mm]",
            "thin-ring sigma_b [MPa]",
            "FE WG only [MPa]",
            "FE / sigma_b [-]",
        ],
        tid="tab-thin-ring",
    )
    fe_cfg = run.config.get("fe", {})
    e, nu = fe_cfg.get("youngs_modulus_mpa", 206000.0), fe_cfg.get("poisson_ratio", 0.3)
    phi = math.radians(fe_cfg.get("position_deg", 0.0))
    for case in run.cases:
        s, w0 = rim_thickness_mm(run, case), w0_mm(run, case)
        r_root = case.geometry.root_radius_mm if case.geometry else None
        if not case.ok or not (s and w0 and r_root):
            cell = failed_cell(t, case.row) if not case.ok else "–"
            t.rows.append([case.name, cell, *(["–"] * 5)])
            continue
        r_m = r_root - s / 2
        sig = 3 * e * s * w0 * math.cos(2 * phi) / (2 * r_m**2)
        if fe_cfg.get("plane") == "strain":
            sig /= 1 - nu**2
        fe = case.record.root_stress[WAVE_GENERATOR].max_tension_mpa
        t.rows.append(
            [
                case.name,
                num(s, ".4g"),
                num(r_m, ".5g"),
                num(w0, ".4g"),
                num(sig, ".1f"),
                case_stress(t, case, WAVE_GENERATOR),
                num(fe / sig, ".2f") if fe is not None else {"text": "not converged", "cls": "nc"},
            ]
        )
    return t


def case_family(run: RunData, case: CaseData) -> str:
    """Profile family of a case (summary row, else the resolved config)."""
    return case.row.get("family") or case_config(run, case.name).get("profile", {}).get("family", "?")
