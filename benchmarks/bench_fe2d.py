"""Time the 2D FE stage: the default segment per level, the whole ring, sharp-corner CTC meshing.

    python benchmarks/bench_fe2d.py                        # all tables (~2 min on 2 cores)
    python benchmarks/bench_fe2d.py --only segment ring    # a subset (segment, ring, ctc)
    python benchmarks/bench_fe2d.py --only export --export /tmp/fe2d_msh
        # meshes (.msh, gmsh 2.2) + our assembly/solve timings for benchmarks/ngsolve_p2.py

Case: ISO 53 A involute, m 0.3, Z 270, the default ``FEConfig()`` (5 teeth, three
levels, wave generator + tooth load, one factorisation per level);
``pipeline.stages.fe2d.analyse_segment`` and ``pipeline.stages.ring.analyse_ring``.
Columns are ``LevelResult.timings`` [s]: mesh (one gmsh run, shared by the levels
when the finer ones are uniform splits), convert (meshio -> scikit-fem), assembly
(vector P2 basis + stiffness), factor+solve (condensation, factorisation, solves),
stress (P2 recovery of three cases), post (root sampling, stiffness).

CTC table: gmsh time of the sharp-corner CTC segment (``build_ctc_rack(0.3)``, 2.7 um
tool-corner micro-fillet, 6e-5 mm size floor) for ``Mesh.LcIntegrationPrecision``
(gmsh default 1e-9, now 1e-4 in ``pipeline/mesh/segment_mesh.py``) and
``Mesh.Algorithm`` 6/5/1, then the full analysis with both precisions to show the
root stress does not move.
"""

from __future__ import annotations

import argparse
import json
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from pipeline.config import FEConfig
from pipeline.geometry.ctc import build_ctc_rack
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack

CASES = ("wave_generator", "tooth_load", "combined")
COLS = ("mesh_s", "convert_s", "assembly_s", "factor_solve_s", "stress_recovery_s", "postprocess_s")
HEAD = ("mesh", "convert", "assembly", "fac+solve", "stress", "post")


@contextmanager
def gmsh_options(**overrides: float):
    """Override gmsh options the mesher sets (keys with '.' written as '__')."""
    import gmsh

    wanted = {k.replace("__", "."): v for k, v in overrides.items()}
    original = gmsh.option.setNumber

    def set_number(name: str, value: float) -> None:
        original(name, wanted.get(name, value))
        if name == "Mesh.Algorithm":  # options the mesher does not set itself
            for key, val in wanted.items():
                if key != name:
                    original(key, val)

    gmsh.option.setNumber = set_number
    try:
        yield
    finally:
        gmsh.option.setNumber = original


def involute_outline():
    return generate_tooth(build_involute_rack(0.3), 270)


def _row(label: str, dofs: int, tri: int, t: dict) -> str:
    vals = [t.get(c, float("nan")) for c in COLS]
    total = float(np.nansum(vals))
    return f"{label:>10s} {dofs:>8d} {tri:>8d} " + " ".join(f"{v:9.2f}" for v in vals) + f" {total:9.2f}"


def _head(first: str) -> str:
    return f"{first:>10s} {'DOFs':>8s} {'tri':>8s} " + " ".join(f"{h:>9s}" for h in HEAD) + f" {'total':>9s}"


def bench_segment() -> None:
    from pipeline.stages.fe2d import analyse_segment

    cfg = FEConfig()
    t0 = time.perf_counter()
    res = analyse_segment(involute_outline(), cfg)
    wall = time.perf_counter() - t0
    print("\nDefault segment (ISO 53 A involute, m 0.3, Z 270, 5 teeth), analyse_segment [s]")
    print(_head("size"))
    for lv in res.levels:
        print(_row(f"{lv.refine:g}", lv.dofs, lv.quality.get("triangles", -1), lv.timings))
    gmsh_total = sum(lv.timings.get("mesh_s", 0.0) for lv in res.levels)
    print(f"wall {wall:.2f} s (gmsh run in total {gmsh_total:.2f} s, shown per level)")
    print(
        "finest-level central-tooth max principal [MPa]: "
        + ", ".join(f"{c} {res.summary[c]['max_tension_mpa_finest_level']:.2f}" for c in CASES)
    )


def bench_ring() -> None:
    from pipeline.stages.ring import analyse_ring

    t0 = time.perf_counter()
    res = analyse_ring(involute_outline(), FEConfig())
    wall = time.perf_counter() - t0
    print("\nWhole ring (270 teeth, 5 fine around tooth 0), analyse_ring [s]")
    print(_head(""))
    print(_row("ring", res.dofs, res.quality.get("triangles", -1), res.timings))
    print(f"wall {wall:.2f} s; min angle {res.quality.get('min_angle_deg', float('nan')):.1f} deg")


def _ctc_mesh(cfg: FEConfig):
    from pipeline.fe.tooth_loads import segment_loads
    from pipeline.geometry.segment import build_segment
    from pipeline.mesh.segment_mesh import mesh_segment, segment_mesh_sizes

    outline = generate_tooth(build_ctc_rack(0.3), 270)
    geom = build_segment(outline, cfg.teeth, cfg.rim_thickness_mm)
    loads = segment_loads(geom, cfg, outline.z)
    sizes = segment_mesh_sizes(cfg, outline.module_mm, loads)
    t0 = time.perf_counter()
    sm = mesh_segment(geom, sizes)
    return time.perf_counter() - t0, sm


def bench_ctc(stress: bool) -> None:
    from pipeline.stages.fe2d import analyse_segment

    cfg = FEConfig()
    print(f"\nSharp-corner CTC segment, coarsest level (size factor {cfg.size_factor:g}), gmsh only [s]")
    print(f"{'LcIntegrationPrecision':>22s} {'Algorithm':>9s} {'gmsh':>7s} {'tri':>7s} {'min angle':>9s}")
    for prec, alg in ((1e-9, 6), (1e-9, 5), (1e-9, 1), (1e-4, 6), (1e-4, 5), (1e-3, 6)):
        with gmsh_options(Mesh__LcIntegrationPrecision=prec, Mesh__Algorithm=alg):
            t, sm = _ctc_mesh(cfg)
        q = sm.quality
        print(f"{prec:>22.0e} {alg:>9d} {t:7.2f} {q['triangles']:>7d} {q['min_angle_deg']:9.2f}")
    if not stress:
        return
    outline = generate_tooth(build_ctc_rack(0.3), 270)
    print("\nCTC root stress, central tooth max principal, finest level [MPa]")
    print(f"{'precision':>10s} {'gmsh':>7s} " + " ".join(f"{c:>15s}" for c in CASES))
    ref = None
    for prec in (1e-9, 1e-4):
        with gmsh_options(Mesh__LcIntegrationPrecision=prec):
            res = analyse_segment(outline, cfg)
        vals = [res.summary[c]["max_tension_mpa_finest_level"] for c in CASES]
        gmsh_t = sum(lv.timings.get("mesh_s", 0.0) for lv in res.levels)
        txt = " ".join(f"{v:15.3f}" for v in vals)
        if ref is not None:
            txt += "   diff " + ", ".join(
                f"{100 * (v / r - 1):+.3f} %" for v, r in zip(vals, ref, strict=True)
            )
        ref = ref or vals
        print(f"{prec:>10.0e} {gmsh_t:7.2f} {txt}")


def export_levels(out: Path, repeat: int = 3, backend: str = "auto") -> None:
    """Write each level's mesh as gmsh 2.2 .msh plus our timings on exactly that problem."""
    import meshio
    from skfem import Basis, ElementTriP2

    from pipeline.fe.dofs import boundary_dofs, dof_coordinates
    from pipeline.fe.elasticity import assemble_condensed, assemble_stiffness, vector_size
    from pipeline.fe.flexspline import kinematic_displacement
    from pipeline.fe.solve import factorize_lower
    from pipeline.fe.tooth_loads import segment_loads
    from pipeline.geometry.segment import build_segment
    from pipeline.mesh.segment_mesh import mesh_segment, segment_mesh_sizes
    from pipeline.mesh.skfem_io import to_skfem

    cfg = FEConfig()
    outline = involute_outline()
    geom = build_segment(outline, cfg.teeth, cfg.rim_thickness_mm)
    loads = segment_loads(geom, cfg, outline.z)
    sizes = segment_mesh_sizes(cfg, outline.module_mm, loads)
    sm = mesh_segment(geom, sizes, refinements=cfg.levels - 1)
    r_m = geom.bore_radius + geom.rim_thickness / 2
    w0 = cfg.w0_mm if cfg.w0_mm is not None else outline.module_mm
    phi_major = float(np.pi / 2 - np.radians(cfg.position_deg))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    print("\nOur assembly + solve on the exported meshes (WG case, Dirichlet on bore + cuts) [s]")
    print(
        f"{'level':>5s} {'DOFs':>8s} {'basis':>7s} {'assemble':>8s} {'factor':>7s} {'solve':>7s} {'asm+sol':>7s}"
    )
    for k, mm in enumerate((sm.mesh, *sm.refined)):
        path = out / f"segment_level{k}.msh"
        write_msh22(mm, path, meshio)
        mesh = to_skfem(mm)
        best = None
        for _ in range(repeat):  # best of (the first pays for imports and MKL/CHOLMOD loading)
            t0 = time.perf_counter()
            basis = Basis(mesh, ElementTriP2())  # as solve_cases: DOF 2 d + i
            t1 = time.perf_counter()
            ux, uy = boundary_dofs(basis, ["bore", "cut_left", "cut_right"])
            g = kinematic_displacement(dof_coordinates(basis, ux), r_m, w0, phi_major)
            D, gD = np.concatenate([ux, uy]), np.concatenate([g[:, 0], g[:, 1]])
            system = assemble_condensed(basis, cfg.youngs_modulus_mpa, cfg.poisson_ratio, D, gD, cfg.plane)
            t2 = time.perf_counter()
            solve = factorize_lower(system.lower, backend)
            t3 = time.perf_counter()
            n = vector_size(basis)
            u = np.zeros(n)
            u[D] = gD
            u[system.free] = solve(system.dirichlet_rhs[:, 0])
            t4 = time.perf_counter()
            times = (t1 - t0, t2 - t1, t3 - t2, t4 - t3)
            best = times if best is None or sum(times) < sum(best) else best
        K = assemble_stiffness(basis, cfg.youngs_modulus_mpa, cfg.poisson_ratio, cfg.plane)  # check only
        energy = 0.5 * float(u @ (K @ u))
        area = float(basis.dx.sum())  # isoparametric (curved) element areas
        rows.append(
            {
                "level": k,
                "msh": path.name,
                "dofs": int(n),
                "dirichlet_dofs": int(D.size),
                "basis_s": best[0],
                "assemble_s": best[1],
                "factor_s": best[2],
                "solve_s": best[3],
                "energy_n_mm_per_mm": energy,
                "area_mm2": area,
            }
        )
        print(f"{k:>5d} {n:>8d} {best[0]:7.2f} {best[1]:8.2f} {best[2]:7.2f} {best[3]:7.2f} {sum(best):7.2f}")
    meta = {
        "problem": "plane stress, vector P2, Dirichlet = Kirchhoff WG displacement on bore + cut_left + cut_right",
        "E_mpa": cfg.youngs_modulus_mpa,
        "nu": cfg.poisson_ratio,
        "r_m_mm": r_m,
        "w0_mm": w0,
        "phi_major_rad": phi_major,
        "dirichlet": ["bore", "cut_left", "cut_right"],
        "ours_backend": backend,
        "levels": rows,
    }
    (out / "ours.json").write_text(json.dumps(meta, indent=2))
    print(f"wrote {out}/segment_level*.msh and ours.json")


def write_msh22(mm, path: Path, meshio) -> None:
    """meshio mesh with named cell sets -> gmsh 2.2 ASCII with physical names (ReadGmsh reads it).

    Every cell set becomes a physical group whose geometrical entity has the same tag;
    triangles are oriented counter-clockwise and nodes no cell uses are dropped.
    """
    blocks = [(b.type, np.asarray(b.data)) for b in mm.cells]
    names = [n for n in mm.cell_sets if not n.startswith("gmsh:")]
    phys = [np.zeros(len(d), dtype=int) for _, d in blocks]
    field_data = {}
    for tag, name in enumerate(names, start=1):
        for b, idx in enumerate(mm.cell_sets[name]):
            if len(idx):
                phys[b][np.asarray(idx)] = tag
                field_data[name] = np.array([tag, 2 if blocks[b][0].startswith("triangle") else 1])
    cells = []
    for (ctype, data), p in zip(blocks, phys, strict=True):
        if ctype.startswith("triangle"):
            a, b_, c = (mm.points[data[:, i], :2] for i in range(3))
            cw = (b_[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b_[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
            data = data.copy()
            perm = [0, 2, 1, 5, 4, 3] if ctype == "triangle6" else [0, 2, 1]
            data[cw] = data[cw][:, perm]
        keep = p > 0
        cells.append((ctype, data[keep], p[keep]))
    used = np.unique(np.concatenate([d.ravel() for _, d, _ in cells]))  # drop gmsh's orphan nodes
    renum = np.full(len(mm.points), -1)
    renum[used] = np.arange(used.size)
    out = meshio.Mesh(
        mm.points[used],
        [(t, renum[d]) for t, d, _ in cells],
        cell_data={"gmsh:physical": [p for *_, p in cells], "gmsh:geometrical": [p for *_, p in cells]},
        field_data=field_data,
    )
    meshio.write(path, out, file_format="gmsh22", binary=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="+", choices=("segment", "ring", "ctc", "export"), default=None)
    parser.add_argument("--no-ctc-stress", action="store_true", help="CTC: gmsh timings only")
    parser.add_argument("--export", type=Path, default=None, help="folder for the .msh files and ours.json")
    parser.add_argument("--repeat", type=int, default=3, help="export: best of this many solves")
    parser.add_argument("--backend", default="auto", help="export: solver backend (auto, cholmod, pardiso)")
    args = parser.parse_args(argv)
    todo = args.only or ["segment", "ring", "ctc"] + (["export"] if args.export else [])
    if "segment" in todo:
        bench_segment()
    if "ring" in todo:
        bench_ring()
    if "ctc" in todo:
        bench_ctc(stress=not args.no_ctc_stress)
    if "export" in todo:
        if args.export is None:
            parser.error("--only export needs --export DIR")
        export_levels(args.export, args.repeat, args.backend)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
