"""Closed triangulated surfaces (STL, OBJ, PLY) -> tagged tetrahedral meshes (pytetwild).

A surface a user brings (e.g. a flexspline segment exported from CAD, gear axis = z,
lengths in mm) is read with meshio, its duplicate STL vertices merged, checked to be
closed and manifold, and tetrahedralised by fTetWild (pytetwild), optionally with a
background sizing mesh (the 2D size rules of :mod:`pipeline.mesh.segment3d`).  fTetWild
keeps the output surface within an envelope ``epsilon`` x bounding-box diagonal of the
input, so its boundary faces are then tagged geometrically:

- :func:`tag_by_outline`: against a known segment outline: end faces by their normal and
  z, every other face by the nearest named 2D curve (``root_fillet_drive``, ``bore``,
  ``cut_left`` ...); a face farther than the tolerance from every curve is an error
  (the surface is not that segment);
- :func:`tag_by_rules`: without an outline, from the axis and radii alone: end faces,
  bore (innermost, normal towards the axis), cut faces (extreme polar angle, normal
  tangential), tip (outermost), and the tooth sides split into drive/coast by the
  sense of their normal, root fillet below 35 % of the tooth height, flank above.

With an outline, the vertices of the lateral faces are then moved onto it (in x, y;
:func:`snap_to_outline`) and, for second order, the mid-edge nodes of those faces too
(:func:`curve_side_edges`: curved P2, as gmsh's); elsewhere mid-edge nodes sit at edge
midpoints.  fTetWild puts the surface anywhere within its envelope (vertices up to
1.4 um, 0.08 um on average, off the outline at epsilon 1e-3 on a one-tooth segment);
straight P2 on that slightly wavy fillet read the root stress 1.1 - 1.3 % (once 3 %)
high in the wave-generator case and up to 2.5 % in the tooth-load case against gmsh's
curved P2; snapped, -1.2 .. +0.5 % over the three cases in 5 runs
(``tests/validation/test_fe3d_pytetwild.py``), for about 0.05 s.  Orientation and
quality are checked by :func:`pipeline.mesh.skfem_io3d.to_skfem_3d`.
"""

from __future__ import annotations

import logging
from pathlib import Path

import meshio
import numpy as np
from scipy.spatial import cKDTree

from pipeline import artifacts
from pipeline.errors import SurfaceError
from pipeline.geometry.polyline import check_closed, project_onto_polyline
from pipeline.geometry.segment import SegmentGeometry
from pipeline.mesh.tet_p2 import TET_EDGES

logger = logging.getLogger(__name__)

END_FACES = ("end_minus", "end_plus")


def read_surface(path: str | Path, merge_tol_rel: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Read a triangulated surface and merge coincident vertices.

    Parameters
    ----------
    path : str or Path
        .stl, .obj or .ply file (coordinates in mm).
    merge_tol_rel : float
        Vertices closer than this times the bounding-box diagonal are merged.

    Returns
    -------
    points : ndarray, shape (n, 3) [mm]
    triangles : ndarray of int, shape (m, 3)
    """
    p = Path(path)
    if p.suffix.lower() not in (".stl", ".obj", ".ply"):
        raise SurfaceError(f"{p}: surface must be .stl, .obj or .ply")
    try:
        m = meshio.read(p)
    except Exception as err:  # noqa: BLE001 - meshio raises many types for bad files
        raise SurfaceError(f"{p}: cannot read surface ({err})") from None
    tris = [c.data for c in m.cells if c.type == "triangle"]
    if not tris:
        raise SurfaceError(f"{p}: no triangles (cell types {[c.type for c in m.cells]})")
    points = np.asarray(m.points, float)
    if points.ndim != 2 or points.shape[1] < 3:
        raise SurfaceError(f"{p}: vertices must have x, y and z (shape {points.shape})")
    bad = np.flatnonzero(~np.isfinite(points[:, :3]).all(axis=1))
    if bad.size:
        raise SurfaceError(
            f"{p}: vertex {int(bad[0])} = {points[bad[0], :3].tolist()} is not finite "
            f"({bad.size} such vertices); allowed: finite coordinates in mm"
        )
    tri = np.vstack(tris)
    if tri.size and (tri.min() < 0 or tri.max() >= len(points)):
        raise SurfaceError(f"{p}: a triangle refers to a vertex that does not exist")
    return merge_vertices(points[:, :3], tri, merge_tol_rel)


def merge_vertices(
    points: np.ndarray, tris: np.ndarray, tol_rel: float = 1e-9
) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices closer than tol_rel x diagonal; drop degenerate triangles."""
    diag = float(np.linalg.norm(np.ptp(points, axis=0)))
    key = np.round(points / max(tol_rel * diag, np.finfo(float).tiny)).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    t = inv.ravel()[tris]
    ok = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
    return points[first], t[ok]


def write_surface(path: str | Path, mesh: meshio.Mesh) -> None:
    """Write the triangles of a surface mesh as binary STL (or OBJ/PLY by suffix)."""
    tri = np.vstack([c.data for c in mesh.cells if c.type == "triangle"])
    out = meshio.Mesh(np.asarray(mesh.points, float), [("triangle", tri)])
    p = Path(path)
    fmt = {".stl": "stl", ".obj": "obj", ".ply": "ply"}[p.suffix.lower()]
    artifacts.write_mesh(p, out, file_format=fmt, **({"binary": True} if fmt in ("stl", "ply") else {}))


def tetrahedralize(
    points: np.ndarray,
    tris: np.ndarray,
    edge_length_mm: float,
    *,
    epsilon: float = 2e-4,
    background: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    threads: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Tetrahedralise a closed surface with fTetWild.

    Parameters
    ----------
    points, tris : ndarray
        Surface vertices (n, 3) [mm] and triangles (m, 3).
    edge_length_mm : float
        Target edge length where ``background`` does not cover [mm].
    epsilon : float
        Envelope half-width relative to the bounding-box diagonal [-].
    background : (points (k, 3), tets (l, 4), sizes (k,)), optional
        Sizing mesh: target edge length at its nodes [mm].
    threads : int
        fTetWild threads (0 = all cores).

    Returns
    -------
    points : ndarray, shape (p, 3) [mm]
    tets : ndarray of int, shape (q, 4)
    """
    import pytetwild

    check_closed(tris)
    kw = {}
    if background is not None:
        kw = {
            "bg_vertices": np.ascontiguousarray(background[0], float),
            "bg_tets": np.ascontiguousarray(background[1], np.int32),
            "bg_values": np.ascontiguousarray(background[2], float),
        }
    try:
        v, t = pytetwild.tetrahedralize(
            np.ascontiguousarray(points, float),
            np.ascontiguousarray(tris, np.int32),
            edge_length_abs=float(edge_length_mm),
            epsilon=epsilon,
            num_threads=threads,
            quiet=True,
            **kw,
        )
    except Exception as err:  # noqa: BLE001 - the C++ side raises RuntimeError variants
        raise SurfaceError(f"fTetWild failed: {err}") from None
    if len(t) == 0:
        raise SurfaceError("fTetWild returned no tetrahedra")
    return np.asarray(v, float), np.asarray(t, np.int64)


def prisms_to_tets(prisms: np.ndarray) -> np.ndarray:
    """Split 6-node prisms (bottom triangle, top triangle) into 3 tetrahedra each."""
    a, b, c, d, e, f = prisms.T
    return np.vstack([np.column_stack(t) for t in ((a, b, c, d), (b, c, d, e), (c, d, e, f))])


def boundary_faces(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Faces that belong to one tetrahedron only, oriented outward, and their tet."""
    local = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])  # outward for positive tets
    faces = tets[:, local].reshape(-1, 3)
    owner = np.repeat(np.arange(len(tets)), 4)
    key = np.sort(faces, axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = counts[inv.ravel()] == 1
    return faces[once], owner[once]


def _positive(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    vol = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)
    out = tets.copy()
    out[vol < 0] = tets[vol < 0][:, [0, 2, 1, 3]]
    return out


def _face_frames(points: np.ndarray, faces: np.ndarray):
    p = points[faces]
    c = p.mean(axis=1)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return c, n


def _end_faces(c, n, z0, z1, tol):
    minus = (n[:, 2] < -0.9) & (np.abs(c[:, 2] - z0) < tol)
    plus = (n[:, 2] > 0.9) & (np.abs(c[:, 2] - z1) < tol)
    return minus, plus


def tag_by_outline(
    points: np.ndarray, faces: np.ndarray, geom: SegmentGeometry, tol_mm: float
) -> dict[str, np.ndarray]:
    """Name boundary faces by the nearest curve of a segment outline (see module docstring).

    Parameters
    ----------
    points : ndarray, shape (n, 3) [mm]
    faces : ndarray, shape (m, 3)
        Outward boundary faces.
    geom : SegmentGeometry
        The segment the surface is expected to be.
    tol_mm : float
        Largest accepted distance of a face centroid from its curve (in the section) or
        end plane [mm].

    Returns
    -------
    dict
        Group name -> face indices.
    """
    c, n = _face_frames(points, faces)
    z0, z1 = points[:, 2].min(), points[:, 2].max()
    minus, plus = _end_faces(c, n, z0, z1, tol_mm)
    curve_pts, labels = [], []
    names = list(dict.fromkeys(cv.group for cv in geom.curves))
    for cv in geom.curves:
        p = cv.points
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        k = np.maximum(1, np.ceil(seg / (0.25 * tol_mm)).astype(int))
        t = np.concatenate([np.arange(kk) / kk for kk in k])
        i = np.repeat(np.arange(len(seg)), k)
        curve_pts.append(p[i] + (p[i + 1] - p[i]) * t[:, None])
        labels.append(np.full(len(i), names.index(cv.group)))
    tree = cKDTree(np.vstack(curve_pts))
    lab = np.concatenate(labels)
    side = ~(minus | plus)
    d, j = tree.query(c[side, :2])
    if np.any(d > tol_mm):
        raise SurfaceError(
            f"{int(np.sum(d > tol_mm))} surface faces lie farther than {tol_mm:g} mm from the segment outline "
            f"(max {d.max():.3g} mm): the surface is not this segment (use rule-based tagging)"
        )
    out = {"end_minus": np.flatnonzero(minus), "end_plus": np.flatnonzero(plus)}
    idx = np.flatnonzero(side)
    for k, name in enumerate(names):
        out[name] = idx[lab[j] == k]
    return {k: v for k, v in out.items() if len(v)}


def tag_by_rules(points: np.ndarray, faces: np.ndarray, tol_rel: float = 0.02) -> dict[str, np.ndarray]:
    """Name boundary faces from the axis (z) and radii alone (see module docstring)."""
    c, n = _face_frames(points, faces)
    z0, z1 = points[:, 2].min(), points[:, 2].max()
    r = np.hypot(c[:, 0], c[:, 1])
    a = np.arctan2(c[:, 0], c[:, 1])  # polar angle, clockwise from +y
    e_r = np.column_stack([np.sin(a), np.cos(a), np.zeros_like(a)])
    e_cw = np.column_stack([np.cos(a), -np.sin(a), np.zeros_like(a)])
    nr, nt = np.sum(n * e_r, 1), np.sum(n * e_cw, 1)
    r_all = np.hypot(points[:, 0], points[:, 1])
    r_in, r_out = r_all.min(), r_all.max()
    tol = tol_rel * (r_out - r_in)
    minus, plus = _end_faces(c, n, z0, z1, tol_rel * (z1 - z0))
    rest = ~(minus | plus)
    bore = rest & (nr < -0.9) & (r < r_in + tol)
    a_pts = np.arctan2(points[:, 0], points[:, 1])
    cut = rest & ~bore & (np.abs(nt) > 0.95)
    cut_right = cut & (a > a_pts.max() - tol_rel * np.ptp(a_pts))
    cut_left = cut & (a < a_pts.min() + tol_rel * np.ptp(a_pts))
    teeth = rest & ~bore & ~cut_right & ~cut_left
    tip = teeth & (nr > 0.9) & (r > r_out - tol)
    r_root = r[teeth & ~tip].min() if np.any(teeth & ~tip) else r_in
    low = r < r_root + 0.35 * (r_out - r_root)
    flank = teeth & ~tip
    out = {
        "end_minus": minus,
        "end_plus": plus,
        "bore": bore,
        "cut_left": cut_left,
        "cut_right": cut_right,
        "tip": tip,
        "root_fillet_drive": flank & low & (nt >= 0),
        "root_fillet_coast": flank & low & (nt < 0),
        "flank_drive": flank & ~low & (nt >= 0),
        "flank_coast": flank & ~low & (nt < 0),
    }
    return {k: np.flatnonzero(v) for k, v in out.items() if np.any(v)}


def add_midside_nodes(points: np.ndarray, tets: np.ndarray, faces: np.ndarray):
    """Straight 10-node tetrahedra and 6-node faces from linear ones (midpoint edge nodes).

    Returns points (n + n_edges, 3), tetra10 (ne, 10) and triangle6 (nf, 6) in
    meshio/VTK order (edges 01, 12, 02, 03, 13, 23; faces 01, 12, 20).
    """
    n = len(points)
    e = np.sort(tets[:, TET_EDGES].reshape(-1, 2), axis=1)
    uniq, inv = np.unique(e[:, 0] * n + e[:, 1], return_inverse=True)
    a, b = uniq // n, uniq % n
    new = 0.5 * (points[a] + points[b])
    t10 = np.hstack([tets, n + inv.reshape(-1, 6)])
    fe = np.sort(faces[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    pos = np.searchsorted(uniq, fe[:, 0] * n + fe[:, 1])
    f6 = np.hstack([faces, n + pos.reshape(-1, 3)])
    return np.vstack([points, new]), t10, f6


def _tet_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6


def snap_to_outline(
    points: np.ndarray, tets: np.ndarray, side_faces: np.ndarray, geom: SegmentGeometry
) -> tuple[np.ndarray, dict]:
    """Move the vertices of the lateral boundary faces onto the outline (in x, y).

    fTetWild's surface lies anywhere within its envelope around the faceted input
    (epsilon x the bounding-box diagonal, 2 um at 1e-3 on a one-tooth segment), so the
    fillet it meshes is not the outline's.  Each vertex of a lateral face goes to the
    nearest point of the outline polyline; where that would shrink a tetrahedron to
    below a tenth of its volume (or invert it) the vertices of that tetrahedron stay.

    Parameters
    ----------
    points : ndarray, shape (n, 3) [mm]
    tets : ndarray of int, shape (m, 4)
        Positively oriented linear tetrahedra.
    side_faces : ndarray of int, shape (k, 3)
        Boundary faces other than the end faces.
    geom : SegmentGeometry

    Returns
    -------
    points : ndarray, shape (n, 3) [mm]
        A copy, with the snapped vertices moved.
    info : dict
        ``snap_max_um``, ``snap_mean_um`` (moves of the vertices) and ``snap_kept``
        (vertices left where they were).
    """
    nodes = np.unique(side_faces)
    target = project_onto_polyline(points[nodes, :2], [c.points for c in geom.curves])
    move = np.zeros((len(points), 2))
    move[nodes] = target - points[nodes, :2]
    vol0 = _tet_volumes(points, tets)
    touched = np.flatnonzero(np.any(np.isin(tets, nodes), axis=1))
    kept = np.zeros(len(points), dtype=bool)
    out = points.copy()
    for _ in range(10):
        out[:, :2] = points[:, :2] + np.where(kept[:, None], 0.0, move)
        bad = touched[_tet_volumes(out, tets[touched]) < 0.1 * vol0[touched]]
        if bad.size == 0:
            break
        kept[tets[bad].ravel()] = True
    else:
        out = points.copy()
        kept[:] = True
    moved = np.linalg.norm(move[nodes], axis=1)
    info = {
        "snap_max_um": float(1e3 * moved.max()) if moved.size else 0.0,
        "snap_mean_um": float(1e3 * moved.mean()) if moved.size else 0.0,
        "snap_kept": int(np.count_nonzero(kept[nodes])),
    }
    return out, info


def curve_side_edges(
    points: np.ndarray, faces6: np.ndarray, geom: SegmentGeometry
) -> tuple[np.ndarray, dict]:
    """Put the mid-edge nodes of lateral 6-node faces onto the outline (curved P2).

    A node moves at most a fifth of its edge's length (so the element stays valid);
    farther ones stay at the midpoint.
    """
    mids = faces6[:, 3:].ravel()
    ends = faces6[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2)
    mids, first = np.unique(mids, return_index=True)
    length = np.linalg.norm(points[ends[first, 0]] - points[ends[first, 1]], axis=1)
    target = project_onto_polyline(points[mids, :2], [c.points for c in geom.curves])
    step = np.linalg.norm(target - points[mids, :2], axis=1)
    ok = step <= 0.2 * length
    out = points.copy()
    out[mids[ok], :2] = target[ok]
    return out, {
        "curved_mid_max_um": float(1e3 * step[ok].max()) if ok.any() else 0.0,
        "curved_kept": int((~ok).sum()),
    }


#: Largest distance of a lateral face's centroid from the outline it is tagged with, as a
#: fraction of the module.  Its job is to refuse a surface that is not the segment (other
#: teeth are 100 um and more away at m 0.5); fTetWild's faces across the sharp S-tooth
#: tool corner's 12 um micro-fillet sat up to 10.4 um (2.1 % of m 0.5) from the outline.
TAG_TOL_COEF = 0.04

#: Curved tets whose det J ratio (min / max over vertices and Gauss points) falls below
#: this get their mid-edge nodes put back on the straight edges (see straighten_folded).
MIN_CURVED_JACOBIAN_RATIO = 0.2


def straighten_folded(
    points: np.ndarray, straight: np.ndarray, tets10: np.ndarray, limit: float = MIN_CURVED_JACOBIAN_RATIO
) -> tuple[np.ndarray, int]:
    """Undo the curving of mid-edge nodes where it folds or badly distorts an element.

    Moving the mid-edge nodes of the lateral faces onto the outline
    (:func:`curve_side_edges`) can fold a flat tetrahedron whose edge is long against
    the outline's curvature radius: a sharp-cornered tool's 12 um micro-fillet in
    fTetWild's envelope gave det J ratios down to -3.7.  Such tetrahedra get their
    mid-edge nodes back at the edge midpoints (``straight``: straight P2 there, the
    vertices stay snapped), repeated until every element is above ``limit``.

    Returns
    -------
    points : ndarray, shape (n, 3)
    straightened : int
        Number of tetrahedra whose mid-edge nodes were put back.
    """
    from pipeline.mesh.skfem_io3d import jacobian_ratios

    out = points.copy()
    moved = np.any(out != straight, axis=1)
    touched = np.flatnonzero(np.any(moved[tets10[:, 4:]], axis=1))
    done = np.zeros(len(tets10), dtype=bool)
    for _ in range(10):
        if touched.size == 0:
            break
        bad = touched[jacobian_ratios(out, tets10[touched]) < limit]
        if bad.size == 0:
            break
        done[bad] = True
        mids = np.unique(tets10[bad, 4:])
        out[mids] = straight[mids]
    return out, int(done.sum())


def tetra_mesh(
    points: np.ndarray,
    tets: np.ndarray,
    geom: SegmentGeometry | None,
    *,
    order: int = 2,
    tol_mm: float | None = None,
    snap: bool = True,
) -> tuple[meshio.Mesh, dict]:
    """Tagged ``meshio.Mesh`` from a fTetWild tetrahedralisation.

    Parameters
    ----------
    points, tets : ndarray
        Linear tetrahedra [mm].
    geom : SegmentGeometry or None
        Outline to tag against (:func:`tag_by_outline`); None for :func:`tag_by_rules`.
    order : {1, 2}
        Linear or straight-sided second-order cells.
    tol_mm : float, optional
        Tagging tolerance [mm] (default :data:`TAG_TOL_COEF` x the module).
    snap : bool
        With an outline: vertices of the lateral faces moved onto it
        (:func:`snap_to_outline`) and, for P2, their mid-edge nodes too
        (:func:`curve_side_edges`), so the fillet is the outline's, not fTetWild's.

    Returns
    -------
    meshio.Mesh
        'tetra'/'tetra10' and 'triangle'/'triangle6' blocks, cell sets per group and
        ``flexspline`` for the volume.
    info : dict
        ``tagging`` ("outline" or "rules") and face counts per group.
    """
    used = np.unique(tets)
    renum = np.full(len(points), -1, np.int64)
    renum[used] = np.arange(used.size)
    pts, tets = points[used], _positive(points[used], renum[tets])
    faces, _ = boundary_faces(tets)
    if geom is not None:
        tol = TAG_TOL_COEF * geom.outline.module_mm if tol_mm is None else tol_mm
        groups, how = tag_by_outline(pts, faces, geom, tol), "outline"
    else:
        groups, how = tag_by_rules(pts, faces), "rules"
    tagged = np.concatenate(list(groups.values()))
    if np.unique(tagged).size != len(faces) or tagged.size != len(faces):
        raise SurfaceError(f"{len(faces) - np.unique(tagged).size} boundary faces got no (or two) names")
    snapped = {}
    side = np.concatenate([idx for name, idx in groups.items() if name not in END_FACES])
    if snap and geom is not None:
        pts, snapped = snap_to_outline(pts, tets, faces[side], geom)
    if order == 2:
        pts, cells, tri = add_midside_nodes(pts, tets, faces)
        types = ("tetra10", "triangle6")
        if snap and geom is not None:
            straight = pts
            pts, curved = curve_side_edges(pts, tri[side], geom)
            pts, curved["straightened_tets"] = straighten_folded(pts, straight, cells)
            snapped |= curved
    else:
        cells, tri, types = tets, faces, ("tetra", "triangle")
    empty = np.zeros(0, np.int64)
    sets = {name: [empty, idx] for name, idx in groups.items()}
    sets["flexspline"] = [np.arange(len(cells)), empty]
    mesh = meshio.Mesh(
        pts, [meshio.CellBlock(types[0], cells), meshio.CellBlock(types[1], tri)], cell_sets=sets
    )
    info = {"tagging": how, "faces": {k: int(len(v)) for k, v in groups.items()}, **snapped}
    logger.info("fTetWild mesh: %d nodes, %d tets, tags %s", len(pts), len(cells), info)
    return mesh, info
