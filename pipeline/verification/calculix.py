"""CalculiX cross-check of the 2D segment: same mesh, same loads, an independent solver.

The default segment (ISO 53 A involute, m 0.3, Z 270, ``FEConfig()`` teeth and rim) is
meshed as the pipeline meshes it and one level is written as a CalculiX deck of 6-node
triangles (CPS6 plane stress or CPE6 plane strain) with three linear static steps:

1. wave generator: the Kirchhoff displacement of
   :func:`~pipeline.fe.flexspline.kinematic_displacement` on every node of the bore and
   the two cut faces (``*BOUNDARY``), teeth free;
2. tooth load: the same nodes held at zero and the pipeline's own consistent nodal
   forces of the pressure patches (:func:`~pipeline.fe.flexspline.tooth_traction_entries`)
   as ``*CLOAD``;
3. combined: both.

``ccx`` solves it, the nodal displacements and stresses (extrapolated from the
integration points and averaged over the elements at a node) are read from the .frd
file and compared with :func:`~pipeline.fe.flexspline.solve_cases` on the same mesh,
node by node: displacement everywhere, and the surface-tangent stress (the only stress
of a free surface in 2D, signed) and the max principal stress on the central tooth's
root region (outline below the mid radius between root and pitch circle).

Thickness: ccx expands 2D elements into one layer of 15-node wedges (C3D15) of the
section thickness.  For CPE6 the out-of-plane motion is suppressed, the wedge with a
z-independent field is the 2D P2 element and the thickness cancels (the forces are
written per slab, F/b times the thickness).  For CPS6 it is free, so the result is a 3D
slab that is plane stress only when the slab is thin next to the in-plane features: a
1 mm slab on a tooth 0.3 mm high reads 5 % above plane stress; 0.01 mm (the default)
is thin enough (0.002 mm changes the peak by 0.2 %).

What can differ on the same mesh and element: (a) quadrature on curved (isoparametric)
boundary elements, (b) for CPS6 the slab's departure from plane stress, (c) stress
recovery: ccx extrapolates integration-point stresses to the nodes and averages the
element values there; the pipeline L2-projects the stress onto the P2 space.  Both
recoveries converge to the exact stress, so their difference must shrink under mesh
refinement (:func:`segment_comparison` at two levels shows it); a wrong load, boundary
condition or constitutive law does not shrink.

Used by ``tests/validation/test_calculix_segment.py`` (slow, skipped without ccx),
``benchmarks/calculix_check.py`` and ``python -m pipeline verify``.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.config import FEConfig
from pipeline.errors import PipelineError
from pipeline.verification.check import Check

logger = logging.getLogger(__name__)

CASES = ("wave_generator", "tooth_load", "combined")
DIRICHLET = ("bore", "cut_left", "cut_right")

#: Tolerances, each with its reason.  Measured (default segment, levels 0 / 1 / 2 with
#: 9.5k / 37k / 145k DOFs): displacement CPE6 3e-6..9e-6 (the wave-generator cases sit at
#: 1.7e-6, the 5 digits the .frd file prints), CPS6 0.01 mm 6.7e-4..8.7e-4 (tooth load; the
#: slab: 5.7e-3 at 0.05 mm, 3.1e-4 at 0.002 mm); node-wise root stress 1.2-2.1 % / 0.4-0.7 % /
#: 0.24-0.28 % (CPE6 0.22-0.30 %) of the root peak; peaks 0.9-2.1 % / 0.2-0.6 % / 0.07-0.16 %.
DISP_TOL = {
    "strain": (
        1e-4,
        "1e-4 of max |u|: same P2 mesh and nodal loads, CPE6 with u_z = 0 is the 2D element, so only "
        "curved-edge quadrature and the .frd's 5 printed digits differ (observed <= 9e-6); a wrong "
        "load, constraint or modulus shows at 1e-2 and more",
    ),
    "stress": (
        2e-3,
        "2e-3 of max |u|: same P2 mesh and nodal loads; the 0.01 mm CPS6 slab departs from plane "
        "stress (observed 6.7e-4..8.7e-4, growing with the slab: 5.7e-3 at 0.05 mm); a wrong load, "
        "constraint or modulus shows at 1e-2 and more",
    ),
}
STRESS_TOL = (
    0.03,
    "3 % of the root peak, node by node on the central tooth's root (sigma_t, signed): ccx "
    "extrapolates and averages element stresses, ours is an L2 projection; both converge, so the "
    "difference shrinks with h (observed 1.2-2.1 %, 0.4-0.7 %, 0.24-0.28 % on levels 0, 1, 2)",
)
SHRINK_TOL = (
    0.7,
    "<= 0.7 per mesh halving: a stress-recovery difference converges with h (observed 0.30-0.34 "
    "from level 0 to 1, 0.32-0.59 from 1 to 2 where the CPS6 slab's own floor starts to show); a "
    "modelling difference (load, constraint, material) would stay near 1",
)
PEAK_TOL = (
    0.01,
    "1 %: root peak max principal of the two recoveries on level >= 1 (observed 0.2-0.6 % on level 1, "
    "0.07-0.16 % on level 2)",
)


class CalculixError(PipelineError):
    """ccx failed, is missing, or its output cannot be read."""


def find_ccx() -> str | None:
    """Path of the ``ccx`` executable on PATH, or None."""
    return shutil.which("ccx")


@dataclass
class SegmentProblem:
    """The default segment at one mesh level, with what the deck and the comparison need."""

    cfg: FEConfig
    outline: object
    geom: object
    loads: list
    mesh: object  # meshio mesh of the level
    level: int
    r_m: float
    w0: float
    phi_major: float


def default_segment(level: int, plane: str = "stress") -> SegmentProblem:
    """The default segment (involute, m 0.3, Z 270) meshed as the pipeline meshes it, at ``level``."""
    from pipeline.fe.tooth_loads import segment_loads
    from pipeline.geometry.generate import generate_tooth
    from pipeline.geometry.involute import build_involute_rack
    from pipeline.geometry.segment import build_segment
    from pipeline.mesh.segment_mesh import mesh_segment, segment_mesh_sizes

    cfg = FEConfig(plane=plane)
    outline = generate_tooth(build_involute_rack(0.3), 270)
    geom = build_segment(outline, cfg.teeth, cfg.rim_thickness_mm)
    loads = segment_loads(geom, cfg, outline.z)
    sizes = segment_mesh_sizes(cfg, outline.module_mm, loads)
    sm = mesh_segment(geom, sizes, refinements=level)
    mm = (sm.mesh, *sm.refined)[level]
    return SegmentProblem(
        cfg=cfg,
        outline=outline,
        geom=geom,
        loads=loads,
        mesh=mm,
        level=level,
        r_m=geom.bore_radius + geom.rim_thickness / 2,
        w0=cfg.w0_mm if cfg.w0_mm is not None else outline.module_mm,
        phi_major=float(np.pi / 2 - np.radians(cfg.position_deg)),
    )


def _cells(mm, kind: str) -> np.ndarray:
    return next(np.asarray(b.data) for b in mm.cells if b.type == kind)


def group_nodes(mm, names) -> np.ndarray:
    """Point indices of the line3 cells in the named cell sets."""
    lines = _cells(mm, "line3")
    b = next(i for i, c in enumerate(mm.cells) if c.type == "line3")
    idx = np.concatenate([np.asarray(mm.cell_sets[n][b]) for n in names if n in mm.cell_sets])
    return np.unique(lines[idx])


def ccw_triangles(mm) -> np.ndarray:
    """triangle6 connectivity (n, 6), reordered counter-clockwise (CPS6 node order = gmsh's)."""
    tri = _cells(mm, "triangle6").copy()
    p = mm.points[:, :2]
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    cw = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    tri[cw] = tri[cw][:, [0, 2, 1, 5, 4, 3]]
    return tri


def tooth_nodal_forces(problem: SegmentProblem, mesh2d) -> tuple[np.ndarray, np.ndarray]:
    """The pipeline's consistent nodal forces of every tooth load, per mesh point.

    Returns point indices (n,) and forces (n, 2) [N per mm of face width], from
    :func:`~pipeline.fe.flexspline.tooth_traction_entries` on the P2 basis of ``mesh2d``
    (the skfem mesh of ``problem.mesh``), so ccx gets exactly what our solve gets.
    """
    from scipy.spatial import cKDTree
    from skfem import Basis, ElementTriP2

    from pipeline.fe.flexspline import flank_facets, tooth_traction_entries

    basis = Basis(mesh2d, ElementTriP2())
    groups = [k for k in mesh2d.boundaries if k.endswith(("_drive", "_coast"))]
    flanks = flank_facets(mesh2d, groups)
    f = np.zeros(2 * basis.N)
    for load in problem.loads:
        d, v = tooth_traction_entries(basis, groups, load, flanks)
        np.add.at(f, d, v)
    f = f.reshape(-1, 2)  # DOF 2 d + i
    nz = np.flatnonzero(np.abs(f).max(axis=1) > 0)
    dist, pt = cKDTree(problem.mesh.points[:, :2]).query(basis.doflocs[:, nz].T)
    if dist.max() > 1e-9:
        raise CalculixError("P2 DOF locations and mesh points differ")
    return pt, f[nz]


@dataclass
class Deck:
    """Where the deck's nodes came from."""

    path: Path
    used: np.ndarray  # mesh point index of node k + 1
    node_of: np.ndarray  # node number of each mesh point (-1: unused)
    n_prescribed: int
    n_loaded: int
    n_elements: int
    plane: str
    thickness_mm: float


def write_deck(
    problem: SegmentProblem,
    path: Path,
    *,
    mesh2d,
    plane: str,
    thickness_mm: float = 0.01,
    cases: tuple[str, ...] = CASES,
) -> Deck:
    """Write the CalculiX deck: one ``*STEP`` per case of ``cases`` (see the module docstring)."""
    from pipeline.fe.flexspline import kinematic_displacement

    mm = problem.mesh
    tri = ccw_triangles(mm)
    p = mm.points[:, :2]
    used = np.unique(tri)
    node_of = np.full(len(p), -1)
    node_of[used] = np.arange(1, used.size + 1)
    fixed = group_nodes(mm, DIRICHLET)
    g = kinematic_displacement(p[fixed], problem.r_m, problem.w0, problem.phi_major)
    pts, forces = tooth_nodal_forces(problem, mesh2d)
    forces = forces * thickness_mm  # per slab: F/b times the slab thickness
    el = "CPS6" if plane == "stress" else "CPE6"
    nf = node_of[fixed]

    def boundary(f, values: np.ndarray) -> None:
        f.write("*BOUNDARY, OP=NEW\n")
        rows = np.vstack(
            [
                np.column_stack([nf, np.full(nf.size, k + 1), np.full(nf.size, k + 1), values[:, k]])
                for k in (0, 1)
            ]
        )
        np.savetxt(f, rows, fmt="%d, %d, %d, %.12e")

    with path.open("w") as f:
        f.write(
            f"*HEADING\nflexspline segment, level {problem.level}, {', '.join(cases)} (pipeline cross-check)\n"
        )
        f.write("*NODE, NSET=NALL\n")
        # ccx reads at most 20 characters per number
        np.savetxt(
            f, np.column_stack([node_of[used], p[used], np.zeros(used.size)]), fmt="%d, %.12e, %.12e, %.1f"
        )
        f.write(f"*ELEMENT, TYPE={el}, ELSET=EALL\n")
        np.savetxt(f, np.column_stack([np.arange(1, len(tri) + 1), node_of[tri]]), fmt="%d", delimiter=", ")
        f.write(
            f"*MATERIAL, NAME=STEEL\n*ELASTIC\n{problem.cfg.youngs_modulus_mpa:.6g}, {problem.cfg.poisson_ratio:.6g}\n"
            f"*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n{thickness_mm:g}\n"
        )
        for case in cases:
            f.write(f"** case {case}\n*STEP\n*STATIC\n")
            boundary(f, g if case in ("wave_generator", "combined") else np.zeros_like(g))
            f.write("*CLOAD, OP=NEW\n")
            if case in ("tooth_load", "combined"):
                rows = np.vstack(
                    [np.column_stack([node_of[pts], np.full(pts.size, k + 1), forces[:, k]]) for k in (0, 1)]
                )
                np.savetxt(f, rows, fmt="%d, %d, %.12e")
            f.write("*NODE FILE\nU\n*EL FILE\nS\n*END STEP\n")
    return Deck(path, used, node_of, int(fixed.size), int(pts.size), len(tri), plane, thickness_mm)


def run_ccx(deck: Path, *, ccx: str | None = None, threads: int = 1, timeout_s: float = 1800.0) -> Path:
    """Run ccx on ``deck`` (``name.inp``) in its folder; returns the .frd path."""
    exe = ccx or find_ccx()
    if exe is None:
        raise CalculixError("ccx not found on PATH (Debian: apt-get install calculix-ccx)")
    env = {"OMP_NUM_THREADS": str(threads), "PATH": os.environ.get("PATH", "/usr/bin:/bin")}
    run = subprocess.run(
        [exe, deck.stem], cwd=deck.parent, env=env, capture_output=True, text=True, timeout=timeout_s
    )
    frd = deck.with_suffix(".frd")
    if run.returncode != 0 or not frd.exists() or "*ERROR" in run.stdout:
        tail = "\n".join((run.stdout + run.stderr).splitlines()[-15:])
        raise CalculixError(f"ccx failed on {deck} (exit {run.returncode}):\n{tail}")
    return frd


def read_frd(path: Path) -> list[dict[str, dict[int, np.ndarray]]]:
    """Nodal result blocks of an ASCII .frd file at the end of each step, one dict per step:
    name -> {node: values}.

    ``DISP`` gives (D1, D2, D3) [mm]; ``STRESS`` (SXX, SYY, SZZ, SXY, SYZ, SZX) [MPa];
    ``FORC`` the reaction forces (``*NODE FILE`` RF) [N per slab].  ccx writes a result
    set per increment of a nonlinear step (``1PSTEP set increment step`` before each
    block); the last set of every step is kept.
    """
    sets: list[tuple[int, dict[str, dict[int, np.ndarray]]]] = []
    block: dict[int, np.ndarray] | None = None
    step = 0
    for line in path.read_text().splitlines():
        if line.startswith("    1PSTEP"):
            step = int(line.split()[-1])
            continue
        if line.startswith(" -4  "):
            name = line[5:13].strip()
            if name == "DISP" or not sets or sets[-1][0] != step:
                sets.append((step, {}))
            block = sets[-1][1].setdefault(name, {})
            continue
        if block is None:
            continue
        if line.startswith(" -3"):
            block = None
        elif line.startswith(" -1"):
            n = (len(line) - 13) // 12
            block[int(line[3:13])] = np.array([float(line[13 + 12 * k : 25 + 12 * k]) for k in range(n)])
    last: dict[int, dict[str, dict[int, np.ndarray]]] = {}
    for st, res in sets:
        last[st] = res  # later sets of the same step replace earlier ones
    steps = [last[k] for k in sorted(last)]
    if not steps or any("DISP" not in s or "STRESS" not in s for s in steps):
        raise CalculixError(f"no DISP/STRESS blocks in {path}")
    return steps


def root_nodes(problem: SegmentProblem) -> tuple[np.ndarray, np.ndarray]:
    """Mesh points on the central tooth's root region and their surface tangents (n, 2).

    Root region: teeth boundary below the mid radius between root and pitch circle,
    within half a pitch of the central tooth's axis (both sides).
    """
    mm, geom, outline = problem.mesh, problem.geom, problem.outline
    teeth_groups = [n for n in mm.cell_sets if n.endswith(("_drive", "_coast"))]
    lines = _cells(mm, "line3")
    b = next(i for i, c in enumerate(mm.cells) if c.type == "line3")
    segs = lines[np.concatenate([np.asarray(mm.cell_sets[n][b]) for n in teeth_groups])]
    p = mm.points[:, :2]
    # tangent at a node: sum of the unit chord directions of the line3 cells through it
    tan = np.zeros_like(p)
    chord = p[segs[:, 1]] - p[segs[:, 0]]
    chord /= np.linalg.norm(chord, axis=1)[:, None]
    for k in range(3):
        np.add.at(tan, segs[:, k], chord)
    nodes = np.unique(segs)
    q = p[nodes]
    r = np.hypot(q[:, 0], q[:, 1])
    ang = np.arctan2(q[:, 0], q[:, 1])  # clockwise from +y, as geom.tooth_angles
    centre = geom.tooth_angles[len(geom.tooth_angles) // 2]
    pitch = 2 * np.pi / outline.z
    sel = (r <= 0.5 * (outline.root_radius + outline.pitch_radius_mm)) & (np.abs(ang - centre) <= 0.5 * pitch)
    nodes = nodes[sel]
    t = tan[nodes]
    return nodes, t / np.linalg.norm(t, axis=1)[:, None]


def max_principal(sxx, syy, sxy):
    return 0.5 * (sxx + syy) + np.hypot(0.5 * (sxx - syy), sxy)


def tangent_stress(sxx, syy, sxy, t):
    return sxx * t[:, 0] ** 2 + 2 * sxy * t[:, 0] * t[:, 1] + syy * t[:, 1] ** 2


@dataclass
class CaseComparison:
    """One load case, ours against ccx on the same nodes."""

    case: str
    disp_max_mm: float  # max |u| (ccx)
    disp_rel: float  # max nodal |u_ours - u_ccx| / max |u_ccx|
    st_peak_ccx_mpa: float  # max |sigma_t| on the root region (ccx)
    st_rel: float  # max nodal |st_ours - st_ccx| / st_peak_ccx
    s1_peak_ccx_mpa: float
    s1_peak_ours_mpa: float  # P2-projected field at the nodes

    @property
    def s1_peak_rel(self) -> float:
        return self.s1_peak_ours_mpa / self.s1_peak_ccx_mpa - 1


@dataclass
class SegmentComparison:
    level: int
    plane: str
    thickness_mm: float
    nodes: int
    elements: int
    prescribed: int
    loaded: int
    root_nodes: int
    dofs_ours: int
    cpu_ours_s: float
    wall_ccx_s: float
    cases: dict[str, CaseComparison] = field(default_factory=dict)


def segment_comparison(
    level: int,
    *,
    plane: str = "stress",
    thickness_mm: float = 0.01,
    workdir: Path | None = None,
    ccx: str | None = None,
    threads: int = 1,
    ccx_plane: str | None = None,
) -> SegmentComparison:
    """Solve the default segment at ``level`` with ccx and with the pipeline; compare node by node.

    ``ccx_plane`` (default ``plane``) gives ccx another idealisation than ours: a
    deliberately wrong model, to show that the checks fail on a modelling difference.
    """
    from scipy.spatial import cKDTree

    from pipeline.fe.flexspline import solve_cases
    from pipeline.mesh.skfem_io import to_skfem

    problem = default_segment(level, plane)
    mesh2d = to_skfem(problem.mesh)
    t0 = time.process_time()
    groups = [k for k in mesh2d.boundaries if k.endswith(("_drive", "_coast"))]
    sol = solve_cases(
        mesh2d,
        problem.geom,
        loads=problem.loads,
        flank_groups=groups,
        w0_mm=problem.w0,
        phi_major_rad=problem.phi_major,
        E_mpa=problem.cfg.youngs_modulus_mpa,
        nu=problem.cfg.poisson_ratio,
        plane=plane,
    )
    cpu_ours = time.process_time() - t0
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="ccx_segment_")
        workdir = Path(tmp.name)
    try:
        workdir.mkdir(parents=True, exist_ok=True)
        deck = write_deck(
            problem,
            workdir / "segment.inp",
            mesh2d=mesh2d,
            plane=ccx_plane or plane,
            thickness_mm=thickness_mm,
        )
        t1 = time.perf_counter()
        steps = read_frd(run_ccx(deck.path, ccx=ccx, threads=threads))
        wall_ccx = time.perf_counter() - t1
    finally:
        if tmp is not None:
            tmp.cleanup()
    if len(steps) != len(CASES):
        raise CalculixError(f"expected {len(CASES)} result steps from ccx, got {len(steps)}")
    doflocs = sol.basis.doflocs.T
    dist, dof_of_point = cKDTree(doflocs).query(problem.mesh.points[deck.used, :2])
    if dist.max() > 1e-9:
        raise CalculixError("mesh points and P2 nodes differ")
    rn, tan = root_nodes(problem)
    _, dof_root = cKDTree(doflocs).query(problem.mesh.points[rn, :2])
    out = SegmentComparison(
        level=level,
        plane=plane,
        thickness_mm=thickness_mm,
        nodes=int(deck.used.size),
        elements=deck.n_elements,
        prescribed=deck.n_prescribed,
        loaded=deck.n_loaded,
        root_nodes=int(rn.size),
        dofs_ours=int(sol.dofs),
        cpu_ours_s=cpu_ours,
        wall_ccx_s=wall_ccx,
    )
    for case, res in zip(CASES, steps, strict=True):
        nodes = np.arange(1, deck.used.size + 1)
        u_ccx = np.array([res["DISP"][n][:2] for n in nodes])
        u = sol.u[case].reshape(-1, 2)[dof_of_point]
        umax = float(np.hypot(*u_ccx.T).max())
        s_ccx = np.array([res["STRESS"][int(deck.node_of[k])] for k in rn])
        st_c = tangent_stress(s_ccx[:, 0], s_ccx[:, 1], s_ccx[:, 3], tan)
        s1_c = max_principal(s_ccx[:, 0], s_ccx[:, 1], s_ccx[:, 3])
        s = sol.fields[case].nodal
        st_o = tangent_stress(s.sxx[dof_root], s.syy[dof_root], s.sxy[dof_root], tan)
        s1_o = max_principal(s.sxx[dof_root], s.syy[dof_root], s.sxy[dof_root])
        peak = float(np.abs(st_c).max())
        out.cases[case] = CaseComparison(
            case=case,
            disp_max_mm=umax,
            disp_rel=float(np.hypot(*(u - u_ccx).T).max() / umax),
            st_peak_ccx_mpa=peak,
            st_rel=float(np.abs(st_o - st_c).max() / peak),
            s1_peak_ccx_mpa=float(s1_c.max()),
            s1_peak_ours_mpa=float(s1_o.max()),
        )
    return out


def comparison_checks(cmp: SegmentComparison) -> list[Check]:
    """:class:`Check` rows of one comparison: displacement and node-wise root stress per case,
    and the root peak on level >= 1 (level 0 is too coarse for a 1 % peak, see :data:`PEAK_TOL`)."""
    el = "CPS6" if cmp.plane == "stress" else "CPE6"
    dtol, dreason = DISP_TOL[cmp.plane]
    out = []
    for case, c in cmp.cases.items():
        name = f"CalculiX {el} vs ours, default segment level {cmp.level} ({cmp.nodes} nodes), {case}"
        out.append(
            Check(
                name, "max nodal |u - u_ccx| / max |u_ccx| [-]", 0.0, c.disp_rel, dtol, dreason, absolute=True
            )
        )
        out.append(
            Check(
                name,
                "root: max nodal |st - st_ccx| / max |st_ccx| [-]",
                0.0,
                c.st_rel,
                STRESS_TOL[0],
                STRESS_TOL[1],
                absolute=True,
            )
        )
        if cmp.level >= 1:
            out.append(
                Check(
                    name,
                    "root peak max principal, nodal [MPa]",
                    c.s1_peak_ccx_mpa,
                    c.s1_peak_ours_mpa,
                    PEAK_TOL[0],
                    PEAK_TOL[1],
                )
            )
    return out


def shrink_checks(coarse: SegmentComparison, fine: SegmentComparison) -> list[Check]:
    """Ratio of the node-wise root-stress differences of two levels, per case (see :data:`SHRINK_TOL`)."""
    el = "CPS6" if fine.plane == "stress" else "CPE6"
    out = []
    for case in fine.cases:
        out.append(
            Check(
                f"CalculiX {el} vs ours, default segment level {coarse.level} -> {fine.level}, {case}",
                "node-wise root stress difference, fine / coarse [-]",
                0.0,
                fine.cases[case].st_rel / coarse.cases[case].st_rel,
                SHRINK_TOL[0],
                SHRINK_TOL[1],
                absolute=True,
            )
        )
    return out


def calculix_checks(
    levels: tuple[int, ...] = (0, 1), *, plane: str = "stress", threads: int = 1
) -> list[Check]:
    """Every CalculiX check on the given levels (raises :class:`CalculixError` without ccx)."""
    if find_ccx() is None:
        raise CalculixError("ccx not found on PATH")
    cmps = [segment_comparison(lv, plane=plane, threads=threads) for lv in levels]
    out: list[Check] = []
    for c in cmps:
        out += comparison_checks(c)
    for a, b in zip(cmps[:-1], cmps[1:], strict=True):
        out += shrink_checks(a, b)
    return out


CASE_NAME = "CalculiX cross-check of the default segment (CPS6, same mesh, three load cases)"


def calculix_section(quick: bool = False, *, threads: int = 1) -> tuple[list[Check], list[tuple[str, str]]]:
    """The CalculiX rows of ``verify``: (checks, skipped).

    Level 0 only when ``quick`` (about 5 s of ccx), else levels 0 and 1 with the
    mesh-halving rows (about 30 s); skipped, with the reason, when ``ccx`` is not on PATH.
    """
    if find_ccx() is None:
        return [], [(CASE_NAME, "ccx not found on PATH (Debian package calculix-ccx)")]
    try:
        return calculix_checks((0,) if quick else (0, 1), threads=threads), []
    except CalculixError as exc:  # ccx is there but failed: a failed check, not a skip
        first = str(exc).splitlines()[0]
        return [Check(CASE_NAME, "ccx run completed [-]", 0.0, float("nan"), 0.0, first, absolute=True)], []
