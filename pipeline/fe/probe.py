"""Sampling the smoothed stress field at points on a named (curved) boundary."""

from __future__ import annotations

import hashlib
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from skfem import MeshTri2

from pipeline.fe.stress import Stress, StressField

_SAMPLES_PER_FACET = 11
_NEWTON_STEPS = 8
_CANDIDATES = 6


@dataclass(frozen=True)
class BoundarySample:
    """The smoothed stress at points projected onto a boundary.

    Attributes
    ----------
    xy : ndarray, shape (n, 2)
        Nearest points on the boundary curve [mm].
    distance_mm : ndarray, shape (n,)
        Distance from each query point to ``xy`` [mm].
    facet : ndarray of int, shape (n,)
        Mesh facet each point lies on.
    stress : Stress
        Smoothed stresses at ``xy``, arrays of shape (n,) [MPa].
    """

    xy: np.ndarray
    distance_mm: np.ndarray
    facet: np.ndarray
    stress: Stress


def _edge_shape(t: np.ndarray) -> np.ndarray:
    """1D quadratic Lagrange functions at t for nodes (t=0, t=1, t=1/2), shape (3, ...)."""
    return np.stack([(1 - t) * (1 - 2 * t), t * (2 * t - 1), 4 * t * (1 - t)])


def _edge_shape_dt(t: np.ndarray) -> np.ndarray:
    return np.stack([4 * t - 3, 4 * t - 1, 4 - 8 * t])


def _project_to_edges(nodes: np.ndarray, pts: np.ndarray):
    """Nearest points on quadratic edges (3, 2, nf) to points (n, 2).

    Returns the edge index, edge parameter t in [0, 1], the point and the distance. The
    few edges owning the nearest curve samples are all tried, so a point near a shared
    vertex lands on the right edge.
    """
    ts = np.linspace(0.0, 1.0, _SAMPLES_PER_FACET)
    curve = np.einsum("kt,kdf->ftd", _edge_shape(ts), nodes).reshape(-1, 2)
    k = min(_CANDIDATES, curve.shape[0])
    _, nearest = cKDTree(curve).query(pts, k=k)
    nearest = nearest.reshape(len(pts), k)
    edge = nearest // ts.size
    t = ts[nearest % ts.size]
    X = nodes[:, :, edge]  # (3, 2, n, k)
    p = pts[:, None, :]
    ddx = np.einsum("k,kdnc->ncd", np.array([4.0, 4.0, -8.0]), X)
    for _ in range(_NEWTON_STEPS):  # minimise |x(t) - p|^2 along each candidate edge
        x = np.einsum("knc,kdnc->ncd", _edge_shape(t), X)
        dx = np.einsum("knc,kdnc->ncd", _edge_shape_dt(t), X)
        r = x - p
        g = np.sum(r * dx, axis=2)
        h = np.sum(dx * dx, axis=2) + np.sum(r * ddx, axis=2)
        h = np.maximum(h, 0.5 * np.sum(dx * dx, axis=2))  # keep the step a descent step
        t = np.clip(t - g / h, 0.0, 1.0)
    x = np.einsum("knc,kdnc->ncd", _edge_shape(t), X)
    d = np.linalg.norm(x - p, axis=2)
    best = np.argmin(d, axis=1)
    rows = np.arange(len(pts))
    return edge[rows, best], t[rows, best], x[rows, best], d[rows, best]


_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 32


def _projection(mesh, name: str, facets, v0, v1, pts: np.ndarray):
    """:func:`_project_to_edges` of ``pts`` onto boundary ``name``, remembered for the
    last few (mesh, boundary, points): every load case and contact state of one mesh
    samples the same root points, and the projection costs more than the sampling."""
    key = (id(mesh), name, pts.shape, hashlib.blake2b(pts.tobytes(), digest_size=16).digest())
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is mesh:
        _CACHE.move_to_end(key)
        return hit[1]
    if isinstance(mesh, MeshTri2):
        mid = mesh.doflocs[:, mesh.dofs.facet_dofs[0, facets]]
    else:
        mid = 0.5 * (mesh.p[:, v0] + mesh.p[:, v1])
    nodes = np.stack([mesh.p[:, v0], mesh.p[:, v1], mid])  # (3, 2, nf)
    out = tuple(_readonly(a) for a in _project_to_edges(nodes, pts))
    try:
        ref = weakref.ref(mesh)
    except TypeError:  # a mesh type without weak references: not remembered
        return out
    _CACHE[key] = (ref, out)
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return out


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def sample_boundary(
    field: StressField, name: str, points_xy: np.ndarray, max_distance_mm: float | None = None
) -> BoundarySample:
    """Evaluate the smoothed stress on a named boundary near given points.

    Each point is projected onto the nearest (isoparametric, curved) boundary edge and
    the smoothed field is evaluated there exactly from the edge's nodal values.

    Parameters
    ----------
    field : StressField
        Result of :func:`pipeline.fe.stress.stresses`.
    name : str
        Boundary name in ``mesh.boundaries`` (e.g. "root_fillet").
    points_xy : ndarray, shape (n, 2)
        Query points on or near the boundary [mm].
    max_distance_mm : float, optional
        If given, raise ``ValueError`` when a point is farther than this from the boundary.

    Returns
    -------
    BoundarySample
        Projected points, distances and stresses.
    """
    basis = field.nodal_basis
    mesh = basis.mesh
    facets = np.asarray(mesh.boundaries[name])
    v0, v1 = mesh.facets[:, facets]
    pts = np.atleast_2d(np.asarray(points_xy, dtype=np.float64))
    local, t, xy, dist = _projection(mesh, name, facets, v0, v1, pts)
    if max_distance_mm is not None and np.any(dist > max_distance_mm):
        raise ValueError(
            f"{int(np.sum(dist > max_distance_mm))} points farther than {max_distance_mm} mm "
            f"from boundary {name!r} (max {dist.max():.3g} mm)"
        )

    f = facets[local]
    d0, d1 = basis.nodal_dofs[0, v0[local]], basis.nodal_dofs[0, v1[local]]
    if basis.facet_dofs.shape[0] > 0:  # P2: the edge's mid node carries a value
        dofs, weights = np.stack([d0, d1, basis.facet_dofs[0, f]]), _edge_shape(t)
    else:
        dofs, weights = np.stack([d0, d1]), np.stack([1.0 - t, t])

    def at(values: np.ndarray) -> np.ndarray:
        return np.sum(weights * values[dofs], axis=0)

    s = field.nodal
    return BoundarySample(xy, dist, f, Stress(at(s.sxx), at(s.syy), at(s.sxy), at(s.szz)))
