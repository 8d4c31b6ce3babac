"""The case's fatigue step, as a value: the verdict from the whole-ring cycle
(:func:`pipeline.fatigue.stage.case_verdict`), the seed paper's contact ratio, the
central tooth's stiffness convergence and the mesh-angle flags.

Runs after the ring when the run is 2D and ``[fatigue] enabled``; writes nothing
(:mod:`pipeline.stages.summary` puts it into the row and ``metrics.json``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.fatigue.stage import case_verdict, mesh_angle_warnings
from pipeline.stages.fe2d import DISPLACEMENT_ORDER_BOUNDS, FEResult, richardson
from pipeline.stages.geometry import CaseGeometry, flank_pressure_angle_deg


@dataclass(frozen=True)
class FatigueStage:
    """The fatigue step's values (plain dicts, JSON-ready).

    ``verdict``: ``metrics.json`` ``fatigue`` (status ``ok`` / ``not converged`` /
    ``not run``); ``paper_contact_ratio``: the paper's C_r and its parts, mm;
    ``central_tooth_convergence``: Richardson verdict of the central tooth's stiffness,
    N/(mm um); ``mesh_warnings``: one line per minimum angle below the flag;
    ``contact_verdict``: the verdict on the contact stress cycle (:func:`contact_verdict`;
    None when contact did not run or has no rated step), beside the kinematic one.
    """

    verdict: dict
    paper_contact_ratio: dict
    central_tooth_convergence: dict
    mesh_warnings: tuple[str, ...]
    contact_verdict: dict | None = None  # the same criteria on the contact stress cycle


def stiffness_convergence(res: FEResult, centre: int) -> dict:
    """Richardson verdict of the central tooth's stiffness over the segment's levels."""
    vals = []
    for lv in res.levels:
        k = {s["tooth"]: s for s in lv.stiffness}.get(centre, {}).get("stiffness_n_per_mm_um")
        vals.append(float("nan") if k is None else float(k))
    return richardson(vals, order_bounds=DISPLACEMENT_ORDER_BOUNDS)


def paper_ratio(g: CaseGeometry) -> dict:
    """The seed paper's contact ratio of the case's rack (:mod:`pipeline.geometry.contact_ratio`)."""
    from pipeline.geometry.contact_ratio import paper_contact_ratio

    fs, cs = g.flexspline, g.circular
    r = paper_contact_ratio(
        g.rack,
        fs.tip_radius_mm - fs.pitch_radius_mm,
        cs.pitch_radius_mm - cs.tip_radius_mm,
        flank_pressure_angle_deg(g.rack),
    )
    return {
        "contact_ratio": float(r.contact_ratio),
        "arc_a_mm": r.arc_a_mm,
        "straight_mm": r.straight_mm,
        "arc_b_mm": r.arc_b_mm,
        "base_pitch_mm": r.base_pitch_mm,
        "pressure_angle_deg": r.pressure_angle_deg,
        "working_depth_mm": list(r.working_depth_mm),
        "definition": (
            "C_r = (L_a + L_i + L_b) / p_b (the seed paper's): path of contact of the rack in rigid gearing "
            "between the FS and CS tips, on arc a (convex), the straight and arc b (concave), over "
            "p_b = pi m cos(alpha)"
        ),
    }


CONTACT_BASIS = (
    "fatigue at the rated torque, yield at the peak torque (the smallest solved contact torque >= it, "
    "else the rated one); stresses: the contact solution's surface-tangent stress at fixed root points of "
    "each tooth (both roots), FE notch stress used in full; per point, sigma_max and sigma_min are its "
    "largest and smallest value over the teeth of the ring (one WG position stands for a revolution, "
    "see cycle_symmetry); the verdict is the point with the lowest factor"
)


def _relative_error(contact, point: dict) -> tuple[float | None, str]:
    """The root stress's relative error at the critical point: the coarse teeth's when its
    max or min is read on a coarse tooth of the ring, else the fine teeth's."""
    rel = contact.root_stress_relative_error
    kinds = {point["max_mesh"], point["min_mesh"]}
    if not rel:
        return None, "no error estimate"
    vals = [rel[k] for k in sorted(kinds)]
    if any(v[0] is None for v in vals):
        return None, "; ".join(v[1] for v in vals if v[0] is None)
    k = max(vals, key=lambda v: v[0])
    return float(k[0]), k[1]


def _at_point(state: dict, i: int) -> dict:
    """One load state of :meth:`Verdict.as_dict` reduced to point ``i``: one-element lists,
    the per-point layout of the kinematic verdict's states (read by the same record)."""
    return {
        k: ({c: [vals[i]] for c, vals in v.items()} if isinstance(v, dict) else [v[i]])
        for k, v in state.items()
    }


def contact_verdict(*, kinematic_verdict: dict, contact, fatigue_cfg) -> dict | None:
    """The kinematic verdict's criteria and strengths applied to the contact stress cycle at
    every fixed root point (:func:`pipeline.stages.contact.contact_tooth_cycles`); the worst
    point is the verdict.  None without a rated contact step."""
    from pipeline.fatigue.verdict import Strength, ToothCycles, assess
    from pipeline.stages.contact import (
        CYCLE_SYMMETRY,
        contact_cycle_point,
        contact_tooth_cycles,
        per_tooth_max_cycle,
    )

    if contact is None:
        return None
    peak = kinematic_verdict["peak_torque_nm"]
    cycles = contact_tooth_cycles(contact, peak_torque_nm=peak)
    if cycles is None:
        return None
    mat = kinematic_verdict["material"]
    strength = Strength(
        kinematic_verdict["endurance_limit_mpa"], mat["ultimate_strength_mpa"], mat["yield_strength_mpa"]
    )
    kw = {
        "criterion": fatigue_cfg.criterion,
        "life_hours": fatigue_cfg.life_hours,
        "input_speed_rpm": fatigue_cfg.input_speed_rpm,
    }
    # the critical point does not depend on the error; its error depends on where it was read
    point = contact_cycle_point(contact, assess(cycles, strength, **kw).critical_index)
    rel, rel_basis = _relative_error(contact, point)
    v = assess(cycles, strength, relative_error=rel or 0.0, **kw)
    peak_solved = None
    if "peak" in cycles:
        peak_solved = min(
            s.torque_nm for s in contact.result.steps if s.torque_nm >= peak - 1e-9 * max(1.0, peak)
        )
    # the per-tooth-maximum cycle the verdict used before following fixed points, beside it
    hi, lo = per_tooth_max_cycle(contact.result.steps[contact.rated_index()])
    old = assess({"rated": ToothCycles([hi], [lo], [0], ("any",), [0.0])}, strength, **kw)
    rated = cycles["rated"]
    at_max = int(np.argmax(rated.max_mpa))  # the point holding the ring's largest root stress
    out = v.as_dict()
    # every state at the critical point only: the ring has hundreds of root points (both
    # roots of every tooth's fillet, land and lower flank), too many for metrics.json
    i = v.critical_index
    out["states"] = {k: _at_point(d, i) for k, d in out["states"].items()}
    out["points"] = len(cycles["rated"].max_mpa)
    if rel is None:  # no error estimate of the stress: no error of the factor either (not ranked)
        out["fatigue_safety_error"] = None
    return {
        **out,
        "status": "ok",
        "basis": CONTACT_BASIS,
        "cycle_symmetry": CYCLE_SYMMETRY,
        "critical_point": point,
        "stress_relative_error": rel,
        "stress_error_basis": rel_basis,
        "peak_torque_solved_nm": peak_solved,
        "per_tooth_maximum_cycle": {
            "max_mpa": hi,
            "min_mpa": lo,
            "alternating_mpa": float(old.states["rated"].alternating_mpa[0]),
            "fatigue_safety": old.fatigue_safety,
            "fixed_point_alternating_at_ring_max_mpa": float(v.states["rated"].alternating_mpa[at_max]),
            "fixed_point_fatigue_safety_at_ring_max": float(
                v.states["rated"].fatigue[fatigue_cfg.criterion][at_max]
            ),
            "definition": (
                "max and min over the ring of each tooth's root maximum (not one material point): "
                "its amplitude is a lower bound of the fixed point's at the ring's maximum"
            ),
        },
    }


def assess_fatigue(
    *, cfg, geometry: CaseGeometry, engagement, fe2d: FEResult, ring, contact=None
) -> FatigueStage:
    """The fatigue step of one case (``engagement``: the engagement result; ``ring``: the
    whole ring's result, or None with ``--no-ring``, giving a ``not run`` verdict;
    ``contact``: the contact stage or None)."""
    fe_cfg = cfg.fe
    centre = len(fe2d.segment.tooth_angles) // 2
    verdict = case_verdict(
        ring_cycle=ring.cycle if ring is not None else None,
        root_combined=fe2d.summary["combined"],
        rim_thickness_mm=engagement.summary()["rim_thickness_mm"],
        fe_cfg=fe_cfg,
        cfg=cfg.fatigue,
        z=geometry.flexspline.z,
        ring_level=min(1, fe_cfg.levels - 1),
        ring_resolution=ring.resolution if ring is not None else None,
    )
    meshes: dict = {"levels": [{"quality": lv.quality} for lv in fe2d.levels]}
    if ring is not None:
        meshes["ring"] = {"quality": ring.quality}
    return FatigueStage(
        verdict=verdict,
        paper_contact_ratio=paper_ratio(geometry),
        central_tooth_convergence=stiffness_convergence(fe2d, centre),
        mesh_warnings=tuple(mesh_angle_warnings(meshes)),
        contact_verdict=contact_verdict(kinematic_verdict=verdict, contact=contact, fatigue_cfg=cfg.fatigue),
    )
