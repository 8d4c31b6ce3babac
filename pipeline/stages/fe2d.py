"""2D FE stage: generated tooth -> segment mesh levels -> three load cases -> root stress.

For each refinement level the segment is meshed, solved for the wave generator
only, the tooth load only and both combined (one factorisation), and the smoothed
stress is sampled on the root region of every tooth flank side.  The reported
root stresses come with a Richardson estimate over the levels; a stress whose
observed order collapses is flagged as not converged and not reported.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from pipeline.config import FEConfig
from pipeline.fe.flexspline import ContactLoad, Solution, displacement_at, solve_cases
from pipeline.fe.load_cases import TOOTH_LOAD
from pipeline.fe.root_sampling import sample_root
from pipeline.fe.stiffness import axis_point, lever_arm_mm
from pipeline.fe.tooth_loads import segment_loads
from pipeline.geometry.outline import ToothOutline
from pipeline.geometry.segment import SegmentGeometry, build_segment, rotate_polar

if TYPE_CHECKING:  # pragma: no cover
    from pipeline.mesh.segment_mesh import MeshSizes

logger = logging.getLogger(__name__)

PHYSICS = (
    "2D, linear elastic, small strain, {plane}; per unit face width (forces / b, b = {b:g} mm). "
    "Wave generator: prescribed cosine bore (w = w0 cos 2phi, v = -(w0/2) sin 2phi on the neutral line, "
    "w0 = {w0:g} mm), imposed on the bore and on the segment's radial cut faces through the rim's Kirchhoff "
    "section kinematics; tooth surfaces free; the bore is not compliant (no flexible bearing, no cup). "
    "Tooth load: torque {T:g} N m shared by the engaged teeth with a sine-shaped share over {ne:g} teeth "
    "per engagement zone (two zones), each tooth's force along the inward drive-flank normal at r = {rc:.5g} mm, "
    "spread as an elliptical pressure over a {pw:.3g} mm patch; the constrained boundary is held fixed under "
    "the tooth load (rigid generator). E = {E:g} MPa, nu = {nu:g}."
)


@dataclass(frozen=True)
class LevelResult:
    """One refinement level: mesh size, solution summary and root-stress samples."""

    refine: float
    dofs: int
    quality: dict
    flags: tuple[str, ...]
    timings: dict
    samples: dict  # column -> ndarray (one row per probed point)
    stiffness: list[dict]
    solution: Solution | None = None  # kept for the finest level only
    mesh: object = None
    #: :func:`pipeline.mesh.segment_mesh.fillet_resolution` of this level (corner element
    #: size against the smallest fillet radius); a level that does not resolve its fillet
    #: is never part of a converged series
    resolution: dict = field(default_factory=dict)


@dataclass(frozen=True)
class FEResult:
    """Everything the 2D stage computed for one case."""

    segment: SegmentGeometry
    loads: list[ContactLoad]
    levels: list[LevelResult]
    summary: dict
    physics: str
    extra: dict = field(default_factory=dict)


def _stiffness(sol: Solution, geom: SegmentGeometry, loads: list[ContactLoad]) -> list[dict]:
    """Tooth stiffness k = (F/b) / delta per loaded tooth (:mod:`pipeline.fe.stiffness`).

    ``stiffness_n_per_mm_um`` uses delta of the tooth-axis point at the contact radius
    relative to the neutral-line point (independent of the patch width);
    ``stiffness_flank_point_n_per_mm_um`` the former load-point displacement.
    """
    out = []
    r_m = geom.bore_radius + geom.rim_thickness / 2
    u = sol.u[TOOTH_LOAD]
    for ld in loads:
        ang = geom.tooth_angles[ld.tooth]
        ref = r_m * np.array([np.sin(ang), np.cos(ang)])
        inside = ld.point + ld.direction * 1e-4 * geom.outline.module_mm  # just inside the flank
        disp = displacement_at(sol.basis, u, np.vstack([inside, axis_point(ld.point, ang), ref]))
        flank = float((disp[0] - disp[2]) @ ld.direction)
        delta = float((disp[1] - disp[2]) @ ld.direction)
        f = ld.force_n_per_mm
        out.append(
            {
                "tooth": ld.tooth,
                "force_per_width_n_per_mm": f,
                "lever_arm_mm": lever_arm_mm(ld.point, ld.direction),
                "patch_width_mm": ld.patch_width_mm,
                "deflection_um": 1e3 * delta,
                "stiffness_n_per_mm_um": f / (1e3 * delta) if delta > 0 else float("nan"),
                "deflection_flank_point_um": 1e3 * flank,
                "stiffness_flank_point_n_per_mm_um": f / (1e3 * flank) if flank > 0 else float("nan"),
            }
        )
    return out


#: Largest estimated DOF count of the finest 2D level.  levels = 5 of the default
#: segment (about 4.6 M DOFs) ran PARDISO out of memory on this 24 GB machine; 3 M keeps
#: a 41-tooth segment at the default 3 levels (about 2.4 M) and refuses 5 levels.
MAX_2D_DOFS = 3_000_000

#: P2 displacement DOFs per triangle of a refined segment mesh (about 2 nodes per
#: triangle, 2 components, plus the load-patch refinement): 71 950 DOFs on 10 860
#: triangles for the small CTC at 2 levels.
DOFS_PER_TRIANGLE = 6.6


def segment_sizes(outline: ToothOutline, cfg: FEConfig, loads) -> MeshSizes:
    """The coarsest level's size rules for a segment with these loads
    (:func:`pipeline.mesh.segment_mesh.segment_mesh_sizes`)."""
    from pipeline.mesh.segment_mesh import segment_mesh_sizes

    return segment_mesh_sizes(cfg, outline.module_mm, loads)


def check_2d_size(outline: ToothOutline, cfg: FEConfig, geom: SegmentGeometry, loads) -> int:
    """Estimated DOFs of the finest level; MeshError naming the fields when above
    :data:`MAX_2D_DOFS` (before gmsh starts: a tiny size would sit in gmsh for hours).

    The triangle estimate is within a factor 0.35-1.45 of gmsh's count on the shipped
    families (:func:`pipeline.mesh.segment_mesh.estimate_triangles`)."""
    from pipeline.errors import MeshError
    from pipeline.mesh.segment_mesh import estimate_triangles

    tri = estimate_triangles(geom, segment_sizes(outline, cfg, loads))
    dofs = int(DOFS_PER_TRIANGLE * tri * 4 ** (cfg.levels - 1))
    if dofs > MAX_2D_DOFS:
        raise MeshError(
            f"fe.size_factor = {cfg.size_factor:g}, fe.levels = {cfg.levels}, fe.fillet_factor = "
            f"{cfg.fillet_factor:g}, fe.floor_coef = {cfg.floor_coef:g}, fe.boundary_coef = {cfg.boundary_coef:g}, "
            f"fe.teeth = {cfg.teeth}: the finest 2D level would have about {dofs:.3g} DOFs; allowed at most "
            f"{MAX_2D_DOFS:.3g} (raise size_factor or the size coefficients, or lower levels)"
        )
    return dofs


def run_levels(outline: ToothOutline, cfg: FEConfig, geom: SegmentGeometry, loads, progress=None):
    """Mesh once at the coarsest level, split uniformly for the finer ones, solve each."""
    from pipeline.mesh.segment_mesh import fillet_resolution, mesh_segment, resolution_flag
    from pipeline.mesh.skfem_io import to_skfem

    check_2d_size(outline, cfg, geom, loads)
    t0 = time.perf_counter()
    sizes = segment_sizes(outline, cfg, loads)
    sm = mesh_segment(geom, sizes, refinements=cfg.levels - 1)
    t_mesh = (time.perf_counter() - t0) / cfg.levels  # one gmsh run shared by all levels
    out = []
    for k, (factor, mm) in enumerate(zip(cfg.level_factors, (sm.mesh, *sm.refined), strict=True)):
        if progress:
            progress(f"level {k + 1}/{cfg.levels} (size factor {factor:g})")
        t1 = time.perf_counter()
        mesh = to_skfem(mm)
        t_conv = time.perf_counter() - t1
        sol = solve_config(mesh, geom, loads, cfg)
        t2 = time.perf_counter()
        samples = sample_root(sol, geom)
        stiff = _stiffness(sol, geom, loads)
        timings = {
            "mesh_s": t_mesh,
            "convert_s": t_conv,
            **sol.timings,
            "postprocess_s": time.perf_counter() - t2,
        }
        last = k == cfg.levels - 1
        quality = sm.quality if k == 0 else {**sm.quality, **_counts(mm)}
        # every uniform split halves the coarsest level's element sizes, the corner's too
        res = fillet_resolution(sm.sizes["corner_size_mm"] / 2**k, sm.sizes["min_fillet_radius_mm"])
        flag = resolution_flag(res)
        flags = tuple(f for f in sm.flags if "NOT resolved" not in f) + ((flag,) if flag else ())
        out.append(
            LevelResult(
                factor,
                sol.dofs,
                quality,
                flags,
                timings,
                samples,
                stiff,
                sol if last else None,
                mm if last else None,
                res,
            )
        )
    return out


def solve_config(mesh, geom: SegmentGeometry, loads, cfg: FEConfig) -> Solution:
    """:func:`solve_cases` with the WG and material data of an FE config."""
    w0 = cfg.w0_mm if cfg.w0_mm is not None else geom.outline.module_mm
    # Math angle of the WG major axis: the central tooth (+y) sits position_deg from it.
    phi_major = np.pi / 2 - np.radians(cfg.position_deg)
    flank_groups = [g for g in mesh.boundaries if g.endswith(("_drive", "_coast"))]
    return solve_cases(
        mesh,
        geom,
        loads=loads,
        flank_groups=flank_groups,
        w0_mm=w0,
        phi_major_rad=phi_major,
        E_mpa=cfg.youngs_modulus_mpa,
        nu=cfg.poisson_ratio,
        plane=cfg.plane,
        backend=cfg.backend,
    )


def _counts(mesh) -> dict:
    tri = next(c.data for c in mesh.cells if c.type.startswith("triangle"))
    return {"triangles": int(len(tri)), "nodes": int(len(mesh.points))}


#: Observed-order bounds of a converged series of quadratic (P2) elements.  Stresses are
#: displacement derivatives: O(h^2) pointwise on a smooth (resolved, singularity-free)
#: fillet, and the nodal-averaged stress may superconverge by at most one order, so an
#: observed order above 3 says the three levels are not in the asymptotic range (the
#: differences are dominated by something other than the leading error term, e.g. a
#: floor-limited corner being resolved level by level); below 0.5 the series is singular
#: or pre-asymptotic.  Displacement quantities (stiffness) converge one order faster:
#: O(h^3), bound 4.
STRESS_ORDER_BOUNDS = (0.5, 3.0)
DISPLACEMENT_ORDER_BOUNDS = (0.5, 4.0)


def richardson(
    values: list[float],
    ratio: float = 2.0,
    *,
    order_bounds: tuple[float, float] = STRESS_ORDER_BOUNDS,
    resolved: list[bool] | None = None,
) -> dict:
    """Convergence verdict, observed order, extrapolated value and error estimate.

    ``values`` run coarse -> fine with mesh sizes in ``ratio`` steps; ``resolved`` (one
    flag per level, same order) says whether each level's mesh resolves the geometry the
    value depends on (the root fillet).  Rules, on the three finest levels f1, f2, f3:

    - any of them unresolved: not converged, whatever the numbers do (a floor-limited
      sharp corner gives a smooth-looking series that converges to the wrong value);
    - monotone with the three-level ratio R = (f2 - f1) / (f3 - f2) in
      [ratio^p_min, ratio^p_max] (observed order p = log R / log ratio inside
      ``order_bounds``: the asymptotic range): Richardson, error = |f_ext - f3|;
    - otherwise, if the two finest levels differ by at most 1 %: converged without an
      established order, error = 2 |f3 - f2| (conservative);
    - otherwise not converged (e.g. a re-entrant corner: the stress keeps rising by
      tens of percent per halving), and the value must not be reported.

    The result carries ``three_level_ratio``, ``order_bounds`` and ``resolved``.
    """
    f = np.asarray(values, float)
    p_min, p_max = order_bounds
    out = {
        "levels": f.tolist(),
        "order": None,
        "three_level_ratio": None,
        "order_bounds": [float(p_min), float(p_max)],
        "extrapolated": None,
        "error_estimate": None,
        "converged": False,
        "resolved": None if resolved is None else [bool(r) for r in resolved],
    }
    if len(f) < 3:
        out["reason"] = "fewer than 3 levels: no error estimate"
        return out
    if not np.all(np.isfinite(f[-3:])):
        out["reason"] = "a level's value is not finite: not converged"
        return out
    f1, f2, f3 = f[-3:]
    scale = max(abs(f3), 1e-12)
    monotone = abs(f1 - f2) > 0 and abs(f2 - f3) > 0 and (f1 - f2) * (f2 - f3) > 0
    if monotone:
        r3 = float(abs(f1 - f2) / abs(f2 - f3))
        out["three_level_ratio"] = r3
        out["order"] = float(np.log(r3) / np.log(ratio))
    if resolved is not None:
        bad = [i + 1 for i, r in enumerate(resolved) if not r and i >= len(f) - 3]
        if bad:
            out["reason"] = (
                f"fillet not resolved on level{'s' if len(bad) > 1 else ''} {', '.join(map(str, bad))} "
                f"of {len(f)}: not converged (a series on an unresolved corner converges to a wrong value)"
            )
            return out
    p = out["order"]
    if monotone and p_min <= p <= p_max:
        ext = f3 + (f3 - f2) / (ratio**p - 1)
        out.update(
            extrapolated=float(ext),
            error_estimate=float(abs(ext - f3)),
            converged=True,
            reason=f"monotone, observed order {p:.2f} (asymptotic range {p_min:g} to {p_max:g})",
        )
        return out
    if abs(f3 - f2) <= 0.01 * scale:
        why = f"observed order {p:.2f} outside {p_min:g} to {p_max:g}" if monotone else "not monotone"
        out.update(
            extrapolated=float(f3),
            error_estimate=float(max(2 * abs(f3 - f2), 1e-9 * scale)),
            converged=True,
            reason=f"two finest levels within 1 % ({why}: order not established)",
        )
        return out
    out["reason"] = (
        f"changes {100 * abs(f3 - f2) / scale:.1f} % between the finest levels"
        + (f" at observed order {p:.2f} (asymptotic range {p_min:g} to {p_max:g})" if p is not None else "")
        + ": not converged (singular or under-resolved)"
    )
    return out


def _extremes(samples: dict, case: str, tooth: int) -> dict:
    """Extremes over both root sides of one tooth (the segment's central tooth: the outer
    teeth feel the cut-face conditions)."""
    on = np.flatnonzero(samples["tooth"] == tooth)
    s1, s2 = samples[f"{case}_s1"][on], samples[f"{case}_s2"][on]
    i, k = int(on[np.argmax(s1)]), int(on[np.argmin(s2)])

    def where(idx):
        return {
            "tooth": int(samples["tooth"][idx]),
            "side": str(samples["side"][idx]),
            "segment": str(samples["segment"][idx]),
            "radius_mm": float(samples["r_mm"][idx]),
            "normal_angle_deg": float(samples["normal_angle_deg"][idx]),
        }

    return {
        "max_tension_mpa": float(samples[f"{case}_s1"][i]),
        "max_tension_at": where(i),
        "max_compression_mpa": float(samples[f"{case}_s2"][k]),
        "max_compression_at": where(k),
        "max_von_mises_mpa": float(samples[f"{case}_vm"][on].max()),
    }


def analyse_segment(
    outline: ToothOutline, cfg: FEConfig, iso_point_mm=None, progress=None, kinematic=None
) -> FEResult:
    """Run every refinement level for one case and summarise with error estimates."""
    geom = build_segment(outline, cfg.teeth, cfg.rim_thickness_mm)
    loads = segment_loads(geom, cfg, outline.z, kinematic)
    levels = run_levels(outline, cfg, geom, loads, progress)
    summary = {}
    resolved = [bool(lv.resolution.get("resolved", True)) for lv in levels]
    for case in levels[-1].solution.u:
        per_level = [_extremes(lv.samples, case, len(geom.tooth_angles) // 2) for lv in levels]
        fine = per_level[-1]
        entry = dict(fine)
        for key in ("max_tension_mpa", "max_compression_mpa", "max_von_mises_mpa"):
            conv = richardson([p[key] for p in per_level], resolved=resolved)
            entry[f"{key}_convergence"] = conv
            entry[key] = fine[key] if conv["converged"] else None
            entry[f"{key}_finest_level"] = fine[key]
            entry[f"{key}_error_estimate"] = conv["error_estimate"] if conv["converged"] else None
        if iso_point_mm is not None:
            entry["iso30_point_mpa"] = _at_point(levels[-1], case, iso_point_mm, geom)
        summary[case] = entry
    stiff = levels[-1].stiffness
    summary["stiffness"] = stiff
    w0 = cfg.w0_mm if cfg.w0_mm is not None else outline.module_mm
    from pipeline.fe.model_range import model_range

    summary["model_range"] = model_range(
        w0_mm=w0,
        module_mm=outline.module_mm,
        neutral_radius_mm=geom.bore_radius + geom.rim_thickness / 2,
        max_von_mises_mpa=max(summary[c]["max_von_mises_mpa_finest_level"] for c in levels[-1].solution.u),
        youngs_modulus_mpa=cfg.youngs_modulus_mpa,
    )
    rc = cfg.contact_radius_mm or outline.pitch_radius_mm
    physics = PHYSICS.format(
        plane=f"plane {cfg.plane}",
        b=cfg.face_width_mm,
        w0=w0,
        T=cfg.torque_nm,
        ne=cfg.engaged_teeth,
        rc=rc,
        pw=cfg.patch_width_coef * outline.module_mm,
        E=cfg.youngs_modulus_mpa,
        nu=cfg.poisson_ratio,
    )
    return FEResult(geom, loads, levels, summary, physics)


def _at_point(level: LevelResult, case: str, point_right_half: np.ndarray, geom: SegmentGeometry) -> dict:
    """Max principal at the ISO 30-degree tangent point of the most stressed tooth side."""
    s = level.samples
    out = {}
    centre = len(geom.tooth_angles) // 2
    for side, mirror in (("drive", 1.0), ("coast", -1.0)):
        sel = (s["tooth"] == centre) & (s["side"] == side)
        p = rotate_polar(np.asarray(point_right_half) * [mirror, 1.0], geom.tooth_angles[centre])
        d = np.hypot(s["x_mm"][sel] - p[0], s["y_mm"][sel] - p[1])
        i = int(np.argmin(d))
        out[side] = float(s[f"{case}_s1"][sel][i])
    return out
