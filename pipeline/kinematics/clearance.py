"""Signed distances between a flexspline tooth and the circular spline (pure NumPy/SciPy).

Both gears are symmetric teeth repeated round a circle (or along a line, for the
rack approximation), so a point's distance to the whole circular spline (CS) equals
its distance to *one* half outline once the point is folded into the half tooth's
wedge: rotated by whole CS pitches and mirrored about the tooth axis.  For a point
in a chamber of a reflection group the nearest image of the fundamental curve lies in
the same chamber, so the fold is exact.  The same holds for the flexspline (FS) tooth
folded about its own axis (one tooth, so only the mirror is used).

Coordinates of a :class:`HalfOutline`: ``lateral`` u (polar angle from +y, clockwise
positive, rad, for a ring; x in mm for a rack) and ``height`` h (radius, or y, mm).
Every generated outline here is single valued in polar form (u increases along the
half outline), so "inside the material" is h > H(u) for the CS and h < H(u) for the
FS, with H the interpolated half outline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from pipeline.errors import GeometryError
from pipeline.geometry.outline import ToothOutline


@dataclass(frozen=True)
class HalfOutline:
    """Right half of a symmetric tooth, densified, with what folding needs.

    Attributes
    ----------
    points : ndarray, shape (n, 2), mm
        Tooth frame (axis +y), tip first, at most ``max_step`` apart.
    names : ndarray, shape (n,), object
        Segment name of each point (segment i runs from point i to i + 1).
    lateral, height : ndarray, shape (n,)
        u (rad for a ring, mm for a rack) and h (mm) of each point; u increases.
    ring : bool
        Polar (gear) geometry; False for a rack (straight pitch line).
    period : float or None
        Tooth pitch in u (2 pi / Z rad, or pi m mm); None for a single tooth.
    domain : float
        Half width of the tooth's own wedge in u (pi / Z, or pi m / 2).
    above : bool
        Material on the large-h side (internal gear / CS); False for the FS.
    flank : slice
        Points from the tip corner to the start of the root (for h -> u lookups).
    """

    points: np.ndarray
    names: np.ndarray
    lateral: np.ndarray
    height: np.ndarray
    ring: bool
    period: float | None
    domain: float
    above: bool
    flank: slice
    tree: cKDTree

    @property
    def h_min(self) -> float:
        """Smallest height of the outline, mm."""
        return float(self.height.min())

    @property
    def h_max(self) -> float:
        """Largest height of the outline, mm."""
        return float(self.height.max())


def lateral_height(xy: np.ndarray, ring: bool) -> tuple[np.ndarray, np.ndarray]:
    """(u, h) of Cartesian points (..., 2): polar angle cw from +y and radius, or (x, y)."""
    if ring:
        return np.arctan2(xy[..., 0], xy[..., 1]), np.hypot(xy[..., 0], xy[..., 1])
    return xy[..., 0], xy[..., 1]


def from_lateral_height(u: np.ndarray, h: np.ndarray, ring: bool) -> np.ndarray:
    """Inverse of :func:`lateral_height`, shape (..., 2)."""
    if ring:
        return np.stack([h * np.sin(u), h * np.cos(u)], axis=-1)
    return np.stack([u, h], axis=-1)


def densify(points: np.ndarray, names: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Insert points on the polyline so that neighbours are at most ``max_step`` apart."""
    seg = np.diff(points, axis=0)
    k = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / max_step).astype(int))
    t = np.concatenate([np.arange(ki) / ki for ki in k])
    i = np.repeat(np.arange(len(seg)), k)
    pts = np.vstack([points[i] + t[:, None] * seg[i], points[-1:]])
    return pts, np.concatenate([names[i], names[-1:]])


def decimate(points: np.ndarray, names: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Subset of the vertices about ``step`` apart along the polyline.

    Keeps both ends and both vertices of every change of segment name (corners), so
    only smooth runs are thinned.
    """
    arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(points, axis=0).T))]
    keep = np.zeros(len(points), bool)
    keep[[0, -1]] = True
    change = np.nonzero(names[1:] != names[:-1])[0]
    keep[change] = keep[change + 1] = True
    bucket = np.floor(arc / step).astype(int)
    keep[np.r_[True, bucket[1:] != bucket[:-1]]] = True
    return points[keep], names[keep]


def _flank_slice(names: np.ndarray) -> slice:
    tips = np.nonzero(names == "tip")[0]
    roots = np.nonzero(names == "root")[0]
    start = int(tips.max()) if len(tips) else 0
    stop = int(roots.min()) + 1 if len(roots) else len(names)
    return slice(start, stop)


def make_half_outline(
    points: np.ndarray,
    names: np.ndarray,
    *,
    ring: bool,
    period: float | None,
    domain: float,
    above: bool,
    max_step: float,
) -> HalfOutline:
    """Build a :class:`HalfOutline` from a half outline (tooth frame, tip first)."""
    pts, nm = densify(np.asarray(points, float), np.asarray(names, dtype=object), max_step)
    u, h = lateral_height(pts, ring)
    if np.any(np.diff(u) <= 0):
        raise GeometryError("half outline is not single valued in u (polar angle or x must increase)")
    for a in (pts, u, h):
        a.setflags(write=False)
    # Unbalanced, non-compact: built faster and queried no slower here; same neighbours.
    tree = cKDTree(pts, balanced_tree=False, compact_nodes=False)
    return HalfOutline(pts, nm, u, h, ring, period, domain, above, _flank_slice(nm), tree)


def outline_halves(fs: ToothOutline, cs: ToothOutline, max_step: float) -> tuple[HalfOutline, HalfOutline]:
    """Half outlines of a generated FS tooth and CS tooth (ring geometry)."""
    f = make_half_outline(
        fs.points, fs.names, ring=True, period=None, domain=np.pi / fs.z, above=False, max_step=max_step
    )
    c = make_half_outline(
        cs.points,
        cs.names,
        ring=True,
        period=2 * np.pi / cs.z,
        domain=np.pi / cs.z,
        above=True,
        max_step=max_step,
    )
    return f, c


def query_half(half: HalfOutline, step: float) -> HalfOutline:
    """A thinned copy of ``half`` (vertices about ``step`` apart) to use as query points.

    The distance *to* an outline needs its dense segments; the points measured *from*
    it do not: between two query vertices L apart on a smooth run the least distance
    is missed by about L^2 / (8 rho) (rho the relative radius of curvature, 0.01 um
    for L = 3 um, rho = 0.1 mm), and corners are kept as vertices.
    """
    pts, nm = decimate(half.points, half.names, step)
    return make_half_outline(
        pts, nm, ring=half.ring, period=half.period, domain=half.domain, above=half.above, max_step=np.inf
    )


def fold(half: HalfOutline, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fold points into the half outline's wedge.

    For a periodic outline the tooth axes sit at u = P/2 + j P (tooth spaces at
    u = j P); a single tooth has its axis at u = 0.  Returns the folded points
    (..., 2), the side (+1 where the unfolded u lies clockwise of the nearest tooth
    axis, -1 otherwise) and the signed offset from that axis (u units).
    """
    u, h = lateral_height(xy, half.ring)
    if half.period is not None:
        p = half.period
        d = u - p / 2
        d = d - p * np.round(d / p)
    else:
        d = u
    side = np.where(d >= 0, 1, -1)
    return from_lateral_height(np.abs(d), h, half.ring), side, d


def signed_distance(
    half: HalfOutline, xy: np.ndarray, k: int = 2
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance of points from the outline (negative inside the material).

    Parameters
    ----------
    half : HalfOutline
    xy : ndarray, shape (m, 2), mm
        Points in the frame the outline's teeth are laid out in.
    k : int
        Nearest vertices whose adjacent segments are tried (exact once the outline is
        dense compared with the distance to it; see :func:`densify`).

    Returns
    -------
    dist : ndarray, shape (m,), mm
    segment : ndarray, shape (m,), int
        Index of the nearest outline segment (its name is ``half.names[segment]``).
    foot : ndarray, shape (m, 2), mm
        Nearest outline point, in the folded frame (the half outline's own frame).
    """
    q, _, _ = fold(half, xy)
    _, idx = half.tree.query(q, k=k)
    idx = np.atleast_2d(idx.T).T if k > 1 else idx[:, None]
    n = len(half.points)
    cand = np.concatenate([np.clip(idx - 1, 0, n - 2), np.clip(idx, 0, n - 2)], axis=1)
    ax, ay = half.points[cand, 0], half.points[cand, 1]
    bx, by = half.points[cand + 1, 0] - ax, half.points[cand + 1, 1] - ay
    px, py = q[:, :1] - ax, q[:, 1:] - ay
    t = np.clip((px * bx + py * by) / np.maximum(bx * bx + by * by, 1e-300), 0.0, 1.0)
    ex, ey = px - t * bx, py - t * by
    d2 = ex * ex + ey * ey
    best = np.argmin(d2, axis=1)
    rows = np.arange(len(q))
    dist = np.sqrt(d2[rows, best])
    foot = np.column_stack(
        [ax[rows, best] + t[rows, best] * bx[rows, best], ay[rows, best] + t[rows, best] * by[rows, best]]
    )
    uq, hq = lateral_height(q, half.ring)
    H = np.interp(uq, half.lateral, half.height)
    inside = hq > H if half.above else hq < H
    if half.period is None:
        inside &= uq <= half.domain
    return np.where(inside, -dist, dist), cand[rows, best], foot


def flank_lateral(half_points_u: np.ndarray, half_points_h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(h, u) samples of a flank polyline, h strictly increasing, for ``np.interp``.

    Non-monotone steps (round-off, a tilted tip arc) are dropped, keeping the first
    point of each rise.
    """
    order = np.argsort(half_points_h, kind="stable")
    h, u = half_points_h[order], half_points_u[order]
    keep = np.concatenate(([True], np.diff(h) > 0))  # np.r_ cost 3x this whole function
    return h[keep], u[keep]


def unroll(points: np.ndarray, pitch_radius_mm: float, model: str = "ring") -> np.ndarray:
    """Points (n, 2) as (arc on the CS pitch circle cw, height over it), mm.

    Ring points are taken relative to space 0 (lateral u, radius r):
    (R_c u, r - R_c) with R_c = ``pitch_radius_mm``, the circular spline's pitch radius;
    rack points are already (x, y) on the CS pitch line.
    """
    if model == "rack":
        return np.asarray(points, float)
    u, h = lateral_height(np.asarray(points, float), True)
    return np.column_stack([pitch_radius_mm * u, h - pitch_radius_mm])
