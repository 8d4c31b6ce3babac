"""Writers for the geometry stage outputs: CSV, JSON and DXF (mm throughout), written through
:mod:`pipeline.artifacts`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline import artifacts
from pipeline.geometry.outline import ToothOutline
from pipeline.geometry.rack import RackProfile


def write_points_csv(path: Path, points: np.ndarray, names) -> None:
    """``x_mm, y_mm, segment`` rows, full float precision."""
    artifacts.write_csv(
        path,
        ["x_mm", "y_mm", "segment"],
        ([repr(float(x)), repr(float(y)), n] for (x, y), n in zip(points, names, strict=True)),
    )


def write_rack_csv(path: Path, rack: RackProfile) -> None:
    """One full pitch of the tool profile (x1 from -pi m/2 to pi m/2)."""
    pts, names = rack.polyline(full=True)
    write_points_csv(path, pts, names)


def write_tooth_csv(path: Path, outline: ToothOutline) -> None:
    """The whole tooth (left space middle to right space middle)."""
    pts, names = outline.full_tooth()
    write_points_csv(path, pts, names)


def write_tooth_dxf(path: Path, outline: ToothOutline) -> None:
    """The whole tooth as one LWPOLYLINE per segment, on a layer named after it."""
    import ezdxf

    doc = ezdxf.new("R2010")
    doc.units = ezdxf.units.MM
    msp = doc.modelspace()
    pts, names = outline.full_tooth()
    start = 0
    for i in range(1, len(names) + 1):
        if i == len(names) or names[i] != names[start]:
            layer = str(names[start])
            if layer not in doc.layers:
                doc.layers.add(layer)
            run = pts[start : min(i + 1, len(pts))]
            msp.add_lwpolyline([tuple(map(float, p)) for p in run], dxfattribs={"layer": layer})
            start = i
    artifacts.write_dxf(path, doc)


def write_geometry_outputs(folder: Path, g, whole_gear: bool = True) -> None:
    """Everything the geometry stage writes for one case (``g``: CaseGeometry)."""
    from pipeline import plots

    artifacts.write_json(folder / artifacts.PROFILE_JSON, g.numbers)
    write_rack_csv(folder / artifacts.RACK_CSV, g.rack)
    write_tooth_csv(folder / artifacts.TOOTH_CSV, g.flexspline)
    write_tooth_csv(folder / artifacts.CS_TOOTH_CSV, g.circular)
    write_tooth_dxf(folder / artifacts.TOOTH_DXF, g.flexspline)
    plots.plot_rack(folder / artifacts.RACK_PNG, g.rack, g.name)
    plots.plot_tooth(folder / artifacts.TOOTH_PNG, g.flexspline, g.circular, g.name)
    if whole_gear:
        plots.plot_gear(folder / artifacts.GEAR_PNG, g.flexspline, g.circular, g.name)
