"""Stress images of the finest segment level, sampled in the case's worker.

The report shows, per case and load case, the whole FE segment and two close-ups of
the critical root (the combined case's maximum, metrics.json
``root_stress.combined.max_tension_at``) with one colour scale per load case shared
by every case.  The shared scale is known only once every case has finished, so the
worker does not store colours: it samples the smoothed max principal stress at the
pixel centres of each view (VTK's probe of the quadratic triangles, so the P2 field
is evaluated exactly inside each element; NaN outside the mesh) and writes the value
images, the close-ups' mesh edges and the views' extents in mm to
``stress_images.npz`` (called from :func:`pipeline.stages.outputs.write_case`).  The report
colours them (:mod:`pipeline.report.pictures`) without reading the 180 MB
``solution.vtu`` back or rendering a scene.

Values are stored as float16 (relative resolution 5e-4, finer than the 256 colours a
picture shows); the colour range uses the float64 minimum and 99.5th percentile of
the nodal field, stored beside the images.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pipeline import artifacts
from pipeline.fe.load_cases import COMBINED, WAVE_GENERATOR

logger = logging.getLogger(__name__)

#: the load cases :func:`pipeline.stages.outputs.write_case` pictures (the report shows what the file holds)
PICTURE_CASES = (COMBINED, WAVE_GENERATOR)
FIELD_SUFFIX = "_max_principal_mpa"  # image key: <load case><FIELD_SUFFIX>__<view>
WHOLE_WIDTH_PX = 1000  # the report shows the whole-segment panel about 960 px wide
ZOOM_PX = 480


def critical_point(max_tension_at: dict, samples: dict) -> np.ndarray | None:
    """(x, y) of the root sample at ``max_tension_at`` (tooth, side, segment, radius), mm.

    Ties in radius go to the larger combined max principal stress.
    """
    sel = np.flatnonzero(
        (np.asarray(samples["tooth"]) == max_tension_at["tooth"])
        & (np.asarray(samples["side"]) == max_tension_at["side"])
        & (np.asarray(samples["segment"]) == max_tension_at["segment"])
    )
    if not len(sel):
        return None
    r, s1 = np.asarray(samples["r_mm"], float), np.asarray(samples["combined_s1"], float)
    i = sel[np.argmin(np.abs(r[sel] - max_tension_at["radius_mm"]) - 1e-9 * s1[sel])]
    return np.array([float(samples["x_mm"][i]), float(samples["y_mm"][i])])


def views(bounds: tuple, point: np.ndarray, module_mm: float, min_fillet_radius_mm: float | None) -> dict:
    """The three views: name -> (centre (x, y), half height, (width, height) px), mm.

    Whole segment: 1000 px wide, height from the segment's aspect (200 to 720 px);
    critical root: half height 0.3 m; fillet detail: 8 times the smallest fillet
    radius, between 0.003 m and 0.08 m (a few um for a sharp tool corner).
    """
    x0, x1, y0, y1 = bounds
    w, h = x1 - x0, y1 - y0
    size = (WHOLE_WIDTH_PX, int(np.clip(WHOLE_WIDTH_PX * h / w * 1.08, 200, 720)))
    m = module_mm
    rho = min_fillet_radius_mm or m
    return {
        "whole": (((x0 + x1) / 2, (y0 + y1) / 2), 0.53 * max(h, w * size[1] / size[0]), size),
        "root": (tuple(point), 0.3 * m, (ZOOM_PX, ZOOM_PX)),
        "fillet": (tuple(point), min(0.08 * m, max(8 * rho, 0.003 * m)), (ZOOM_PX, ZOOM_PX)),
    }


def _grid(points: np.ndarray, tri6: np.ndarray, fields: dict):
    import pyvista as pv

    grid = pv.UnstructuredGrid({pv.CellType.QUADRATIC_TRIANGLE: tri6}, points)
    for name, v in fields.items():
        grid.point_data[name] = np.asarray(v, dtype=np.float64)
    return grid


def _sample(grid, centre, half_height: float, size) -> tuple[dict, list[float]]:
    """Fields at the pixel centres of one view, rows bottom to top; NaN off the mesh."""
    import pyvista as pv

    wpx, hpx = size
    half_w = half_height * wpx / hpx
    dx, dy = 2 * half_w / wpx, 2 * half_height / hpx
    x0, y0 = centre[0] - half_w, centre[1] - half_height
    img = pv.ImageData(
        dimensions=(wpx, hpx, 1), spacing=(dx, dy, 1.0), origin=(x0 + dx / 2, y0 + dy / 2, 0.0)
    )
    out = img.sample(grid, locator="static_cell")
    valid = np.asarray(out.point_data["vtkValidPointMask"]).reshape(hpx, wpx).astype(bool)
    vals = {}
    for name in grid.point_data.keys():
        a = np.asarray(out.point_data[name], dtype=np.float64).reshape(hpx, wpx)
        vals[name] = np.where(valid, a, np.nan).astype(np.float16)
    return vals, [x0, x0 + 2 * half_w, y0, y0 + 2 * half_height]


def _edges(points: np.ndarray, tri6: np.ndarray) -> np.ndarray:
    """Each element edge once, as a polyline through its mid node: (n, 3, 2) mm."""
    local = ((0, 3, 1), (1, 4, 2), (2, 5, 0))  # VTK quadratic triangle: corners, then mids 01, 12, 20
    e = np.concatenate([tri6[:, list(k)] for k in local])
    key = np.sort(e[:, [0, 2]], axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    return points[e[np.sort(first)]][:, :, :2].astype(np.float32)


def stress_images(
    points_xy: np.ndarray,
    tri6: np.ndarray,
    fields: dict,
    point: np.ndarray,
    module_mm: float,
    min_fillet_radius_mm: float | None,
) -> dict:
    """Value images of ``fields`` (name -> nodal values, MPa) for the three views.

    Parameters
    ----------
    points_xy : ndarray, shape (n, 2)
        Nodes of the P2 mesh [mm].
    tri6 : ndarray, shape (ne, 6)
        Quadratic triangles in VTK order (corners, then mid nodes of edges 01, 12, 20).
    fields : dict of str -> ndarray, shape (n,)
        Nodal fields [MPa].
    point : ndarray, shape (2,)
        Critical root point the close-ups centre on [mm].
    module_mm, min_fillet_radius_mm : float
        Module and smallest root fillet radius (None: the module), sizing the close-ups.

    Returns
    -------
    dict
        Arrays ready for :func:`numpy.savez_compressed`: ``<field>__<view>`` (rows bottom
        to top, float16, NaN off the mesh), ``extent__<view>`` ([x0, x1, y0, y1] mm),
        ``edges`` (close-up mesh edges, (n, 3, 2) mm), ``point``, ``<field>__range``
        (nodal minimum and 99.5th percentile, MPa), ``zoom_half_heights_mm``.
    """
    pts3 = np.column_stack([points_xy[:, 0], points_xy[:, 1], np.zeros(len(points_xy))])
    bounds = (pts3[:, 0].min(), pts3[:, 0].max(), pts3[:, 1].min(), pts3[:, 1].max())
    v = views(bounds, point, module_mm, min_fillet_radius_mm)
    grid = _grid(pts3, tri6, fields)
    # the close-ups (square views) need only the cells whose bounding box meets theirs
    reach = 1.01 * max(v["root"][1], v["fillet"][1])
    cell_xy = points_xy[tri6]  # (ne, 6, 2)
    p = np.asarray(point, float)
    near = np.all(cell_xy.max(axis=1) >= p - reach, axis=1) & np.all(cell_xy.min(axis=1) <= p + reach, axis=1)
    local_tri = tri6[near]
    local_grid = _grid(pts3, local_tri, fields)
    out: dict = {"point": np.asarray(point, float), "edges": _edges(pts3, local_tri)}
    for view, (centre, half_height, size) in v.items():
        vals, extent = _sample(grid if view == "whole" else local_grid, centre, half_height, size)
        out[f"extent__{view}"] = np.asarray(extent)
        out.update({f"{name}__{view}": a for name, a in vals.items()})
    for name, f in fields.items():
        out[f"{name}__range"] = np.array([float(np.min(f)), float(np.percentile(f, 99.5))])
    out["zoom_half_heights_mm"] = np.array([v["root"][1], v["fillet"][1]])
    return out


def write_stress_images(
    path: Path,
    solution,
    summary: dict,
    samples: dict,
    numbers: dict,
    *,
    load_cases: Sequence[str] = PICTURE_CASES,
) -> bool:
    """Sample the finest level's max principal stress of ``load_cases`` into ``path``.

    The file lists them (``load_cases``), so the report shows what was sampled; a load
    case the solution lacks is left out.

    ``solution`` is the level's :class:`pipeline.fe.flexspline.Solution`, ``summary``
    the segment summary (its ``combined.max_tension_at`` is the critical point),
    ``samples`` the level's root samples; ``numbers`` the geometry numbers
    (``module_mm``, ``min_fillet_radius_mm``).  Returns False (and writes nothing, the
    report then says the case has no pictures) when the critical point is not among
    the root samples or the sampling fails.
    """
    point = critical_point(summary[COMBINED]["max_tension_at"], samples)
    if point is None:
        logger.warning("critical point not among the root samples: no stress images")
        return False
    load_cases = [lc for lc in load_cases if lc in solution.fields]
    if not load_cases:
        logger.warning("none of the picture load cases was solved: no stress images")
        return False
    nb = solution.fields[load_cases[0]].nodal_basis
    fields = {f"{lc}{FIELD_SUFFIX}": solution.fields[lc].nodal.max_principal for lc in load_cases}
    try:
        imgs = stress_images(
            np.asarray(nb.doflocs.T),
            nb.element_dofs.T.astype(np.int64),
            fields,
            point,
            float(numbers["module_mm"]),
            numbers.get("min_fillet_radius_mm"),
        )
    except Exception as exc:  # pictures are not results: the case stands without them
        logger.warning("stress images not sampled: %s: %s", type(exc).__name__, exc)
        return False
    artifacts.write_npz(path, load_cases=np.array(load_cases), **imgs)
    return True
