"""Master surfaces as segment sets, and the closest-point projection of slave nodes.

A master is a set of straight segments p0 -> p1 with a unit normal pointing to the
side where slave points are allowed (out of the master body), and, for an elastic
master, the two displacement nodes (scalar DOFs of the P2 basis) at the ends.  A P2
boundary facet gives two segments (corner - midside - corner): the master geometry is
the polyline through its nodes, and its displacement is interpolated linearly along
each segment (second-order accurate in the node spacing).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Segments:
    """Master segments.

    Attributes
    ----------
    p0, p1 : ndarray, shape (ns, 2), mm
        Segment end points.
    normal : ndarray, shape (ns, 2)
        Unit normal towards the allowed (slave) side.
    nodes : ndarray of int, shape (ns, 2)
        Scalar DOFs of the end nodes of an elastic master; -1 for a rigid one.
    vertex_normal : ndarray, shape (ns, 2, 2), optional
        Unit normals at each segment's ends (rigid masters, :func:`rigid_polyline` with
        ``smooth_normals``): the contact normal is then interpolated along the segment, so
        it is continuous from one segment to the next.  None: each segment's own normal.
    """

    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray
    nodes: np.ndarray
    vertex_normal: np.ndarray | None = None  # (ns, 2, 2): unit normals at p0 and p1, or None

    def __post_init__(self) -> None:
        for k in ("p0", "p1", "normal", "nodes"):
            object.__setattr__(self, k, _readonly(getattr(self, k)))
        if self.vertex_normal is not None:
            object.__setattr__(self, "vertex_normal", _readonly(self.vertex_normal))

    @cached_property
    def midpoint_tree(self) -> tuple[cKDTree, float]:
        """(KD-tree of the segment midpoints, half the longest segment), built once."""
        mid = 0.5 * (self.p0 + self.p1)
        return cKDTree(mid), 0.5 * float(np.max(np.linalg.norm(self.p1 - self.p0, axis=1)))

    @property
    def rigid(self) -> bool:
        return bool(np.all(self.nodes < 0))

    def moved(self, u_nodes: np.ndarray) -> Segments:
        """The segments displaced by nodal displacements ``u_nodes`` (scalar DOF -> (2,))."""
        if self.rigid:
            return self
        p0 = self.p0 + u_nodes[self.nodes[:, 0]]
        p1 = self.p1 + u_nodes[self.nodes[:, 1]]
        d = p1 - p0
        n = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
        n *= np.sign(np.sum(n * self.normal, axis=1))[:, None]
        vn = None if self.vertex_normal is None else node_normals(n, self.nodes)
        return Segments(p0, p1, n, self.nodes, vn)


def rigid_polyline(points: np.ndarray, side: str, *, smooth_normals: bool = False) -> Segments:
    """Closed rigid polyline; ``side`` "inside" or "outside" is where slaves may be.

    ``smooth_normals``: each vertex gets the normalised mean of its two segments'
    normals and the contact normal is interpolated between a segment's end normals
    (Phong-style), so it does not jump from one segment to the next.  A slave sitting on
    a vertex then sees one normal whichever side it is projected on; with the jump a
    linearised gap about one side's normal puts it on the other side, and back (a
    2-cycle of the pairing, found on the rigid circular spline at twice the rated torque).
    """
    p0 = np.asarray(points, float)
    p1 = np.roll(p0, -1, axis=0)
    d = p1 - p0
    keep = np.linalg.norm(d, axis=1) > 0
    p0, p1, d = p0[keep], p1[keep], d[keep]
    left = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
    area2 = float(np.sum(p0[:, 0] * p1[:, 1] - p1[:, 0] * p0[:, 1]))  # > 0: counter-clockwise
    inward = left if area2 > 0 else -left
    if side not in ("inside", "outside"):
        raise ValueError(f"side must be 'inside' or 'outside', not {side!r}")
    n = inward if side == "inside" else -inward
    vn = None
    if smooth_normals:
        at_p0 = n + np.roll(n, 1, axis=0)  # vertex p0[i] is shared by segments i - 1 and i
        at_p0 /= np.linalg.norm(at_p0, axis=1)[:, None]
        vn = np.stack([at_p0, np.roll(at_p0, -1, axis=0)], axis=1)
    return Segments(p0, p1, n, -np.ones((len(p0), 2), np.int64), vn)


def smooth_outline(
    points: np.ndarray,
    *,
    sigma_mm: float,
    step_mm: float,
    corner_deg: float = 6.0,
    window_mm: float | None = None,
    max_turn_deg: float = 0.25,
) -> tuple[np.ndarray, float]:
    """An open outline (n, 2) with sub-micron noise, as a smooth polyline; (points, max deviation mm).

    The generated circular spline is the boundary of a union of sampled flexspline poses:
    between two samples it carries a scallop (a cusp with a slope jump of a few degrees
    every few microns, depth about ``sigma_mm``).  A node pressed on a cusp has no
    defined normal.  Here the outline is resampled at ``step_mm`` / 4, split at its
    corners (chord directions over ``window_mm`` either side turning by more than
    ``corner_deg``: the tip edge, branch junctions of the envelope, the root pocket),
    and each piece between corners is a cubic smoothing spline (residual about
    ``sigma_mm`` per point; corner points kept), resampled so that no segment is longer
    than ``step_mm`` or turns by more than ``max_turn_deg``.  The deviation returned is
    the largest distance of an input point from the result (the caller states it).
    """
    from scipy.interpolate import splev, splprep

    P = np.asarray(points, float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    h = step_mm / 4
    ss = np.linspace(0.0, s[-1], max(int(np.ceil(s[-1] / h)), 2) + 1)
    Q = np.column_stack([np.interp(ss, s, P[:, 0]), np.interp(ss, s, P[:, 1])])
    k = max(int(round((window_mm or 2 * step_mm) / (ss[1] - ss[0]))), 1)
    # windowed turn at every interior sample: chord (i - k, i) against chord (i, i + k)
    turn = np.zeros(len(Q))
    if len(Q) > 2 * k:
        a = Q[k:-k] - Q[: -2 * k]
        b = Q[2 * k :] - Q[k:-k]
        turn[k:-k] = np.degrees(
            np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.sum(a * b, axis=1)))
        )
    corners = [0]
    above = turn > corner_deg
    i = 0
    while i < len(Q):
        if above[i]:
            j = i
            while j + 1 < len(Q) and above[j + 1]:
                j += 1
            corners.append(i + int(np.argmax(turn[i : j + 1])))
            i = j + 1
        else:
            i += 1
    corners.append(len(Q) - 1)
    # each corner snapped to the input vertex that turns most within a resampling step
    # of it (the grid need not pass through the corner itself)
    d_in = np.diff(P, axis=0)
    a_in = np.arctan2(d_in[:, 1], d_in[:, 0])
    raw_turn = np.zeros(len(P))
    raw_turn[1:-1] = np.abs(np.angle(np.exp(1j * np.diff(a_in))))
    s_corner = [0.0]
    for c in sorted(set(corners))[1:-1]:
        near = np.flatnonzero(np.abs(s - ss[c]) <= ss[1] - ss[0])
        if len(near):
            s_corner.append(float(s[near[np.argmax(raw_turn[near])]]))
        else:
            s_corner.append(float(ss[c]))
    s_corner.append(float(s[-1]))
    s_corner = sorted(set(s_corner))
    out = [P[:1]]
    for sa, sb in zip(s_corner[:-1], s_corner[1:], strict=True):
        inner = ss[(ss > sa + 1e-3 * (ss[1] - ss[0])) & (ss < sb - 1e-3 * (ss[1] - ss[0]))]
        sp_ = np.concatenate([[sa], inner, [sb]])
        piece = np.column_stack([np.interp(sp_, s, P[:, 0]), np.interp(sp_, s, P[:, 1])])
        if len(piece) < 6:  # too short to smooth: keep the resampled points
            out.append(piece[1:])
            continue
        w = np.ones(len(piece))
        w[[0, -1]] = 1e4  # the corners stay where they are
        tck, _ = splprep(piece.T, w=w, s=len(piece) * sigma_mm**2, k=3)
        uu = np.linspace(0.0, 1.0, 8 * len(piece) + 1)
        c = np.array(splev(uu, tck)).T
        dc = np.diff(c, axis=0)
        ds = np.linalg.norm(dc, axis=1)
        ang = np.unwrap(np.arctan2(dc[:, 1], dc[:, 0]))
        turn_c = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(ang)))])
        measure = np.concatenate([[0.0], np.cumsum(ds)]) / step_mm
        measure = measure + np.concatenate([turn_c, turn_c[-1:]]) / np.radians(max_turn_deg)
        n_seg = max(int(np.ceil(measure[-1])), 1)
        pick = np.searchsorted(measure, np.linspace(0.0, measure[-1], n_seg + 1))
        pick = np.unique(np.clip(pick, 0, len(c) - 1))
        pts = c[pick]
        pts[0], pts[-1] = piece[0], piece[-1]
        out.append(pts[1:])
    R = np.vstack(out)
    import shapely

    dev = float(np.max(shapely.distance(shapely.LineString(R), shapely.points(P))))
    return R, dev


def node_normals(normal: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """(ns, 2, 2) end normals of elastic segments: at each node the normalised mean of
    the normals of the segments that share it (a boundary end keeps its own)."""
    acc = np.zeros((int(nodes.max()) + 1, 2))
    np.add.at(acc, nodes[:, 0], normal)
    np.add.at(acc, nodes[:, 1], normal)
    ln = np.linalg.norm(acc, axis=1)
    acc[ln > 0] /= ln[ln > 0][:, None]
    return np.stack([acc[nodes[:, 0]], acc[nodes[:, 1]]], axis=1)


def elastic_boundary(basis, facets: np.ndarray, *, smooth_normals: bool = False) -> Segments:
    """Segments of a P2 boundary (facet indices of ``basis.mesh``), normals outward;
    ``smooth_normals``: continuous end normals (:func:`node_normals`, kept up to date
    by :meth:`Segments.moved`), as for :func:`rigid_polyline`."""
    mesh = basis.mesh
    facets = np.asarray(facets)
    v0 = basis.nodal_dofs[0, mesh.facets[0, facets]]
    v1 = basis.nodal_dofs[0, mesh.facets[1, facets]]
    e = basis.facet_dofs[0, facets]
    locs = basis.doflocs
    elem = mesh.f2t[0, facets]
    centre = mesh.p[:, mesh.t[:, elem]].mean(axis=1).T  # (nf, 2)
    nodes = np.vstack([np.column_stack([v0, e]), np.column_stack([e, v1])])
    cen = np.vstack([centre, centre])
    p0, p1 = locs[:, nodes[:, 0]].T, locs[:, nodes[:, 1]].T
    d = p1 - p0
    n = np.column_stack([d[:, 1], -d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
    n *= np.sign(np.sum(n * (0.5 * (p0 + p1) - cen), axis=1))[:, None]
    return Segments(p0, p1, n, nodes, node_normals(n, nodes) if smooth_normals else None)


@dataclass(frozen=True)
class Projection:
    """Closest master point of each slave point.

    ``segment`` (n,) index, ``t`` (n,) in [0, 1] along it, ``gap`` (n,) signed
    distance along the segment normal [mm] (negative: penetration), ``normal`` (n, 2).
    """

    segment: np.ndarray
    t: np.ndarray
    gap: np.ndarray
    normal: np.ndarray


def project(master: Segments, points: np.ndarray, k: int = 8) -> Projection:
    """Closest segment of each point (exact): searched among the ``k`` segments with the
    nearest midpoints, ``k`` doubled for the points where that set cannot be shown to
    hold it (a segment's closest point lies within half its length of its midpoint, so
    the set is complete once the k-th midpoint is farther than the best distance plus
    half the longest segment; with segments of very different lengths, e.g. a
    simplified outline, the nearest midpoints need not belong to the closest segment).

    The gap is (p - c) . n with c the closest point and n that segment's normal: the
    signed distance on the segment's interior, its normal-direction part beyond an end.
    With vertex normals n is interpolated between the segment's end normals at c.
    """
    pts = np.atleast_2d(np.asarray(points, float))
    tree, half_max = master.midpoint_tree  # rigid masters keep theirs across calls
    n_mid = len(master.p0)
    n_pts = len(pts)
    seg, tt, cc = np.zeros(n_pts, np.int64), np.zeros(n_pts), np.zeros((n_pts, 2))
    todo = np.arange(n_pts)
    k = min(k, n_mid)
    while len(todo):
        dk, cand = tree.query(pts[todo], k=k)
        cand, dk = cand.reshape(len(todo), k), dk.reshape(len(todo), k)
        a, b = master.p0[cand], master.p1[cand]  # (n, k, 2)
        d = b - a
        q = pts[todo]
        t = np.clip(np.einsum("nkj,nkj->nk", q[:, None, :] - a, d) / np.einsum("nkj,nkj->nk", d, d), 0.0, 1.0)
        c = a + t[..., None] * d
        dist = np.linalg.norm(q[:, None, :] - c, axis=2)
        best = np.argmin(dist, axis=1)
        rows = np.arange(len(todo))
        seg[todo], tt[todo], cc[todo] = cand[rows, best], t[rows, best], c[rows, best]
        done = (k == n_mid) | (dk[:, -1] > dist[rows, best] + half_max)
        todo = todo[~done]
        k = min(2 * k, n_mid)
    n = master.normal[seg]
    if master.vertex_normal is not None:
        vn = master.vertex_normal[seg]
        n = (1.0 - tt)[:, None] * vn[:, 0] + tt[:, None] * vn[:, 1]
        n /= np.linalg.norm(n, axis=1)[:, None]
    gap = np.sum((pts - cc) * n, axis=1)
    return Projection(seg, tt, gap, n)
