"""A case's summary row and its ``metrics.json`` content, built from typed stage results
in one place (the report reads both back through :mod:`pipeline.artifacts`)."""

from __future__ import annotations

import numpy as np

from pipeline.stages.case import CaseResult
from pipeline.stages.fe2d import FEResult
from pipeline.timing import solver_seconds

#: what the stiffness numbers mean (metrics.json ``stiffness.definition``)
STIFFNESS_DEFINITION = (
    "k = (F_n/b) / delta, delta = displacement along the force line of the tooth-axis point at the "
    "contact radius relative to the neutral-line point under the tooth, tooth load only (independent "
    "of the load patch; the local indentation under the patch is left to the contact model); "
    "K = 1 / sum s_i^2 / (k b a_i^2) over the loaded teeth with torque shares s_i and lever arms a_i "
    "(work-conjugate output rotation, every tooth as stiff as the central one); leaves out the cup, "
    "wave-generator bearing and circular spline compliance and the load-dependent contact pattern. "
    "Former values for comparison: *_flank_point_* (load-point displacement) and "
    "mesh_torsional.former_n_m_per_rad = N_engaged k_flank b R2^2 with N_engaged = {n:g} (both zones)."
)


def model_range_of(result: CaseResult) -> dict | None:
    """The 2D result's range check (:mod:`pipeline.fe.model_range`) with the yield check of
    the fatigue step's material (the default table material when the fatigue step did not run)."""
    res = result.segment.fe2d
    if res is None or "model_range" not in res.summary:
        return None
    from pipeline.fe.model_range import with_yield

    mat = (result.fatigue.verdict.get("material") if result.fatigue is not None else None) or {}
    if not mat:
        from pipeline.fatigue.config import FatigueConfig
        from pipeline.fatigue.stage import resolve_material

        m = resolve_material(FatigueConfig())
        mat = {
            "yield_strength_mpa": m.yield_strength_mpa,
            "designation": m.designation + " (default material)",
        }
    return with_yield(
        res.summary["model_range"],
        yield_strength_mpa=mat.get("yield_strength_mpa"),
        material=mat.get("designation", ""),
    )


def load_case_names(res: FEResult) -> list[str]:
    """Names of the 2D load cases, in the order they were solved."""
    return list(res.levels[-1].solution.u)


def case_metrics(result: CaseResult, *, stage_times_s: dict, wall_time_s: float) -> dict:
    """The content of a case's ``metrics.json`` (JSON-ready up to NumPy scalars)."""
    metrics: dict = {"case": result.case.name, "analyses": list(result.analyses)}
    res = result.segment.fe2d
    if res is not None:
        st = result.stiffness
        metrics.update(
            {
                "physics": res.physics,
                "levels": [
                    {
                        "size_factor": lv.refine,
                        "dofs": lv.dofs,
                        "quality": lv.quality,
                        "flags": list(lv.flags),
                        "resolution": dict(lv.resolution),
                        "timings_s": lv.timings,
                    }
                    for lv in res.levels
                ],
                "root_stress": {c: res.summary[c] for c in load_case_names(res)},
                "model_range": model_range_of(result),
                "stiffness": {
                    "teeth": res.summary["stiffness"],
                    "central_tooth_n_per_mm_um": st.central_tooth_n_per_mm_um,
                    "mesh_torsional_n_m_per_rad": st.mesh_torsional_n_m_per_rad,
                    "mesh_torsional": None if st.mesh_torsional is None else dict(st.mesh_torsional),
                    "definition": STIFFNESS_DEFINITION.format(n=st.engaged_teeth_both_zones),
                },
            }
        )
    eng = result.engagement.result
    metrics.update(
        {
            "estimates": result.estimates.as_dict(),
            "engagement": eng.summary(),
            "load_distribution": result.load_distribution,
        }
    )
    if result.ring is not None:
        ring = result.ring
        metrics["ring"] = {
            "dofs": ring.dofs,
            "quality": ring.quality,
            "timings_s": ring.timings,
            "cycle": ring.cycle,
            "roi_teeth": list(ring.roi),
            "resolution": dict(ring.resolution),
        }
    if result.fatigue is not None:
        fat = result.fatigue
        metrics.setdefault("stiffness", {})["central_tooth_convergence"] = fat.central_tooth_convergence
        metrics["paper_contact_ratio"] = fat.paper_contact_ratio
        metrics["fatigue"] = fat.verdict
        metrics["mesh_warnings"] = list(fat.mesh_warnings)
        if fat.contact_verdict is not None:
            metrics["fatigue_contact"] = fat.contact_verdict
    if result.contact is not None:
        from pipeline.stages.contact import contact_summary

        metrics["contact"] = contact_summary(result.contact)
    if result.fe3d is not None:
        if result.fe3d.error is not None:
            metrics["fe3d_error"] = result.fe3d.error
        else:
            from pipeline.fe3d.outputs import metrics_3d

            metrics["fe3d"] = metrics_3d(result.fe3d.result)
    metrics["wall_time_s"] = wall_time_s
    metrics["stage_times_s"] = stage_times_s
    return metrics


def _ratio(num: float | None, den: float | None) -> float | None:
    """num / den, or None when either is missing or the denominator is not a nonzero number."""
    if num is None or den is None or not np.isfinite(den) or den == 0:
        return None
    return float(num / den)


def _fe2d_columns(result: CaseResult) -> dict:
    res = result.segment.fe2d
    est = result.estimates
    row = {}
    for c in load_case_names(res):
        e = res.summary[c]
        row[f"{c}_max_tension_mpa"] = e["max_tension_mpa"]
        row[f"{c}_max_tension_error_mpa"] = e["max_tension_mpa_error_estimate"]
        row[f"{c}_max_tension_converged"] = e["max_tension_mpa_convergence"]["converged"]
        row[f"{c}_max_tension_finest_mpa"] = e["max_tension_mpa_finest_level"]
        row[f"{c}_max_tension_radius_mm"] = e["max_tension_at"]["radius_mm"]
        row[f"{c}_max_tension_normal_angle_deg"] = e["max_tension_at"]["normal_angle_deg"]
        row[f"{c}_max_compression_mpa"] = e["max_compression_mpa"]
    row.update(est.scalar_columns())
    fe_tooth = res.summary["tooth_load"]["max_tension_mpa"]
    # no ratio when the central tooth carries no load (torque 0, or outside the zone)
    row["fe_over_lewis"] = _ratio(fe_tooth, est.lewis_stress_mpa)
    row["fe_over_iso"] = _ratio(fe_tooth, est.iso_sigma_F0_mpa)
    row["tooth_stiffness_n_per_mm_um"] = result.stiffness.central_tooth_n_per_mm_um
    row["mesh_torsional_stiffness_n_m_per_rad"] = result.stiffness.mesh_torsional_n_m_per_rad
    fine = res.levels[-1]
    from pipeline.fe.model_range import range_text

    row["model_range"] = range_text(model_range_of(result))
    row["fillet_resolved"] = all(lv.resolution.get("resolved", True) for lv in res.levels)
    row["dofs_finest"] = fine.dofs
    row["mesh_min_angle_deg"] = fine.quality["min_angle_deg"]
    for k, v in fine.timings.items():
        row[f"finest_{k}"] = v
    return row


def _fatigue_columns(result: CaseResult) -> dict:
    """The fatigue step's columns: verdict scalars, the paper's C_r, the stiffness error, N/(mm um)."""
    from pipeline.fatigue.stage import summary_columns

    fat = result.fatigue
    kconv = fat.central_tooth_convergence
    g = result.geometry
    return {
        "mesh_warnings": "; ".join(fat.mesh_warnings),
        **summary_columns(fat.verdict),
        "paper_contact_ratio": fat.paper_contact_ratio["contact_ratio"],
        "tooth_stiffness_error_n_per_mm_um": kconv["error_estimate"] if kconv["converged"] else None,
        "min_fillet_radius_mm": g.numbers.get("min_fillet_radius_mm"),
        "module_mm": g.flexspline.module_mm,
    }


def summary_row(result: CaseResult, *, stage_times_s: dict, wall_time_total_s: float) -> dict:
    """One case's summary row (``summary.csv`` / ``summary.json``), without ``status``."""
    row: dict = {
        "case": result.case.name,
        "family": result.case.profile.family,
        "analyses": "+".join(result.analyses),
    }
    if result.segment.fe2d is not None:
        row.update(_fe2d_columns(result))
    else:
        row.update(result.estimates.scalar_columns())
    eng = result.engagement.result.summary()
    row.update({f"engagement_{k}": v for k, v in eng.items() if isinstance(v, int | float | bool)})
    if result.ring is not None:
        ring = result.ring
        for case_name, sides in ring.cycle.items():
            c = sides["drive"]
            for k in ("max_mpa", "min_mpa", "mean_mpa", "amplitude_mpa"):
                row[f"cycle_{case_name}_{k}"] = c[k]
        row["cycle_resolved"] = ring.resolution.get("cycle_resolved")
        on = ring.samples["tooth"] == 0
        for c in [k.removesuffix("_s1") for k in ring.samples if k.endswith("_s1")]:
            row[f"ring_tooth0_{c}_max_tension_mpa"] = float(ring.samples[f"{c}_s1"][on].max())
    if result.fatigue is not None:
        row.update(_fatigue_columns(result))
    if result.contact is not None:
        from pipeline.stages.contact import contact_columns

        row.update(contact_columns(result.contact))
        cv = result.fatigue.contact_verdict if result.fatigue is not None else None
        if cv is not None:
            row["contact_fatigue_safety"] = cv["fatigue_safety"]
            row["contact_fatigue_safety_error"] = cv["fatigue_safety_error"]
            row["contact_yield_safety"] = cv["yield_safety"]
            row["contact_critical_tooth"] = cv["critical"]["tooth"]
            row["contact_critical_side"] = cv["critical"]["side"]
            row["contact_critical_phi_deg"] = cv["critical"]["phi_deg"]
            row["contact_critical_alternating_mpa"] = cv["critical"]["alternating_mpa"]
            row["contact_critical_mean_mpa"] = cv["critical"]["mean_mpa"]
    if result.fe3d is not None:
        if result.fe3d.error is not None:
            row["fe3d_error"] = result.fe3d.error
        else:
            from pipeline.fe3d.outputs import summary_row_3d

            row.update(summary_row_3d(result.fe3d.result, result.segment.fe2d))
    row["wall_time_geometry_s"] = result.wall_time_geometry_s
    row["wall_time_total_s"] = wall_time_total_s
    row["wall_time_assembly_solve_s"] = solver_seconds(stage_times_s)
    return row
