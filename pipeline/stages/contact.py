"""Load sharing from contact as a stage of ``run``: the whole ring against the circular
spline at every torque of ``[contact] torques_nm`` (:func:`pipeline.contact.ring.solve_ring_contact`),
and the kinematic load-sharing model's numbers beside it.

Runs after the ring stage when ``[contact] enabled`` (``run --no-contact`` skips it).  A
contact solve that fails (not converged, ill-posed) is recorded with its message and the
case keeps its kinematic results, as a failed 3D stage beside 2D does; when torques above
the rated one were asked for, it is first solved once more up to the rated torque and the
torques left out are recorded (``dropped_torques``).  Nothing here
writes a file (:mod:`pipeline.artifacts` writes ``contact/``); :func:`contact_summary` is
the content of ``contact/contact.json`` and of ``metrics.json`` ``contact``,
:func:`contact_columns` the case's summary-row columns.

Definitions (all at the rated torque ``fe.torque_nm``, which must be one of the contact
torques; otherwise the rated numbers are absent and the summary says why):

- teeth in contact: flexspline teeth with at least one active contact node, drive and
  coast flanks counted separately;
- peak tooth force: the largest resultant contact force on one tooth, N (whole face width);
- root stress from contact: the largest surface-tangent root stress of any tooth, MPa;
  its error estimate is the 2D segment's discretisation error at the same element sizes
  (:func:`root_stress_error_mpa`);
- wind-up stiffness: the slope of torque against output rotation over the torque range
  ending at the rated torque (from the solved torque below it), with the cup stand-in's
  twist and without it (``mesh_rim``: tooth mesh and rim only), the analogue of a
  catalogue's K2/K3 for one range; the secant T / (theta(T) - theta(0)) from no load is
  kept beside it (``*_secant_*``): it includes taking up the backlash, which dominates it
  (10 um of backlash at r 40 mm is 1.2e-4 rad).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from pipeline.errors import PipelineError

logger = logging.getLogger(__name__)

#: Relative tolerance for finding the rated torque among the contact torques.
TORQUE_MATCH_RTOL = 1e-9

#: What the wind-up stiffness leaves out beside a catalogue's K1/K2/K3.
WINDUP_LEAVES_OUT = (
    "the wave-generator bearing and cam compliance (the cam is rigid), the circular spline's own "
    "compliance and its mounting (rigid, fixed), the cup's compliance beyond its tangential-spring "
    "stand-in (axial and bending of the cup, its diaphragm and hub), 3D effects (coning of the cup, "
    "load variation across the face width, edge contact), friction and the hysteresis it brings, and "
    "the no-load lost motion: a catalogue's K1/K2/K3 are slopes of a measured, bearing-included "
    "torque-twist curve in three torque ranges"
)

#: What the model assumes besides the contact solver's own physics text.
STAGE_NOTE = (
    "One wave-generator position solved; every tooth is identical, so tooth j at angle phi_j from "
    "the major axis shows what one tooth carries when the generator has turned to put it there "
    "(quasi-static, no dynamics)."
)


@dataclass(frozen=True)
class ContactStage:
    """The contact solution of one case and the kinematic model beside it.

    ``result``: :class:`pipeline.contact.ring.RingContactResult` (None when the solve
    failed, then ``error`` holds its message); ``rated_torque_nm``: ``fe.torque_nm``;
    ``kinematic``: the kinematic load-sharing model's numbers (plain values, see
    :func:`kinematic_beside`); ``root_stress_error_mpa``: error estimate of the rated
    root stress from contact (None: no estimate, not ranked); ``seconds``: stage times;
    ``dropped``: torques above the rated one left out after they failed to converge
    (``torques_nm``, ``reason``; empty when every torque was solved).
    """

    result: object | None
    rated_torque_nm: float
    kinematic: MappingProxyType
    error: str | None = None
    root_stress_error_mpa: float | None = None
    root_stress_error_basis: str = ""
    seconds: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    dropped: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    #: ``[contact] roi_teeth`` of the solve (which ring teeth are meshed fine; 0: unknown)
    roi_teeth: int = 0
    #: relative error of a root stress read on a ``fine`` / ``coarse`` tooth of the ring:
    #: (value or None, basis), :func:`root_stress_error_mpa` per unit stress
    root_stress_relative_error: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))

    @property
    def ok(self) -> bool:
        return self.result is not None

    def summary(self) -> dict:
        """:func:`contact_summary` of this stage (what ``contact/contact.json`` holds)."""
        return contact_summary(self)

    def rated_index(self) -> int | None:
        """Index of the rated torque among the solved steps, or None."""
        if self.result is None:
            return None
        return step_index(self.result, self.rated_torque_nm)


#: Teeth whose root stresses lie within this fraction of the largest are tied: the
#: wave generator's two lobes load two teeth 180 deg apart alike (the ring is built of
#: identical sectors), so their values differ by solver round-off (1e-12 relative) and a
#: plain argmax would name either, from run to run.
TIE_RTOL = 1e-9


def tied_argmax(values, phi_deg) -> int:
    """Index of the largest of ``values`` (Z,); among values tied with it (:data:`TIE_RTOL`)
    the tooth nearest the major axis (least |phi|, then the lower index)."""
    v = np.asarray(values, float)
    top = float(v.max())
    cand = np.flatnonzero(v >= top - TIE_RTOL * abs(top))
    return int(cand[np.argmin(np.abs(np.asarray(phi_deg, float)[cand]))])


def tied_argmin(values, phi_deg) -> int:
    """:func:`tied_argmax` of the smallest value."""
    return tied_argmax(-np.asarray(values, float), phi_deg)


def step_index(result, torque_nm: float) -> int | None:
    """Index of the step solved at ``torque_nm`` (to :data:`TORQUE_MATCH_RTOL`), or None."""
    for i, s in enumerate(result.steps):
        if abs(s.torque_nm - torque_nm) <= TORQUE_MATCH_RTOL * max(1.0, abs(torque_nm)):
            return i
    return None


def kinematic_beside(*, outline, fe_cfg, kinematic_load, stiffness, ring, fe2d) -> dict:
    """The kinematic load-sharing model's numbers at the rated torque, whole ring.

    Tooth forces: :func:`pipeline.fe.tooth_loads.segment_loads` on the whole ring (the
    sine share over ``fe.engaged_teeth`` per zone, or the engagement's shares with
    ``fe.distribution = "kinematic"``), N over the face width.  Root stress: the whole
    ring's combined cycle maximum (both sides) when the ring ran, else the segment's
    combined maximum.  Stiffness: the mesh torsional stiffness of :mod:`pipeline.stages.estimates`.
    """
    from pipeline.fe.tooth_loads import segment_loads
    from pipeline.geometry.segment import build_segment

    z = outline.z
    geom = build_segment(outline, z, fe_cfg.rim_thickness_mm)
    loads = segment_loads(geom, fe_cfg, z, kinematic_load)
    force = np.zeros(z)
    for ld in loads:
        force[ld.tooth] = ld.force_n_per_mm * fe_cfg.face_width_mm
    phi = np.degrees(np.angle(np.exp(1j * (np.radians(fe_cfg.position_deg) - geom.tooth_angles))))
    root, basis = None, "not available"
    if ring is not None:
        root = max(float(np.max(ring.cycle["combined"][s]["stress_mpa"])) for s in ring.cycle["combined"])
        basis = "whole-ring combined cycle, maximum of both sides"
    elif fe2d is not None and fe2d.summary["combined"].get("max_tension_mpa_finest_level") is not None:
        root = float(fe2d.summary["combined"]["max_tension_mpa_finest_level"])
        basis = "2D segment, combined case, finest level (no ring)"
    return {
        "model": "kinematic" if kinematic_load is not None else "sine",
        "phi_deg": phi.tolist(),
        "tooth_force_n": force.tolist(),
        "teeth_loaded": int(np.count_nonzero(force > 0)),
        "max_tooth_force_n": float(force.max()) if len(force) else 0.0,
        "max_root_stress_mpa": root,
        "max_root_stress_basis": basis,
        "mesh_torsional_stiffness_n_m_per_rad": None
        if stiffness is None
        else stiffness.mesh_torsional_n_m_per_rad,
    }


def root_stress_error_mpa(fe2d, *, contact_cfg, stress_mpa: float, in_roi: bool) -> tuple[float | None, str]:
    """Error estimate of a contact root stress from the 2D segment's convergence study.

    The contact ring is meshed by the same size rules at refine 1 on the region-of-interest
    teeth and ``coarse_factor`` elsewhere; the segment's level of the same size factor
    has a known distance from its Richardson extrapolation.  That relative distance plus
    the extrapolation's own error estimate, times the contact value, is the estimate: it
    covers the discretisation of the root, not the contact model.  None (no level of that
    size, or the segment's combined stress did not converge).
    """
    if fe2d is None:
        return None, "no 2D segment"
    conv = fe2d.summary["combined"].get("max_tension_mpa_convergence") or {}
    if not conv.get("converged"):
        return None, "segment combined root stress not converged"
    factor = 1.0 if in_roi else float(contact_cfg.coarse_factor)
    sizes = [lv.refine for lv in fe2d.levels]
    k = next((i for i, s in enumerate(sizes) if abs(s - factor) < 1e-9), None)
    if k is None:
        return None, f"no segment level at size factor {factor:g} (levels {sizes})"
    ext = conv["extrapolated"]
    rel = (abs(conv["levels"][k] - ext) + (conv.get("error_estimate") or 0.0)) / abs(ext)
    return rel * abs(stress_mpa), (
        f"segment level {k + 1} (size factor {factor:g}, as the contact ring's "
        f"{'fine' if in_roi else 'coarse'} teeth): {100 * rel:.2g} % from the Richardson extrapolation incl. its error"
    )


def analyse_contact(*, cfg, geometry, engagement, stiffness, ring, fe2d, progress=None) -> ContactStage:
    """The contact stage of one case (see the module docstring); never raises for a
    failed solve (:class:`~pipeline.errors.PipelineError`): the error is recorded."""
    from pipeline.contact.ring import solve_ring_contact

    fe_cfg, cc = cfg.fe, cfg.contact
    t0 = time.perf_counter()
    kin = kinematic_beside(
        outline=geometry.flexspline,
        fe_cfg=fe_cfg,
        kinematic_load=engagement.kinematic,
        stiffness=stiffness,
        ring=ring,
        fe2d=fe2d,
    )
    t_kin = time.perf_counter() - t0
    try:
        # a torque above the rated one that does not converge must not cost the rated
        # numbers: the solver keeps the torques below it and records what was dropped
        res = solve_ring_contact(
            fs_outline=geometry.flexspline,
            cs_outline=geometry.circular,
            fe_cfg=fe_cfg,
            contact_cfg=cc,
            drop_above_nm=abs(fe_cfg.torque_nm) * (1 + TORQUE_MATCH_RTOL),
            progress=progress,
        )
        dropped = dict(res.dropped)
        if dropped:
            logger.warning("contact: %s N m not solved (%s)", dropped["torques_nm"], dropped["reason"])
    except PipelineError as exc:
        logger.warning("contact failed: %s", exc)
        return ContactStage(
            None,
            fe_cfg.torque_nm,
            MappingProxyType(kin),
            error=f"{type(exc).__name__}: {exc}",
            seconds=MappingProxyType(
                {"contact.kinematic": t_kin, "contact.other": time.perf_counter() - t0 - t_kin}
            ),
        )
    wall = time.perf_counter() - t0 - t_kin
    secs = {
        "contact.mesh": res.timings.get("mesh_s", 0.0),
        "contact.solve": res.timings.get("contact_s", 0.0),
        "contact.stress_recovery": res.timings.get("root_stress_s", 0.0),
        "contact.kinematic": t_kin,
    }
    secs["contact.other"] = max(
        wall - secs["contact.mesh"] - secs["contact.solve"] - secs["contact.stress_recovery"], 0.0
    )
    stage = ContactStage(
        res,
        fe_cfg.torque_nm,
        MappingProxyType(kin),
        seconds=MappingProxyType(secs),
        dropped=MappingProxyType(dropped),
    )
    i = stage.rated_index()
    err, basis = None, "rated torque not among the contact torques"
    if i is not None:
        st = res.steps[i].root_stress_mpa
        j = tied_argmax(st, res.phi_deg)
        roi = _roi_teeth(geometry.flexspline.z, cc.roi_teeth)
        err, basis = root_stress_error_mpa(fe2d, contact_cfg=cc, stress_mpa=float(st[j]), in_roi=j in roi)
    rel = {
        kind: root_stress_error_mpa(fe2d, contact_cfg=cc, stress_mpa=1.0, in_roi=kind == "fine")
        for kind in ("fine", "coarse")
    }
    from dataclasses import replace

    return replace(
        stage,
        root_stress_error_mpa=err,
        root_stress_error_basis=basis,
        roi_teeth=cc.roi_teeth,
        root_stress_relative_error=MappingProxyType(rel),
    )


def _roi_teeth(z: int, roi_teeth: int) -> set[int]:
    """The contact ring's fine teeth (as :func:`pipeline.contact.ring._ring_mesh` picks them)."""
    half = roi_teeth // 2
    return {j % z for j in range(-half, half + 1)} | {(j + z // 2) % z for j in range(-half, half + 1)}


def _secant(windup: dict, torque_nm: float, key: str) -> float | None:
    T = np.asarray(windup["torque_nm"], float)
    th = np.asarray(windup[key], float)
    i = np.flatnonzero(np.abs(T - torque_nm) <= TORQUE_MATCH_RTOL * max(1.0, abs(torque_nm)))
    j = np.flatnonzero(T == 0.0)
    if not len(i) or not len(j) or torque_nm == 0.0:
        return None
    d = th[i[0]] - th[j[0]]
    return float(torque_nm / d) if d != 0 else None


def _slope_to(windup: dict, torque_nm: float, key: str) -> tuple[float | None, list | None]:
    """Secant from the solved torque just below ``torque_nm`` to it (sorted by torque): the
    stiffness in that torque range, past the backlash take-up of the first range when the
    rated torque is not the first load step; (value, [T_lo, T_hi])."""
    T = np.asarray(windup["torque_nm"], float)
    th = np.asarray(windup[key], float)
    o = np.argsort(T)
    T, th = T[o], th[o]
    i = np.flatnonzero(np.abs(T - torque_nm) <= TORQUE_MATCH_RTOL * max(1.0, abs(torque_nm)))
    if not len(i) or i[0] == 0:
        return None, None
    k = int(i[0])
    d = th[k] - th[k - 1]
    return (float((T[k] - T[k - 1]) / d) if d != 0 else None), [float(T[k - 1]), float(T[k])]


def _finite_list(a) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(a, float)]


def contact_summary(stage: ContactStage) -> dict:
    """``contact/contact.json`` (and ``metrics.json`` ``contact``): plain values."""
    out: dict = {
        "status": "ok" if stage.ok else "failed",
        "rated_torque_nm": stage.rated_torque_nm,
        "kinematic": dict(stage.kinematic),
        "stage_note": STAGE_NOTE,
        "windup_leaves_out": WINDUP_LEAVES_OUT,
    }
    if not stage.ok:
        out["error"] = stage.error
        return out
    out["dropped_torques"] = dict(stage.dropped) if stage.dropped else None
    r = stage.result
    z = len(r.phi_deg)
    steps = []
    for s in r.steps:
        bp = np.asarray(s.bore_pressure_mpa, float)
        on = bp > 0
        steps.append(
            {
                "torque_nm": s.torque_nm,
                "rotation_rad": s.rotation_rad,
                "teeth_drive": s.teeth_drive,
                "teeth_coast": s.teeth_coast,
                "fraction_drive": s.teeth_drive / z,
                "fraction_coast": s.teeth_coast / z,
                "peak_tooth_force_n": float(np.max(s.tooth_force_n)),
                "sum_tooth_force_n": float(np.sum(s.tooth_force_n)),
                "peak_pressure_mpa": s.peak_pressure_mpa,
                "max_root_stress_mpa": None
                if s.root_stress_mpa is None
                else float(np.max(s.root_stress_mpa)),
                "max_root_stress_tooth": None
                if s.root_stress_mpa is None
                else tied_argmax(s.root_stress_mpa, r.phi_deg),
                "bore": {
                    "max_pressure_mpa": float(bp.max()) if len(bp) else 0.0,
                    "mean_pressure_in_contact_mpa": float(bp[on].mean()) if on.any() else 0.0,
                    "fraction_in_contact": float(on.mean()) if len(bp) else 0.0,
                },
                "moments": dict(s.moments),
                "forces": dict(s.forces),
                "outer_iterations": s.outer,
                "iterations": list(s.iterations),
                "factorizations": s.factorizations,
                "back_solves": getattr(s, "back_solves", 0),
                "seconds": s.seconds,
            }
        )
    w = r.windup
    i = stage.rated_index()
    rated = None
    if i is not None:
        s = steps[i]
        rated = {
            "torque_nm": s["torque_nm"],
            "teeth_drive": s["teeth_drive"],
            "teeth_coast": s["teeth_coast"],
            "peak_tooth_force_n": s["peak_tooth_force_n"],
            "max_root_stress_mpa": s["max_root_stress_mpa"],
            "max_root_stress_tooth": s["max_root_stress_tooth"],
            "max_root_stress_phi_deg": float(r.phi_deg[s["max_root_stress_tooth"]]),
            "max_root_stress_error_mpa": stage.root_stress_error_mpa,
            "max_root_stress_error_basis": stage.root_stress_error_basis,
            "windup_secant_n_m_per_rad": _secant(w, stage.rated_torque_nm, "rotation_rad"),
            "windup_mesh_rim_secant_n_m_per_rad": _secant(w, stage.rated_torque_nm, "rotation_mesh_rad"),
            "windup_slope_n_m_per_rad": _slope_to(w, stage.rated_torque_nm, "rotation_rad")[0],
            "windup_mesh_rim_slope_n_m_per_rad": _slope_to(w, stage.rated_torque_nm, "rotation_mesh_rad")[0],
            "windup_slope_range_nm": _slope_to(w, stage.rated_torque_nm, "rotation_rad")[1],
        }
    out.update(
        {
            "physics": r.physics,
            # rigid CS: the largest distance of the generated outline from the smoothed
            # contact surface (um; None for the elastic CS, whose surface is its mesh)
            "cs_smoothing_deviation_um": None
            if r.extra.get("cs_smoothing_deviation_mm") is None
            else 1e3 * r.extra["cs_smoothing_deviation_mm"],
            "dofs": r.dofs,
            "tooth_surface_nodes": r.candidates,
            "cup_stiffness_nm_per_rad": r.cup_stiffness_nm_per_rad,
            "factorizations_wave_generator": r.timings.get("factorizations_wave_generator"),
            "factorizations_total": int(
                r.timings.get("factorizations")
                or (r.timings.get("factorizations_wave_generator") or 0)
                + sum(s.factorizations for s in r.steps)
            ),
            "solver": r.timings.get("solver", "factorize"),
            "timings_s": {k: v for k, v in r.timings.items() if k.endswith("_s")},
            "steps": steps,
            "root_points": _root_points_summary(stage),
            "rated": rated,
            "rated_missing_reason": None
            if rated is not None
            else (
                f"the rated torque {stage.rated_torque_nm:g} N m is not among the contact torques "
                f"{[s['torque_nm'] for s in steps]}"
            ),
            "windup": {
                "torque_nm": list(w["torque_nm"]),
                "rotation_rad": list(w["rotation_rad"]),
                "rotation_mesh_rim_rad": list(w["rotation_mesh_rad"]),
                "slope_n_m_per_rad": _finite_list(w["slope_nm_per_rad"]),
                "slope_mesh_rim_n_m_per_rad": _finite_list(w["slope_mesh_nm_per_rad"]),
                "definition": (
                    "output rotation theta (clockwise positive, drive) against the output torque; slopes: "
                    "secants between consecutive torques. 'mesh_rim': the cup stand-in's twist T / k_cup "
                    "removed, leaving the tooth mesh, the teeth and the rim"
                ),
            },
        }
    )
    return out


def _root_points_summary(stage: ContactStage) -> dict | None:
    """The fixed root points the fatigue cycle follows: how many, and how far the points read
    on the fine and on the coarse teeth lie from tooth 0's (each in its tooth's frame)."""
    rs = next((s.root_samples for s in stage.result.steps if s.root_samples is not None), None)
    if rs is None:
        return None
    z = len(stage.result.phi_deg)
    roi = _roi_teeth(z, stage.roi_teeth) if stage.roi_teeth else set()  # unknown: all counted coarse
    off = np.asarray(rs.offset_mm, float)
    fine = [j for j in range(z) if j in roi]
    coarse = [j for j in range(z) if j not in roi]
    return {
        "per_tooth": len(rs.side),
        "drive": int(sum(1 for x in rs.side if x == "drive")),
        "coast": int(sum(1 for x in rs.side if x == "coast")),
        "radius_range_mm": [float(np.min(rs.radius_mm)), float(np.max(rs.radius_mm))],
        "max_offset_fine_mm": float(off[fine].max()) if fine else None,
        "max_offset_coarse_mm": float(off[coarse].max()) if coarse else None,
        "definition": (
            "the same outline points on every tooth (fillet, root land and lower flank of both roots); "
            "offset: largest distance between where a tooth's points were read on its mesh boundary "
            "and where tooth 0's were, in the tooth's own frame"
        ),
    }


def contact_columns(stage: ContactStage) -> dict:
    """The case's summary-row columns from contact (rated torque), beside the kinematic ones."""
    kin = stage.kinematic
    cols: dict = {
        "contact_status": "ok" if stage.ok else "failed",
        "kinematic_teeth_loaded": kin["teeth_loaded"],
        "kinematic_max_tooth_force_n": kin["max_tooth_force_n"],
        "kinematic_max_root_stress_mpa": kin["max_root_stress_mpa"],
    }
    if not stage.ok:
        cols["contact_error"] = stage.error
        return cols
    rated = contact_summary(stage)["rated"]
    if rated is None:
        return cols
    cols.update(
        {
            "contact_teeth_drive": rated["teeth_drive"],
            "contact_teeth_coast": rated["teeth_coast"],
            "contact_peak_tooth_force_n": rated["peak_tooth_force_n"],
            "contact_max_root_stress_mpa": rated["max_root_stress_mpa"],
            "contact_max_root_stress_error_mpa": rated["max_root_stress_error_mpa"],
            "contact_windup_stiffness_n_m_per_rad": rated["windup_slope_n_m_per_rad"],
            "contact_windup_mesh_rim_stiffness_n_m_per_rad": rated["windup_mesh_rim_slope_n_m_per_rad"],
            "contact_windup_mesh_rim_secant_n_m_per_rad": rated["windup_mesh_rim_secant_n_m_per_rad"],
        }
    )
    return cols


#: What the contact fatigue cycle assumes (the report and ``metrics.json`` carry it).
CYCLE_SYMMETRY = (
    "Every FS tooth is identical and the pairing repeats after the wave generator turns one CS pitch "
    "(each FS tooth then sits where its neighbour was; rigid CS with Z_c = Z_f + 2, quasi-static, load "
    "direction fixed), so over a revolution a given tooth takes the states that the teeth of the ring hold "
    "at the one solved WG position, sampled once per tooth pitch: the largest and smallest stress of one "
    "root point over the ring are its cycle's sigma_max and sigma_min (a peak between two teeth's "
    "positions is not seen)"
)


def contact_tooth_cycles(stage: ContactStage, *, peak_torque_nm: float) -> dict | None:
    """Load states for the fatigue verdict from contact (:class:`pipeline.fatigue.verdict.ToothCycles`).

    One point per fixed root point of a tooth (both roots; ``TorqueStep.root_samples``):
    by :data:`CYCLE_SYMMETRY` the stress that point shows on tooth j at the solved WG
    position is what one tooth sees at phi_j, so its sigma_max / sigma_min are the max and
    min of its column over the ring.  ``tooth`` / ``phi_at_max_deg`` name the ring tooth
    holding the maximum at the solved position and its angle from the major axis.
    ``no_load`` is torque 0, ``rated`` the rated torque, ``peak`` the smallest solved
    torque >= ``peak_torque_nm`` (left out when none is solved; yield is then judged at
    the rated state).  None without a rated step.
    """
    from pipeline.fatigue.verdict import ToothCycles

    if not stage.ok or stage.rated_index() is None:
        return None
    r = stage.result
    phi = np.asarray(r.phi_deg, float)

    def state(s) -> ToothCycles:
        if s.root_samples is None:
            raise ValueError(f"contact step at {s.torque_nm:g} N m has no root samples")
        table = np.asarray(s.root_samples.stress_mpa, float)  # (Z, P)
        k = np.array([tied_argmax(table[:, p], phi) for p in range(table.shape[1])], int)
        return ToothCycles(table.max(axis=0), table.min(axis=0), k, s.root_samples.side, phi[k])

    out = {"rated": state(r.steps[stage.rated_index()])}
    i0 = step_index(r, 0.0)
    if i0 is not None:
        out["no_load"] = state(r.steps[i0])
    above = [s for s in r.steps if s.torque_nm >= peak_torque_nm - 1e-9 * max(1.0, abs(peak_torque_nm))]
    if above:
        out["peak"] = state(min(above, key=lambda s: s.torque_nm))
    return out


def contact_cycle_point(stage: ContactStage, index: int) -> dict:
    """Where root point ``index`` of the contact cycle sits and which teeth hold its extremes
    at the rated torque: side, local index, radius, tooth and angle of the max and of the min,
    and whether those teeth are fine (region of interest) or coarse in the ring mesh."""
    r = stage.result
    s = r.steps[stage.rated_index()]
    rs = s.root_samples
    col = np.asarray(rs.stress_mpa, float)[:, index]
    jmax, jmin = tied_argmax(col, r.phi_deg), tied_argmin(col, r.phi_deg)
    z = len(r.phi_deg)
    roi = _roi_teeth(z, stage.roi_teeth) if stage.roi_teeth else set()  # unknown: coarse (larger error)
    return {
        "side": rs.side[index],
        "local": int(rs.local[index]),
        "radius_mm": float(rs.radius_mm[index]),
        "tooth_at_max": jmax,
        "phi_at_max_deg": float(r.phi_deg[jmax]),
        "tooth_at_min": jmin,
        "phi_at_min_deg": float(r.phi_deg[jmin]),
        "max_mesh": "fine" if jmax in roi else "coarse",
        "min_mesh": "fine" if jmin in roi else "coarse",
    }


def per_tooth_max_cycle(step) -> tuple[float, float]:
    """(max, min) over the ring of each tooth's root maximum: the cycle the contact verdict
    used before it followed fixed points (a lower bound of the amplitude at the point of the
    ring's maximum, kept to show the difference)."""
    st = np.asarray(step.root_stress_mpa, float)
    return float(st.max()), float(st.min())
