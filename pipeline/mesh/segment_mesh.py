"""Second-order triangle meshes of flexspline segments and rings (gmsh).

Each named boundary curve becomes a gmsh spline through a subsample of its exact
points; physical curve groups carry ``<segment>_<side>`` names (``root_fillet_drive``,
``straight_flank_coast``, ``tip``, ``bore``, ``cut_left``, ``cut_right``) and the
surface is ``flexspline``.

Size control (all sizes in mm): along every concave root curve (fillet, root and
concave flank parts) the element size is at most ``fillet_factor`` (0.1) times the
local radius of curvature, never below ``floor_mm`` (a sharp tool corner's
micro-fillet below the floor is flagged as unresolved); elsewhere on the teeth
``boundary_mm``; away from the boundary the size grows linearly with distance
(``grading``) up to ``rim_mm``.  ``refine`` scales every size (convergence levels).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import meshio
import numpy as np

from pipeline.geometry.runs import outline_runs
from pipeline.geometry.segment import SegmentGeometry
from pipeline.mesh.session import gmsh_session, model_to_meshio, point_adder

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class MeshSizes:
    """Element size rules, mm (``None`` = derived from the module and rim)."""

    fillet_factor: float = 0.1
    floor_mm: float | None = (
        None  # default 2e-4 m: resolves the paper tool corner micro-fillet (2.7 um at m 0.3)
    )
    boundary_mm: float | None = None  # default m / 12
    rim_mm: float | None = None  # default rim thickness / 4
    grading: float = 0.3
    refine: float = 1.0
    extra_points: tuple = field(default_factory=tuple)  # ((x, y, h), ...) e.g. load patches
    roi_teeth: tuple[int, ...] | None = None  # ring: teeth meshed fine; others coarse
    #: ring teeth outside ``roi_teeth``: every size (fillet rule included) times this.
    #: Scaling the fillet rule, rather than flooring the fillet at the coarse boundary
    #: size, keeps the stress cycle read on those teeth within ~1.3 % of an all-fine
    #: ring at 2 (it was +2.7 % at the cycle maximum; tests/validation/test_ring_cycle.py)
    coarse_factor: float = 2.0
    #: smallest size on those teeth, times the module (and ``refine``): leaves fillet
    #: radii above 0.1 m alone and keeps a sharp-corner micro-fillet (paper CTC, 2.7 um)
    #: from refining all Z teeth (1.3 M DOFs for that ring without it, 0.7 M with it);
    #: the ring stage lowers it to resolve such a fillet ([fe] ring_coarse_fillet, 1.16 M)
    coarse_floor_coef: float = 0.02
    #: gmsh 2D algorithm: 6 Frontal-Delaunay (segments), 5 Delaunay (the ring: 1.5x
    #: faster there and a better worst angle across the coarse/fine transitions)
    algorithm: int = 6


def patch_size_mm(patch_width_mm: float, refine: float) -> float:
    """Element size rule at a load patch of width w (before ``refine`` scales it), mm.

    w/4, so that the default refine 2 puts about two elements across the patch, but never
    above w / (2 refine): after scaling the size is min(w refine / 4, w / 2), so a coarse
    level (refine up to 16) still has facets inside the pressure patch.  Identical to
    w/4 for refine <= 2.
    """
    return min(patch_width_mm / 4, patch_width_mm / (2 * refine))


def load_patch_points(loads, refine: float) -> tuple[tuple[float, float, float], ...]:
    """``extra_points`` (x, y, h) of the load patches of ``loads`` (objects with ``point``
    and ``patch_width_mm``) at a level meshed with ``refine``."""
    return tuple(
        (float(ld.point[0]), float(ld.point[1]), patch_size_mm(ld.patch_width_mm, refine)) for ld in loads
    )


def segment_mesh_sizes(fe_cfg, module_mm: float, loads) -> MeshSizes:
    """The coarsest level's size rules of a segment: the ``[fe]`` size fields of ``fe_cfg``
    (``fillet_factor``, ``floor_coef``, ``boundary_coef`` times the module, ``size_factor``)
    and the load patches of ``loads`` (:func:`patch_size_mm`).  The one place this rule
    is written: the 2D stage, the CalculiX check, benchmarks and tests all call it."""
    return MeshSizes(
        fillet_factor=fe_cfg.fillet_factor,
        floor_mm=fe_cfg.floor_coef * module_mm,
        boundary_mm=fe_cfg.boundary_coef * module_mm,
        refine=fe_cfg.size_factor,
        extra_points=load_patch_points(loads, fe_cfg.size_factor),
    )


@dataclass(frozen=True)
class SegmentMesh:
    """A meshed segment: the meshio mesh plus what the sizing decided.

    ``flags`` lists human-readable warnings (e.g. an unresolved sharp-corner fillet).
    """

    mesh: meshio.Mesh
    geometry: SegmentGeometry
    quality: dict
    sizes: dict
    flags: tuple[str, ...]
    #: Uniformly refined copies (each triangle split in four, new boundary nodes on the
    #: geometry): exact size ratio 2 between levels, for Richardson extrapolation.
    refined: tuple[meshio.Mesh, ...] = ()


_ROOT_NAMES = ("root_fillet", "root", "concave_arc", "concave_dedendum", "dedendum_extension")

#: A root fillet counts as resolved by a mesh when its elements there are at most this
#: fraction of the smallest fillet radius.  At 0.5 a 90-degree fillet arc (length
#: pi/2 rho) carries at least 3 quadratic elements (7 nodes), and the stress gradient,
#: which decays over about one radius, spans at least 2 elements; coarser than that the
#: peak is not yet in the asymptotic range of the refinement study (on the seed CTC's
#: 2.67 um micro-fillet, corner elements of 8 / 4 / 2 um, h/rho 3 to 0.75, give a tooth
#: load stress 2.9 % above the resolved one with an observed order of 3.2; at h/rho
#: 1 / 0.5 / 0.25 the wave-generator stress passes the 1 % rule at 361.2 +- 2.8 MPa
#: against the resolved 355-357).  At 0.5 / 0.25 / 0.125 the series is resolved by this
#: rule and the bounded Richardson verdict stays honest there: tooth load and combined
#: not converged (not monotone, 1.1-1.5 % steps), wave generator 358.8 +- 7.0 MPa.
#: The default rule (fillet_factor 0.1, coarsest level x2) gives h/rho = 0.2 / 0.1 / 0.05.
FILLET_RESOLVED_RATIO = 0.5


def fillet_resolution(corner_size_mm: float, min_fillet_radius_mm: float) -> dict:
    """Whether elements of ``corner_size_mm`` resolve the smallest root fillet radius.

    Returns ``corner_size_mm``, ``min_fillet_radius_mm``, ``size_over_radius`` and
    ``resolved`` (``size_over_radius <= FILLET_RESOLVED_RATIO``); a root without
    curvature (infinite radius) is resolved.
    """
    rho = float(min_fillet_radius_mm)
    ratio = float(corner_size_mm) / rho if np.isfinite(rho) and rho > 0 else 0.0
    return {
        "corner_size_mm": float(corner_size_mm),
        "min_fillet_radius_mm": rho,
        "size_over_radius": ratio,
        "resolved": bool(ratio <= FILLET_RESOLVED_RATIO),
    }


def resolution_flag(res: dict) -> str | None:
    """The warning for an unresolved fillet (None when resolved)."""
    if res["resolved"]:
        return None
    return (
        f"root fillet radius {res['min_fillet_radius_mm'] * 1e3:.3g} µm meshed with "
        f"{res['corner_size_mm'] * 1e3:.3g} µm elements (h/rho = {res['size_over_radius']:.2g} > "
        f"{FILLET_RESOLVED_RATIO:g}): the fillet is NOT resolved (sharp-corner singularity or floor; "
        "the root stress of this mesh is not part of a converged series)"
    )


def _size_sources(geom: SegmentGeometry, sizes: MeshSizes):
    """Points with target sizes: the fillet/root curves and the rest of the teeth."""
    o = geom.outline
    m = o.module_mm
    floor = (sizes.floor_mm or 2e-4 * m) * sizes.refine
    h_b = (sizes.boundary_mm or m / 12) * sizes.refine
    flags = []
    # Local curvature radius along the half outline (exact splines per run).
    pts_half, h_half = [], []
    min_rho = np.inf
    for run in outline_runs(o):
        s = np.linspace(0.0, run.length, max(64, int(run.length / (2e-3 * m)) + 1))
        h = np.full(len(s), h_b)
        if run.name in _ROOT_NAMES:
            kappa = np.abs(run.curvature(s))
            rho = np.where(kappa > 0, 1 / np.maximum(kappa, 1e-300), np.inf)
            min_rho = min(min_rho, float(rho.min()))
            h = np.clip(sizes.fillet_factor * rho * sizes.refine, floor, h_b)
        # Sources spaced by about their own size, so point distances resolve them.
        steps = np.r_[0.0, np.cumsum(np.diff(s) / h[:-1])]
        pick = np.unique(np.searchsorted(steps, np.arange(0.0, steps[-1], 0.7)).clip(0, len(s) - 1))
        pick = np.unique(np.r_[pick, len(s) - 1])
        pts_half.append(run.point(s[pick]))
        h_half.append(h[pick])
    p = np.vstack(pts_half)
    h = np.concatenate(h_half)
    corner = (
        float(np.clip(sizes.fillet_factor * min_rho * sizes.refine, floor, h_b))
        if np.isfinite(min_rho)
        else h_b
    )
    # teeth outside ``roi_teeth``: the coarse rule below, at the fillet's smallest radius
    coarse_corner = max(corner * sizes.coarse_factor, sizes.coarse_floor_coef * m * sizes.refine)
    all_coarse = sizes.roi_teeth is not None and not set(sizes.roi_teeth) & set(range(len(geom.tooth_angles)))
    res = fillet_resolution(coarse_corner if all_coarse else corner, min_rho)
    flag = resolution_flag(res)
    if flag:
        flags.append(flag)
    full_p = np.vstack([p, p * [-1, 1]])
    full_h = np.concatenate([h, h])
    src_p, src_h = [], []
    for j, ang in enumerate(geom.tooth_angles):
        c, s_ = np.cos(-ang), np.sin(-ang)
        rp = full_p @ np.array([[c, -s_], [s_, c]]).T
        coarse = sizes.roi_teeth is not None and j not in sizes.roi_teeth
        src_p.append(rp)
        coarse_h = np.maximum(full_h * sizes.coarse_factor, sizes.coarse_floor_coef * m * sizes.refine)
        src_h.append(coarse_h if coarse else full_h)
    for x, y, hh in sizes.extra_points:
        src_p.append(np.array([[x, y]]))
        src_h.append(np.array([hh * sizes.refine]))
    info = {
        "floor_mm": floor,
        "boundary_mm": h_b,
        "min_fillet_radius_mm": min_rho,
        "corner_size_mm": res["corner_size_mm"],
    }
    if sizes.roi_teeth is not None:
        info["coarse_corner_size_mm"] = coarse_corner
    return np.vstack(src_p), np.concatenate(src_h), info, flags


def _subsample(points: np.ndarray, max_pts: int = 160) -> np.ndarray:
    """Spline control points: the exact outline points, thinned evenly to ``max_pts``.

    Independent of the mesh size, so every refinement level meshes the same geometry
    (a convergence study must not change the shape it converges on).
    """
    if len(points) <= max_pts:
        return points
    idx = np.unique(np.r_[np.linspace(0, len(points) - 1, max_pts).round().astype(int), len(points) - 1])
    return points[idx]


def mesh_segment(
    geom: SegmentGeometry,
    sizes: MeshSizes = MeshSizes(),
    order: int = 2,
    refinements: int = 0,
    periodic_cuts: tuple[int, float] | None = None,
) -> SegmentMesh:
    """Mesh a segment (or ring) outline with second-order triangles.

    ``refinements`` > 0 also returns that many uniformly split meshes (``refined``),
    each with half the element size of the previous one.  ``periodic_cuts`` = (n, q)
    meshes ``cut_left`` with n nodes whose spacing grows by q from the tooth space to
    the bore, and ``cut_right`` as its image under the rotation by the segment's angle,
    so copies of the segment rotated by that angle fit node to node
    (:mod:`pipeline.mesh.ring_mesh`).
    """
    import gmsh

    src_p, src_h, info, flags = _size_sources(geom, sizes)
    grade = sizes.grading
    rim = (sizes.rim_mm or geom.rim_thickness / 4) * sizes.refine

    with gmsh_session("flexspline_segment"):
        geo = gmsh.model.geo
        tags_by_group: dict[str, list[int]] = {}
        pt = point_adder()

        def coarse_curve(c) -> bool:
            return sizes.roi_teeth is not None and c.tooth >= 0 and c.tooth not in sizes.roi_teeth

        def add_curves(curves) -> list[int]:
            tags = []
            for c in curves:
                ctrl = _subsample(c.points, 160 if not coarse_curve(c) else 24)
                ids = [pt(q) for q in ctrl]
                if np.hypot(*(c.points[0] - c.points[-1])) < 1e-12:  # closed curve (ring bore)
                    ids[-1] = ids[0]
                tag = geo.addLine(*ids) if len(ids) == 2 else geo.addSpline(ids)
                tags.append(tag)
                tags_by_group.setdefault(c.group, []).append(tag)
            return tags

        if geom.full_ring:
            outer = [c for c in geom.curves if c.name != "bore"]
            bore = [c for c in geom.curves if c.name == "bore"][0]
            outer_tags = add_curves(outer)
            closed = np.vstack([bore.points, bore.points[:1]])
            bore_tags = add_curves([type(bore)("bore", -1, "", closed)])
            loops = [geo.addCurveLoop(outer_tags), geo.addCurveLoop(bore_tags)]
        else:
            loops = [geo.addCurveLoop(add_curves(geom.curves))]
        surf = geo.addPlaneSurface(loops)
        if periodic_cuts is not None:
            n_cut, q = periodic_cuts
            left, right = tags_by_group["cut_left"][0], tags_by_group["cut_right"][0]
            # cut_left runs from the tooth space to the bore: sizes grow along it
            geo.mesh.setTransfiniteCurve(left, int(n_cut), "Progression", float(q))
        geo.synchronize()
        if periodic_cuts is not None:
            th = -2.0 * geom.half_angle  # cut_left -> cut_right: clockwise by the segment angle
            c, s_ = np.cos(th), np.sin(th)
            gmsh.model.mesh.setPeriodic(
                1, [right], [left], [c, -s_, 0, 0, s_, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
            )
        for name, tags in tags_by_group.items():
            gmsh.model.setPhysicalName(1, gmsh.model.addPhysicalGroup(1, tags), name)
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, [surf]), "flexspline")

        for opt, val in (
            ("Mesh.MeshSizeFromPoints", 0),
            ("Mesh.MeshSizeFromCurvature", 0),
            ("Mesh.MeshSizeExtendFromBoundary", 0),
            ("Mesh.Algorithm", sizes.algorithm),
            # 1D meshing integrates the size field along each spline adaptively to this
            # relative precision; gmsh's default 1e-9 costs ~12 s on a sharp-corner CTC
            # segment (floor 6e-5 mm), 1e-4 takes 0.5 s for the same element sizes
            # (root stress within 0.13 %, min angle unchanged; benchmarks/bench_fe2d.py)
            ("Mesh.LcIntegrationPrecision", 1e-4),
            ("Mesh.ElementOrder", order),
            ("Mesh.HighOrderOptimize", 0),
            ("Mesh.SecondOrderLinear", 0),
        ):
            gmsh.option.setNumber(opt, val)
        _size_fields(src_p, src_h, rim, grade)
        gmsh.model.mesh.generate(2)
        mesh = model_to_meshio()
        refined = []
        for _ in range(refinements):
            gmsh.model.mesh.setOrder(1)
            gmsh.model.mesh.refine()
            gmsh.model.mesh.setOrder(order)
            refined.append(model_to_meshio())
    quality = mesh_quality(mesh)
    info["rim_mm"] = rim
    logger.info("segment mesh: %d nodes, quality %s", len(mesh.points), quality)
    return SegmentMesh(mesh, geom, quality, info, tuple(flags), tuple(refined))


def _size_fields(src_p: np.ndarray, src_h: np.ndarray, rim: float, grade: float) -> None:
    """Background size: per size class, distance to its source points, graded to ``rim``.

    Sizes are grouped in classes a factor sqrt(2) apart (each class uses its smallest
    size), and every class is a gmsh Distance + Threshold field, so sizing runs in
    gmsh's C++ code instead of a Python callback.
    """
    import gmsh

    fld = gmsh.model.mesh.field
    h = np.minimum(src_h, rim)
    cls = np.floor(np.log(h / h.min()) / np.log(np.sqrt(2))).astype(int)
    thresholds = []
    for c in np.unique(cls):
        sel = cls == c
        hc = float(h[sel].min())
        tags = [gmsh.model.geo.addPoint(float(x), float(y), 0.0) for x, y in src_p[sel]]
        gmsh.model.geo.synchronize()
        d = fld.add("Distance")
        fld.setNumbers(d, "PointsList", tags)
        t = fld.add("Threshold")
        fld.setNumber(t, "InField", d)
        fld.setNumber(t, "SizeMin", hc)
        fld.setNumber(t, "SizeMax", rim)
        fld.setNumber(t, "DistMin", 0.0)
        fld.setNumber(t, "DistMax", max((rim - hc) / grade, 1e-12))
        thresholds.append(t)
    mn = fld.add("Min")
    fld.setNumbers(mn, "FieldsList", thresholds)
    fld.setAsBackgroundMesh(mn)


def mesh_quality(mesh: meshio.Mesh) -> dict:
    """Minimum angle (deg) and worst aspect ratio of the triangles' corner vertices."""
    tri = next(c.data for c in mesh.cells if c.type.startswith("triangle"))[:, :3]
    p = mesh.points[:, :2][tri]
    e = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 1], p[:, 0] - p[:, 2]], axis=1)
    ln = np.linalg.norm(e, axis=2)
    cosang = [
        -np.einsum("ij,ij->i", e[:, a], e[:, b]) / (ln[:, a] * ln[:, b]) for a, b in ((0, 1), (1, 2), (2, 0))
    ]
    ang = np.degrees(np.arccos(np.clip(np.stack(cosang, axis=1), -1, 1)))
    area = 0.5 * np.abs(e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0])
    # aspect ratio: longest edge / (2 sqrt(3) inradius), 1 for equilateral
    inr = 2 * area / ln.sum(axis=1)
    aspect = ln.max(axis=1) / (2 * np.sqrt(3) * inr)
    return {
        "triangles": int(len(tri)),
        "nodes": int(len(mesh.points)),
        "min_angle_deg": float(ang.min()),
        "max_aspect_ratio": float(aspect.max()),
        "min_edge_mm": float(ln.min()),
    }


#: Triangles per boundary element of a graded mesh: a boundary of sizes h, grown at
#: ``grading`` g into the interior, holds about 1 / (0.433 g) triangles per unit length
#: per 1/h (equilateral triangles of edge h have area 0.433 h^2); calibrated on gmsh's
#: segment meshes (0.35-1.45 x gmsh's count on the small config's three families at size factors 1-4, measured).
TRIANGLES_PER_BOUNDARY_ELEMENT = 1.0 / (0.433 * 0.3)


def estimate_triangles(geom: SegmentGeometry, sizes: MeshSizes = MeshSizes()) -> int:
    """Triangles gmsh will make for ``geom`` under ``sizes`` (coarse level), before meshing.

    Counts the boundary elements the size rules put on every tooth outline (the same
    rules as :func:`_size_sources`, without building its source points), times the
    graded band per boundary element, plus the rim interior at the rim size.  Cheap
    (about 1 ms) and never allocates more than the outline samples, however small the
    sizes are; used to refuse a mesh the machine cannot hold before gmsh starts.
    """
    o = geom.outline
    m = o.module_mm
    floor = (sizes.floor_mm or 2e-4 * m) * sizes.refine
    h_b = (sizes.boundary_mm or m / 12) * sizes.refine
    rim = (sizes.rim_mm or geom.rim_thickness / 4) * sizes.refine
    per_tooth = 0.0
    for run in outline_runs(o):
        s = np.linspace(0.0, run.length, max(64, int(run.length / (2e-3 * m)) + 1))
        h = np.full(len(s), h_b)
        if run.name in _ROOT_NAMES:
            kappa = np.abs(run.curvature(s))
            rho = np.where(kappa > 0, 1 / np.maximum(kappa, 1e-300), np.inf)
            h = np.clip(sizes.fillet_factor * rho * sizes.refine, floor, h_b)
        per_tooth += 2.0 * float(np.sum(np.diff(s) / h[:-1]))  # both halves
    teeth = len(geom.tooth_angles)
    span = teeth * 2 * np.pi / o.z
    area = 0.5 * span * max(o.tip_radius_mm**2 - geom.bore_radius**2, 0.0)
    boundary = teeth * per_tooth + span * geom.bore_radius / rim + 2 * geom.rim_thickness / rim
    return int(TRIANGLES_PER_BOUNDARY_ELEMENT * boundary + area / (0.433 * rim**2))
