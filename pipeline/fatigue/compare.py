"""The profiles of one run side by side: rankings with their errors and a "why" each.

Works on the run's summary rows alone (``summary.json`` ``cases``), so the CLI, the
summary and the report say the same thing from the same numbers.
"""

from __future__ import annotations

import numpy as np

from pipeline.fatigue.ranking import Entry, Ranking, rank

#: Accuracy of the generated tooth outline against an independent cut-blank
#: construction, as a fraction of the module (README "generation" row): two flanks
#: make the backlash's error estimate.
OUTLINE_ACCURACY_PER_MODULE = 1e-4

#: Relative uncertainty of a wind-up stiffness from the contact method, beyond the mesh:
#: the CalculiX contact cross-check (``benchmarks/calculix_contact.py``, an independent
#: node-to-surface penalty formulation on the same ring mesh and CS polyline) agrees on the
#: torsional mesh stiffness between 20 and 40 N m to +1.0 %.  Two profiles whose wind-up
#: stiffnesses differ by less than that are not told apart by the method, however small
#: their discretisation errors (the two CTCs of the default comparison differ by 0.04 %).
WINDUP_METHOD_REL = 0.01

#: Relative uncertainty of a wind-up stiffness from the cup stand-in, as it moves one
#: profile against another: ``bench_contact.py configs/compare.toml --cup-modal 24
#: --cup-held`` (docs/theory.md section 10) solved the five default profiles with the modal
#: cup's open end free and held round, the two sides of the cup's edge stiffness.  The held
#: end raises every mesh + rim wind-up stiffness by 19-30 %, a shift common to all profiles
#: that does not reorder them; among the four profiles within 4 % of each other the ratio
#: held / free spans 1.192-1.225, and their order changed between the two.  Half that
#: differential spread, 1.7 %, is each value's share: two profiles closer than the cup
#: model can tell apart are not ranked.  (The root-stress order was the same under every
#: cup stand-in tried, uniform x 0.1 / 1 / 10 and modal free / held: no such term there.)
WINDUP_CUP_REL = 0.017

#: (quantity label, value column, error column or None, better)
QUANTITIES = (
    ("root stress, combined [MPa]", "combined_max_tension_mpa", "combined_max_tension_error_mpa", "lower"),
    ("fatigue safety factor [-]", "fatigue_safety", "fatigue_safety_error", "higher"),
    (
        "tooth stiffness [N/(mm µm)]",
        "tooth_stiffness_n_per_mm_um",
        "tooth_stiffness_error_n_per_mm_um",
        "higher",
    ),
    ("|backlash| at the major axis [µm]", "backlash_abs_um", "backlash_error_um", "lower"),
)

#: Ranked first when any case ran the contact stage (:mod:`pipeline.stages.contact`):
#: the worst tooth root stress from contact at the rated torque, its fatigue factor and
#: the wind-up (mesh + rim) secant stiffness.  Errors: the root stress's is the segment's
#: discretisation error at the same element sizes; the stiffness's combines (root sum of
#: squares) the central tooth stiffness's relative Richardson error applied to the wind-up
#: value (same mesh rules: discretisation) with :data:`WINDUP_METHOD_REL` (the contact
#: method itself) and, for the stiffness, :data:`WINDUP_CUP_REL` (the cup stand-in); the
#: rigid CS is not covered (docs/theory.md section 10: it moves the profiles alike).
CONTACT_QUANTITIES = (
    (
        "root stress from contact, rated torque [MPa]",
        "contact_max_root_stress_mpa",
        "contact_max_root_stress_error_mpa",
        "lower",
    ),
    (
        "fatigue safety factor from contact [-]",
        "contact_fatigue_safety",
        "contact_fatigue_safety_error",
        "higher",
    ),
    (
        "wind-up stiffness from contact, mesh + rim [N m/rad]",
        "contact_windup_mesh_rim_stiffness_n_m_per_rad",
        "contact_windup_error_n_m_per_rad",
        "higher",
    ),
)


def _value(row: dict, key: str | None):
    if key is None or row.get("status") != "ok":
        return None
    if key == "backlash_abs_um":
        b = row.get("engagement_backlash_at_major_axis_mm")
        return None if b is None else abs(b) * 1e3
    if key == "contact_windup_error_n_m_per_rad":
        k, ek = row.get("tooth_stiffness_n_per_mm_um"), row.get("tooth_stiffness_error_n_per_mm_um")
        kw = row.get("contact_windup_mesh_rim_stiffness_n_m_per_rad")
        if not k or ek is None or kw is None:
            return None
        return abs(kw) * float(np.sqrt((ek / k) ** 2 + WINDUP_METHOD_REL**2 + WINDUP_CUP_REL**2))
    if key == "backlash_error_um":
        m = row.get("module_mm")
        return None if m is None else 2 * OUTLINE_ACCURACY_PER_MODULE * m * 1e3
    v = row.get(key)
    return None if v is None or v != v else float(v)  # NaN: not ranked


def contact_ran(rows: list[dict]) -> bool:
    """True when any case has contact numbers (then the ranking leads with them)."""
    return any(r.get("contact_max_root_stress_mpa") is not None for r in rows)


def rankings(rows: list[dict]) -> list[Ranking]:
    """One :class:`~pipeline.fatigue.ranking.Ranking` per quantity: :data:`CONTACT_QUANTITIES`
    first when contact ran (:func:`contact_ran`), then :data:`QUANTITIES` (the kinematic model's)."""
    out = []
    quantities = (CONTACT_QUANTITIES if contact_ran(rows) else ()) + QUANTITIES
    for label, vkey, ekey, better in quantities:
        entries = []
        for r in rows:
            v, e = _value(r, vkey), _value(r, ekey)
            entries.append(Entry(r["case"], v if e is not None else None, e))  # no error: not ranked
        out.append(rank(label, entries, better))
    return out


def why(row: dict, rows: list[dict]) -> str:
    """A short reason for a profile's standing, from its numbers beside the run's others."""
    if row.get("status") != "ok":
        return f"failed: {row.get('error', 'no error message')}"
    parts = []
    rho, m = row.get("min_fillet_radius_mm"), row.get("module_mm")
    others = [r.get("min_fillet_radius_mm") for r in rows if r.get("status") == "ok"]
    others = [x for x in others if x is not None]
    if rho is not None and m:
        txt = f"smallest root fillet radius {rho * 1e3:.3g} µm ({rho / m:.3g} m)"
        if len(others) > 1:
            txt += (
                ", the run's largest"
                if rho == max(others)
                else (", the run's smallest" if rho == min(others) else "")
            )
        parts.append(txt)
    wg, comb = row.get("wave_generator_max_tension_mpa"), row.get("combined_max_tension_mpa")
    if wg is not None and comb:
        parts.append(f"WG ring bending {100 * wg / comb:.0f} % of the combined root stress")
    elif comb is None and "combined_max_tension_mpa" in row:
        parts.append("combined root stress not converged (no factor)")
    if row.get("contact_teeth_drive") is not None:
        parts.append(
            f"{row['contact_teeth_drive']} teeth in contact on the drive side at the rated torque "
            f"(contact; peak tooth force {row['contact_peak_tooth_force_n']:.0f} N)"
        )
    n = row.get("engagement_teeth_engaged")
    if n is not None:
        parts.append(f"{n} teeth engaged (kinematics, whole ring)")
    if row.get("fatigue_status") == "ok":
        parts.append(
            f"fatigue set by the {row['critical_side']} root at phi = {row['critical_phi_deg']:.0f}° "
            f"(sigma_a {row['critical_alternating_mpa']:.0f}, sigma_m {row['critical_mean_mpa']:.0f} MPa)"
        )
    if row.get("contact_critical_tooth") is not None:
        parts.append(
            f"contact fatigue set by the {row['contact_critical_side']} root of tooth "
            f"{row['contact_critical_tooth']} at phi = {row['contact_critical_phi_deg']:.0f}° "
            f"(sigma_a {row['contact_critical_alternating_mpa']:.0f}, "
            f"sigma_m {row['contact_critical_mean_mpa']:.0f} MPa)"
        )
    return "; ".join(parts) + "." if parts else "no numbers to explain it."


def ranking_dict(rows: list[dict]) -> dict:
    """Rankings and reasons as plain values (for summary.json)."""
    return {
        "rule": "A ranks ahead of B when better by more than the sum of their error estimates; otherwise no ranking",
        "basis": (
            "contact: ranked first on the root stress and wind-up stiffness from the whole-ring contact solution; "
            "the kinematic load-sharing model's quantities follow"
            if contact_ran(rows)
            else "kinematic load-sharing model (contact not run)"
        ),
        "quantities": [
            {
                "quantity": rk.quantity,
                "better": rk.better,
                "ranks": {e.name: rk.label(e.name) for e in rk.entries},
                "values": {e.name: e.value for e in rk.entries},
                "errors": {e.name: e.error for e in rk.entries},
                "no_ranking_pairs": [list(p) for p in rk.ties],
                "sentence": rk.sentence(),
            }
            for rk in rankings(rows)
        ],
        "why": {r["case"]: why(r, rows) for r in rows},
    }
