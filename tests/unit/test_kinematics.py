"""Engagement kinematics: placements, clearances, symmetry, load shares, outputs."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest
import shapely

from pipeline.errors import KinematicsError
from pipeline.fe.wave_generator import bore_displacement
from pipeline.geometry.ctc import build_ctc_rack
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.geometry.stooth import build_stooth_rack
from pipeline.kinematics import analyse_engagement, comparison_rows
from pipeline.kinematics.clearance import lateral_height, outline_halves
from pipeline.kinematics.evaluate import MeshPair, evaluate_teeth
from pipeline.kinematics.placement import RackKinematics, RingKinematics, rotation
from pipeline.kinematics.rack_teeth import rack_halves
from pipeline.kinematics.summary import intervals

M = 0.3
RACKS = {
    "ctc": lambda: build_ctc_rack(M),
    "involute": lambda: build_involute_rack(M),
    "s_tooth": lambda: build_stooth_rack(M),
}


@pytest.fixture(scope="module")
def ctc_case():
    """The seed paper's CTC case: m 0.3, Z 270/272, w0 = m, tolerance 5 um."""
    return analyse_engagement(build_ctc_rack(M), 270, 272, tolerance_mm=0.005, trajectory_samples=181)


def _pair(rack, zf=270, zc=272):
    fs, cs = generate_tooth(rack, zf), generate_tooth(rack, zc, internal=True)
    f, c = outline_halves(fs, cs, M / 200)
    return fs, cs, MeshPair(f, c, cs.pitch_radius_mm, np.array([0.0, fs.pitch_radius_mm]), 0.01)


@pytest.mark.parametrize("theta_deg", [0.0, 17.0, 123.4])
def test_no_deflection_and_equal_tooth_counts_give_zero_displacement(theta_deg):
    ring = RingKinematics(270, 270, 0.0, 39.8)
    pl = ring.place(*ring.ring_phi(np.radians(theta_deg)))
    np.testing.assert_array_equal(pl.w, 0.0)
    np.testing.assert_array_equal(pl.v, 0.0)
    np.testing.assert_array_equal(pl.psi, 0.0)
    assert np.abs(pl.t).max() < 1e-12  # round-off of r_m R(alpha) e_y - r_m R(alpha) e_y, mm
    np.testing.assert_allclose(pl.rho, 2 * np.pi * np.arange(270) / 270, atol=1e-15)  # no relative motion


def test_no_deflection_and_equal_tooth_counts_give_identical_flank_contact():
    # Z_c = Z_f and w0 = 0: every FS tooth sits in the space its own rack's complement
    # generated on the same pitch circle, so the flanks coincide whatever the WG angle.
    res = analyse_engagement(
        build_ctc_rack(M), 270, 270, w0_mm=0.0, wg_angles_deg=(0.0, 31.0), trajectory_samples=5
    )
    for st in res.teeth:
        assert np.abs(st.clearance).max() < 1e-6  # polyline sampling of the same curve, mm
        assert np.ptp(st.clearance) < 1e-6  # all teeth alike (same bound), mm
        tip0 = np.array([0.0, res.flexspline.tip_radius_mm])
        expected = np.einsum("nij,j->ni", rotation(st.placement.alpha), tip0)
        np.testing.assert_allclose(st.tip, expected, atol=1e-12)  # tips do not move, mm (round-off)


def test_tooth_motion_is_the_wave_generator_field_on_the_bore():
    # A tooth-axis point on the bore (z = -s/2) moves as the FE's prescribed bore field.
    s, w0, r_root = 0.81, M, 40.17
    r_m = r_root - s / 2
    ring = RingKinematics(270, 272, w0, r_m)
    theta = np.radians(23.0)
    pl = ring.place(*ring.ring_phi(theta))
    bore = np.array([0.0, r_m - s / 2])
    undeformed = np.einsum("nij,j->ni", rotation(pl.alpha), bore)
    moved = pl.apply(bore[None])[:, 0]
    # phi_major as a polar angle from +x; the CS frame's angles are ccw from +y.
    expected = bore_displacement(undeformed, r_m, s, w0, phi_major=theta + np.pi / 2)
    # Second order: the rigid rotation moves the point by z (cos chi - 1) <= s/2 chi^2 / 2
    # ~ 2.5e-5 mm radially, which the linear FE field leaves out.
    np.testing.assert_allclose(moved - undeformed, expected, atol=3e-5)


def test_teeth_pass_the_major_axis_centred_in_their_space():
    ring = RingKinematics(270, 272, M, 39.8)
    for k in (0, 5, 136):
        alpha, phi = ring.ring_phi(2 * np.pi * k / 272)
        assert abs(phi[k]) < 1e-12  # tooth k is on the major axis, rad
        assert abs(alpha[k] - 2 * np.pi * k / 272) < 1e-12  # ... centred in space k, rad


@pytest.mark.parametrize("family", ["ctc", "involute"])
def test_drive_and_coast_mirror_and_the_two_zones_agree(family):
    _, _, pair = _pair(RACKS[family]())
    ring = RingKinematics(270, 272, M, 39.8)
    st = evaluate_teeth(pair, ring.place(*ring.ring_phi(0.0)))
    c = st.clearance
    mirror = (-np.arange(270)) % 270
    # The WG shape is even in phi (w) / odd (v, psi) and the profiles are symmetric:
    # tooth k's drive flank sees what tooth -k's coast flank sees.  Only round-off
    # differs (the searches run on mirrored inputs), mm.
    np.testing.assert_allclose(c[:, 0], c[mirror, 1], atol=1e-9)
    # w, v, psi have period pi and Z_f, Z_c are even: the second zone repeats the first.
    np.testing.assert_allclose(c, np.roll(c, -135, axis=0), atol=1e-9)
    np.testing.assert_allclose(st.circumferential[:, 0], st.circumferential[mirror, 1], atol=1e-9)


def test_single_tooth_path_is_the_ring_at_one_wg_angle():
    _, _, pair = _pair(RACKS["s_tooth"]())
    ring = RingKinematics(270, 272, M, 39.8)
    ring_state = evaluate_teeth(pair, ring.place(*ring.ring_phi(np.radians(0.2))))
    phi = ring_state.placement.phi[:20]
    path = evaluate_teeth(pair, ring.place(*ring.single_tooth(phi)))
    # The state relative to the tooth's space depends on phi alone (module docstring).
    np.testing.assert_allclose(path.clearance, ring_state.clearance[:20], atol=1e-9)  # round-off, mm


def _cs_local_polygon(cs, teeth=3):
    """CS material near space 0 (CS frame), closed by a large arc."""
    pts, _ = cs.full_tooth()
    u, h = lateral_height(pts, True)
    p = 2 * np.pi / cs.z
    outline = np.vstack([np.column_stack([h * np.sin(u + (j + 0.5) * p), h * np.cos(u + (j + 0.5) * p)])
                         for j in range(-teeth, teeth)])  # fmt: skip
    a0, a1 = np.arctan2(*outline[0]), np.arctan2(*outline[-1])
    big = 1.05 * cs.root_radius * np.column_stack([np.sin([a1, a0]), np.cos([a1, a0])])
    return outline, shapely.Polygon(np.vstack([outline, big]))


@pytest.mark.parametrize("family", ["ctc", "involute", "s_tooth"])
def test_clearance_matches_a_shapely_brute_force(family):
    fs, cs, pair = _pair(RACKS[family]())
    ring = RingKinematics(270, 272, M, fs.root_radius - 0.405)
    phi = np.radians([-75.3, -61.0, -44.7, -20.3, -8.1, 3.3, 30.9, 52.2])
    pl = ring.place(*ring.single_tooth(phi))
    st = evaluate_teeth(pair, pl)
    outline, poly = _cs_local_polygon(cs)
    ring_line = shapely.LineString(outline)
    for i in range(len(phi)):
        for s, sign in ((0, 1.0), (1, -1.0)):
            pts = pl.select(i).apply(fs.points * np.array([sign, 1.0]))[0]
            inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
            if inside.any():  # interference: at least as deep as the deepest FS vertex
                depth = shapely.distance(shapely.points(pts[inside]), ring_line).max()
                # Ours also counts CS vertices inside the FS tooth (deeper at CS corners)
                # and queries every ~3 um of the FS outline: 0.5 um slack, mm.
                assert st.clearance[i, s] <= -depth + 5e-4
            else:
                ref = shapely.distance(shapely.LineString(pts), ring_line)
                # Query vertices ~3 um apart on a dense (1.5 um) target: L^2/(8 rho)
                # ~ 0.01 um on smooth runs, corners kept; measured <= 0.006 um, mm.
                assert st.clearance[i, s] == pytest.approx(ref, abs=2e-5)


def test_rack_teeth_coincide_at_the_locus_apex():
    rf, rc = rack_halves(build_stooth_rack(M, datum_pressure_angle_deg=0.0), M / 200)
    pair = MeshPair(rf, rc, 1.0, np.zeros(2), 0.01)
    st = evaluate_teeth(pair, RackKinematics(M, M).place(np.array([0.0])))
    # At the apex the FS rack tooth is the tool space: both flanks touch exactly, mm.
    np.testing.assert_allclose(st.clearance, 0.0, atol=1e-12)


def test_intervals_interpolate_the_crossings():
    x = np.linspace(0.0, 10.0, 11)
    y = np.abs(x - 5.0) - 2.0  # below 0 on (3, 7)
    assert intervals(x, y, 0.0) == [[3.0, 7.0]]
    assert intervals(x, y, -5.0) == []
    assert intervals(x, y, 10.0) == [[0.0, 10.0]]


def test_ctc_paper_case_teeth_in_engagement(ctc_case):
    s = ctc_case.summary()
    # Measured 162 of 270 (60 %) at 5 um: 100 of them interfere (tip-to-tip near
    # phi = +-60 deg), 62 engage cleanly (23 %); vendors quote ~30 % of Z_f.  A
    # regression value: +-4 teeth allows for the envelope sampling near the tolerance.
    assert s["teeth_engaged"] == pytest.approx(162, abs=4)
    assert s["teeth_engaged_clean"] == pytest.approx(62, abs=4)
    assert s["interference"]
    assert s["interference_depth_mm"] == pytest.approx(0.0298, abs=1e-3)  # mm; +-1 um: path sampling
    # The time average over the path and the ring count at one angle agree within the
    # tooth-passing fluctuation (a few teeth).
    assert abs(s["teeth_engaged_mean"] - s["teeth_engaged"]) < 6
    assert s["teeth_engaged_by_tolerance_um"]["5"] == s["teeth_engaged"]


def test_kinematic_shares_follow_the_clearance(ctc_case):
    load = ctc_case.kinematic_shares(torque_nm=20.0)
    assert load.share.sum() == pytest.approx(1.0, abs=1e-12)  # round-off
    assert load.torque_nmm.sum() == pytest.approx(2.0e4, rel=1e-12)  # N mm, round-off
    c = np.maximum(ctc_case.teeth[0].clearance[:, 0], 0.0)
    assert np.all(load.share[c >= ctc_case.tolerance_mm] == 0)
    loaded = load.share > 0
    assert np.all(load.contact_point_mm[loaded, 0] > 0)  # drive flank: right half of the tooth
    assert np.all(np.diff(load.share[loaded][np.argsort(c[loaded])]) <= 1e-15)  # closer = more
    coast = ctc_case.kinematic_shares(torque_nm=-20.0)
    assert coast.flank == "coast" and np.all(coast.contact_point_mm[coast.share > 0, 0] < 0)
    assert load.share_at(0.0) == pytest.approx(load.share[0], abs=0)
    with pytest.raises(KinematicsError, match="approach_mm"):
        ctc_case.kinematic_shares(approach_mm=0.0)


def test_engagement_rows_and_comparison(ctc_case):
    rows = ctc_case.engagement_rows()
    assert len(rows) == 270
    keys = {"clearance_drive_mm", "clearance_coast_mm", "contact_drive_x_mm", "fs_segment_coast"}
    assert keys <= set(rows[0])
    table = comparison_rows({"ctc_paper": ctc_case})
    assert table[0]["case"] == "ctc_paper"
    assert table[0]["teeth_engaged"] == ctc_case.summary()["teeth_engaged"]


@pytest.mark.slow
def test_outputs_are_written(ctc_case, tmp_path):
    from pipeline.kinematics import write_engagement_outputs

    files = write_engagement_outputs(ctc_case, tmp_path / "case")
    with open(files["engagement_csv"], newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 270
    for key in ("trajectory_png", "clearance_png", "backlash_png"):
        assert files[key].stat().st_size > 10_000


def test_kinematics_math_imports_neither_gmsh_nor_matplotlib():
    code = (
        "import sys, pipeline.kinematics, pipeline.kinematics.engagement; "
        "print('gmsh' in sys.modules, 'matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


@pytest.mark.parametrize("module", [0.3, 0.5])
def test_rack_halves_when_the_tip_line_passes_through_a_profile_point(module):
    """The S-tooth's addendum arc starts exactly on the FS tip line (y = h_a): the cut
    must not repeat that point (it made u non-increasing and crashed the m 0.5 case)."""
    rack = build_stooth_rack(module)
    ends = np.array([s.points[0, 1] for s in rack.segments])
    assert np.any(np.isclose(ends, rack.addendum, rtol=0, atol=1e-12))  # the situation tested
    fs, cs = rack_halves(rack, 0.01 * module)
    for half in (fs, cs):
        assert np.all(np.diff(half.lateral) > 0)
        assert np.all(np.hypot(*np.diff(half.points, axis=0).T) > 1e-9 * module)


@pytest.mark.parametrize("family", ["ctc", "involute", "s_tooth"])
@pytest.mark.parametrize("kappa", [0.6, 1.0, 1.4])
def test_least_only_path_gives_the_full_evaluations_least_clearance_and_its_sample(family, kappa):
    # The clash scan reads only each side's least clearance along the path; the pruned
    # search must return that value and its sample exactly (same arithmetic, so equal to
    # the bit), whether the pair interferes (rack-generated CS, kappa 1) or not.
    _, _, pair = _pair(RACKS[family]())
    ring = RingKinematics(270, 272, kappa * M, 39.8)
    pl = ring.place(*ring.single_tooth(np.linspace(-np.pi / 2, np.pi / 2, 181)))
    full = evaluate_teeth(pair, pl, circumferential=False)
    least = evaluate_teeth(pair, pl, least_only=True)
    np.testing.assert_array_equal(least.clearance.min(axis=0), full.clearance.min(axis=0))
    np.testing.assert_array_equal(np.argmin(least.clearance, axis=0), np.argmin(full.clearance, axis=0))
    assert np.all(least.clearance >= full.clearance)  # the other samples: upper bounds


def test_pruned_descent_equals_the_exhaustive_minimum():
    # Every query point evaluated (no Lipschitz or height pruning) against the pruned
    # coarse-to-fine search, on the ring at one WG angle: the per-row least distance is
    # the same number (pruning only skips points that cannot beat it).
    from pipeline.kinematics.clearance import signed_distance
    from pipeline.kinematics.evaluate import _arc, _descend

    _, _, pair = _pair(RACKS["ctc"]())
    ring = RingKinematics(270, 272, M, 39.8)
    pl = ring.place(*ring.ring_phi(0.1))
    fq = pair.fs_query.points
    q = pl.apply(fq)[::9]  # 30 teeth, drive half
    h = np.hypot(q[..., 0], q[..., 1])
    d, best, _, _ = _descend(pair.cs, q, _arc(fq), pair.cs.h_min - h)
    brute = signed_distance(pair.cs, q.reshape(-1, 2))[0].reshape(q.shape[:2])
    np.testing.assert_array_equal(d, brute.min(axis=1))
    np.testing.assert_array_equal(best, np.argmin(brute, axis=1))
