"""Clearances of a batch of placed flexspline teeth against the circular spline.

For every tooth and each side (drive = the ToothOutline's right half, x > 0 in the
tooth frame, the FE's ``flank_drive``; coast = its mirror) this finds

- the signed normal clearance: the least distance between that half of the placed
  FS outline and the CS outline, negative when the FS outline enters the CS material
  (then minus the penetration depth of the deepest point), with the FS and CS points
  where it occurs;
- the circumferential clearance: the rigid rotation of the tooth about the CS centre
  (a translation along the pitch line for racks) that closes that side, as an arc on
  the CS pitch circle; infinite where the tooth does not reach the CS teeth.

Method: the FS points are folded onto one CS half outline (:mod:`.clearance`).  A
coarse subset gives an upper bound U per tooth side; since every CS point lies at a
height >= h_min (the CS tip circle), only FS points higher than h_min - U can do
better, and only those are evaluated in full.  Near teeth (clearance below
``refine_mm``) are also checked the other way round, CS vertices against the FS tooth,
which makes sharp CS corners exact.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from pipeline.kinematics.clearance import (
    HalfOutline,
    flank_lateral,
    fold,
    from_lateral_height,
    lateral_height,
    query_half,
    signed_distance,
)
from pipeline.kinematics.placement import Placement, rotation, wrap

SIDES = ("drive", "coast")


@dataclass(frozen=True)
class MeshPair:
    """FS and CS half outlines with the constants the evaluation needs.

    Attributes
    ----------
    fs, cs : HalfOutline
    arc_radius : float, mm
        Converts lateral differences to arc length: the CS pitch radius for a ring,
        1 for a rack (lateral already in mm).
    pitch_point : ndarray, shape (2,), mm
        FS tooth-frame point on the tooth axis on the FS pitch circle (line).
    refine_mm : float
        Tooth sides closer than this get the reverse (CS vertex) check.
    """

    fs: HalfOutline
    cs: HalfOutline
    arc_radius: float
    pitch_point: np.ndarray
    refine_mm: float = 0.05
    query_step_mm: float = 0.003

    @cached_property
    def fs_query(self) -> HalfOutline:
        """The FS half outline thinned for use as query points."""
        return query_half(self.fs, self.query_step_mm)

    @cached_property
    def cs_query(self) -> HalfOutline:
        """The CS half outline thinned for use as query points."""
        return query_half(self.cs, self.query_step_mm)

    @cached_property
    def cs_window(self) -> tuple[np.ndarray, np.ndarray]:
        """CS query outline of the two teeth beside space 0 (space frame), with names."""
        c = self.cs_query
        full_u = np.concatenate([-c.lateral[::-1], c.lateral[1:]])
        full_h = np.concatenate([c.height[::-1], c.height[1:]])
        names = np.concatenate([c.names[::-1], c.names[1:]])
        p = c.period
        u = np.concatenate([full_u - p / 2, full_u + p / 2])
        h = np.concatenate([full_h, full_h])
        return from_lateral_height(u, h, c.ring), np.concatenate([names, names])


@dataclass(frozen=True)
class ToothStates:
    """Engagement state of a batch of n placed teeth; side axis = (drive, coast).

    Attributes
    ----------
    placement : Placement
    clearance : ndarray, shape (n, 2), mm
        Signed normal clearance (negative = interference depth).
    circumferential : ndarray, shape (n, 2), mm
        Circumferential clearance on the CS pitch circle (inf: no overlap in height).
    fs_point, cs_point : ndarray, shape (n, 2, 2), mm
        Closest (or deepest) FS point and its nearest CS point, CS frame.
    fs_local : ndarray, shape (n, 2, 2), mm
        That FS point in the undeformed tooth frame (x > 0 drive, x < 0 coast).
    fs_segment, cs_segment : ndarray, shape (n, 2), object
        Segment names at those points.
    tip, pitch : ndarray, shape (n, 2), mm
        Tip centre and pitch point of each tooth, CS frame.
    space : ndarray, shape (n,), int
        Index of the CS tooth space the tooth is in (lateral j P).
    """

    placement: Placement
    clearance: np.ndarray
    circumferential: np.ndarray
    fs_point: np.ndarray
    cs_point: np.ndarray
    fs_local: np.ndarray
    fs_segment: np.ndarray
    cs_segment: np.ndarray
    tip: np.ndarray
    pitch: np.ndarray
    space: np.ndarray


def _to_space(pair: MeshPair, pts: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Move space-0 frame points (n, m, 2) into space j (n,), row by row: (n, m, 2)."""
    p = pair.cs.period
    if pair.cs.ring:
        c, s = np.cos(-j * p)[:, None], np.sin(-j * p)[:, None]
        x, y = pts[..., 0], pts[..., 1]
        return np.stack([c * x - s * y, s * x + c * y], axis=-1)
    return pts + np.stack([j * p, np.zeros_like(j, dtype=float)], -1)[:, None, :]


def _descend(
    target: HalfOutline,
    query: np.ndarray,
    arc: np.ndarray,
    bound: np.ndarray,
    valid: np.ndarray | None = None,
    *,
    cap: np.ndarray | None = None,
    group: np.ndarray | None = None,
    floor: float = -np.inf,
) -> tuple[np.ndarray, ...]:
    """Least signed distance per row of ``query`` (R, k, 2) from ``target``.

    Coarse to fine along each row's polyline: the signed distance is 1-Lipschitz,
    so a point at arc length |s - s_i| from a visited point i is no closer than
    lo_i - |s - s_i| (lo = its distance, or the bound that skipped it), and no closer
    than ``bound`` (R, k) (a height bound); points that cannot beat the best value so
    far are skipped.  Each row starts from its point of least ``bound`` (an upper bound
    that lets the first pass skip on ``bound`` alone).  ``valid`` (R, k) excludes points.

    ``cap`` (R,): values the caller already holds per row (a point matters only below
    it; a row with nothing below it returns inf).  ``group`` (R,) int: only each group's
    least value is wanted, so a point is also skipped when it cannot beat
    max(least value of its group so far, ``floor``); a row whose result is then not its
    own least distance gets a value at least that (an upper bound, or inf), and whether
    its least distance is below ``floor`` still follows from the result exactly.

    Returns per row the distance (inf if no valid point), the query point index, the
    target segment and foot.
    """
    r, k, _ = query.shape
    arc = np.broadcast_to(arc, (r, k))
    d_all = np.full((r, k), np.inf)
    lo = np.full((r, k), -np.inf)
    seg_all = np.zeros((r, k), int)
    foot_all = np.zeros((r, k, 2))
    ok = np.ones((r, k), bool) if valid is None else valid
    held = np.full(r, np.inf) if cap is None else np.asarray(cap, float)
    if group is not None:
        group = np.asarray(group)
        n_group = int(group.max()) + 1 if len(group) else 0

    def evaluate(rr: np.ndarray, cc: np.ndarray) -> None:
        if len(rr):
            d, seg, foot = signed_distance(target, query[rr, cc])
            d_all[rr, cc], lo[rr, cc], seg_all[rr, cc], foot_all[rr, cc] = d, d, seg, foot

    def threshold() -> np.ndarray:
        best = np.minimum(d_all.min(-1), held)
        if group is None:
            return best
        least = np.full(n_group, np.inf)
        np.minimum.at(least, group, best)
        # Until a row has a value below ``floor``, whether it has one is still open.
        return np.minimum(best, np.where(best < floor, least[group], np.maximum(least[group], floor)))

    seed = np.argmin(np.where(ok, bound, np.inf), axis=-1)
    rows = np.arange(r)
    first = ok[rows, seed] & (bound[rows, seed] < held)
    evaluate(rows[first], seed[first])
    done = np.zeros(k, bool)
    for stride in (24, 6, 1):
        new = np.zeros(k, bool)
        new[::stride] = True
        new[-1] = True
        new &= ~done
        cols = np.nonzero(new)[0]
        lb = bound[:, cols]
        if done.any():
            ev = np.nonzero(done)[0]
            pos = np.searchsorted(ev, cols)
            left, right = ev[np.clip(pos - 1, 0, len(ev) - 1)], ev[np.clip(pos, 0, len(ev) - 1)]
            s = arc[:, cols]
            lb = np.maximum(lb, lo[:, left] - np.abs(s - arc[:, left]))
            lb = np.maximum(lb, lo[:, right] - np.abs(arc[:, right] - s))
        go = ok[:, cols] & (lb < threshold()[:, None]) & ~np.isfinite(d_all[:, cols])
        lo[:, cols] = np.where(np.isfinite(d_all[:, cols]), d_all[:, cols], np.where(go, -np.inf, lb))
        rr, cc = np.nonzero(go)
        evaluate(rr, cols[cc])
        done |= new
    best = np.argmin(d_all, axis=-1)
    return d_all[rows, best], best, seg_all[rows, best], foot_all[rows, best]


def _arc(points: np.ndarray) -> np.ndarray:
    return np.r_[0.0, np.cumsum(np.hypot(*np.diff(points, axis=0).T))]


def _unfold_near(cs: HalfOutline, folded: np.ndarray, near: np.ndarray) -> np.ndarray:
    """CS-frame positions of folded CS points (n, 2), in the wedge next to ``near`` (n, 2)."""
    _, _, off = fold(cs, near)
    u_f, h_f = lateral_height(folded, cs.ring)
    u_p, _ = lateral_height(near, cs.ring)
    return from_lateral_height(u_p - off + np.where(off >= 0, 1.0, -1.0) * u_f, h_f, cs.ring)


def _relative(cs: HalfOutline, u: np.ndarray, space: np.ndarray) -> np.ndarray:
    """Lateral offset from the centre of tooth space ``space`` (wrapped for a ring)."""
    d = u - space * cs.period
    return wrap(d) if cs.ring else d


def _circumferential(pair: MeshPair, placed: np.ndarray, space: np.ndarray) -> np.ndarray:
    """Stage 4: rotation (arc on the CS pitch circle) that closes each side."""
    fs, cs = pair.fs_query, pair.cs
    half_p = cs.period / 2
    cs_h, cs_u = flank_lateral(cs.lateral[cs.flank], cs.height[cs.flank])
    u, h = lateral_height(placed[:, :, fs.flank], cs.ring)
    u = _relative(cs, u, space[:, None, None])
    sgn = np.array([1.0, -1.0])[None, :, None]
    ok = (h >= cs_h[0]) & (h <= cs_h[-1])
    gap = half_p - np.interp(h, cs_h, cs_u) - sgn * u
    out = np.where(ok, gap, np.inf).min(-1)
    for i in np.nonzero(h.max(axis=(1, 2)) > cs_h[0])[0]:
        for s in (0, 1):
            fh, fu = flank_lateral(u[i, s], h[i, s])
            sel = (cs_h >= fh[0]) & (cs_h <= fh[-1])
            if sel.any():
                g = half_p - cs_u[sel] - sgn[0, s, 0] * np.interp(cs_h[sel], fh, fu)
                out[i, s] = min(out[i, s], g.min())
    return out * pair.arc_radius


def evaluate_teeth(
    pair: MeshPair, pl: Placement, *, circumferential: bool = True, least_only: bool = False
) -> ToothStates:
    """Clearances of every tooth of placement ``pl`` (see module docstring).

    ``circumferential=False`` skips stage 4 (its column is NaN): for callers that read only
    the normal clearance, which does not depend on it.  ``least_only=True`` (implies
    ``circumferential=False``): only each side's least clearance over the batch is wanted;
    it and its tooth are exact (as without the flag), every other tooth's clearance is at
    least that value but may be larger than its own (an upper bound; its points and
    segments then belong to that bound).
    """
    if least_only:
        circumferential = False
    fs, cs, fq = pair.fs, pair.cs, pair.fs_query
    sides = np.stack([fq.points, fq.points * np.array([-1.0, 1.0])])  # (2, k, 2)
    n, k = len(pl.phi), len(fq.points)
    placed = pl.apply(sides.reshape(-1, 2)).reshape(n, 2, k, 2)
    h = np.hypot(placed[..., 0], placed[..., 1]) if cs.ring else placed[..., 1]
    side_of_row = np.tile([0, 1], n) if least_only else None
    d, best, cseg, foot = _descend(
        cs,
        placed.reshape(2 * n, k, 2),
        _arc(fq.points),
        (cs.h_min - h).reshape(2 * n, k),
        group=side_of_row,
        floor=pair.refine_mm,  # which teeth get the reverse check below stays exact
    )
    clear, best, cs_seg = d.reshape(n, 2), best.reshape(n, 2), cseg.reshape(n, 2)
    ii, ss = np.indices((n, 2))
    fs_pt = placed[ii, ss, best]
    cs_pt = _unfold_near(cs, foot, fs_pt.reshape(-1, 2)).reshape(n, 2, 2)
    fs_local = sides[ss, best]
    fs_seg = best.copy()
    tip = pl.apply(fq.points[:1])[:, 0]
    u_tip, _ = lateral_height(tip, fs.ring)
    space = np.round(u_tip / cs.period).astype(int)
    rows = np.nonzero(clear.min(axis=1) < pair.refine_mm)[0]
    if len(rows):
        win, win_names = pair.cs_window
        # Only the window points within the tooth's own wedge (lateral is monotone).
        win_u, _ = lateral_height(win, cs.ring)
        rel = _relative(cs, lateral_height(tip[rows], cs.ring)[0], space[rows])
        i0 = np.searchsorted(win_u, rel - 1.05 * fs.domain)
        width = int((np.searchsorted(win_u, rel + 1.05 * fs.domain) - i0).max())
        take = np.clip(i0[:, None] + np.arange(width)[None], 0, len(win) - 1)
        glob = _to_space(pair, win[take], space[rows])
        sub = pl.select(rows)
        local = sub.invert(glob)
        u, h_loc = lateral_height(local, fs.ring)
        arc = _arc(win)[take]
        for s in (0, 1):
            valid = (u >= 0 if s == 0 else u < 0) & (np.abs(u) <= fs.domain)
            held = clear[rows, s]  # a reverse value counts only below the forward one
            if least_only:
                held = np.minimum(held, clear[:, s].min())
            one = np.zeros(len(rows), int) if least_only else None  # one group: the least value
            d, j, fseg, foot = _descend(fs, local, arc, h_loc - fs.h_max, valid, cap=held, group=one)
            better = d < clear[rows, s]
            t = rows[better]
            clear[t, s] = d[better]
            f_loc = foot[better] * np.array([1.0 if s == 0 else -1.0, 1.0])
            fs_local[t, s] = f_loc
            fs_pt[t, s] = np.einsum("nij,nj->ni", rotation(pl.rho[t]), f_loc) + pl.t[t]
            cs_pt[t, s] = glob[np.nonzero(better)[0], j[better]]
            j = take[np.arange(len(rows)), j]
            fs_seg[t, s] = -1 - fseg[better]  # dense FS segment index, resolved below
            cs_seg[t, s] = -1 - j[better]  # window index, resolved below
    cs_names = np.where(cs_seg >= 0, cs.names[np.maximum(cs_seg, 0)], None)
    if len(rows):
        cs_names = np.where(cs_seg < 0, win_names[np.maximum(-1 - cs_seg, 0)], cs_names)
    pitch = pl.apply(pair.pitch_point[None])[:, 0]
    circ = _circumferential(pair, placed, space) if circumferential else np.full((n, 2), np.nan)
    fs_names = np.where(fs_seg >= 0, fq.names[np.maximum(fs_seg, 0)], fs.names[np.maximum(-1 - fs_seg, 0)])
    return ToothStates(pl, clear, circ, fs_pt, cs_pt, fs_local, fs_names, cs_names, tip, pitch, space)


def merge_states(a: ToothStates, b: ToothStates, order: np.ndarray) -> ToothStates:
    """States of a and b stacked, then taken in ``order`` (indices into the stack)."""
    pl_a, pl_b = a.placement, b.placement
    pl = Placement(
        *(np.concatenate([getattr(pl_a, f.name), getattr(pl_b, f.name)])[order] for f in fields(pl_a))
    )
    rest = (np.concatenate([getattr(a, f.name), getattr(b, f.name)])[order] for f in fields(a)[1:])
    return ToothStates(pl, *rest)
