"""Whole-ring 2D model: every tooth at once, fine only around a region of interest.

Used (a) to check the segment's cut-face conditions (the segment's central tooth
against ring tooth 0 at the same wave-generator position) and (b) to give the
stress cycle a root point sees per wave-generator revolution: all Z teeth are
identical, so tooth j at angle phi_j from the major axis shows what one tooth sees
when the generator has turned to put it there.  The cycle is read at one material
point (the critical point of the combined case) as the surface-tangent stress
(signed: the only stress component on a free surface in 2D).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from pipeline.config import FEConfig
from pipeline.fe.flexspline import Solution
from pipeline.fe.load_cases import COMBINED, WAVE_GENERATOR
from pipeline.fe.root_sampling import sample_root
from pipeline.fe.tooth_loads import segment_loads
from pipeline.geometry.outline import ToothOutline
from pipeline.geometry.segment import SegmentGeometry, build_segment
from pipeline.stages.fe2d import solve_config


@dataclass(frozen=True)
class RingResult:
    """Ring solution summary.

    ``cycle`` maps case -> side -> dict with ``phi_deg`` (tooth angle from the WG
    major axis, one value per tooth) and ``stress_mpa`` at the tracked point, plus
    max / min / mean / amplitude (mean = (max + min)/2, amplitude = (max - min)/2).
    """

    geometry: SegmentGeometry
    dofs: int
    quality: dict
    timings: dict
    samples: dict
    cycle: dict
    roi: tuple[int, ...]
    solution: Solution | None = None
    #: fillet resolution of the fine (region-of-interest) and the coarse teeth
    #: (:func:`pipeline.mesh.segment_mesh.fillet_resolution`) and ``cycle_resolved``: the
    #: cycle is read on every tooth, so it is resolved only when both kinds are
    resolution: dict = field(default_factory=dict)


def analyse_ring(
    outline: ToothOutline,
    cfg: FEConfig,
    *,
    roi_teeth: int = 5,
    coarse_factor: float = 2.0,
    refine: float = 1.0,
    mesher: str = "sectors",
    progress=None,
) -> RingResult:
    """Mesh and solve the whole ring (WG on the bore, tooth loads on every engaged tooth).

    ``mesher``: "sectors" (default) copies a fine and a coarse one-tooth sector mesh
    round the ring (:mod:`pipeline.mesh.ring_mesh`); "gmsh" meshes the whole outline in
    one gmsh run (the reference the sector mesh is tested against).  ``progress(text)``
    (optional) hears "mesh", "solve" and "stress cycle".
    """
    from pipeline.geometry.segment import rotate_polar
    from pipeline.mesh.ring_mesh import mesh_ring
    from pipeline.mesh.segment_mesh import MeshSizes, load_patch_points, mesh_segment, patch_size_mm
    from pipeline.mesh.skfem_io import to_skfem

    z, m = outline.z, outline.module_mm
    geom = build_segment(outline, z, cfg.rim_thickness_mm)
    loads = segment_loads(geom, cfg, z)
    half = roi_teeth // 2
    roi = tuple(sorted({j % z for j in range(-half, half + 1)}))
    say = progress or (lambda _s: None)
    say("mesh")
    t0 = time.perf_counter()
    base = MeshSizes(
        fillet_factor=cfg.fillet_factor,
        floor_mm=cfg.floor_coef * m,
        boundary_mm=cfg.boundary_coef * m,
        refine=refine,
        coarse_factor=coarse_factor,
    )
    if getattr(cfg, "ring_coarse_fillet", "resolve") == "resolve":
        base = replace(base, coarse_floor_coef=resolving_coarse_floor_coef(outline, geom.rim_thickness, base))
    if mesher == "sectors":
        # the fine teeth's load patches, brought into the sector frame (tooth on +y)
        local = {}
        for ld in loads:
            if ld.tooth in roi:
                q = rotate_polar(np.asarray(ld.point, float)[None, :], -geom.tooth_angles[ld.tooth])[0]
                local[tuple(np.round(q, 9))] = (
                    float(q[0]),
                    float(q[1]),
                    patch_size_mm(ld.patch_width_mm, refine),
                )
        sm = mesh_ring(outline, geom.rim_thickness, base, roi, tuple(local.values()))
    elif mesher == "gmsh":
        extra = load_patch_points([ld for ld in loads if ld.tooth in roi], refine)
        sizes = replace(base, extra_points=extra, roi_teeth=roi, algorithm=5)
        sm = mesh_segment(geom, sizes)
    else:
        raise ValueError(f"mesher must be 'sectors' or 'gmsh', not {mesher!r}")
    resolution = ring_resolution(sm, all_fine=len(roi) >= z)
    mesh = to_skfem(sm.mesh)
    t_mesh = time.perf_counter() - t0
    say("solve")
    sol = solve_config(mesh, geom, loads, cfg)
    t1 = time.perf_counter()
    say("stress cycle")
    samples = sample_root(sol, geom, teeth=roi)  # full root curves on the fine teeth only
    cycle = _cycle(sol, samples, geom, cfg)
    timings = {"mesh_s": t_mesh, **sol.timings, "postprocess_s": time.perf_counter() - t1}
    return RingResult(geom, sol.dofs, sm.quality, timings, samples, cycle, roi, sol, resolution)


#: ``[fe] ring_coarse_fillet = "resolve"``: the coarse teeth's corner elements at this
#: fraction of the smallest fillet radius (below the 0.5 of the resolution rule, so
#: gmsh's size rounding cannot push them over it)
RESOLVE_RATIO = 0.45


def resolving_coarse_floor_coef(outline: ToothOutline, rim_thickness_mm: float, sizes) -> float:
    """The coarse teeth's floor (times m and ``refine``) that resolves the fillet:
    min(the default floor, 0.45 rho_min / (m refine))."""
    from pipeline.mesh.segment_mesh import _size_sources

    sector = build_segment(outline, 1, rim_thickness_mm)
    rho = _size_sources(sector, sizes)[2]["min_fillet_radius_mm"]
    if not np.isfinite(rho):
        return sizes.coarse_floor_coef
    return float(min(sizes.coarse_floor_coef, RESOLVE_RATIO * rho / (outline.module_mm * sizes.refine)))


def ring_resolution(sm, *, all_fine: bool = False) -> dict:
    """Fillet resolution of a ring mesh's fine and coarse teeth and ``cycle_resolved``.

    ``sm``: a :class:`pipeline.mesh.ring_mesh.RingMesh` (sector-built) or a
    :class:`pipeline.mesh.segment_mesh.SegmentMesh` of the whole ring with ``roi_teeth``.
    The stress cycle is read on every tooth, so it is resolved only when the coarse
    teeth resolve the fillet too (or there are none: ``all_fine``).
    """
    from pipeline.mesh.segment_mesh import fillet_resolution

    if hasattr(sm, "sectors"):
        rho = sm.sectors["fine"].sizes["min_fillet_radius_mm"]
        h_fine, h_coarse = (sm.sectors[k].sizes["corner_size_mm"] for k in ("fine", "coarse"))
    else:
        rho = sm.sizes["min_fillet_radius_mm"]
        h_fine, h_coarse = sm.sizes["corner_size_mm"], sm.sizes["coarse_corner_size_mm"]
    out = {"fine": fillet_resolution(h_fine, rho), "coarse": fillet_resolution(h_coarse, rho)}
    out["cycle_resolved"] = out["fine"]["resolved"] and (all_fine or out["coarse"]["resolved"])
    return out


#: the load cases whose cycle the ring tracks (the report shows whichever metrics.json holds)
CYCLE_CASES = (WAVE_GENERATOR, COMBINED)


def _cycle(
    sol: Solution, samples: dict, geom: SegmentGeometry, cfg: FEConfig, cases: tuple[str, ...] = CYCLE_CASES
) -> dict:
    """Surface-tangent stress at the critical local point of each side, on every tooth, for
    each of ``cases``.

    The point is the combined case's maximum over the fine region-of-interest teeth;
    the same material point (same local position on the root curve) is then probed on
    all Z teeth, which is what one tooth sees as the generator turns.
    """
    from pipeline.fe.probe import sample_boundary
    from pipeline.fe.tooth_loads import root_points

    phi = np.degrees(np.radians(cfg.position_deg) - geom.tooth_angles)  # CCW from the major axis
    phi = (phi + 180.0) % 360.0 - 180.0
    order = np.argsort(phi)
    local_pts = {}  # side -> list of (group, points (n, 2), normals (n, 2)) in tooth 0's frame
    for nm, side, _ids, q, n in root_points(geom, teeth=[0]):
        local_pts.setdefault(side, []).append((f"{nm}_{side}", q, n))
    out = {c: {} for c in cases if c in sol.fields}
    for side in ("drive", "coast"):
        on = (samples["side"] == side) & (samples["tooth"] == 0)
        local = int(samples["local"][on][int(np.argmax(samples[f"{COMBINED}_s1"][on]))])
        group, q, n, k = _locate(local_pts[side], local)
        ang = geom.tooth_angles
        c, sn = np.cos(-ang), np.sin(-ang)
        pts = np.column_stack([c * q[k, 0] - sn * q[k, 1], sn * q[k, 0] + c * q[k, 1]])
        nrm = np.column_stack([c * n[k, 0] - sn * n[k, 1], sn * n[k, 0] + c * n[k, 1]])
        tan = np.column_stack([nrm[:, 1], -nrm[:, 0]])
        for case in out:
            st = sample_boundary(
                sol.fields[case], group, pts, max_distance_mm=0.05 * geom.outline.module_mm
            ).stress
            vals = st.sxx * tan[:, 0] ** 2 + 2 * st.sxy * tan[:, 0] * tan[:, 1] + st.syy * tan[:, 1] ** 2
            out[case][side] = {
                "phi_deg": phi[order].tolist(),
                "stress_mpa": vals[order].tolist(),
                "local_point": local,
                "radius_mm": float(np.hypot(*q[k])),
                "max_mpa": float(vals.max()),
                "min_mpa": float(vals.min()),
                "mean_mpa": float(0.5 * (vals.max() + vals.min())),
                "amplitude_mpa": float(0.5 * (vals.max() - vals.min())),
            }
    return out


def _locate(curves: list, local: int):
    """(group, points, normals, index) of the ``local``-th root point of one side."""
    for group, q, n in curves:
        if local < len(q):
            return group, q, n, local
        local -= len(q)
    raise IndexError("tracked root point outside the sampled curves")
