"""One case through every stage, as values: geometry -> engagement -> segment (2D) ->
estimates -> ring -> fatigue -> 3D.  Nothing here writes a file: :mod:`pipeline.artifacts` writes a
:class:`CaseResult`, :mod:`pipeline.stages.summary` turns it into the summary row and
``metrics.json``.

Each stage is a function of frozen inputs (the case config, the run config, earlier
stages' results) returning a frozen result; :func:`run_case` is their sequence.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

from pipeline.config import CaseConfig, RunConfig
from pipeline.errors import PipelineError
from pipeline.fe.flexspline import ContactLoad
from pipeline.geometry.segment import SegmentGeometry
from pipeline.stages.estimates import Estimates, Stiffness, estimate_central, stiffness_2d
from pipeline.stages.fe2d import FEResult
from pipeline.stages.geometry import CaseGeometry, build_geometry
from pipeline.timing import StageTimes

if TYPE_CHECKING:  # pragma: no cover
    from pipeline.kinematics.engagement import EngagementResult, KinematicLoad
    from pipeline.stages.contact import ContactStage
    from pipeline.stages.fatigue import FatigueStage
    from pipeline.stages.fe3d import FE3DResult
    from pipeline.stages.ring import RingResult

Progress = Callable[[str], None]


@dataclass(frozen=True)
class EngagementStage:
    """The engagement kinematics and, with ``fe.distribution = "kinematic"``, the load
    shares taken from it (else ``kinematic`` is None and the sine distribution is used)."""

    result: EngagementResult
    kinematic: KinematicLoad | None


@dataclass(frozen=True)
class SegmentStage:
    """The 2D segment (None in a 3D-only run) and the segment's contact loads."""

    segment: SegmentGeometry
    loads: tuple[ContactLoad, ...]
    fe2d: FEResult | None


@dataclass(frozen=True)
class Fe3dStage:
    """The 3D segment, or the message of its failure beside a 2D run."""

    result: FE3DResult | None
    error: str | None = None


@dataclass(frozen=True)
class CaseResult:
    """Everything one case computed; ``stage_times_s`` [s] per stage (read-only);
    ``fatigue`` the fatigue verdict step (None unless 2D ran and ``[fatigue] enabled``);
    ``contact`` the load sharing from contact (None unless 2D ran and ``[contact] enabled``)."""

    case: CaseConfig
    analyses: tuple[str, ...]
    geometry: CaseGeometry
    engagement: EngagementStage
    segment: SegmentStage
    estimates: Estimates
    stiffness: Stiffness | None
    ring: RingResult | None
    fe3d: Fe3dStage | None
    load_distribution: str
    fatigue: FatigueStage | None = None  # 2D runs with [fatigue] enabled
    contact: ContactStage | None = None  # 2D runs with [contact] enabled
    stage_times_s: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    wall_time_geometry_s: float = 0.0

    @property
    def run_2d(self) -> bool:
        return "2d" in self.analyses


def analyses_of(cfg: RunConfig) -> tuple[str, ...]:
    """What runs: ``("2d",)``, ``("2d", "3d")`` or ``("3d",)`` (``fe3d.run_2d = false``)."""
    run_2d = not (cfg.fe3d.enabled and not cfg.fe3d.run_2d)
    return (("2d",) if run_2d else ()) + (("3d",) if cfg.fe3d.enabled else ())


def run_engagement(case: CaseConfig, cfg: RunConfig, geometry: CaseGeometry) -> EngagementStage:
    """Engagement kinematics of the generated pair (and the kinematic load shares)."""
    from pipeline.kinematics import analyse_engagement

    fe_cfg = cfg.fe
    w0 = fe_cfg.w0_mm if fe_cfg.w0_mm is not None else case.gear.module_mm
    eng = analyse_engagement(
        geometry.rack,
        case.gear.z_flexspline,
        case.gear.zc,
        w0_mm=w0,
        rim_thickness_mm=fe_cfg.rim_thickness_mm,
        tolerance_mm=fe_cfg.engagement_tolerance_mm,
        flexspline=geometry.flexspline,
        circular=geometry.circular,
        clash_scan=fe_cfg.clash_scan,
    )
    kin = eng.kinematic_shares(fe_cfg.torque_nm) if fe_cfg.distribution == "kinematic" else None
    return EngagementStage(eng, kin)


def run_segment(
    cfg: RunConfig, geometry: CaseGeometry, engagement: EngagementStage, *, run_2d: bool, progress: Progress
) -> SegmentStage:
    """The 2D segment over its refinement levels; in a 3D-only run only its loads."""
    fe_cfg = cfg.fe
    if run_2d:
        from pipeline.stages.fe2d import analyse_segment

        res = analyse_segment(
            geometry.flexspline,
            fe_cfg,
            iso_point_mm=geometry.numbers.get("iso_critical_point_mm"),
            kinematic=engagement.kinematic,
            progress=lambda s: progress(f"FE {s}"),
        )
        return SegmentStage(res.segment, tuple(res.loads), res)
    from pipeline.fe.tooth_loads import segment_loads
    from pipeline.geometry.segment import build_segment

    progress("3D only (fe3d.run_2d = false): 2D segment and whole ring not run (as with --no-ring)")
    segment = build_segment(geometry.flexspline, fe_cfg.teeth, fe_cfg.rim_thickness_mm)  # loads only, no FE
    loads = segment_loads(segment, fe_cfg, geometry.flexspline.z, engagement.kinematic)
    return SegmentStage(segment, tuple(loads), None)


def run_ring(cfg: RunConfig, geometry: CaseGeometry, progress=None) -> RingResult:
    """The whole ring at the second refinement level (the stress cycle round the gear)."""
    from pipeline.stages.ring import analyse_ring

    fe_cfg = cfg.fe
    return analyse_ring(
        geometry.flexspline,
        fe_cfg,
        refine=fe_cfg.level_factors[min(1, fe_cfg.levels - 1)],
        progress=progress,
    )


def run_fe3d(cfg: RunConfig, geometry: CaseGeometry, *, run_2d: bool, progress: Progress) -> Fe3dStage:
    """The 3D segment; beside 2D a failure is recorded, in a 3D-only run it fails the case."""
    from pipeline.stages.fe3d import analyse_segment_3d

    try:
        return Fe3dStage(analyse_segment_3d(geometry.flexspline, cfg.fe, cfg.fe3d, progress=progress))
    except PipelineError as exc:
        if not run_2d:  # nothing else to show: the case failed
            raise type(exc)(f"3D stage failed in a 3D-only run (fe3d.run_2d = false): {exc}") from exc
        progress(f"FE 3D FAILED: {exc}")
        return Fe3dStage(None, str(exc))


def _level_sum(levels) -> dict[str, float]:
    """The refinement levels' timings summed key by key (each level holds its share of
    the one gmsh run, so the sum of ``mesh_s`` is that run)."""
    out: dict[str, float] = {}
    for lv in levels:
        for key, v in lv.timings.items():
            out[key] = out.get(key, 0.0) + v
    return out


def run_case(
    case: CaseConfig,
    cfg: RunConfig,
    *,
    with_ring: bool,
    progress: Callable[[str, str], None],
) -> CaseResult:
    """All stages of one case (see the module docstring); writes nothing.

    Geometry, engagement kinematics and the Lewis / ISO 6336-3 estimates always run;
    the 2D segment unless the run is 3D only, the whole ring when ``with_ring`` and 2D
    runs, the contact stage after it when 2D runs and ``cfg.contact.enabled`` (``run
    --no-contact`` switches it off in the config), the fatigue step when 2D runs and ``cfg.fatigue.enabled`` (its verdict is
    ``not run`` without the ring; with contact it also judges the contact cycle), the 3D
    segment when ``cfg.fe3d.enabled``.

    Raises
    ------
    pipeline.errors.PipelineError
        A stage failed; in a 3D-only run also a failed 3D stage.
    """

    def say(stage: str) -> None:
        progress(case.name, stage)

    analyses = analyses_of(cfg)
    run_2d = "2d" in analyses
    st = StageTimes()
    say("geometry")
    t0 = time.perf_counter()
    with st.stage("geometry.build"):
        geometry = build_geometry(case, cfg.generation, cfg.fe)
    t_geom = time.perf_counter() - t0
    say("engagement kinematics")
    with st.stage("engagement.analysis"):
        engagement = run_engagement(case, cfg, geometry)
    t_seg = time.perf_counter()
    seg = run_segment(cfg, geometry, engagement, run_2d=run_2d, progress=say)
    if seg.fe2d is not None:
        st.add_solver_timings("segment", _level_sum(seg.fe2d.levels), time.perf_counter() - t_seg)
    estimates = estimate_central(
        outline=geometry.flexspline, rack=geometry.rack, fe_cfg=cfg.fe, segment=seg.segment
    )
    stiffness = (
        stiffness_2d(seg.fe2d, outline=geometry.flexspline, fe_cfg=cfg.fe, kinematic=engagement.kinematic)
        if seg.fe2d
        else None
    )
    ring = None
    if with_ring and run_2d:
        say("whole ring")
        t_ring = time.perf_counter()
        ring = run_ring(cfg, geometry, progress=lambda s: say(f"whole ring: {s}"))
        st.add_solver_timings("ring", ring.timings, time.perf_counter() - t_ring)
    contact = None
    if run_2d and cfg.contact.enabled:
        from pipeline.stages.contact import analyse_contact

        say("contact (whole ring, " + ", ".join(f"{t:g}" for t in cfg.contact.torques_nm) + " N m)")
        contact = analyse_contact(
            cfg=cfg,
            geometry=geometry,
            engagement=engagement,
            stiffness=stiffness,
            ring=ring,
            fe2d=seg.fe2d,
            progress=lambda s: say(f"contact: {s}"),
        )
        for k, v in contact.seconds.items():
            st.add(k, v)
        if contact.error is not None:
            say(f"contact FAILED: {contact.error}")
    fatigue = None
    if seg.fe2d is not None and cfg.fatigue.enabled:  # verdict, uncertainty, the paper's contact ratio
        from pipeline.stages.fatigue import assess_fatigue

        fatigue = assess_fatigue(
            cfg=cfg,
            geometry=geometry,
            engagement=engagement.result,
            fe2d=seg.fe2d,
            ring=ring,
            contact=contact,
        )
    fe3d = None
    if cfg.fe3d.enabled:
        say("FE 3D")
        t_3d = time.perf_counter()
        fe3d = run_fe3d(cfg, geometry, run_2d=run_2d, progress=say)
        if fe3d.result is not None:
            st.add_solver_timings("fe3d", fe3d.result.timings, time.perf_counter() - t_3d)
        else:
            st.add("fe3d.other", time.perf_counter() - t_3d)  # the 2D results stand
    return CaseResult(
        case=case,
        analyses=analyses,
        geometry=geometry,
        engagement=engagement,
        segment=seg,
        estimates=estimates,
        stiffness=stiffness,
        ring=ring,
        fe3d=fe3d,
        load_distribution=cfg.fe.distribution,
        fatigue=fatigue,
        contact=contact,
        stage_times_s=MappingProxyType(dict(st.seconds)),
        wall_time_geometry_s=t_geom,
    )
