"""Result tables: root stress, stiffness, convergence, stress cycle, segment vs ring."""

from __future__ import annotations

from pipeline.fe.load_cases import COMBINED
from pipeline.report.data import LOAD_CASE_LABELS, CaseData, RunData, load_cases_of
from pipeline.report.fmt import Table, failed_cell, num, stress_cell
from pipeline.report.records import LevelRecord

#: Catalogue drive for orientation (docs/theory.md section 6): HFUC-32-100, d about 81.3 mm.
CATALOGUE_K3_N_M_PER_RAD = 1.2e5
CATALOGUE_PITCH_DIAMETER_MM = 81.28


def case_stress(table: Table, case: CaseData, load_case: str):
    """Cell for one case's root stress (max tension: number ± error, 'not converged' or 'failed')."""
    if not case.ok:
        return failed_cell(table, case.row)
    e = case.record.root_stress[load_case]
    cell = stress_cell(
        table,
        e.max_tension_mpa,
        e.max_tension_error_mpa,
        {"converged": e.convergence.converged, "reason": e.convergence.reason},
        f"{case.name}, {LOAD_CASE_LABELS[load_case]}",
    )
    flags = case.record.model_range_flags
    if flags and e.max_tension_mpa is not None:
        text = cell["text"] if isinstance(cell, dict) else cell
        mark = table.note(f"{case.name}: outside the model's range: " + "; ".join(flags))
        return {"text": f"{text} (OUTSIDE model range {mark})", "cls": "nc"}
    return cell


def root_stress_table(run: RunData) -> Table:
    """Central-tooth root stress (max principal) per case and load case, with location."""
    t = Table(
        "Root stress of the segment's central tooth: maximum principal stress over both root "
        "sides, finest mesh, ± the error estimate of the refinement study (Richardson, section 5).",
        [
            "case",
            "family",
            *(f"{LOAD_CASE_LABELS[c]} [MPa]" for c in run.load_cases),
            "combined: side",
            "combined: segment",
            "combined: radius [mm]",
            "combined: surface normal vs tooth axis [deg]",
        ],
        tid="tab-root-stress",
    )
    for case in run.cases:
        cells = [case.name, case.family, *(case_stress(t, case, c) for c in run.load_cases)]
        if case.ok:
            at = case.record.root_stress[COMBINED].max_tension_at
            cells += [
                at.side,
                at.segment,
                num(at.radius_mm, ".4f"),
                num(at.normal_angle_deg, ".1f"),
            ]
        else:
            cells += ["–"] * 4
        t.rows.append(cells)
    return t


def stiffness_table(run: RunData) -> Table:
    """Central-tooth stiffness and the mesh torsional stiffness built from it."""
    t = Table(
        "Tooth and mesh stiffness (tooth load case only). Definition (metrics.json): see the text. "
        f"Catalogue HFUC-32-100 K3 = {CATALOGUE_K3_N_M_PER_RAD:.2g} N m/rad is the whole drive "
        "(cup, bearing, CS included), shown for orientation where the size matches.",
        [
            "case",
            "force per width F_n/b [N/mm]",
            "deflection along the force line [µm]",
            "tooth stiffness k [N/(mm µm)]",
            "mesh torsional stiffness K [N m/rad]",
            "K / catalogue K3 [-]",
        ],
        tid="tab-stiffness",
    )
    for case in run.cases:
        if not case.ok:
            t.rows.append([case.name, failed_cell(t, case.row), "–", "–", "–", "–"])
            continue
        st = case.record.stiffness
        centre = case.record.root_stress[COMBINED].max_tension_at.tooth
        tooth = next((s for s in st.teeth if s.tooth == centre), None) if st else None
        k_mesh = st.mesh_torsional_n_m_per_rad if st else None
        d = (case.geometry.pitch_radius_mm if case.geometry else 0) * 2
        ratio = (
            k_mesh / CATALOGUE_K3_N_M_PER_RAD
            if k_mesh and abs(d - CATALOGUE_PITCH_DIAMETER_MM) < 0.1 * CATALOGUE_PITCH_DIAMETER_MM
            else None
        )
        t.rows.append(
            [
                case.name,
                num(tooth.force_per_width_n_per_mm if tooth else None, ".4g"),
                num(tooth.deflection_um if tooth else None, ".4g"),
                num(st.central_tooth_n_per_mm_um if st else None, ".4g"),
                num(k_mesh, ".3e"),
                num(ratio, ".3g") if ratio is not None else "size differs",
            ]
        )
    return t


def convergence_table(run: RunData) -> Table:
    """Refinement study of the central-tooth max principal stress, per case and load case."""
    t = Table(
        "Mesh refinement study of the central-tooth maximum principal stress (mesh size halves "
        "from level to level). The per-level values are the evidence for the verdict; only a "
        "converged value is reported elsewhere.",
        [
            "case",
            "load case",
            "size factors [-]",
            "DOFs per level [-]",
            "fillet h/rho per level [-]",
            "max principal per level, coarse to fine [MPa]",
            "observed order p [-]",
            "Richardson estimate [MPa]",
            "error estimate [MPa]",
            "verdict",
            "reason",
        ],
        tid="tab-convergence",
    )
    for case in run.cases:
        if not case.ok:
            t.rows.append([case.name, "all", failed_cell(t, case.row), *(["–"] * 8)])
            continue
        levels = case.record.levels
        sizes = " / ".join(num(lv.size_factor, "g") for lv in levels)
        dofs = " / ".join(num(lv.dofs, ".0f") for lv in levels)
        resolution = _resolution_cell(t, case.name, levels)
        for lc in run.load_cases:
            conv = case.record.root_stress[lc].convergence
            ok = conv.converged
            t.rows.append(
                [
                    case.name,
                    LOAD_CASE_LABELS[lc],
                    sizes,
                    dofs,
                    resolution,
                    " / ".join(num(v, ".1f") for v in conv.levels),
                    num(conv.order, ".2f"),
                    num(conv.extrapolated, ".1f") if ok else {"text": "not converged", "cls": "nc"},
                    num(conv.error_estimate, ".2g") if ok else "–",
                    {"text": "converged", "cls": "ok"} if ok else {"text": "not converged", "cls": "nc"},
                    conv.reason or "–",
                ]
            )
    return t


def _resolution_cell(t: Table, case_name: str, levels: tuple[LevelRecord, ...]):
    """Corner element size / smallest fillet radius per level; 'NOT resolved' marked."""
    res = [lv.resolution for lv in levels]
    if not any(res):
        return "–"
    text = " / ".join(
        (num(r.size_over_radius, ".2g") + ("" if r.resolved else " (NOT resolved)")) if r else "–"
        for r in res
    )
    if all(r is None or r.resolved for r in res):
        return text
    rho = next((r.min_fillet_radius_mm for r in res if r and r.min_fillet_radius_mm), None)
    note = t.note(
        f"{case_name}: a level whose root-fillet elements exceed half the smallest fillet radius"
        + (f" ({1e3 * rho:.3g} µm)" if rho else "")
        + " does not resolve the fillet; such a level is never part of a converged series"
    )
    return {"text": f"{text} {note}", "cls": "nc"}


def _ring_trusted(case: CaseData) -> bool:
    """Ring numbers are single-mesh: trusted only where the segment study converged."""
    rs = case.record.root_stress
    return COMBINED in rs and rs[COMBINED].convergence.converged


def cycle_table(run: RunData) -> Table | None:
    """Stress cycle over one WG revolution at the tracked root point (whole-ring model)."""
    with_ring = [c for c in run.ok_cases if c.record.has_ring]
    if not with_ring:
        return None
    t = Table(
        "Stress cycle over one wave-generator revolution at the critical root point of the combined "
        "case (surface-tangent stress, the only stress on a free surface in 2D; whole-ring model, "
        "one mesh). mean = (max + min)/2, amplitude = (max - min)/2.",
        [
            "case",
            "side",
            "load case",
            "tracked point radius [mm]",
            "max [MPa]",
            "min [MPa]",
            "mean [MPa]",
            "amplitude [MPa]",
            "stress ratio min/max [-]",
        ],
        tid="tab-cycle",
    )
    for case in with_ring:
        trusted = _ring_trusted(case)
        cycle = case.record.cycle  # load case -> side -> cycle, as the ring stage tracked them
        for side in ("drive", "coast"):
            for lc in cycle:
                c = cycle[lc][side]
                res = case.record.ring_resolution
                if res is not None and not res.cycle_resolved:
                    bad = res.coarse if res.fine.resolved else res.fine
                    mark = t.note(
                        f"{case.name}: unresolved - the cycle is read on every tooth of the ring, and the teeth "
                        f"outside the region of interest mesh the {1e3 * bad.min_fillet_radius_mm:.3g} µm fillet "
                        f"with {1e3 * bad.corner_size_mm:.3g} µm elements (h/rho {bad.size_over_radius:.2g} > "
                        "0.5): one unresolved level with no convergence check; not reported (on the seed CTC "
                        "the floored teeth read the cycle amplitude 1.0 to 2.3 % above the resolved ring). "
                        '[fe] ring_coarse_fillet = "resolve" (the default) meshes those fillets finer.'
                    )
                    vals = [{"text": f"unresolved {mark}", "cls": "nc"}] * 5
                elif not trusted:
                    mark = t.note(
                        f"{case.name}: the segment's combined root stress did not converge (see the convergence table, section 5); "
                        "the single-mesh ring values at the same point are not reported."
                    )
                    vals = [{"text": f"not converged {mark}", "cls": "nc"}] * 5
                else:
                    ratio = c.min_mpa / c.max_mpa if c.max_mpa else None
                    vals = [num(v, ".1f") for v in (c.max_mpa, c.min_mpa, c.mean_mpa, c.amplitude_mpa)]
                    vals.append(num(ratio, ".2f"))
                t.rows.append([case.name, side, LOAD_CASE_LABELS[lc], num(c.radius_mm, ".4f"), *vals])
    return t


def ring_check_table(run: RunData) -> Table | None:
    """Segment central tooth vs whole-ring tooth 0 at the same WG position (cut-face check)."""
    with_ring = [c for c in run.ok_cases if c.record.has_ring]
    if not with_ring:
        return None
    t = Table(
        "Check of the segment's cut-face conditions: central-tooth root stress of the 5-tooth "
        "segment (finest level) against tooth 0 of the whole-ring model at the same WG position "
        "(ring mesh: one level, coarser away from the region of interest).",
        ["case", "load case", "segment [MPa]", "whole ring [MPa]", "difference ring - segment [%]"],
        tid="tab-ring-check",
    )
    for case in with_ring:
        for lc in load_cases_of([case]):
            seg = case.record.root_stress[lc].max_tension_mpa
            ring = case.row.get(f"ring_tooth0_{lc}_max_tension_mpa")
            cell = case_stress(t, case, lc)
            if seg is None:
                t.rows.append(
                    [case.name, LOAD_CASE_LABELS[lc], cell, {"text": "not reported", "cls": "nc"}, "–"]
                )
                continue
            diff = 100 * (ring - seg) / seg if ring is not None else None
            t.rows.append([case.name, LOAD_CASE_LABELS[lc], cell, num(ring, ".1f"), num(diff, "+.1f")])
    return t
