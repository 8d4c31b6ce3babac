"""The rigid circular spline's contact surface: smoothed outline and continuous normals.

The generated circular spline is the boundary of a union of sampled flexspline poses, a
scalloped polyline (slope jumps of a few degrees every few microns).  A node pressed on
a scallop cusp had a normal that jumped with the side it was projected on, and the
pairing alternated between the two (a 2-cycle at twice the rated torque).
"""

import numpy as np

from pipeline.contact.master import project, rigid_polyline, smooth_outline


def _scalloped_arc(radius=1.0, span=0.5, n_scallops=120, depth=5e-5, pts_per=9):
    """An arc of ``radius`` made of ``n_scallops`` circular scallops of ``depth`` that
    bulge outwards (cusps on the arc, slope jump 8 depth / chord at each)."""
    edges = np.linspace(0.0, span, n_scallops + 1)
    out = []
    for a0, a1 in zip(edges[:-1], edges[1:], strict=True):
        a = np.linspace(a0, a1, pts_per)[:-1]
        bump = 4 * depth * (a - a0) * (a1 - a) / (a1 - a0) ** 2  # parabola, 0 at the cusps
        out.append(np.column_stack([(radius + bump) * np.cos(a), (radius + bump) * np.sin(a)]))
    out.append([[radius * np.cos(span), radius * np.sin(span)]])
    return np.vstack(out)


def test_scallops_are_smoothed_within_their_depth():
    depth = 5e-5
    P = _scalloped_arc(depth=depth)
    # raw outline: the slope jumps at the cusps are about 8 depth / chord = 0.1 rad
    d = np.diff(P, axis=0)
    raw_turn = np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0])))))
    assert raw_turn.max() > 3.0
    R, dev = smooth_outline(P, sigma_mm=depth / 2, step_mm=2e-3, corner_deg=10.0, max_turn_deg=0.25)
    r = np.hypot(*R.T)
    # the smooth curve runs between the cusps (r = 1) and the scallop crests (1 + depth):
    # within the depth of the true arc, and the deviation from the input is at most it
    assert np.all(r > 1.0 - 0.2 * depth) and np.all(r < 1.0 + 1.2 * depth)
    assert dev <= 1.2 * depth
    # ends kept exactly (they join the neighbouring pieces and the mirror)
    assert np.allclose(R[[0, -1]], P[[0, -1]], atol=1e-12)
    dr = np.diff(R, axis=0)
    turn = np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(dr[:, 1], dr[:, 0])))))
    # 0.25 deg per vertex as asked (+ 0.05: the pick is on a grid of 8 points per input point)
    assert turn.max() < 0.3
    # segments at most the step (+ 1/16: the picks lie on a grid of step / 32)
    assert np.linalg.norm(dr, axis=1).max() <= 2e-3 * (1 + 1 / 16)


def test_a_genuine_corner_is_kept_sharp():
    # two straight legs meeting at 40 deg, each with scallop noise of 1e-5
    t = np.linspace(0.0, 1.0, 400)
    leg1 = np.column_stack([t - 1.0, np.zeros_like(t)])
    ang = np.radians(40.0)
    leg2 = np.column_stack([t * np.cos(ang), t * np.sin(ang)])[1:]
    P = np.vstack([leg1, leg2])
    P[1:-1, 1] += 1e-5 * np.sin(np.arange(1, len(P) - 1) * 2.1)
    R, dev = smooth_outline(P, sigma_mm=1e-5, step_mm=0.01, corner_deg=6.0)
    # the corner point (0, 0) stays a vertex of the result (within the noise)
    assert np.min(np.linalg.norm(R, axis=1)) < 2e-5
    i = int(np.argmin(np.linalg.norm(R, axis=1)))
    a = R[i] - R[i - 1]
    b = R[i + 1] - R[i]
    turn = np.degrees(np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b))
    assert abs(turn - 40.0) < 1.0  # the whole corner at one vertex, not rounded away
    assert dev < 5e-5


def test_vertex_normals_make_the_contact_normal_continuous():
    # a coarse regular 12-gon: face normals jump by 30 deg at every vertex
    th = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    poly = np.column_stack([np.cos(th), np.sin(th)])
    eps = 1e-9
    v = poly[3] * 1.01  # a point just outside vertex 3
    side = np.array([-poly[3][1], poly[3][0]])
    pts = np.array([v - 1e-6 * side, v + 1e-6 * side])
    for smooth, expect_jump in ((False, True), (True, False)):
        ms = rigid_polyline(poly, "outside", smooth_normals=smooth)
        pr = project(ms, pts)
        jump = np.degrees(np.arccos(np.clip(pr.normal[0] @ pr.normal[1], -1, 1)))
        if expect_jump:
            assert jump > 29.0
        else:
            assert jump < 1e-3
            # at the vertex the normal is the mean of the faces': radial here
            assert np.allclose(pr.normal[0], poly[3], atol=1e-5)
    # mid-face the interpolated normal is the face's own (symmetric end normals)
    ms = rigid_polyline(poly, "outside", smooth_normals=True)
    mid = 0.5 * (poly[0] + poly[1]) * 1.001
    pr = project(ms, mid[None])
    face = ms.normal[pr.segment[0]]
    assert np.allclose(pr.normal[0], face, atol=eps)
