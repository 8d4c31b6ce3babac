"""Whole-ring contact on a clash-free pair: the no-load state touches nothing.

The Z 40 test ring (m 1, rim 5) against the CS conjugate to its tooth with 10 um of
backlash (the pair of :mod:`pipeline.verification.calculix_contact`) on a coarse mesh
(about 7 s CPU per bore model).  With the bore prescribed, the no-load ring is held by
nothing but the bore and turns freely: its output rotation is defined as 0 (before,
the singular torque row made the solver fail with "contact pairing not converged").
"""

import numpy as np
import pytest

from pipeline.config_contact import ContactConfig
from pipeline.contact.ring import solve_ring_contact
from pipeline.verification import calculix_contact as cc

T_NM = 20.0


@pytest.fixture(scope="module")
def pair_and_mesh():
    fs, cs = cc._teeth("conjugate")
    fe_cfg = cc._fe_cfg(boundary_coef=0.5, fillet_factor=1.0)
    geom, _, sk = cc._ring(fs, fe_cfg)
    return fs, cs, fe_cfg, (geom, sk)


def _solve(pair_and_mesh, bore):
    fs, cs, fe_cfg, mesh = pair_and_mesh
    cfg = ContactConfig(enabled=True, bore=bore, roi_teeth=1, coarse_factor=1.0, torques_nm=(0.0, T_NM))
    return solve_ring_contact(fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cfg, mesh=mesh)


def test_prescribed_bore_no_load_is_defined_and_loaded_state_balances(pair_and_mesh):
    r = _solve(pair_and_mesh, "prescribed")
    s0, s1 = r.steps
    # no load: no tooth touches (the pair is clash-free) and the free turn is fixed at 0
    assert s0.torque_nm == 0.0
    assert s0.rotation_rad == 0.0
    assert np.all(s0.tooth_force_n == 0.0)
    # under load: some teeth carry it and the tooth moments give back the torque (the
    # bore reactions are the output; 1e-6: the solver's exact multipliers, round-off only)
    assert np.count_nonzero(s1.tooth_force_n) >= 2
    assert s1.rotation_rad > 0.0  # drive: clockwise positive
    assert abs(s1.moments["output_nm"] + T_NM) < 1e-6 * T_NM
    assert abs(s1.moments["teeth_nm"] - T_NM) < 1e-6 * T_NM
    # the lightest loaded tooth's gap closed by the turn: rotation x pitch radius is at
    # least the 5 um half backlash (the flanks are 5 um apart along the whole path)
    assert s1.rotation_rad * cc.Z * cc.MODULE_MM / 2 > 0.5 * cc.CS_BACKLASH_MM


def test_radial_bore_no_load_on_the_clash_free_pair(pair_and_mesh):
    # the radial bore's cup springs hold the rotation (the torque row is regular), so it
    # needs no special case: at no load the springs settle where their moment vanishes
    # (the ring's own tangential bore motion differs from the ideal wave's: about
    # 0.9 mrad here) and no tooth carries load (1e-6 N: round-off of a ~500 N scale)
    r = _solve(pair_and_mesh, "radial")
    s0, s1 = r.steps
    assert np.isfinite(s0.rotation_rad)
    assert abs(s0.moments["output_nm"]) < 1e-9 * T_NM
    assert s0.tooth_force_n.max() < 1e-6
    assert np.count_nonzero(s1.tooth_force_n > 1.0) >= 2
    assert abs(s1.moments["output_nm"] + T_NM) < 1e-6 * T_NM
    assert abs(s1.moments["teeth_nm"] - T_NM) < 1e-6 * T_NM


def test_first_contact_from_no_contact_on_a_finer_fillet_mesh():
    # fillet_factor 0.5: starting the 20 N m step from no contact, the bordered active
    # set used to take the singular free turn (S ~ 0) as its first guess and cycle
    # ("active set cycles after 6 iterations"); it now starts from the first row the
    # turn closes and converges, with the torque carried by the teeth (round-off only)
    fs, cs = cc._teeth("conjugate")
    fe_cfg = cc._fe_cfg(boundary_coef=0.5, fillet_factor=0.5)
    geom, _, sk = cc._ring(fs, fe_cfg)
    r = _solve((fs, cs, fe_cfg, (geom, sk)), "prescribed")
    s0, s1 = r.steps
    assert np.all(s0.tooth_force_n == 0.0)
    assert np.count_nonzero(s1.tooth_force_n) >= 2
    assert abs(s1.moments["teeth_nm"] - T_NM) < 1e-6 * T_NM


def test_cam_bore_pairing_converges_on_the_smoothed_cs(pair_and_mesh):
    # On the rigid CS as generated (a scalloped polyline, slope jumps of a few degrees
    # every few microns) this case failed at no load: "contact pairing not converged in
    # 12 re-linearisations" (a node on a cusp alternating between its two sides).  On
    # the smoothed surface with continuous normals every torque converges; 5 is the
    # most linearisations any torque needed here (3) with room for round-off.
    fs, cs, fe_cfg, mesh = pair_and_mesh
    torques = (0.0, T_NM, 4 * T_NM, 8 * T_NM)
    cfg = ContactConfig(
        enabled=True, bore="cam", roi_teeth=1, coarse_factor=1.0, torques_nm=torques, max_outer=12
    )
    r = solve_ring_contact(fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cfg, mesh=mesh)
    assert [s.torque_nm for s in r.steps] == list(torques)
    for s in r.steps:
        assert s.outer <= 5
        # equilibrium of the FS: tooth, cam and output moments (1e-6: round-off of exact
        # multipliers, the bar)
        assert s.moments["residual_rel"] < 1e-6
    # the smoothing moved the CS surface by less than 0.1 % of m (1 um at m 1): far below
    # the 5 um half backlash the pair is built with
    assert 0.0 < r.extra["cs_smoothing_deviation_mm"] < 1e-3 * cc.MODULE_MM


def test_a_torque_above_the_limit_that_fails_is_dropped_without_a_second_setup(pair_and_mesh, monkeypatch):
    # a failure injected into the condensed solve at 4 T: with drop_above_nm = T the
    # solver keeps 0 and T, lists 4 T and 8 T as dropped, and the case's factorisations
    # stay the two of one setup (the retry of the earlier stage redid the whole setup)
    import pipeline.contact.ring as ring
    from pipeline.contact.lcp import ContactError

    fs, cs, fe_cfg, mesh = pair_and_mesh
    real = ring.solve_rows_condensed
    fail_target = -4 * T_NM * 1000.0 / fe_cfg.face_width_mm

    def flaky(*a, **kw):
        if kw.get("torque") is not None and abs(kw["target"] - fail_target) < 1e-9 * abs(fail_target):
            raise ContactError("injected")
        return real(*a, **kw)

    monkeypatch.setattr(ring, "solve_rows_condensed", flaky)
    torques = (0.0, T_NM, 4 * T_NM, 8 * T_NM)
    cfg = ContactConfig(
        enabled=True, bore="cam", roi_teeth=1, coarse_factor=1.0, torques_nm=torques, max_outer=12
    )
    r = solve_ring_contact(
        fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cfg, mesh=mesh, drop_above_nm=T_NM
    )
    assert [s.torque_nm for s in r.steps] == [0.0, T_NM]
    assert r.dropped["torques_nm"] == [4 * T_NM, 8 * T_NM] and "injected" in r.dropped["reason"]
    assert r.timings["factorizations"] == 2
    with pytest.raises(ContactError):  # at or below the limit a failure is the case's
        solve_ring_contact(
            fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cfg, mesh=mesh, drop_above_nm=5 * T_NM
        )


def test_the_search_distance_decides_cost_not_the_result(pair_and_mesh):
    # The search distance only picks which tooth nodes get rows (the cost of each LCP): with
    # no node within it the nearest ones get rows (before, 0.002 m = 2 um, under the 5 um half
    # backlash, left the ring with no rows at 20 N m, and the torque was silently ignored:
    # rotation 0), and a converged pairing is checked for nodes without a row that penetrate
    # at the solution.  So 0.02 and 0.002 m must give the default's (0.1 m) contact: tooth
    # forces to 1e-6 of the peak, the rotation to 1e-9 (measured 3.5e-11 and 2e-12: an exact
    # LCP on the same active set)
    fs, cs, fe_cfg, mesh = pair_and_mesh
    out = []
    for coef in (0.1, 0.02, 0.002):
        cfg = ContactConfig(
            enabled=True,
            bore="radial",
            roi_teeth=1,
            coarse_factor=1.0,
            torques_nm=(0.0, T_NM),
            search_distance_coef=coef,
        )
        out.append(
            solve_ring_contact(fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cfg, mesh=mesh)
        )
    a = out[0].steps[-1]
    peak = a.tooth_force_n.max()
    for r in out[1:]:
        b = r.steps[-1]
        assert np.abs(a.tooth_force_n - b.tooth_force_n).max() < 1e-6 * peak
        assert b.rotation_rad == pytest.approx(a.rotation_rad, rel=1e-9)
