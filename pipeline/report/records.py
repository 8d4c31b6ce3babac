"""Typed read-back of a case's ``metrics.json`` (written by :mod:`pipeline.stages.summary`).

The report reads the numbers it shows through these records, so a field renamed on the
writing side fails here with a one-line :class:`RecordError`
naming the file and the field (and fails the round-trip test), instead of leaving a
blank on a page.  Stresses in MPa, lengths in mm, stiffness as in the field names.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import TypeAdapter, ValidationError

from pipeline.errors import PipelineError
from pipeline.stages.estimates import Estimates


class RecordError(PipelineError):
    """A metrics.json lacks a field the report needs, or holds the wrong type."""


@dataclass(frozen=True)
class StressAt:
    """Where a root-stress extreme sits: tooth index, flank side, outline segment, radius, and
    the angle of the surface normal to the tooth axis."""

    tooth: int
    side: str
    segment: str
    radius_mm: float
    normal_angle_deg: float


@dataclass(frozen=True)
class Convergence:
    """Richardson study of one quantity over the refinement levels: the value per level
    (coarse to fine), the extrapolated value, its error estimate, the observed order and
    the verdict with its reason."""

    levels: tuple[float, ...]
    extrapolated: float | None
    error_estimate: float | None
    order: float | None
    converged: bool
    reason: str


@dataclass(frozen=True)
class RootStress:
    """The central tooth's root stress of one load case over the refinement levels.

    ``max_tension_mpa`` is None when the Richardson estimate did not converge (then only
    ``max_tension_finest_mpa`` is shown, flagged); ``max_tension_error_mpa`` the error
    estimate; ``iso30_point_mpa`` side -> stress at ISO's 30-degree tangent point.
    """

    max_tension_mpa: float | None
    max_tension_finest_mpa: float
    max_tension_error_mpa: float | None
    converged: bool
    max_tension_at: StressAt
    max_compression_mpa: float | None
    iso30_point_mpa: dict[str, Any] | None
    convergence: Convergence


@dataclass(frozen=True)
class Resolution:
    """Whether a mesh resolves the root fillet: corner element size over the smallest fillet
    radius (resolved at <= 0.5), both in mm."""

    size_over_radius: float
    resolved: bool
    min_fillet_radius_mm: float
    corner_size_mm: float


@dataclass(frozen=True)
class RingResolution:
    """The whole ring's two tooth meshes (fine region of interest, coarse rest) and whether
    the stress cycle read on every tooth is resolved."""

    fine: Resolution
    coarse: Resolution
    cycle_resolved: bool


@dataclass(frozen=True)
class LevelRecord:
    """One refinement level of the 2D segment: its mesh size factor, DOF count and fillet
    resolution (None when the level has no fillet resolution entry)."""

    size_factor: float
    dofs: int
    resolution: Resolution | None = None


# ---- the 3D segment (metrics.json fe3d, written by pipeline.fe3d.outputs.metrics_3d) ----


@dataclass(frozen=True)
class Where3D:
    """A root point of the 3D segment's fillet line: flank side, outline segment, radius [mm]."""

    side: str
    segment: str
    radius_mm: float


@dataclass(frozen=True)
class OutlierSection:
    """A section z [mm] left out of the 3D maximum: its stress [MPa] and departure [%]."""

    z_mm: float
    s1_mpa: float
    departure_pct: float


@dataclass(frozen=True)
class RootStress3D:
    """The central tooth's root tension of one load case over the face width [MPa, mm]."""

    mid_plane_max_tension_mpa: float
    mid_plane_from_neighbours: bool
    max_tension_mpa: float
    max_tension_z_mm: float
    section_scatter_pct: float | None
    outlier_sections: tuple[OutlierSection, ...]
    max_tension_at: Where3D


@dataclass(frozen=True)
class Surface3D:
    """A user's surface the 3D model was built from, against the configured tooth [um]."""

    path: str
    vs_configured_tooth_um: float
    tol_um: float
    is_configured_segment: bool


@dataclass(frozen=True)
class Fe3dRecord:
    """What the report reads of the 3D segment: model statement, DOFs, root stress per load
    case (in the order solved) and, for a user's surface, how it compares to the configured tooth."""

    physics: str
    dofs: int
    root_stress: dict[str, RootStress3D]
    surface: Surface3D | None = None

    @property
    def is_configured_segment(self) -> bool:
        """False when the 3D model is a user's surface of another tooth (no 2D comparison)."""
        return self.surface is None or self.surface.is_configured_segment


# ---- the fatigue verdicts (metrics.json fatigue / fatigue_contact, pipeline.fatigue.stage) ----


@dataclass(frozen=True)
class Material:
    """The material and its strengths [MPa], with their source and whether it was checked."""

    designation: str
    condition: str
    source: str
    youngs_modulus_mpa: float
    ultimate_strength_mpa: float
    yield_strength_mpa: float
    endurance_limit_mpa: float
    endurance_basis: str
    verification: str | None = None


@dataclass(frozen=True)
class EnduranceFactors:
    """Marin factors of the endurance limit [-]."""

    surface_ka: float
    size_kb: float
    load_kc: float
    temperature_kd: float
    reliability_ke: float
    miscellaneous_kf: float


@dataclass(frozen=True)
class CriticalPoint:
    """Where the rated state's chosen factor is smallest: tooth, side, angle [deg], stresses [MPa]."""

    tooth: int
    side: str
    phi_deg: float
    alternating_mpa: float
    mean_mpa: float
    max_mpa: float
    min_mpa: float


@dataclass(frozen=True)
class FatigueState:
    """One load state (rated, peak, no load): per root point [MPa, deg, -]."""

    alternating_mpa: tuple[float, ...]
    mean_mpa: tuple[float, ...]
    side: tuple[str, ...]
    fatigue_safety: dict[str, tuple[float, ...]]
    yield_safety: tuple[float, ...]


@dataclass(frozen=True)
class FatigueFactors:
    """The factors of a verdict that ran (status ok): chosen criterion's factor and its error
    (None: no error estimate), every criterion's, yield, critical point, strengths, states."""

    fatigue_safety: float
    fatigue_safety_error: float | None
    fatigue_safety_by_criterion: dict[str, float]
    yield_safety: float
    critical: CriticalPoint
    ultimate_strength_mpa: float
    yield_strength_mpa: float
    states: dict[str, FatigueState]
    notes: tuple[str, ...] = ()

    def state_index(self, state: str = "rated") -> int:
        """The index of the critical point's side in ``states[state]``."""
        return next(k for k, s in enumerate(self.states[state].side) if s == self.critical.side)


@dataclass(frozen=True)
class FatigueRecord:
    """The kinematic fatigue verdict: its inputs always, ``factors`` only when it ran
    (``status`` "ok"; else "not run" / "not converged" with its ``reason``)."""

    status: str
    criterion: str
    material: Material
    endurance_factors: EnduranceFactors
    endurance_limit_mpa: float
    peak_torque_factor: float
    peak_torque_nm: float
    rated_torque_nm: float
    life_hours: float
    input_speed_rpm: float
    basis: str
    reason: str = ""
    factors: FatigueFactors | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class ContactCriticalPoint:
    """Where the contact verdict's critical root point sits (pipeline.stages.contact.
    contact_cycle_point): root side, radius [mm], and the teeth (angle [deg]) holding its
    cycle's largest and smallest stress."""

    side: str
    radius_mm: float
    tooth_at_max: int
    phi_at_max_deg: float
    tooth_at_min: int
    phi_at_min_deg: float


@dataclass(frozen=True)
class ContactFatigueRecord:
    """The same criteria on the contact stress cycle (always status ok when present)."""

    status: str
    basis: str
    factors: FatigueFactors
    critical_point: ContactCriticalPoint | None = None


@dataclass(frozen=True)
class ToothStiffness:
    """One loaded tooth of the stiffness evaluation: line load [N/mm] and deflection [um]."""

    tooth: int
    force_per_width_n_per_mm: float
    deflection_um: float


@dataclass(frozen=True)
class StiffnessRecord:
    central_tooth_n_per_mm_um: float
    mesh_torsional_n_m_per_rad: float | None
    definition: str
    teeth: tuple[ToothStiffness, ...] = ()


@dataclass(frozen=True)
class CycleRecord:
    """Stress cycle of one load case at the tracked root point of one side of the ring [MPa]:
    the surface-tangent stress ``stress_mpa`` per tooth angle ``phi_deg`` from the WG major
    axis, its extremes, and the tracked point's radius [mm]."""

    max_mpa: float
    min_mpa: float
    mean_mpa: float
    amplitude_mpa: float
    phi_deg: tuple[float, ...]
    stress_mpa: tuple[float, ...]
    radius_mm: float | None


@dataclass(frozen=True)
class CaseRecord:
    """What the report reads of one case's metrics.json.

    ``root_stress`` maps load-case name -> :class:`RootStress` in the order the cases were
    solved (empty for a 3D-only run); ``cycle`` load case -> side -> :class:`CycleRecord`
    for the load cases the ring tracked (empty without the ring); ``levels`` the 2D
    refinement levels; ``physics`` the one-line model description; ``contact_ratio`` the
    paper's contact ratio (None if not computed); ``mesh_warnings`` one line each.
    """

    name: str
    analyses: tuple[str, ...]
    root_stress: dict[str, RootStress]
    estimates: Estimates
    stiffness: StiffnessRecord | None
    cycle: dict[str, dict[str, CycleRecord]]
    levels: tuple[LevelRecord, ...] = ()
    physics: str = ""
    contact_ratio: float | None = None
    mesh_warnings: tuple[str, ...] = ()
    ring_roi_teeth: tuple[int, ...] = ()
    ring_resolution: RingResolution | None = None
    model_range_flags: tuple[str, ...] = ()
    fe3d: Fe3dRecord | None = None
    fe3d_error: str | None = None
    fatigue: FatigueRecord | None = None
    fatigue_contact: ContactFatigueRecord | None = None

    @property
    def has_ring(self) -> bool:
        return bool(self.cycle)

    @property
    def has_fe3d(self) -> bool:
        return self.fe3d is not None

    @property
    def load_cases(self) -> tuple[str, ...]:
        return tuple(self.root_stress)


@functools.cache
def _adapter(cls) -> TypeAdapter:
    return TypeAdapter(cls)


def _typed(cls, data: Any, path: str, where: Path, writer: str):
    """``data`` validated into the dataclass ``cls`` (nested records, tuples and dicts by the
    type hints); the first problem as one RecordError line naming the field."""
    try:
        return _adapter(cls).validate_python(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join([path.rstrip(".")] * bool(path) + [str(p) for p in err["loc"]])
        what = "missing" if err["type"] == "missing" else f"{err['msg'][:1].lower()}{err['msg'][1:]}"
        raise RecordError(f"{where}: field {field} {what} (written by {writer})") from None


def fatigue_record(d: dict, where: Path, path: str = "fatigue.") -> FatigueRecord:
    """The kinematic verdict (metrics.json ``fatigue``); ``factors`` read only when it ran."""
    rec = _typed(FatigueRecord, {**d, "factors": None}, path, where, "pipeline.fatigue.stage")
    if rec.ok:
        factors = _typed(FatigueFactors, d, path, where, "pipeline.fatigue.verdict")
        rec = FatigueRecord(**{**rec.__dict__, "factors": factors})
    return rec


def _get(d: Any, key: str, path: str, where: Path):
    if not isinstance(d, dict) or key not in d:
        raise RecordError(f"{where}: field {path}{key} missing (written by pipeline.stages.summary)")
    return d[key]


def _root_stress(entry: dict, path: str, where: Path) -> RootStress:
    at = _get(entry, "max_tension_at", path, where)
    conv = _get(entry, "max_tension_mpa_convergence", path, where)
    return RootStress(
        max_tension_mpa=_get(entry, "max_tension_mpa", path, where),
        max_tension_finest_mpa=_get(entry, "max_tension_mpa_finest_level", path, where),
        max_tension_error_mpa=_get(entry, "max_tension_mpa_error_estimate", path, where),
        converged=bool(_get(conv, "converged", f"{path}max_tension_mpa_convergence.", where)),
        max_tension_at=StressAt(
            **{k: _get(at, k, f"{path}max_tension_at.", where) for k in StressAt.__dataclass_fields__}
        ),
        max_compression_mpa=_get(entry, "max_compression_mpa", path, where),
        iso30_point_mpa=entry.get("iso30_point_mpa"),
        convergence=Convergence(
            levels=tuple(_get(conv, "levels", f"{path}max_tension_mpa_convergence.", where)),
            extrapolated=conv.get("extrapolated"),
            error_estimate=conv.get("error_estimate"),
            order=conv.get("order"),
            converged=bool(conv["converged"]),
            reason=str(conv.get("reason", "")),
        ),
    )


def _cycle_side(d: dict, path: str, where: Path) -> CycleRecord:
    return CycleRecord(
        **{k: _get(d, k, path, where) for k in ("max_mpa", "min_mpa", "mean_mpa", "amplitude_mpa")},
        phi_deg=tuple(_get(d, "phi_deg", path, where)),
        stress_mpa=tuple(_get(d, "stress_mpa", path, where)),
        radius_mm=d.get("radius_mm"),
    )


_SUMMARY = "pipeline.stages.summary"


def case_record(metrics: dict, where: Path) -> CaseRecord:
    """Parse one metrics.json (``where``: its path, for messages)."""
    rs = metrics.get("root_stress", {})
    est = _get(metrics, "estimates", "", where)
    fields = Estimates.__dataclass_fields__
    est_kw = {k: _get(est, k, "estimates.", where) for k in fields}
    est_kw["iso_critical_point_mm"] = tuple(est_kw["iso_critical_point_mm"])
    stiff = None
    if "stiffness" in metrics:
        s = metrics["stiffness"]
        stiff = StiffnessRecord(
            _get(s, "central_tooth_n_per_mm_um", "stiffness.", where),
            _get(s, "mesh_torsional_n_m_per_rad", "stiffness.", where),
            _get(s, "definition", "stiffness.", where),
            tuple(
                ToothStiffness(
                    **{
                        k: _get(tt, k, f"stiffness.teeth[{i}].", where)
                        for k in ToothStiffness.__dataclass_fields__
                    }
                )
                for i, tt in enumerate(s.get("teeth", []))
            ),
        )
    cycle = {}
    if metrics.get("ring"):
        for lc, sides in _get(metrics["ring"], "cycle", "ring.", where).items():
            _get(sides, "drive", f"ring.cycle.{lc}.", where)
            cycle[lc] = {side: _cycle_side(d, f"ring.cycle.{lc}.{side}.", where) for side, d in sides.items()}
    levels = tuple(
        LevelRecord(
            size_factor=_get(lv, "size_factor", f"levels[{i}].", where),
            dofs=int(_get(lv, "dofs", f"levels[{i}].", where)),
            resolution=_typed(Resolution, lv["resolution"], f"levels[{i}].resolution.", where, _SUMMARY)
            if lv.get("resolution")
            else None,
        )
        for i, lv in enumerate(metrics.get("levels", []))
    )
    pcr = metrics.get("paper_contact_ratio") or {}
    ring = metrics.get("ring") or {}
    fc = metrics.get("fatigue_contact")
    return CaseRecord(
        name=str(_get(metrics, "case", "", where)),
        analyses=tuple(_get(metrics, "analyses", "", where)),
        root_stress={lc: _root_stress(e, f"root_stress.{lc}.", where) for lc, e in rs.items()},
        estimates=Estimates(**est_kw),
        stiffness=stiff,
        cycle=cycle,
        levels=levels,
        physics=str(metrics.get("physics", "")),
        contact_ratio=pcr.get("contact_ratio"),
        mesh_warnings=tuple(metrics.get("mesh_warnings", [])),
        ring_roi_teeth=tuple(int(j) for j in ring.get("roi_teeth", [])),
        ring_resolution=_typed(RingResolution, ring["resolution"], "ring.resolution.", where, _SUMMARY)
        if ring.get("resolution")
        else None,
        model_range_flags=tuple((metrics.get("model_range") or {}).get("flags") or ()),
        fe3d=_typed(Fe3dRecord, metrics["fe3d"], "fe3d.", where, "pipeline.fe3d.outputs.metrics_3d")
        if "fe3d" in metrics
        else None,
        fe3d_error=metrics.get("fe3d_error"),
        fatigue=fatigue_record(metrics["fatigue"], where) if metrics.get("fatigue") else None,
        fatigue_contact=ContactFatigueRecord(
            status=str(_get(fc, "status", "fatigue_contact.", where)),
            basis=str(_get(fc, "basis", "fatigue_contact.", where)),
            factors=_typed(
                FatigueFactors, fc, "fatigue_contact.", where, "pipeline.stages.fatigue.contact_verdict"
            ),
            critical_point=_typed(
                ContactCriticalPoint,
                fc["critical_point"],
                "fatigue_contact.critical_point.",
                where,
                "pipeline.stages.contact.contact_cycle_point",
            )
            if fc.get("critical_point")
            else None,
        )
        if fc
        else None,
    )


# ---- the contact stage (contact/contact.json and contact_teeth.csv, pipeline.stages.contact) ----

_CONTACT = "pipeline.stages.contact.contact_summary"


@dataclass(frozen=True)
class KinematicShare:
    """The kinematic load-sharing model at the rated torque, whole ring: tooth angle [deg] and
    force [N] per tooth, teeth loaded, largest force [N], root stress [MPa], mesh stiffness."""

    phi_deg: tuple[float, ...]
    tooth_force_n: tuple[float, ...]
    teeth_loaded: int
    max_tooth_force_n: float
    max_root_stress_mpa: float | None
    mesh_torsional_stiffness_n_m_per_rad: float | None


@dataclass(frozen=True)
class BoreContact:
    """The cam bore at one torque: largest pressure [MPa], fraction of the bore in contact."""

    max_pressure_mpa: float
    fraction_in_contact: float


@dataclass(frozen=True)
class Moments:
    """Moment balance of the flexspline: |sum| over the sum of sizes [-]."""

    residual_rel: float


@dataclass(frozen=True)
class ContactStep:
    """The contact solution at one torque [N m]: rotation [rad], teeth in contact per flank and
    as fractions of Z_f, peak tooth force [N] and pressure [MPa], largest root stress [MPa],
    bore, balance and solver effort."""

    torque_nm: float
    rotation_rad: float
    teeth_drive: int
    teeth_coast: int
    fraction_drive: float
    fraction_coast: float
    peak_tooth_force_n: float
    peak_pressure_mpa: float
    max_root_stress_mpa: float | None
    bore: BoreContact
    moments: Moments
    iterations: tuple[int, ...]
    factorizations: int


@dataclass(frozen=True)
class RatedContact:
    """The step at the rated torque with its error and wind-up stiffness [N m/rad] (None:
    not computed, e.g. fewer than two torques up to the rated one)."""

    torque_nm: float
    teeth_drive: int
    teeth_coast: int
    peak_tooth_force_n: float
    max_root_stress_mpa: float | None
    max_root_stress_tooth: int | None
    max_root_stress_phi_deg: float
    max_root_stress_error_mpa: float | None
    max_root_stress_error_basis: str | None
    windup_mesh_rim_secant_n_m_per_rad: float | None
    windup_slope_n_m_per_rad: float | None
    windup_mesh_rim_slope_n_m_per_rad: float | None


@dataclass(frozen=True)
class Windup:
    """Torque [N m] against output rotation [rad], with and without the cup stand-in's twist,
    and the secant slopes between consecutive torques [N m/rad]."""

    torque_nm: tuple[float, ...]
    rotation_rad: tuple[float, ...]
    rotation_mesh_rim_rad: tuple[float, ...]
    slope_n_m_per_rad: tuple[float | None, ...]
    slope_mesh_rim_n_m_per_rad: tuple[float | None, ...]


@dataclass(frozen=True)
class DroppedTorques:
    """Torques left out after they did not converge [N m], and why."""

    torques_nm: tuple[float, ...]
    reason: str


@dataclass(frozen=True)
class ContactSolved:
    """What a contact solve that ran (status ok) adds: model statement, DOFs, the cup spring
    [N m/rad], every torque's step, the rated step (None: the rated torque was not solved,
    ``rated_missing_reason`` says why), the wind-up curve and any dropped torques."""

    physics: str
    dofs: int
    cup_stiffness_nm_per_rad: float
    steps: tuple[ContactStep, ...]
    rated: RatedContact | None
    windup: Windup
    rated_missing_reason: str | None = None
    dropped_torques: DroppedTorques | None = None
    cs_smoothing_deviation_um: float | None = None  # rigid CS: generated outline vs contact surface


@dataclass(frozen=True)
class ContactSummary:
    """``contact.json``: always the status, rated torque [N m], the kinematic model beside it
    and the section's notes; ``error`` for a failed solve, ``solved`` for one that ran."""

    status: str
    rated_torque_nm: float
    kinematic: KinematicShare
    stage_note: str = ""
    windup_leaves_out: str = ""
    error: str | None = None
    solved: ContactSolved | None = None


@dataclass(frozen=True)
class ContactRecord:
    """One case's contact results as the report reads them: ``summary`` (``contact.json``) and
    ``teeth``: torque [N m] -> dict of per-tooth arrays (``phi_deg``, ``force_n``, ``drive_n``,
    ``coast_n``, ``tip_n``, ``root_stress_mpa``; NaN where empty), teeth sorted by angle."""

    case: str
    summary: ContactSummary
    teeth: dict

    @property
    def ok(self) -> bool:
        return self.summary.status == "ok"

    @property
    def solved(self) -> ContactSolved | None:
        return self.summary.solved

    @property
    def rated(self) -> RatedContact | None:
        return self.solved.rated if self.ok else None


def contact_record(case_folder: Path, name: str) -> ContactRecord | None:
    """The contact record of one case folder; None when the case has no ``contact/``."""
    import csv
    import json

    import numpy as np

    from pipeline.artifacts import CONTACT_DIR, CONTACT_JSON, CONTACT_TEETH_CSV

    folder = Path(case_folder) / CONTACT_DIR
    path = folder / CONTACT_JSON
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordError(f"{path} cannot be read: {exc}") from None
    summary = _typed(ContactSummary, {**data, "solved": None}, "", path, _CONTACT)
    teeth: dict = {}
    if summary.status == "ok":
        solved = _typed(ContactSolved, data, "", path, _CONTACT)
        summary = ContactSummary(**{**summary.__dict__, "solved": solved})
        csv_path = folder / CONTACT_TEETH_CSV
        if not csv_path.is_file():
            raise RecordError(f"{csv_path}: missing (written by pipeline.stages.outputs.write_contact)")
        with csv_path.open(encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        cols = ("phi_deg", "force_n", "drive_n", "coast_n", "tip_n", "root_stress_mpa")
        need = {"torque_nm", *cols}
        if rows and not need <= set(rows[0]):
            missing = sorted(need - set(rows[0]))
            raise RecordError(f"{csv_path}: column {missing[0]} missing (written by pipeline.stages.outputs)")
        for t in sorted({float(r["torque_nm"]) for r in rows}):
            sel = [r for r in rows if float(r["torque_nm"]) == t]
            arr = {c: np.array([float(r[c]) if r[c] != "" else np.nan for r in sel]) for c in cols}
            order = np.argsort(arr["phi_deg"])
            teeth[t] = {c: v[order] for c, v in arr.items()}
    return ContactRecord(name, summary, teeth)


# ---- the engagement (kinematics) stage: engagement.json (pipeline.kinematics.summary) ----

_KINEMATICS = "pipeline.kinematics.summary.summarise"


@dataclass(frozen=True)
class ClashScan:
    """The clash-free ranges of the WG deflection: [lo, hi] pairs of kappa = w0 / (m n) [-],
    of w0 [mm] and of kappa that also engages, with the scan's definition."""

    clash_free_kappa: tuple[tuple[float, float], ...]
    clash_free_w0_mm: tuple[tuple[float, float], ...]
    clash_free_engaging_kappa: tuple[tuple[float, float], ...]
    clash_scan_definition: str


@dataclass(frozen=True)
class EngagementRecord:
    """What the report reads of a case's ``engagement.json``: the pair (m [mm], Z_f, Z_c, w0
    [mm]), teeth engaged at the tolerance [mm], the engaged angle range [deg] (empty: none),
    contact ratios [-], backlash per tooth angle [mm] (keys: the angle in deg as text),
    the deepest interference along the path and where it sits (``interference_phi_deg`` and
    the segments only when there is interference), the no-load interference per ring tooth
    [mm], and the clash scan when it ran."""

    module_mm: float
    z_flexspline: int
    z_circular: int
    w0_mm: float
    tolerance_mm: float
    teeth_engaged: int
    teeth_engaged_fraction: float
    teeth_interfering: int
    engaged_tooth_angles_deg: tuple[float, ...]
    contact_ratio_drive: float | None
    contact_ratio_paper_claim: float | None
    contact_ratio_definition: str
    backlash_by_phi_mm: dict[str, float]
    interference: bool
    interference_depth_mm: float
    interference_per_tooth_mm: tuple[float, ...]
    interference_max_per_tooth_mm: float
    interference_phi_deg: float | None = None
    interference_fs_segment: str | None = None
    interference_cs_segment: str | None = None
    clash: ClashScan | None = None


def engagement_record(data: dict, where: Path) -> EngagementRecord:
    """Parse one engagement.json (``where``: its path, for messages)."""
    rec = _typed(EngagementRecord, {**data, "clash": None}, "", where, _KINEMATICS)
    if rec.interference:
        for k in ("interference_phi_deg", "interference_fs_segment", "interference_cs_segment"):
            if getattr(rec, k) is None:
                raise RecordError(
                    f"{where}: field {k} missing (written by {_KINEMATICS}; interference is true)"
                )
    if "clash_free_kappa" in data:
        rec = EngagementRecord(**{**rec.__dict__, "clash": _typed(ClashScan, data, "", where, _KINEMATICS)})
    return rec


# ---- the geometry stage: profile.json (pipeline.stages.geometry, pipeline.geometry.metrics) ----

_GEOMETRY = "pipeline.stages.geometry (outline_metrics, form_factor_numbers)"


@dataclass(frozen=True)
class Undercut:
    """The generator's undercut report: whether the tool cut into the flank, and the share of
    the flank height lost [-]."""

    present: bool
    lost_flank_fraction: float


@dataclass(frozen=True)
class ProfileRecord:
    """What the report reads of a case's ``profile.json``: the generated flexspline tooth's
    radii and thicknesses [mm], its smallest fillet radius [mm] and segment, the Lewis and
    ISO 6336-3 factors (load at the tip) and how the circular spline was made."""

    module_mm: float
    tip_radius_mm: float
    pitch_radius_mm: float
    root_radius_mm: float
    tooth_height_mm: float
    thickness_pitch_mm: float
    thickness_root_circle_mm: float
    min_fillet_radius_mm: float | None
    min_fillet_segment: str | None
    undercut: Undercut
    lewis_Y: float  # noqa: N815 (the standard's symbol)
    iso_YFa: float  # noqa: N815
    iso_YSa: float  # noqa: N815
    iso_rhoF_mm: float  # noqa: N815
    iso_qs: float
    iso_qs_in_range: bool
    cs_generation: str


def profile_record(data: dict, where: Path) -> ProfileRecord:
    """Parse one profile.json (``where``: its path, for messages)."""
    return _typed(ProfileRecord, data, "", where, _GEOMETRY)
