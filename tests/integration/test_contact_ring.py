"""Whole-ring contact on a small coarse ring (Z_f 40, m 1): bore models and equilibrium.

Slow (20-50 s each on 2 shared cores): every active-set iteration refactorises the
~50 k-DOF ring.
"""

import numpy as np
import pytest

from pipeline.config import FEConfig, InvoluteProfile
from pipeline.config_contact import ContactConfig
from pipeline.contact.ring import _ring_mesh, solve_ring_contact
from pipeline.geometry.generate import generate_tooth
from pipeline.stages.geometry import build_rack

Z, M, RIM = 40, 1.0, 5.0
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def teeth():
    rack = build_rack(InvoluteProfile(family="involute"), M, 0.005)
    return generate_tooth(rack, Z), generate_tooth(rack, Z + 2, internal=True)


def _fe(w0):
    return FEConfig(w0_mm=w0, rim_thickness_mm=RIM, boundary_coef=0.25, fillet_factor=0.3)


@pytest.fixture(scope="module")
def mesh(teeth):
    cc = ContactConfig(roi_teeth=1, coarse_factor=1.0)
    return _ring_mesh(teeth[0], _fe(0.01), cc)[:2]


def _run(teeth, mesh, w0, bore, cs=False, **kw):
    cc = ContactConfig(enabled=True, bore=bore, roi_teeth=1, coarse_factor=1.0, **kw)
    return solve_ring_contact(
        fs_outline=teeth[0], cs_outline=teeth[1] if cs else None, fe_cfg=_fe(w0), contact_cfg=cc, mesh=mesh
    )


def test_cam_touching_everywhere_is_the_radial_bore(teeth, mesh):
    # w0 = 0.01 mm with a 0.05 mm uniform interference on a thick rim (5 mm: on a thin
    # rim under tall teeth the bore between teeth needs tension even under a uniform
    # stretch, measured -70 MPa against +120 MPa under the teeth for s = 1 mm): the ring
    # is stretched onto the cam, so every bore node stays in contact and the unilateral cam must give the
    # bilateral (radial-only prescribed, tangential free) solution.  They differ only by
    # the cam normal's tilt from radial (2 w0 / r ~ 1e-3 rad) times the tangential
    # sliding, and by the cam's O(w0^2 / r) curvature correction: 1e-3 relative (measured 6.5e-4 on the
    # bore pressure, 3.6e-4 on the root stresses).
    cam = _run(teeth, mesh, 0.01, "cam", cam_interference_mm=0.05)
    rad = _run(teeth, mesh, 0.01, "radial", cam_interference_mm=0.05)
    s_cam, s_rad = cam.steps[0], rad.steps[0]
    assert np.all(s_cam.bore_pressure_mpa > 0)  # in contact everywhere
    np.testing.assert_allclose(
        s_cam.bore_pressure_mpa,
        s_rad.bore_pressure_mpa,
        rtol=0,
        atol=1e-3 * np.abs(s_rad.bore_pressure_mpa).max(),
    )
    np.testing.assert_allclose(
        s_cam.root_stress_mpa, s_rad.root_stress_mpa, rtol=0, atol=1e-3 * np.abs(s_rad.root_stress_mpa).max()
    )


def test_equilibrium_and_load_sharing(teeth, mesh):
    r = _run(teeth, mesh, M, "cam", cs=True, torques_nm=(0.0, 20.0))
    for step in r.steps:
        m = step.moments
        # statics of the linear model: output + tooth + cam moments on the FS vanish
        # (exact for the Lagrange multipliers up to the linear solver's 1e-6 residual)
        assert m["residual_rel"] < 1e-6
        f = np.asarray(step.forces["all_n"])
        assert np.linalg.norm(f) < 1e-6 * max(np.abs(step.tooth_force_n).sum(), 1.0)
        # the output torque is what was asked for
        assert abs(m["output_nm"] + step.torque_nm) < 1e-9 * max(1.0, step.torque_nm)
    loaded = r.steps[-1]
    # under load the drive flanks carry it: more drive force than at no load, and the
    # tooth moments (the CS reaction) equal the torque less the cam's share
    assert loaded.drive_force_n.sum() > r.steps[0].drive_force_n.sum()
    assert (
        abs(loaded.moments["teeth_nm"] + loaded.moments["cam_nm"] - loaded.torque_nm)
        < 1e-6 * loaded.torque_nm
    )
    assert loaded.rotation_rad > r.steps[0].rotation_rad  # drive: the FS turns clockwise


def test_cam_without_interference_lifts_off(teeth, mesh):
    # a cosine cam cannot pull: imposing w0 cos 2 phi needs tension somewhere (the
    # thin-ring demand 9 EI w0 / r^4 cos 2 phi is tensile round the minor axis), so
    # without interference part of the bore leaves the cam
    s = _run(teeth, mesh, 0.3, "cam").steps[0]
    p = s.bore_pressure_mpa
    assert 0 < np.count_nonzero(p > 0) < len(p)


@pytest.mark.parametrize("bore", ["cam", "radial", "prescribed"])
def test_condensed_equals_factorize(teeth, mesh, bore):
    # the two solvers solve the same complementarity problem per linearisation exactly
    # (rotated-Dirichlet PDAS refactorising the ring vs PDAS on the Schur-complement
    # compliance with the rotation as one bordered unknown), with the same
    # re-linearisation loop: they must agree to round-off.  Measured: tooth forces
    # and root stresses 1e-13, rotations 1e-10 relative (the rotation is a small
    # difference of large spring terms); 1e-8 leaves room for other BLAS / PARDISO builds.
    kw = dict(cs=True, torques_nm=(0.0, 20.0))
    a = _run(teeth, mesh, M, bore, solver="condensed", **kw)
    b = _run(teeth, mesh, M, bore, solver="factorize", **kw)
    assert a.timings["factorizations"] <= 2 < b.timings["factorizations"]
    for sa, sb in zip(a.steps, b.steps, strict=True):
        assert (sa.teeth_drive, sa.teeth_coast) == (sb.teeth_drive, sb.teeth_coast)
        np.testing.assert_allclose(
            sa.tooth_force_n, sb.tooth_force_n, rtol=0, atol=1e-8 * sb.tooth_force_n.max()
        )
        np.testing.assert_allclose(
            sa.root_stress_mpa, sb.root_stress_mpa, rtol=0, atol=1e-8 * np.abs(sb.root_stress_mpa).max()
        )
        assert abs(sa.rotation_rad - sb.rotation_rad) <= 1e-8 * abs(sb.rotation_rad)
        assert sa.factorizations == 0 and sa.back_solves > 0


def test_elastic_cs_stiff_limit_and_equilibrium(teeth, mesh, monkeypatch):
    # (a) a CS 1e4 times stiffer than steel must reproduce the rigid CS of the same
    # surface (the meshed CS tooth surface made rigid, so that only the elasticity
    # differs, not the polyline of the surface): the CS share of the contact compliance
    # drops by 1e4 (measured below 1e-4 of the largest tooth force).  The P2 polyline of
    # the elastic master has kinks at its nodes; with continuous node normals the
    # pairing still does not settle to force_rtol 1e-4 at no load on this coarse CS
    # mesh (tried: "not converged in 12 re-linearisations"), so both runs converge to
    # force_rtol 1e-3; 3e-3 of the largest tooth force allows that and the residual
    # compliance.
    import pipeline.contact.ring as ring
    from pipeline.contact.master import Segments

    kw = dict(cs=True, torques_nm=(0.0, 20.0), force_rtol=1e-3, max_outer=12)
    stiff = _run(teeth, mesh, M, "cam", circular_spline="elastic", cs_youngs_modulus_mpa=2.06e9, **kw)
    cc = ContactConfig(circular_spline="elastic")
    body = ring._cs_body(teeth[1], _fe(M), cc, 0)
    rigid_mesh = Segments(
        body.master.p0,
        body.master.p1,
        body.master.normal,
        -np.ones_like(body.master.nodes),
        body.master.vertex_normal,
    )
    monkeypatch.setattr(ring, "_cs_master", lambda cs: (rigid_mesh, None))
    rigid = _run(teeth, mesh, M, "cam", **kw)
    for se, sr in zip(stiff.steps, rigid.steps, strict=True):
        scale = sr.tooth_force_n.max()
        np.testing.assert_allclose(se.tooth_force_n, sr.tooth_force_n, rtol=0, atol=3e-3 * scale)
        np.testing.assert_allclose(
            se.root_stress_mpa, sr.root_stress_mpa, rtol=0, atol=3e-3 * np.abs(sr.root_stress_mpa).max()
        )
        # (b) equilibrium of each body: the FS moments (output, teeth, cam) vanish; the
        # CS support reaction balances the contact forces on the CS teeth (the same
        # multipliers, B_cs^T lam): exact up to the linear solves' round-off
        assert se.moments["residual_rel"] < 1e-6
        c = se.cs_reaction
        assert c["force_residual_rel"] < 1e-6 and c["moment_residual_rel"] < 1e-6
        # the tooth forces on the FS and on the CS are equal and opposite
        np.testing.assert_allclose(
            np.asarray(c["teeth_force_n"]), -np.asarray(se.forces["teeth_n"]), rtol=0, atol=1e-9 * scale
        )
