"""NGSolve reference timing for the 3D segment's P2 WG solve, on the same meshes.

Runs in its own virtual environment, outside the repository (it does not import
``pipeline``)::

    python -m venv /tmp/ngsolve-venv
    /tmp/ngsolve-venv/bin/pip install ngsolve meshio numpy mkl
    python benchmarks/export_fe3d.py --size-factors 4 2 --out /tmp/fe3d_msh     # our side
    /tmp/ngsolve-venv/bin/python benchmarks/ngsolve_p2_3d.py /tmp/fe3d_msh

Problem (as in ``ours.json`` written by the export): each exported gmsh mesh of curved
10-node tetrahedra (:class:`SegmentMesh`; NGSolve uses the mid-edge nodes, so the
elements are curved exactly as in ours: the volumes agree to ~1e-14), ``VectorH1``
order 2 (same DOFs), 3D linear elasticity (E, nu from ``ours.json``), stiffness
integrated with the same 4-point rule as ours (``--intorder 2``; NGSolve's default
for order 2 would be 4).  Dirichlet: u_x, u_y on ``bore``, ``cut_left`` and
``cut_right`` (``dirichletx/y``), u_z at one bore vertex (ours holds it at one bore
node; a rigid axial translation costs no energy).  Boundary values ``--lift nodal``
(default): the WG displacement at the same nodes as ours, i.e. at the vertices and,
through NGSolve's hierarchical edge functions, at the mid-edge nodes, so both codes
solve the same discrete problem; ``--lift set``: NGSolve's ``GridFunction.Set`` on
the Dirichlet faces (boundary projection instead of nodal interpolation).

Timed (best of ``--repeat``, per thread count): FE space + bilinear form + ``Assemble``
(BDDC and h1amg are set up inside it), the Dirichlet lift with r = -A g, and the
solve: preconditioned CG stopped when |r_free| <= rtol |b| with ours' rtol and ours'
|b| (``ours.json``), i.e. the same absolute residual threshold as our AMG-CG; or
``Inverse(freedofs, inverse=...)`` + one solve.  The strain energy 0.5 u.A u and the
free-row relative residual of both codes show that the two solved the same problem
to the same accuracy.

Variants (``--variants``): ``bddc`` (``condense=True``; at order 2 there are no
interior DOFs to condense, and in 3D NGSolve puts the edge DOFs into the wirebasket,
so the BDDC coarse problem is the whole system, factorised by sparsecholesky: CG then
takes 1 iteration), ``bddc-vertex`` (``wb_withedges=False``: vertex-only coarse space),
``h1amg``, ``local`` (Jacobi), and the direct ``sparsecholesky`` and ``pardiso``
(``Inverse``).  Threads: ``SetNumThreads(n)`` + ``TaskManager``; whether NGSolve's
PARDISO follows n was not checked.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

# meshio tetra10 (VTK): corners, then edges 01 12 02 03 13 23; netgen TET10: 01 02 03 12 13 23
_TET10_TO_NETGEN = [0, 1, 2, 3, 4, 6, 7, 5, 8, 9]
_TET10_EDGES = ((0, 1, 4), (1, 2, 5), (0, 2, 6), (0, 3, 7), (1, 3, 8), (2, 3, 9))
# meshio triangle6: edges 01 12 20; netgen TRIG6: mid nodes opposite vertex 0, 1, 2
_TRI6_TO_NETGEN = [0, 1, 2, 4, 5, 3]

#: variant -> (kind, preconditioner or inverse, FE-space flags, condense)
VARIANTS = {
    "bddc": ("cg", "bddc", {}, True),
    "bddc-vertex": ("cg", "bddc", {"wb_withedges": False}, True),
    "h1amg": ("cg", "h1amg", {}, False),
    "local": ("cg", "local", {}, False),
    "sparsecholesky": ("direct", "sparsecholesky", {}, False),
    "pardiso": ("direct", "pardiso", {}, False),
}

#: h1amg (a scalar AMG), local (Jacobi) and vertex-only BDDC need 458 / >500 / >500 CG
#: iterations at 40 k DOF: not run unless asked for
DEFAULT_VARIANTS = ("bddc", "sparsecholesky", "pardiso")


class SegmentMesh:
    """A curved NGSolve mesh of the exported segment with the node data the nodal lift needs.

    ``points`` (n, 3) [mm] in NGSolve's point order (corners first); ``edge_ends``
    (nedge, 2) NGSolve's vertices of each edge, ``edge_mid`` (nedge,) its mid-edge node.
    """

    def __init__(self, ng, path: Path):
        import meshio
        from netgen.meshing import FaceDescriptor
        from netgen.meshing import Mesh as NGMesh

        m = meshio.read(path)
        tet, tri = m.cells_dict["tetra10"], m.cells_dict["triangle6"]
        tri_tag = m.cell_data_dict["gmsh:physical"]["triangle6"]
        names = {int(v[0]): k for k, v in m.field_data.items() if int(v[1]) == 2}
        # NGSolve takes every point numbered below the last vertex for a vertex: corners first
        corners = np.unique(tet[:, :4])
        order = np.r_[corners, np.setdiff1d(np.arange(len(m.points)), corners)]
        new = np.empty(len(m.points), dtype=np.int64)
        new[order] = np.arange(order.size)
        ngm = NGMesh(dim=3)
        ngm.AddPoints(np.ascontiguousarray(m.points[order]))
        ngm.SetMaterial(1, "flexspline")
        tags = sorted(set(tri_tag.tolist()))
        for k, tag in enumerate(tags, start=1):
            ngm.Add(FaceDescriptor(surfnr=k, domin=1, domout=0, bc=k))
            ngm.SetBCName(k - 1, names[tag])
        tn = new[tet]
        ngm.AddElements(dim=3, index=1, data=np.ascontiguousarray(tn[:, _TET10_TO_NETGEN], np.int32), base=0)
        for k, tag in enumerate(tags, start=1):
            data = new[tri[tri_tag == tag]][:, _TRI6_TO_NETGEN]
            ngm.AddElements(dim=2, index=k, data=np.ascontiguousarray(data, np.int32), base=0)
        self.mesh = ng.Mesh(ngm)
        self.points = np.asarray(m.points[order], dtype=np.float64)
        nv = self.mesh.nv
        ends = np.sort(np.array([[v.nr for v in e.vertices] for e in self.mesh.edges]), axis=1)
        keys = np.concatenate([np.sort(tn[:, [i, j]], axis=1) @ [nv, 1] for i, j, _ in _TET10_EDGES])
        mids = np.concatenate([tn[:, k] for *_, k in _TET10_EDGES])
        keys, first = np.unique(keys, return_index=True)
        pos = np.searchsorted(keys, ends @ [nv, 1])
        if np.any(keys[np.minimum(pos, keys.size - 1)] != ends @ [nv, 1]):
            raise ValueError("an NGSolve edge is not an edge of the tetra10 mesh")
        self.edge_ends, self.edge_mid = ends, mids[first][pos]


def wg_displacement(xy: np.ndarray, r_m: float, w0: float, phi_major: float) -> np.ndarray:
    """The pipeline's ``kinematic_displacement`` (Kirchhoff ring under the cosine WG), (n, 2) mm."""
    theta = np.arctan2(xy[:, 1], xy[:, 0])
    phi = theta - phi_major
    z = np.hypot(xy[:, 0], xy[:, 1]) - r_m
    w = w0 * np.cos(2 * phi)
    v = -0.5 * w0 * np.sin(2 * phi)
    dw = -2 * w0 * np.sin(2 * phi)
    ut = v - z * (dw - v) / r_m
    c, s = np.cos(theta), np.sin(theta)
    return np.column_stack([w * c - ut * s, w * s + ut * c])


def _wg_cf(ng, r_m: float, w0: float, phi_major: float):
    """:func:`wg_displacement` as a CoefficientFunction (u_z = 0), for ``--lift set``."""
    x, y = ng.x, ng.y
    theta = ng.atan2(y, x)
    phi = theta - phi_major
    z = ng.sqrt(x * x + y * y) - r_m
    w = w0 * ng.cos(2 * phi)
    v = -0.5 * w0 * ng.sin(2 * phi)
    ut = v - z * (-2 * w0 * ng.sin(2 * phi) - v) / r_m
    c, s = ng.cos(theta), ng.sin(theta)
    return ng.CoefficientFunction((w * c - ut * s, w * s + ut * c, 0))


def nodal_lift(sm: SegmentMesh, meta: dict, free: np.ndarray) -> np.ndarray:
    """The WG displacement interpolated at the P2 nodes, in NGSolve's VectorH1 coefficients.

    VectorH1 order 2: component k of H1 DOF j is DOF k ndof1 + j; DOF j < nv is vertex j
    (its value), DOF nv + e is edge e, whose function is -1/8 at the edge midpoint
    (measured), so its coefficient is (g_mid - (g_a + g_b) / 2) / (-1/8).
    Only the prescribed x, y DOFs are filled.
    """
    nv = sm.mesh.nv
    gv = wg_displacement(sm.points[:nv, :2], meta["r_m_mm"], meta["w0_mm"], meta["phi_major_rad"])
    gm = wg_displacement(sm.points[sm.edge_mid, :2], meta["r_m_mm"], meta["w0_mm"], meta["phi_major_rad"])
    ge = (gm - 0.5 * (gv[sm.edge_ends[:, 0]] + gv[sm.edge_ends[:, 1]])) / -0.125
    n1 = nv + len(ge)
    vec = np.zeros(3 * n1)
    for k in range(2):
        comp = np.r_[gv[:, k], ge[:, k]]
        fixed = ~free[k * n1 : (k + 1) * n1]
        vec[k * n1 : (k + 1) * n1][fixed] = comp[fixed]
    return vec


def pcg(ng, A, pre, b, proj, tol_abs: float, maxiter: int):
    """Preconditioned CG on the free rows; stops on the true-recurrence residual |r|_2 <= tol_abs."""
    x = b.CreateVector()
    x[:] = 0.0
    r, z, p, w = (b.CreateVector() for _ in range(4))
    r.data = proj * b
    z.data = pre * r
    p.data = z
    rz = ng.InnerProduct(r, z)
    its = 0
    while ng.Norm(r) > tol_abs and its < maxiter:
        w.data = A * p
        w.data = proj * w
        alpha = rz / ng.InnerProduct(p, w)
        x.data += alpha * p
        r.data -= alpha * w
        z.data = pre * r
        rz_new = ng.InnerProduct(r, z)
        p.data = z + (rz_new / rz) * p
        rz = rz_new
        its += 1
    return x, its


def solve_variant(ng, sm: SegmentMesh, meta: dict, lv: dict, variant: str, args) -> dict:
    """One timed assembly + lift + solve; returns times, iterations, energy, residual."""
    kind, name, flags, condense = VARIANTS[variant]
    E, nu = meta["E_mpa"], meta["nu"]
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    held = "|".join(meta["dirichlet"])
    z_vertex = int(np.argmin(np.linalg.norm(sm.points[: sm.mesh.nv] - lv["z_node_xyz_mm"], axis=1)))
    t0 = time.perf_counter()
    fes = ng.VectorH1(sm.mesh, order=2, dirichletx=held, dirichlety=held, **flags)
    z_dof = fes.GetDofNrs(ng.NodeId(ng.VERTEX, z_vertex))[2]
    for coupling in (False, True):  # in place, so the preconditioners see it too
        fes.FreeDofs(coupling).Clear(z_dof)
    if fes.FreeDofs(True).NumSet() != fes.FreeDofs(False).NumSet():
        raise RuntimeError("local (condensable) DOFs at order 2: the solve below ignores them")
    u, v = fes.TnT()
    eu, ev = ng.Sym(ng.Grad(u)), ng.Sym(ng.Grad(v))
    a = ng.BilinearForm(fes, symmetric=True, condense=condense)
    dx = ng.dx(intrules={ng.TET: ng.IntegrationRule(ng.TET, args.intorder)})
    a += (2 * mu * ng.InnerProduct(eu, ev) + lam * ng.Trace(eu) * ng.Trace(ev)) * dx
    pre = ng.Preconditioner(a, name) if kind == "cg" else None
    a.Assemble()
    t1 = time.perf_counter()
    gfu = ng.GridFunction(fes)
    free_ba = fes.FreeDofs(condense)
    if args.lift == "nodal":
        gfu.vec.FV().NumPy()[:] = nodal_lift(sm, meta, np.array(free_ba, dtype=bool))
    else:
        wg = _wg_cf(ng, meta["r_m_mm"], meta["w0_mm"], meta["phi_major_rad"])
        gfu.Set(wg, definedon=sm.mesh.Boundaries(held))  # Set(wg, BND) leaves it 0 on this mesh
        vals = gfu.vec.FV().NumPy()
        vals[np.array(free_ba, dtype=bool)] = 0.0  # keep the prescribed DOFs only (x, y on held faces)
    b = gfu.vec.CreateVector()
    b.data = -1 * (a.mat * gfu.vec)
    proj = ng.Projector(free_ba, True)
    b.data = proj * b
    t2 = time.perf_counter()
    if kind == "cg":
        tol = meta["rtol"] * lv["rhs_norm"]
        du, its = pcg(ng, a.mat, pre.mat, b, proj, tol, args.maxiter)
        t3 = time.perf_counter()
    else:
        inv = a.mat.Inverse(free_ba, inverse=name)
        t3 = time.perf_counter()
        du = b.CreateVector()
        du.data = inv * b
        its = 0
    gfu.vec.data += du
    t4 = time.perf_counter()
    Au = gfu.vec.CreateVector()
    Au.data = a.mat * gfu.vec
    energy = 0.5 * ng.InnerProduct(gfu.vec, Au)
    r = gfu.vec.CreateVector()
    r.data = proj * Au  # free rows of A u (the loads are zero)
    return {
        "ndof": fes.ndof,
        "prescribed": fes.ndof - free_ba.NumSet(),
        "assemble_s": t1 - t0,
        "lift_s": t2 - t1,
        "factor_s": t3 - t2 if kind == "direct" else 0.0,
        "solve_s": t4 - t2 if kind == "cg" else t4 - t3,
        "total_s": t4 - t0,
        "iterations": its,
        "energy": energy,
        "residual_free": ng.Norm(r) / ng.Norm(b),
    }


def _ours_rows(lv: dict) -> list[tuple[str, float, dict]]:
    rows = []
    for label, r in lv["solvers"].items():
        rows.append((label, lv["assembly_s"] + lv["bc_s"] + r["solve_s"], r))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder", type=Path, help="output of export_fe3d.py --out")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS), default=list(DEFAULT_VARIANTS))
    parser.add_argument("--direct-max-dofs", type=float, default=4.5e5)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--intorder", type=int, default=2, help="2: ours' 4-point rule")
    parser.add_argument("--lift", choices=("nodal", "set"), default="nodal")
    parser.add_argument("--maxiter", type=int, default=500)
    parser.add_argument("--out", type=Path, default=None, help="write the NGSolve rows as JSON")
    args = parser.parse_args(argv)

    import ngsolve as ng

    meta = json.loads((args.folder / "ours.json").read_text())
    print(
        f"NGSolve {ng.__version__}; rtol {meta['rtol']:g} on |b| as ours; intorder {args.intorder}; "
        f"lift {args.lift}; best of {args.repeat}"
    )
    head = (
        f"{'DOFs':>8s} {'code':>6s} {'thr':>3s} {'variant':>14s} {'assemble':>8s} {'lift':>5s} "
        f"{'factor':>6s} {'solve':>6s} {'its':>4s} {'a+s':>6s} {'ours/this':>9s} {'energy diff':>11s} "
        f"{'res free':>8s}"
    )
    out = []
    for lv in meta["levels"]:
        sm = SegmentMesh(ng, args.folder / lv["msh"])
        vol = ng.Integrate(ng.CoefficientFunction(1.0), sm.mesh, order=4)
        ours = _ours_rows(lv)
        ours_best = min(t for _, t, _ in ours)
        e_ref = lv["solvers"]["amg"]["energy_n_mm"]
        print(f"\n{lv['msh']}: volume NGSolve / ours - 1 = {vol / lv['volume_mm3'] - 1:+.1e}; {head}")
        for label, tot, r in ours:
            print(
                f"{lv['dofs']:>8d} {'ours':>6s} {r['threads']:>3d} {label:>14s} {lv['assembly_s']:8.2f} "
                f"{lv['bc_s']:5.2f} {r['setup_s'] if r['iterations'] == 0 else 0.0:6.2f} "
                f"{r['iterate_s'] if r['iterations'] == 0 else r['solve_s']:6.2f} {r['iterations']:>4d} "
                f"{tot:6.2f} {'':>9s} {r['energy_n_mm'] / e_ref - 1:+11.2e} {r['residual_free']:8.1e}"
            )
        best_ng = None
        for nthreads in args.threads:
            ng.SetNumThreads(nthreads)
            for variant in args.variants:
                if VARIANTS[variant][0] == "direct" and lv["dofs"] > args.direct_max_dofs:
                    continue
                best = None
                try:
                    with ng.TaskManager():
                        for _ in range(args.repeat):
                            res = solve_variant(ng, sm, meta, lv, variant, args)
                            if best is None or res["total_s"] < best["total_s"]:
                                best = res
                except Exception as err:  # e.g. an inverse not compiled into this build
                    print(f"{lv['dofs']:>8d} {'ngs':>6s} {nthreads:>3d} {variant:>14s}  failed: {err}")
                    continue
                if best["iterations"] >= args.maxiter:
                    print(f"{lv['dofs']:>8d} {'ngs':>6s} {nthreads:>3d} {variant:>14s}  CG did not converge")
                    continue
                best_ng = best["total_s"] if best_ng is None else min(best_ng, best["total_s"])
                out.append({"msh": lv["msh"], "threads": nthreads, "variant": variant, **best})
                print(
                    f"{best['ndof']:>8d} {'ngs':>6s} {nthreads:>3d} {variant:>14s} {best['assemble_s']:8.2f} "
                    f"{best['lift_s']:5.2f} {best['factor_s']:6.2f} {best['solve_s']:6.2f} "
                    f"{best['iterations']:>4d} {best['total_s']:6.2f} {ours_best / best['total_s']:9.2f} "
                    f"{best['energy'] / e_ref - 1:+11.2e} {best['residual_free']:8.1e}",
                    flush=True,
                )
        if best_ng is not None:
            amg = ours[0][1]
            print(
                f"best ours {ours_best:.2f} s (AMG-CG {amg:.2f} s), best NGSolve {best_ng:.2f} s: "
                f"ratio {ours_best / best_ng:.2f} (AMG-CG {amg / best_ng:.2f})"
            )
    print(
        "a+s = assembly + boundary data / lift + solve (ours: mesh_graph + assemble_stiffness_3d, "
        "boundary_nodes + WG, solve_3d; NGSolve: space + Assemble (BDDC/h1amg setup inside), lift, CG or "
        "Inverse + solve); energy diff vs ours AMG-CG; res free = |A_ff u_f + A_fD g| / |A_fD g|"
    )
    if args.out:
        args.out.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
