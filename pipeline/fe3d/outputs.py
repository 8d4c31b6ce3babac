"""Writers for the 3D stage: solution.vtu, root-stress CSVs, off-screen pyvista pictures.

- ``solution.vtu``: the 10-node (or 4-node) tetrahedra with, per load case,
  ``<case>_displacement_mm`` (n, 3), ``<case>_stress_mpa`` (n, 6, Voigt xx yy zz xy yz
  xz), ``<case>_max_principal_mpa``, ``<case>_min_principal_mpa``,
  ``<case>_von_mises_mpa`` (smoothed, L2-projected fields), as in 2D.
- ``root_stress_3d.csv``: every root point x section (:func:`pipeline.fe3d.root.sample_root_3d`).
- ``fillet_line_3d.csv``: per case and section, the central tooth's largest root
  tension and where it sits (side, segment, radius): the stress along the fillet line
  across the face width.
- ``stress_3d_<case>.png``: the max principal stress on the surface, rendered off screen.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import meshio
import numpy as np

from pipeline import artifacts
from pipeline.fe3d.root import fillet_line, section_outliers


def _cells(res):
    nodes = res.solution.extra["element_nodes"]
    return "tetra10" if nodes.shape[1] == 10 else "tetra", nodes


def _point_data(res) -> dict:
    n = len(res.solution.xyz)
    data = {}
    for case in res.solution.fields:
        s = res.solution.fields[case].nodal
        pr = s.principal()
        data[f"{case}_displacement_mm"] = np.asarray(res.solution.u[case]).reshape(n, 3)
        data[f"{case}_stress_mpa"] = np.asarray(s.voigt)
        data[f"{case}_max_principal_mpa"] = pr[:, 2]
        data[f"{case}_min_principal_mpa"] = pr[:, 0]
        data[f"{case}_von_mises_mpa"] = s.von_mises
    return data


def write_solution_vtu_3d(path: Path, res) -> None:
    """ParaView file of a :class:`pipeline.stages.fe3d.FE3DResult` (fields as in the module docstring)."""
    kind, nodes = _cells(res)
    mesh = meshio.Mesh(
        res.solution.xyz, [meshio.CellBlock(kind, nodes.astype(np.int64))], point_data=_point_data(res)
    )
    artifacts.write_mesh(path, mesh, file_format="vtu")


def _fmt(v):
    if isinstance(v, float | np.floating):
        return f"{float(v):.9g}"
    if isinstance(v, np.integer):
        return int(v)
    return v


def write_columns_csv(path: Path, columns: dict) -> None:
    """CSV of equal-length columns (the first row holds the names)."""
    keys = list(columns)
    artifacts.write_csv(
        path, keys, ([_fmt(columns[k][i]) for k in keys] for i in range(len(columns[keys[0]])))
    )


def fillet_line_columns(res) -> dict:
    """Per case and section: the central tooth's largest root tension and where it sits."""
    centre = len(res.segment.tooth_angles) // 2
    cols: dict = {}
    for case in res.solution.fields:
        line = fillet_line(res.samples, case, centre)
        cols.setdefault("z_mm", line["z_mm"])
        cols[f"{case}_max_tension_mpa"] = line["s1_mpa"]
        cols[f"{case}_side"] = line["side"]
        cols[f"{case}_segment"] = line["segment"]
        cols[f"{case}_radius_mm"] = line["radius_mm"]
        bad, dep, _ = section_outliers(line["s1_mpa"])
        cols[f"{case}_departure_pct"] = 100 * dep  # from the line through its neighbours
        cols[f"{case}_outlier"] = bad  # left out of the reported maximum
    return cols


def render_pictures(folder: Path, res, cases: Sequence[str] | None = None) -> list[Path]:
    """Off-screen pyvista renderings of the max principal stress on the deformed-free surface.

    ``cases``: the load cases to render (default: every case the 3D solve has, in its order).
    Returns the PNG paths written (``stress_3d_<case>.png``).
    """
    import pyvista as pv

    kind, nodes = _cells(res)
    celltype = pv.CellType.QUADRATIC_TETRA if kind == "tetra10" else pv.CellType.TETRA
    grid = pv.UnstructuredGrid({celltype: nodes.astype(np.int64)}, np.asarray(res.solution.xyz))
    data = _point_data(res)
    out = []
    for case in list(res.solution.fields) if cases is None else cases:
        grid.point_data["s1"] = data[f"{case}_max_principal_mpa"]
        surf = grid.extract_surface(nonlinear_subdivision=2, algorithm="dataset_surface")
        p = pv.Plotter(off_screen=True, window_size=(1400, 1000))
        lo, hi = np.percentile(surf.point_data["s1"], [1, 99.9])
        p.add_mesh(
            surf,
            scalars="s1",
            cmap="turbo",
            clim=(lo, hi),
            scalar_bar_args={"title": f"{case}: max principal stress [MPa]"},
        )
        p.add_text(f"{case}, b = {res.face_width_mm:g} mm", font_size=12)
        p.camera_position = [(0.6, 0.25, 1.0), (0, 0, 0), (0, 1, 0)]
        p.reset_camera()
        p.camera.zoom(1.3)
        path = Path(folder) / artifacts.stress_3d_png(case)
        artifacts.write_screenshot(path, p)
        p.close()
        out.append(path)
    return out


def write_outputs_3d(folder: Path, res, pictures: bool = True) -> list[Path]:
    """Write solution.vtu (3D), root_stress_3d.csv, fillet_line_3d.csv and the pictures."""
    folder = Path(folder)
    files = [
        folder / artifacts.SOLUTION_3D_VTU,
        folder / artifacts.ROOT_STRESS_3D_CSV,
        folder / artifacts.FILLET_LINE_3D_CSV,
    ]
    write_solution_vtu_3d(files[0], res)
    write_columns_csv(files[1], res.samples)
    write_columns_csv(files[2], fillet_line_columns(res))
    if pictures:
        files += render_pictures(folder, res)
    return files


def metrics_3d(res) -> dict:
    """The ``fe3d`` entry of a case's metrics.json (JSON-ready)."""
    rep = res.solution.report
    return {
        "physics": res.physics,
        "dofs": res.solution.dofs,
        "quality": res.quality,
        "mesh": res.extra.get("mesh", {}),
        **({"surface": res.extra["surface"]} if "surface" in res.extra else {}),
        "solver": {
            "name": rep.solver,
            "iterations": rep.iterations,
            "residuals": rep.residuals,
            "amg_levels": rep.levels,
            "operator_complexity": rep.operator_complexity,
            "memory_estimate_gb": res.solution.memory,
        },
        "timings_s": res.timings,
        "root_stress": res.summary,
        "fillet_line": {
            k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in fillet_line_columns(res).items()
        },
    }


def summary_row_3d(res, res_2d=None) -> dict:
    """Summary-row columns of the 3D analysis (``fe3d_`` prefix); 3D / 2D ratios if 2D ran on the
    same tooth (not for a user surface of another tooth than the configured one)."""
    row = {
        "fe3d_dofs": res.solution.dofs,
        "fe3d_solver": res.solution.report.solver,
        "fe3d_iterations": max(res.solution.report.iterations),
        "fe3d_wall_time_s": res.timings["total_s"],
    }
    for case in res.solution.fields:
        s = res.summary[case]
        row[f"fe3d_{case}_mid_plane_max_tension_mpa"] = s["mid_plane_max_tension_mpa"]
        row[f"fe3d_{case}_max_tension_mpa"] = s["max_tension_mpa"]
        row[f"fe3d_{case}_max_tension_z_mm"] = s["max_tension_z_mm"]
        if res_2d is not None and res.extra.get("surface", {}).get("is_configured_segment", True):
            two = res_2d.summary[case].get("max_tension_mpa_finest_level")
            row[f"fe3d_over_2d_{case}"] = s["max_tension_mpa"] / two if two else None
    return row
