"""Writers for the FE stage: solution.vtu (ParaView), root_stress.csv, metrics.json, mesh.msh."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np

from pipeline import artifacts
from pipeline.fe.dofs import component_indices
from pipeline.fe.flexspline import Solution


def write_solution_vtu(path: Path, sol: Solution, *, compression: str | None = None) -> None:
    """Second-order triangle mesh with displacement and stress fields of every load case.

    Point data per case: ``<case>_displacement_mm`` (n, 3), ``<case>_stress_mpa`` (n, 6,
    Voigt order xx yy zz xy yz xz), ``<case>_max_principal_mpa``, ``<case>_min_principal_mpa``,
    ``<case>_von_mises_mpa`` (smoothed, L2-projected P2 fields).  ``compression``:
    None (default), ``"zlib"`` or ``"lzma"`` (meshio's VTU compressors).
    """
    first = next(iter(sol.fields.values()))
    nb = first.nodal_basis
    pts = np.column_stack([nb.doflocs.T, np.zeros(nb.N)])
    cells = [meshio.CellBlock("triangle6", nb.element_dofs.T.astype(np.int64))]
    data = {}
    for case in sol.u:
        comps = [sol.u[case][ix] for ix in component_indices(sol.basis)]
        data[f"{case}_displacement_mm"] = np.column_stack([comps[0], comps[1], np.zeros(nb.N)])
        s = sol.fields[case].nodal
        z = np.zeros(nb.N)
        data[f"{case}_stress_mpa"] = np.column_stack([s.sxx, s.syy, s.szz, s.sxy, z, z])
        data[f"{case}_max_principal_mpa"] = np.asarray(s.max_principal)
        data[f"{case}_min_principal_mpa"] = np.asarray(s.min_principal)
        data[f"{case}_von_mises_mpa"] = np.asarray(s.von_mises)
    # uncompressed binary by default: zlib took 0.7 s of a 0.75 s write on the default
    # segment (20 MB instead of 33 MB); ParaView and pyvista read all three
    artifacts.write_mesh(
        path, meshio.Mesh(pts, cells, point_data=data), file_format="vtu", compression=compression
    )


def write_samples_csv(path: Path, samples: dict) -> None:
    """One row per probed root point; columns as in :func:`pipeline.fe.root_sampling.sample_root`."""
    keys = list(samples)
    n = len(samples[keys[0]])
    artifacts.write_csv(path, keys, ([_fmt(samples[k][i]) for k in keys] for i in range(n)))


def _fmt(v):
    if isinstance(v, float | np.floating):
        return f"{float(v):.9g}"
    if isinstance(v, np.integer):
        return int(v)
    return v


def write_mesh_msh(path: Path, mesh: meshio.Mesh) -> None:
    """The gmsh mesh (physical groups as gmsh:physical tags) in MSH 2.2."""
    names = list(mesh.cell_sets)
    phys = [np.zeros(len(b.data), dtype=np.int32) for b in mesh.cells]
    field_data = {}
    for tag, name in enumerate(names, start=1):
        for k, idx in enumerate(mesh.cell_sets[name]):
            if len(idx):
                phys[k][np.asarray(idx)] = tag
                field_data[name] = np.array([tag, 2 if mesh.cells[k].type.startswith("tri") else 1])
    out = meshio.Mesh(
        mesh.points,
        mesh.cells,
        cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
        field_data=field_data,
    )
    artifacts.write_mesh(
        path, out, file_format="gmsh22", binary=True
    )  # ascii took 1 s for 0.4 M DOFs, binary 0.03 s
