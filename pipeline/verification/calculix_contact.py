"""CalculiX contact cross-check of the whole-ring contact solver on the same mesh.

Model (the Z 40 test ring of ``tests/integration/test_contact_ring.py``: ISO involute,
m 1, Z_f 40 against a Z_c 42 circular spline, rim 5 mm, w0 = m, plane stress): our
:func:`~pipeline.contact.ring.solve_ring_contact` with ``bore = "prescribed"`` (the
Kirchhoff wave-generator field on the bore, turned rigidly by the output rotation that
meets the torque) and a rigid fixed circular spline, at no load and at each torque
(default 20 and 40 N m: the test ring's torque and twice it).

The circular spline (default, :func:`_teeth`) is the clash-free one: conjugate to the FS
tooth under the w0 = m wave with 10 um normal backlash
(:func:`pipeline.kinematics.conjugate.conjugate_circular_spline`), its outline simplified
to 0.1 um (:data:`CS_SIMPLIFY_MM`; the same polyline in both codes).  No tooth touches at
no load; under load the FS tip corners of 3 teeth (20 N m) and 4 teeth (40 N m) in each
engagement zone bear on the CS flanks.  ``cs_generation = "rack"`` keeps the
rack-generated CS, which interferes at no load on 36 of 40 teeth (a torque that is a small
change on a 1e5 N preload, tip-to-tip clash near the minor axis; :func:`rack_checks`):
not a verification.

The same problem in CalculiX, written from the same mesh:

- flexspline: the ring's 6-node triangles as CPS6 (a 0.01 mm slab, see
  :mod:`pipeline.verification.calculix` on the thickness);
- circular spline: a strip of linear triangles (CPS3) laid outside the rigid CS
  polyline our solver uses, every node fixed: its inner edges are exactly our straight
  master segments and it cannot move (rigid and fixed);
- bore: our solution's output rotation is prescribed with the Kirchhoff field
  (``g + theta (-y, x)``), so ccx solves the same displacement-driven contact problem
  and its bore reactions give the torque it carries there;
- contact: ``*CONTACT PAIR, TYPE=NODE TO SURFACE``, slaves the corner nodes of every
  tooth surface (ours are the same nodes), master the strip edges, frictionless,
  ``PRESSURE-OVERCLOSURE=LINEAR`` penalty; run at two slopes to show its results do
  not depend on the penalty (1e8 -> 1e9 still moves the largest force by 15 %, 1e10 ->
  1e11 by 0.2 %: the defaults are 1e10 and 1e11 MPa/mm).

Compared (:func:`clash_free_checks`): at no load that ccx has no CS reaction either;
at each torque the torque from ccx's bore reactions at our rotation, the rotation at
which ccx carries the torque, the torsional mesh stiffness between the two torques, the
set of loaded teeth, every loaded tooth's contact force (ccx: the reactions of the strip
nodes, each given to the tooth of the nearest FS surface node in the deformed
configuration; ours: ``TorqueStep.tooth_force_n``), the penalty change, and the peak
root stress over all teeth and over the loaded teeth (ccx: max surface-tangent stress
over the root-region nodes; ours: ``TorqueStep.root_stress_mpa``).

What was found (2026-12-22): the first run disagreed (ours loaded tooth 2 at 20 N m,
ccx did not); the cause was ours: the closest-segment search in
:func:`pipeline.contact.master.project` looked only at the 8 nearest segment midpoints,
which on an outline with segments of very different lengths (the simplified CS: 0.8 um
to 0.27 mm) missed the true closest segment and made a false contact (gap -1e-15 mm
where the true gap is 2.6 um).  Fixed there (exact search); afterwards every check
passes on the coarse mesh.  What remains between the codes is their FE difference on
the same mesh (no-load tip positions 0.07-0.38 um apart: see the tolerances).  Each ccx
solve takes about 40-90 s wall on 2 shared cores: ``benchmarks/calculix_contact.py`` (exit
status 1 on a failed tolerance) and a slow test.  The contact run works on the coarse mesh
(boundary_coef 0.5, fillet_factor 1.0) only: on finer ones (0.5 / 0.5, 0.4 / 0.7,
0.25 / 0.3) ccx 2.20's SPOOLES factorisation aborts in the contact iterations ("fatal
error in GPart_makeYCmap"; the iterative Cholesky solver did not converge); the same decks
without the contact pair run, which is how the root-stress refinement was measured.
"""

from __future__ import annotations

import logging
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.verification.calculix import (
    CalculixError,
    ccw_triangles,
    find_ccx,
    group_nodes,
    read_frd,
    run_ccx,
    tangent_stress,
)
from pipeline.verification.check import Check

logger = logging.getLogger(__name__)

Z, MODULE_MM, RIM_MM = 40, 1.0, 5.0
THICKNESS_MM = 0.01  # CPS6 slab (plane stress: thin against the 1 mm module)

#: Tolerances, each with its reason.  Measured (``benchmarks/calculix_contact.py``, mesh
#: boundary_coef 0.5, fillet_factor 1.0, T = 0 and 20 N m): on the 16 flank-contact teeth ccx
#: at 1e9 MPa/mm is above ours by 0.3-0.8 % of the largest force on teeth 1-3 and 17-19 and by
#: 4.5-5.1 % on teeth 4 and 16 (beside the excluded ones); a tenfold penalty (1e8 -> 1e9) moves them by <= 2.3 % of the
#: largest, so the 1e9 result is within about 0.3 % of its penalty limit (overclosure ~ 1/K).
#: Torque: ccx gives T - 129.7 N m at both states (-129.7 at T = 0, -108.9 at 20: the same
#: offset, 0.48 % of the 26 844 N m sum of |tooth moments|, from the preload's asymmetry).  Root stress: ours is 5-11 %
#: above ccx tooth by tooth on teeth 1-3 and 17-19 and 74 % on teeth 4 and 16; the peak over
#: the flank teeth 8.5 % (10 917 against 10 064 MPa).  The problem itself is
#: dominated by the rack-generated pair's no-load interference (forces ~1e5 N per tooth,
#: root stresses ~1e4 MPa: far outside the linear-elastic range, but the same linear
#: problem for both codes).
FORCE_TOL = (
    0.06,
    "6 % of the largest flank-contact tooth force, tooth by tooth: the same corner-node slaves on "
    "the same straight master segments, ccx's penalty (<= 0.3 % from its limit at 1e9) against our "
    "Lagrange multipliers; observed 0.3-0.8 %, and 5.1 % on the teeth beside the excluded tip-clash "
    "teeth, which feel them (where the codes differ, see flank_teeth) through the rim",
)
TORQUE_TOL = (
    0.01,
    "1 % of the sum of |tooth moments|: ccx's bore reactions with our output rotation prescribed must "
    "give back our torque; the net torque is a small difference of large preload moments, so it is "
    "measured against their sum",
)
ROOT_TOL = (
    0.10,
    "10 %, loose and partly set on what was seen (+8.5 %): peak root stress over the flank-contact "
    "teeth; ccx's extrapolated, averaged nodal stress against our P2 projection sampled on the outline, "
    "on a coarse fillet mesh (elements as large as the fillet radius, ten times the pipeline's rule; the "
    "segment check shows 1.5-2 % at its level 0), with contact low on the flank at this interference; "
    "tooth by tooth the two differ by 5-11 % and more (not checked)",
)
PENALTY_TOL = (
    0.03,
    "3 % of the largest flank-contact tooth force between the two penalty slopes (x 10 apart): the "
    "penalty overclosure error falls as 1/K, so a change below 3 % puts the stiffer one within 0.3 % "
    "of the penalty limit",
)


#: Clash-free pair (the default): tolerances and their reasons.  Measured
#: (``benchmarks/calculix_contact.py``, coarse mesh boundary_coef 0.5, fillet_factor 1.0,
#: 9 504 nodes, penalties 1e10 / 1e11): at no load, with no contact in either code, the
#: two FE solutions of the prescribed bore differ at the loaded teeth's tips by 0.07-0.38 um
#: (of ~1 mm displacement; 0.93 um at most anywhere): quadrature of the curved P2 / CPS6
#: elements.  Our contact stiffness of the most loaded tooth is 139 N/um (its force from
#: 564 to 755 N over 1.37 um of tip turn between 20 and 40 N m), so that FE difference alone
#: moves a tooth force by up to ~50 N (9 % of the largest) and the rotation at first
#: contact by up to 0.38 um / 21 mm = 18 urad (1.2 %).  Observed: forces within 5.6 % / 3.9 %
#: of the largest, the rotation within 0.22 % / 0.19 %, the torque at our rotation
#: -5.3 % / -2.4 % (20 / 40 N m), the torsional mesh stiffness +0.5 %.
LOADED_SHARE = 0.02
NOLOAD_TOL = (
    1e-3,
    "no load, no contact: the pair is 5 um clear on each flank along the whole path and neither "
    "code's ring closes it (ours: no active row); 1e-3 of the loaded scale leaves room for round-off only",
)
TORQUE_TOL_FREE = (
    0.10,
    "10 %: at a fixed rotation the torque is the steep mesh stiffness (3.1e5 N m/rad) times the rotation "
    "past first contact, which the two FE codes place up to 18 urad apart (their no-load tip positions "
    "differ by up to 0.38 um): up to 5 N m, 27 % at 20 N m in the worst case; the rotation and the mesh "
    "stiffness are the sharper checks",
)
ROTATION_TOL = (
    0.012,
    "1.2 %: the rotation at which ccx carries T (on its own torque-rotation secant) against ours; "
    "the no-load FE tip-position difference (<= 0.38 um at 21 mm, 18 urad) shifts first contact by up "
    "to 1.2 % of the rotation",
)
STIFFNESS_TOL = (
    0.03,
    "3 %: the torsional mesh stiffness dT/dtheta between the two torques (the load-dependent part, free "
    "of the first-contact offset): both codes solve the same linear FE with the same contact nodes and "
    "segments; ccx's penalty at 1e11 is 0.07 % from 1e10; 3 % allows the FE (quadrature) difference in the "
    "tooth compliances",
)
FORCE_TOL_FREE = (
    0.10,
    "10 % of the largest tooth force, tooth by tooth on every loaded tooth: the no-load FE tip-position "
    "difference (<= 0.38 um) times the contact stiffness (139 N/um) is up to 53 N, 9 % of the largest "
    "(564 N at 20 N m); contact itself adds little (same nodes on the same segments, ccx's penalty "
    "converged to 0.2 %)",
)
ROOT_TOL_FREE = (
    0.08,
    "8 %, set after seeing +5.6 % on this coarse mesh (not a priori): peak root stress, which is the wave "
    "generator's bending (the same at no load); ccx's extrapolated, averaged nodal stress against our P2 "
    "field sampled on the outline.  Refining the fillet (no-contact decks, T = 0) shows the difference "
    "is our recovery converging from above while ccx's has settled: fillet_factor 1.0 / 0.5 / 0.3 "
    "(the test ring's mesh): ours 10 078 / 10 836 / 10 554 MPa, ccx 9 547 / 10 262 / 10 238, ours +5.6 / "
    "+5.6 / +3.1 % (the segment check's node-wise band is 3 %)",
)


@dataclass
class ContactComparison:
    torques_nm: tuple[float, ...]
    cs_generation: str
    slopes_mpa_per_mm: tuple[float, ...]
    nodes: int
    elements: int
    slaves: int
    master_faces: int
    ours: dict = field(default_factory=dict)  # tooth_force_n, root_stress_mpa, rotation_rad
    ccx: dict = field(default_factory=dict)  # slope -> dict of the same and torque_nm
    seconds: dict = field(default_factory=dict)


#: The clash-free pair's CS: conjugate to the FS tooth under the w0 = m wave with 10 um
#: normal backlash.  The ISO involute's full-depth FS tip cuts the conjugate CS tip to a
#: point at the rack bore (20 mm; the generation asks for at least 20.244 mm), so the bore
#: is 20.4 mm, and the envelope folds back by 15 um near r = 21.75 mm (its root corner),
#: cut away by ``max_overhang_coef`` 0.02 (20 um).
CS_BACKLASH_MM, CS_BORE_MM, CS_MAX_OVERHANG_COEF = 0.01, 20.4, 0.02


def _teeth(cs_generation: str = "conjugate"):
    """The FS tooth and the CS tooth: ``"conjugate"`` (clash-free, the default) or ``"rack"``
    (the rack-generated Z 42 CS, interfering at no load)."""
    from pipeline.config import InvoluteProfile
    from pipeline.geometry.generate import generate_tooth
    from pipeline.kinematics.conjugate import conjugate_circular_spline
    from pipeline.stages.geometry import build_rack

    rack = build_rack(InvoluteProfile(family="involute"), MODULE_MM, 0.005)
    fs = generate_tooth(rack, Z)
    if cs_generation == "rack":
        return fs, generate_tooth(rack, Z + 2, internal=True)
    cs = conjugate_circular_spline(
        fs,
        Z + 2,
        w0_mm=MODULE_MM,
        neutral_radius_mm=fs.root_radius - RIM_MM / 2,
        bore_radius_mm=CS_BORE_MM,
        root_clearance_mm=rack.tool_root_y - rack.addendum,
        backlash_mm=CS_BACKLASH_MM,
        max_overhang_coef=CS_MAX_OVERHANG_COEF,
    )
    return fs, _simplified(cs, CS_SIMPLIFY_MM)


#: The conjugate CS outline comes at 0.5-20 um spacing (3626 points per half tooth, 137 k
#: master segments on the loaded teeth: over 20 min per ccx solve); both codes use it
#: simplified to 0.1 um chord deviation (1013 points; 2 % of the 5 um half backlash, and
#: the same polyline in both, so it does not enter the comparison).
CS_SIMPLIFY_MM = 1e-4


def _simplified(outline, tol_mm: float):
    """``outline`` with its half-tooth polyline simplified (Douglas-Peucker, end points kept)."""
    from dataclasses import replace

    import shapely

    p = outline.points
    q = np.asarray(shapely.LineString(p).simplify(tol_mm, preserve_topology=False).coords)
    from scipy.spatial import cKDTree

    d, idx = cKDTree(p).query(q)
    if d.max() > 1e-12 or idx[0] != 0 or idx[-1] != len(p) - 1:
        raise CalculixError("CS outline simplification did not keep its own points and ends")
    return replace(outline, points=p[idx], names=outline.names[idx])


def _fe_cfg(boundary_coef: float = 0.25, fillet_factor: float = 0.3):
    from pipeline.config import FEConfig

    return FEConfig(
        w0_mm=MODULE_MM, rim_thickness_mm=RIM_MM, boundary_coef=boundary_coef, fillet_factor=fillet_factor
    )


def _ring(fs, fe_cfg):
    """The ring mesh as the contact stage builds it (one fine tooth pair, coarse factor 1)."""
    from pipeline.geometry.segment import build_segment
    from pipeline.mesh.ring_mesh import mesh_ring
    from pipeline.mesh.segment_mesh import MeshSizes
    from pipeline.mesh.skfem_io import to_skfem

    geom = build_segment(fs, fs.z, fe_cfg.rim_thickness_mm)
    sizes = MeshSizes(
        fillet_factor=fe_cfg.fillet_factor,
        floor_mm=fe_cfg.floor_coef * fs.module_mm,
        boundary_mm=fe_cfg.boundary_coef * fs.module_mm,
        refine=1.0,
        coarse_factor=1.0,
    )
    rm = mesh_ring(fs, geom.rim_thickness, sizes, (0, fs.z // 2))
    return geom, rm.mesh, to_skfem(rm.mesh)


def _cs_polyline(cs) -> np.ndarray:
    """The rigid CS outline our solver uses (the generated one smoothed, see
    :func:`pipeline.contact.ring.smoothed_cs`), counter-clockwise, closed implicitly."""
    from pipeline.contact.ring import smoothed_cs
    from pipeline.geometry.segment import rotate_polar

    p = rotate_polar(smoothed_cs(cs)[0].gear(), np.pi / cs.z)
    d = np.roll(p, -1, axis=0) - p
    p = p[np.linalg.norm(d, axis=1) > 1e-12]
    area2 = float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
    return p if area2 > 0 else p[::-1]


def _strip(p: np.ndarray, depth: float, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (k, 2) and CPS3 triangles (2 m, 3) of a strip outside the chosen ``segments``
    (indices i: p_i -> p_{i+1}) of the closed ccw polyline ``p``.

    Each vertex v gets a node at p_v and one at q_v = p_v + ``depth`` along the vertex
    normal pointing away from the FS (right of the ccw direction).  Triangle k (k < m)
    is (p_{i+1}, p_i, q_i): counter-clockwise, its face 1 (nodes 1-2) is the segment, with
    the outward normal towards the FS; triangle m + k = (p_{i+1}, q_i, q_{i+1}) closes the
    quad.  ``depth`` must be below the shortest segment (the generated CS outline has
    segments of 0.5-20 um) or concave corners invert; the strip is fixed, so its shape
    beyond the master edges does not matter.
    """
    n = len(p)
    d = np.roll(p, -1, axis=0) - p
    t = d / np.linalg.norm(d, axis=1)[:, None]
    right = np.column_stack([t[:, 1], -t[:, 0]])  # segment normals into the CS
    vn = right + np.roll(right, 1, axis=0)
    vn /= np.linalg.norm(vn, axis=1)[:, None]
    i = np.asarray(segments)
    j = (i + 1) % n
    verts = np.unique(np.concatenate([i, j]))
    k = len(verts)
    local = {int(v): c for c, v in enumerate(verts)}
    li = np.array([local[int(v)] for v in i])
    lj = np.array([local[int(v)] for v in j])
    x = np.vstack([p[verts], p[verts] + depth * vn[verts]])
    tri = np.vstack([np.column_stack([lj, li, k + li]), np.column_stack([lj, k + li, k + lj])])
    a, b, c = x[tri[:, 0]], x[tri[:, 1]], x[tri[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    if np.any(area <= 0):
        raise CalculixError(f"CS strip: {int(np.sum(area <= 0))} inverted triangles (depth {depth} mm)")
    return x, tri


def solve_ours(torques_nm: tuple[float, ...], *, cs_generation: str = "conjugate", **mesh_kw):
    """Our contact solution of the test ring at 0 and each of ``torques_nm`` (prescribed bore)."""
    from pipeline.config_contact import ContactConfig
    from pipeline.contact.ring import solve_ring_contact

    fs, cs = _teeth(cs_generation)
    fe_cfg = _fe_cfg(**mesh_kw)
    geom, mm, sk = _ring(fs, fe_cfg)
    cc = ContactConfig(
        enabled=True, bore="prescribed", roi_teeth=1, coarse_factor=1.0, torques_nm=(0.0, *torques_nm)
    )
    res = solve_ring_contact(fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cc, mesh=(geom, sk))
    return fs, cs, fe_cfg, geom, mm, sk, res


def _write_contact_deck(path: Path, *, mm, sk, geom, fs, cs, fe_cfg, rotations_rad, slope, teeth) -> dict:
    """The ccx deck; ``teeth`` are the FS teeth that may touch (slaves on them only, master
    segments within their angular span plus half a pitch)."""
    from skfem import Basis, ElementTriP2

    from pipeline.fe.flexspline import kinematic_displacement

    tri = ccw_triangles(mm)
    p = mm.points[:, :2]
    used = np.unique(tri)
    node_of = np.full(len(p), -1)
    node_of[used] = np.arange(1, used.size + 1)
    nfs = used.size
    bore = group_nodes(mm, ["bore"])
    tooth_sets = [n for n in mm.cell_sets if n != "bore" and not n.startswith("gmsh")]
    tooth_nodes = group_nodes(mm, tooth_sets)
    # slaves: corner nodes only (ours: boundary_weights(..., corners_only=True))
    corners = np.unique(tri[:, :3])
    slaves = np.intersect1d(tooth_nodes, corners)
    pitch = 2 * np.pi / fs.z
    q = p[slaves]
    j_of = np.mod(np.round(np.arctan2(q[:, 0], q[:, 1]) / pitch).astype(int), fs.z)
    slaves = slaves[np.isin(j_of, teeth)]
    poly = _cs_polyline(cs)
    mid = 0.5 * (poly + np.roll(poly, -1, axis=0))
    seg_ang = np.arctan2(mid[:, 0], mid[:, 1])
    tooth_ang = np.asarray(teeth) * pitch
    near = np.abs(np.angle(np.exp(1j * (seg_ang[:, None] - tooth_ang[None, :])))).min(axis=1) <= pitch
    master = np.flatnonzero(near)
    seg_len = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    xs, ts = _strip(poly, 0.25 * float(seg_len.min()), master)
    r_m = geom.bore_radius + geom.rim_thickness / 2
    w0 = fe_cfg.w0_mm
    g = kinematic_displacement(p[bore], r_m, w0, np.pi / 2)
    rot = np.column_stack([-p[bore, 1], p[bore, 0]])
    el0 = len(tri)
    with path.open("w") as f:
        f.write("*HEADING\nZ 40 test ring against a fixed rigid CS strip (pipeline contact cross-check)\n")
        f.write("*NODE, NSET=NALL\n")
        np.savetxt(f, np.column_stack([node_of[used], p[used], np.zeros(nfs)]), fmt="%d, %.12e, %.12e, %.1f")
        np.savetxt(
            f,
            np.column_stack([nfs + 1 + np.arange(len(xs)), xs, np.zeros(len(xs))]),
            fmt="%d, %.12e, %.12e, %.1f",
        )
        f.write("*ELEMENT, TYPE=CPS6, ELSET=EFS\n")
        np.savetxt(f, np.column_stack([np.arange(1, el0 + 1), node_of[tri]]), fmt="%d", delimiter=", ")
        f.write("*ELEMENT, TYPE=CPS3, ELSET=ECS\n")
        np.savetxt(f, np.column_stack([el0 + 1 + np.arange(len(ts)), nfs + 1 + ts]), fmt="%d", delimiter=", ")
        f.write("*NSET, NSET=NCS\n")
        np.savetxt(f, nfs + 1 + np.arange(len(xs)), fmt="%d")
        f.write("*NSET, NSET=NSLAVE\n")
        np.savetxt(f, node_of[slaves], fmt="%d")
        # master: face 1 (nodes 1-2 = p_{i+1}, p_i) of the first ns strip triangles
        f.write("*SURFACE, NAME=SMASTER, TYPE=ELEMENT\n")
        for e in range(master.size):
            f.write(f"{el0 + 1 + e}, S1\n")
        f.write("*SURFACE, NAME=SSLAVE, TYPE=NODE\nNSLAVE\n")
        f.write(
            f"*MATERIAL, NAME=STEEL\n*ELASTIC\n{fe_cfg.youngs_modulus_mpa:.6g}, {fe_cfg.poisson_ratio:.6g}\n"
            f"*SOLID SECTION, ELSET=EFS, MATERIAL=STEEL\n{THICKNESS_MM:g}\n"
            f"*SOLID SECTION, ELSET=ECS, MATERIAL=STEEL\n{THICKNESS_MM:g}\n"
            f"*SURFACE INTERACTION, NAME=SI\n*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n{slope:.6g}\n"
            "*CONTACT PAIR, INTERACTION=SI, TYPE=NODE TO SURFACE\nSSLAVE, SMASTER\n"
            "*BOUNDARY\nNCS, 1, 2, 0\n"
        )
        for theta in rotations_rad:
            u = g + (-theta) * rot  # ours: rotation_rad clockwise positive, the bore turns by -theta ccw
            f.write(
                "*STEP, INC=200\n*STATIC\n1.0, 1.0, 1e-4, 1.0\n"
                "*CONTROLS, PARAMETERS=TIME INCREMENTATION\n4, 8, 9, 200, 10, 4, 0, 200\n"
                "*BOUNDARY, OP=NEW\nNCS, 1, 2, 0\n"
            )
            rows = np.vstack(
                [
                    np.column_stack(
                        [node_of[bore], np.full(bore.size, k + 1), np.full(bore.size, k + 1), u[:, k]]
                    )
                    for k in (0, 1)
                ]
            )
            np.savetxt(f, rows, fmt="%d, %d, %d, %.12e")
            f.write("*NODE FILE\nU, RF\n*EL FILE\nS\n*END STEP\n")
    basis = Basis(sk, ElementTriP2())
    return {
        "used": used,
        "node_of": node_of,
        "bore": bore,
        "strip_nodes": nfs + 1 + np.arange(len(xs)),
        "strip_xy": xs,
        "slaves": slaves,
        "master_faces": int(master.size),
        "elements": el0 + len(ts),
        "tooth_nodes": tooth_nodes,
        "basis": basis,
    }


def _root_nodes_per_tooth(mm, fs, tooth_nodes) -> list[tuple[np.ndarray, np.ndarray]]:
    """(mesh points, unit tangents) of each tooth's root region (r <= mid root-pitch radius)."""
    from pipeline.verification.calculix import _cells

    lines = _cells(mm, "line3")
    b = next(i for i, c in enumerate(mm.cells) if c.type == "line3")
    names = [n for n in mm.cell_sets if n != "bore" and not n.startswith("gmsh")]
    segs = lines[np.concatenate([np.asarray(mm.cell_sets[n][b]) for n in names])]
    p = mm.points[:, :2]
    tan = np.zeros_like(p)
    chord = p[segs[:, 1]] - p[segs[:, 0]]
    chord /= np.linalg.norm(chord, axis=1)[:, None]
    for k in range(3):
        np.add.at(tan, segs[:, k], chord)
    q = p[tooth_nodes]
    r = np.hypot(q[:, 0], q[:, 1])
    pitch = 2 * np.pi / fs.z
    tooth = np.mod(np.round(np.arctan2(q[:, 0], q[:, 1]) / pitch).astype(int), fs.z)
    sel = r <= 0.5 * (fs.root_radius + fs.pitch_radius_mm)
    out = []
    for j in range(fs.z):
        nodes = tooth_nodes[sel & (tooth == j)]
        t = tan[nodes]
        out.append((nodes, t / np.linalg.norm(t, axis=1)[:, None]))
    return out


def contact_comparison(
    torques_nm: tuple[float, ...] = (20.0, 40.0),
    *,
    cs_generation: str = "conjugate",
    slopes_mpa_per_mm: tuple[float, ...] = (1e10, 1e11),
    workdir: Path | None = None,
    threads: int = 1,
    boundary_coef: float = 0.5,
    fillet_factor: float = 1.0,
) -> ContactComparison:
    """Solve the test ring with ours and with ccx (each slope) at no load and each of
    ``torques_nm`` and compare (see the module docstring)."""
    if find_ccx() is None:
        raise CalculixError("ccx not found on PATH")
    t0 = time.process_time()
    fs, cs, fe_cfg, geom, mm, sk, res = solve_ours(
        tuple(torques_nm),
        cs_generation=cs_generation,
        boundary_coef=boundary_coef,
        fillet_factor=fillet_factor,
    )
    t_ours = time.process_time() - t0
    steps = res.steps
    rotations = [s.rotation_rad for s in steps]
    b = fe_cfg.face_width_mm
    out = ContactComparison(tuple(torques_nm), cs_generation, tuple(slopes_mpa_per_mm), 0, 0, 0, 0)
    out.seconds["ours_cpu"] = t_ours
    out.ours = {
        "torques_nm": [s.torque_nm for s in steps],
        "rotation_rad": rotations,
        "tooth_force_n": [np.asarray(s.tooth_force_n) for s in steps],
        "root_stress_mpa": [np.asarray(s.root_stress_mpa) for s in steps],
        "tip_force_n": [np.asarray(s.tip_force_n) for s in steps],
        "output_nm": [s.moments["output_nm"] for s in steps],
    }
    # teeth that may touch: loaded in either state, one tooth of margin on each side
    f_max = max(float(f.max()) for f in out.ours["tooth_force_n"])
    loaded = np.flatnonzero(np.any([f > 1e-3 * f_max for f in out.ours["tooth_force_n"]], axis=0))
    teeth = np.unique(np.mod(loaded[:, None] + np.arange(-1, 2)[None, :], fs.z))
    out.ours["teeth_considered"] = teeth
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="ccx_contact_")
        workdir = Path(tmp.name)
    try:
        workdir.mkdir(parents=True, exist_ok=True)
        for slope in slopes_mpa_per_mm:
            deck_path = workdir / f"ring_{slope:.0e}.inp".replace("+", "")
            info = _write_contact_deck(
                deck_path,
                mm=mm,
                sk=sk,
                geom=geom,
                fs=fs,
                cs=cs,
                fe_cfg=fe_cfg,
                rotations_rad=rotations,
                slope=slope,
                teeth=teeth,
            )
            out.nodes, out.elements = int(info["used"].size), info["elements"]
            out.slaves, out.master_faces = int(info["slaves"].size), info["master_faces"]
            t1 = time.perf_counter()
            frd = run_ccx(deck_path, threads=threads)
            out.seconds[f"ccx_wall_{slope:g}"] = time.perf_counter() - t1
            results = read_frd(frd)
            out.ccx[slope] = _evaluate(results, info, mm, fs, b, len(steps))
    finally:
        if tmp is not None:
            tmp.cleanup()
    return out


def _evaluate(results, info, mm, fs, b, nsteps) -> dict:
    """Per step: torque from the bore reactions, per-tooth force, per-tooth root stress."""
    if len(results) != nsteps:
        raise CalculixError(f"expected {nsteps} steps from ccx, got {len(results)}")
    node_of = info["node_of"]
    bore = info["bore"]
    p = mm.points[:, :2]
    scale = b / THICKNESS_MM  # slab forces -> whole face width
    pitch = 2 * np.pi / fs.z
    tooth_nodes = info["tooth_nodes"]
    root = _root_nodes_per_tooth(mm, fs, tooth_nodes)
    q_t = p[tooth_nodes]
    ang_t = np.arctan2(q_t[:, 0], q_t[:, 1])
    tooth_of_node = np.mod(np.round(ang_t / pitch).astype(int), fs.z)
    out = {"torque_nm": [], "tooth_force_n": [], "root_stress_mpa": []}
    for res in results:
        U, F, S = res["DISP"], res["FORC"], res["STRESS"]
        rf = np.array([F[int(n)][:2] for n in node_of[bore]])
        m = float(np.sum(p[bore, 0] * rf[:, 1] - p[bore, 1] * rf[:, 0]))  # ccw reaction moment on the FS
        out["torque_nm"].append(-m * scale / 1000.0)
        # each loaded strip node goes to the tooth of the nearest FS surface node in the
        # deformed configuration (in contact they coincide up to the penalty overclosure)
        from scipy.spatial import cKDTree

        ut = np.array([U[int(node_of[n])][:2] for n in tooth_nodes])
        tree = cKDTree(q_t + ut)
        fs_force = np.zeros((fs.z, 2))
        xs = info["strip_xy"]
        moment = 0.0
        for k, n in enumerate(info["strip_nodes"]):
            r = F.get(int(n))
            if r is None or not np.any(r[:2]):
                continue
            _, i = tree.query(xs[k])
            fs_force[tooth_of_node[i]] += r[:2]
            moment += abs(xs[k, 0] * r[1] - xs[k, 1] * r[0])
        out.setdefault("moment_scale_nm", []).append(moment * scale / 1000.0)
        out["tooth_force_n"].append(np.linalg.norm(fs_force, axis=1) * scale)
        st = np.full(fs.z, -np.inf)
        for j, (nodes, t) in enumerate(root):
            s = np.array([S[int(node_of[n])] for n in nodes])
            st[j] = tangent_stress(s[:, 0], s[:, 1], s[:, 3], t).max()
        out["root_stress_mpa"].append(st)
    return out


TIP_SHARE_MAX = 0.2


def flank_teeth(tooth_force_n: np.ndarray, tip_force_n: np.ndarray) -> np.ndarray:
    """Teeth in flank contact: loaded, tip share of the force <= :data:`TIP_SHARE_MAX`, and
    no tip-clash tooth (loaded, larger tip share) next to them.

    A tip-to-tip clash (FS tip corner against CS tip corner, the minor-axis region of an
    interfering pair) has no unique closest-point projection: node-to-segment codes may
    push the FS tip off either CS face, so two correct codes need not agree there, nor on
    the teeth beside them, which feel it through the rim.
    """
    f, tip = np.asarray(tooth_force_n), np.asarray(tip_force_n)
    loaded = f > 1e-3 * f.max()
    clash = loaded & (tip > TIP_SHARE_MAX * np.maximum(f, 1e-300))
    near = clash | np.roll(clash, 1) | np.roll(clash, -1)
    return np.flatnonzero(loaded & ~near)


def contact_checks(cmp: ContactComparison) -> list[Check]:
    """:class:`Check` rows of the comparison: :func:`clash_free_checks` for the conjugate
    pair, :func:`rack_checks` for the interfering rack pair."""
    return clash_free_checks(cmp) if cmp.cs_generation == "conjugate" else rack_checks(cmp)


def loaded_teeth(tooth_force_n: np.ndarray) -> np.ndarray:
    """Teeth carrying more than :data:`LOADED_SHARE` of the largest tooth force."""
    f = np.asarray(tooth_force_n)
    return np.flatnonzero(f > LOADED_SHARE * f.max()) if f.max() > 0 else np.zeros(0, np.int64)


def clash_free_checks(cmp: ContactComparison) -> list[Check]:
    """:class:`Check` rows for the clash-free pair, stiffest penalty.

    No load: ccx's CS reactions vanish (no tooth touches) and the peak root stress (the
    wave generator's bending alone) agrees.  Each torque: the torque from ccx's bore
    reactions at our output rotation; the output rotation at which ccx carries the
    torque (interpolated on ccx's own torque-rotation secant between the two loaded
    states); the set of loaded teeth; every loaded tooth's force; the peak root stress
    over all teeth; and the change of the tooth forces between the two penalties.
    """
    slopes = sorted(cmp.ccx)
    stiff = cmp.ccx[slopes[-1]]
    Ts = cmp.ours["torques_nm"]
    th = cmp.ours["rotation_rad"]
    f_ref = max(float(np.max(f)) for f in cmp.ours["tooth_force_n"])
    out = []
    loaded_k = [k for k, T in enumerate(Ts) if T != 0.0]
    for k, T in enumerate(Ts):
        name = f"CalculiX contact, Z {Z} ring, clash-free conjugate CS, T = {T:g} N m, penalty {slopes[-1]:g} MPa/mm"
        f_o, f_c = cmp.ours["tooth_force_n"][k], stiff["tooth_force_n"][k]
        if T == 0.0:
            out.append(
                Check(
                    name,
                    "no load: max ccx tooth force / largest loaded tooth force [-]",
                    0.0,
                    float(f_c.max() / f_ref),
                    NOLOAD_TOL[0],
                    NOLOAD_TOL[1],
                    absolute=True,
                )
            )
        else:
            out.append(
                Check(
                    name,
                    "torque from ccx's bore reactions at our rotation [N m]",
                    T,
                    stiff["torque_nm"][k],
                    *TORQUE_TOL_FREE,
                )
            )
            if len(loaded_k) >= 2:
                k2 = loaded_k[1] if k == loaded_k[0] else loaded_k[0]
                slope_c = (stiff["torque_nm"][k2] - stiff["torque_nm"][k]) / (th[k2] - th[k])
                th_c = th[k] + (T - stiff["torque_nm"][k]) / slope_c
                out.append(Check(name, "output rotation carrying T in ccx [rad]", th[k], th_c, *ROTATION_TOL))
                if k == loaded_k[0]:
                    slope_o = (Ts[k2] - T) / (th[k2] - th[k])
                    out.append(
                        Check(
                            name,
                            f"torsional mesh stiffness {T:g} -> {Ts[k2]:g} N m, ccx / ours [N m/rad]",
                            slope_o,
                            slope_c,
                            *STIFFNESS_TOL,
                        )
                    )
            sel_o, sel_c = loaded_teeth(f_o), loaded_teeth(f_c)
            out.append(
                Check(
                    name,
                    f"teeth in contact (> {LOADED_SHARE:g} of the largest): ccx not ours + ours not ccx [-]",
                    0.0,
                    float(len(np.setxor1d(sel_o, sel_c))),
                    0.0,
                    "the same teeth carry load in both codes (any difference is a failure)",
                    absolute=True,
                )
            )
            sel = np.union1d(sel_o, sel_c)
            out.append(
                Check(
                    name,
                    f"max over the {sel.size} loaded teeth |F_ccx - F_ours| / max F_ours [-]",
                    0.0,
                    float(np.abs(f_c[sel] - f_o[sel]).max() / f_o.max()),
                    *FORCE_TOL_FREE,
                    absolute=True,
                )
            )
            out.append(
                Check(
                    name,
                    "peak root stress over the loaded teeth [MPa]",
                    float(np.max(stiff["root_stress_mpa"][k][sel])),
                    float(np.max(cmp.ours["root_stress_mpa"][k][sel])),
                    *ROOT_TOL_FREE,
                )
            )
            if len(slopes) > 1:
                soft = cmp.ccx[slopes[0]]["tooth_force_n"][k]
                out.append(
                    Check(
                        name,
                        f"penalty {slopes[0]:g} vs {slopes[-1]:g}: max |dF| / max F [-]",
                        0.0,
                        float(np.abs(soft[sel] - f_c[sel]).max() / f_c.max()),
                        *PENALTY_TOL,
                        absolute=True,
                    )
                )
        out.append(
            Check(
                name,
                "peak root stress over all teeth [MPa]",
                float(np.max(stiff["root_stress_mpa"][k])),
                float(np.max(cmp.ours["root_stress_mpa"][k])),
                *ROOT_TOL_FREE,
            )
        )
    return out


def rack_checks(cmp: ContactComparison) -> list[Check]:
    """:class:`Check` rows for the interfering rack pair: per state, torque, tooth forces
    and peak root stress on the flank-contact teeth (:func:`flank_teeth`) for the stiffest
    penalty, and the change of the tooth forces between the two penalties."""
    slopes = sorted(cmp.ccx)
    stiff = cmp.ccx[slopes[-1]]
    out = []
    for k, T in enumerate(cmp.ours["torques_nm"]):
        sel = flank_teeth(cmp.ours["tooth_force_n"][k], cmp.ours["tip_force_n"][k])
        name = (
            f"CalculiX contact, Z {Z} ring (prescribed bore, rigid CS), T = {T:g} N m, penalty {slopes[-1]:g} "
            f"MPa/mm, {sel.size} flank-contact teeth"
        )
        f_o = cmp.ours["tooth_force_n"][k][sel]
        f_c = stiff["tooth_force_n"][k][sel]
        scale = stiff["moment_scale_nm"][k]
        out.append(
            Check(
                name,
                "torque from ccx's bore reactions - ours, / sum |tooth moments| [-]",
                0.0,
                (stiff["torque_nm"][k] - T) / scale,
                TORQUE_TOL[0],
                TORQUE_TOL[1],
                absolute=True,
            )
        )
        out.append(
            Check(
                name,
                "max over teeth |F_ccx - F_ours| / max F_ours [-]",
                0.0,
                float(np.abs(f_c - f_o).max() / f_o.max()),
                FORCE_TOL[0],
                FORCE_TOL[1],
                absolute=True,
            )
        )
        out.append(
            Check(
                name,
                "peak root stress over the teeth [MPa]",
                float(np.max(stiff["root_stress_mpa"][k][sel])),
                float(np.max(cmp.ours["root_stress_mpa"][k][sel])),
                ROOT_TOL[0],
                ROOT_TOL[1],
            )
        )
        if len(slopes) > 1:
            soft = cmp.ccx[slopes[0]]["tooth_force_n"][k][sel]
            out.append(
                Check(
                    name,
                    f"penalty {slopes[0]:g} vs {slopes[-1]:g}: max |dF| / max F [-]",
                    0.0,
                    float(np.abs(soft - f_c).max() / f_c.max()),
                    PENALTY_TOL[0],
                    PENALTY_TOL[1],
                    absolute=True,
                )
            )
    return out
