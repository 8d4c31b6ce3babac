"""Sensitivity of the contact solution to the cup stand-in (tangential bore springs), uniform and modal.

The 2D ring has no cup: the output torque reaches the bore through tangential springs
whose line stiffness is the thin-tube torsion K_cup = G 2 pi R^3 h / L spread over the
bore (pipeline/contact/cup.py, docs/theory.md section 10).  How much the results hang on
that stand-in is checked here on the Z 40 clash-free pair of
:mod:`pipeline.verification.calculix_contact` (radial bore, 0 / 20 / 40 N m) with K_cup
times 0.01 ... 1000; the default comparison's own sensitivity (ctc_r0.38m, x 0.1 / 1 / 10)
is measured with ``benchmarks/bench_contact.py --cup-sensitivity`` and stated in
docs/theory.md.
"""

import numpy as np
import pytest

from pipeline.config_contact import ContactConfig
from pipeline.contact.ring import solve_ring_contact
from pipeline.verification import calculix_contact as cc

pytestmark = pytest.mark.slow
FACTORS = (0.01, 0.1, 1.0, 10.0, 100.0, 1000.0)
T_NM = 40.0


@pytest.fixture(scope="module")
def pair():
    """The Z 40 clash-free pair and its ring mesh, meshed once for every solve here."""
    fs, cs = cc._teeth("conjugate")
    fe_cfg = cc._fe_cfg(boundary_coef=0.5, fillet_factor=1.0)
    geom, _, sk = cc._ring(fs, fe_cfg)
    return fs, cs, fe_cfg, (geom, sk)


def _solve(pair, bore="radial", **contact):
    """The pair at 0, T/2, T (radial bore unless told) with the given ``[contact]`` settings."""
    fs, cs, fe_cfg, mesh = pair
    cfg = ContactConfig(
        enabled=True,
        bore=bore,
        roi_teeth=1,
        coarse_factor=1.0,
        torques_nm=(0.0, T_NM / 2, T_NM),
        **contact,
    )
    return solve_ring_contact(fs_outline=fs, cs_outline=cs, fe_cfg=fe_cfg, contact_cfg=cfg, mesh=mesh)


@pytest.fixture(scope="module")
def solutions(pair):
    return {f: _solve(pair, cup_stiffness_factor=f) for f in FACTORS}


def _last(r):
    s = r.steps[-1]
    return s, float(np.nanmax(s.root_stress_mpa)), r.windup


def test_soft_cup_adds_its_twist_and_leaves_the_ring_alone(solutions):
    # As K_cup -> 0 the cup takes the twist T / K_cup and the ring's own state stops
    # depending on it: the mesh + rim rotation (cup twist removed) of x 0.01 and x 0.1 agree
    # to 2 % (measured 0.5 %), and at x 0.01 the cup's twist is over 90 % of the rotation
    # (measured 91.4 %).
    s1, _, w1 = _last(solutions[0.01])
    _, _, w2 = _last(solutions[0.1])
    assert abs(w1["rotation_mesh_rad"][-1] / w2["rotation_mesh_rad"][-1] - 1) < 0.02
    cup_twist = T_NM / solutions[0.01].cup_stiffness_nm_per_rad  # N m / (N m/rad)
    assert cup_twist / s1.rotation_rad > 0.9


def test_stiff_cup_has_a_limit(solutions):
    # As K_cup -> infinity the bore is held to the ideal wave plus the output rotation: x 100
    # and x 1000 agree on the mesh + rim slope T/2 -> T to 2 % (measured 0.4 %) and on every
    # tooth force to 5 % of the largest (measured 3.1 %): the stand-in has a rigid-cup limit,
    # the results do not run away with its stiffness.
    sa, _, wa = _last(solutions[100.0])
    sb, _, wb = _last(solutions[1000.0])
    assert abs(wa["slope_mesh_nm_per_rad"][-1] / wb["slope_mesh_nm_per_rad"][-1] - 1) < 0.02
    assert np.abs(sa.tooth_force_n - sb.tooth_force_n).max() < 0.05 * sb.tooth_force_n.max()


def test_root_stress_on_the_test_pair_within_five_percent_over_a_decade_of_cup_stiffness(solutions):
    # The ranking's quantity on this pair: the largest root stress under load moves by less
    # than 5 % when K_cup is divided or multiplied by 10 (measured +0.45 / -1.95 %).  On the
    # default comparison it moved by 0.6 to 11 % (docs/theory.md section 10, the DCA the
    # most), and the load distribution much more (here 1.5 / 13 % of the peak tooth force,
    # there 21 to 71 %), which is why the report states the stand-in.
    _, root1, _ = _last(solutions[1.0])
    for f in (0.1, 10.0):
        _, root, _ = _last(solutions[f])
        assert abs(root / root1 - 1) < 0.05, (f, root, root1)
    for r in solutions.values():  # every solve balances the torque (round-off only)
        assert abs(r.steps[-1].moments["teeth_nm"] - T_NM) < 1e-6 * T_NM


@pytest.fixture(scope="module")
def modal(pair):
    return {n_max: _solve(pair, cup_model="modal", cup_modes=n_max) for n_max in (8, 16)}


def test_modal_cup_balances_and_converges_in_its_wave_numbers(modal, solutions):
    # The modal cup's spring moment (its own operator) balances the tooth moment to round-off
    # (measured 8e-13) at every torque: the forces the Woodbury-corrected compliance acts with are the ones
    # the torque is taken from.  Modes above 8 change nothing that matters on this pair:
    # n <= 8 and n <= 16 agree on every tooth force to 0.1 % of the peak and the root stress
    # to 0.01 % (measured 0.03 % and 2e-6).
    for r in modal.values():
        for s in r.steps[1:]:  # at no load nothing touches: the moments are round-off alone
            assert s.moments["residual_rel"] < 1e-9
        assert abs(r.steps[-1].moments["teeth_nm"] - T_NM) < 1e-6 * T_NM
    a, b = modal[8].steps[-1], modal[16].steps[-1]
    assert np.abs(a.tooth_force_n - b.tooth_force_n).max() < 1e-3 * b.tooth_force_n.max()
    assert abs(np.nanmax(a.root_stress_mpa) / np.nanmax(b.root_stress_mpa) - 1) < 1e-4
    # against the uniform cup: k_1 / k_0 = 0.87 and k_n / k_0 = 2.3-20 for n = 2 ... 8 on this
    # cup (L = 1.6 R); root stress -0.5 %, peak tooth force -0.9 %, the smallest tooth's
    # force 42 -> 54 N, mesh + rim slope +2.9 % (measured); within the x 0.1 ... x 10 band
    # of the uniform stand-in (test above)
    u = solutions[1.0].steps[-1]
    root_u, root_m = np.nanmax(u.root_stress_mpa), np.nanmax(b.root_stress_mpa)
    assert abs(root_m / root_u - 1) < 0.05
    lo = min(np.nanmax(solutions[f].steps[-1].root_stress_mpa) for f in (0.1, 1.0, 10.0))
    hi = max(np.nanmax(solutions[f].steps[-1].root_stress_mpa) for f in (0.1, 1.0, 10.0))
    assert lo * (1 - 1e-3) <= root_m <= hi * (1 + 1e-3)


def test_modal_cup_with_the_elastic_circular_spline_balances(pair, modal):
    # the low-rank cup term goes to the flexspline's block of the two-body compliance: the
    # spring moment balances the tooth moment and the CS support balances the tooth forces on
    # it, to round-off (measured 1e-12 / 6e-14); the root stress stays within 1 % of the
    # rigid-CS modal solve's on this pair (measured 0.008 %: 10 414.5 / 10 415.3 MPa)
    r = _solve(pair, cup_model="modal", cup_modes=8, circular_spline="elastic")
    for s in r.steps[1:]:
        assert s.moments["residual_rel"] < 1e-9
        assert s.cs_reaction["moment_residual_rel"] < 1e-9
    assert abs(r.steps[-1].moments["teeth_nm"] - T_NM) < 1e-6 * T_NM
    rigid = np.nanmax(modal[8].steps[-1].root_stress_mpa)
    assert abs(np.nanmax(r.steps[-1].root_stress_mpa) / rigid - 1) < 0.01


def test_coupled_cup_end_is_the_held_one_on_a_radially_held_bore(pair):
    # The coupled cup end moves radially with the bore; with the bore's radial motion
    # prescribed (bore = "radial": the ideal wave's), it has no radial increment, so it is
    # exactly the held end (measured: rotation and root stress equal to 1e-12); on the cam
    # the bore moves radially and the coupled end is its own solution, balanced to round-off
    # (measured 1e-13; at 40 N m its root stress 9867 MPa lies between free 9968 and held
    # 9769, its rotation 1.8951e-4 rad between 1.8941e-4 and 1.9058e-4)
    held = _solve(pair, cup_model="modal", cup_modes=8, cup_end="held")
    coupled = _solve(pair, cup_model="modal", cup_modes=8, cup_end="coupled")
    sh, sc = held.steps[-1], coupled.steps[-1]
    assert sc.rotation_rad == pytest.approx(sh.rotation_rad, rel=1e-9)
    np.testing.assert_allclose(sc.tooth_force_n, sh.tooth_force_n, rtol=0, atol=1e-8 * sh.tooth_force_n.max())
    cam = _solve(pair, bore="cam", cup_model="modal", cup_modes=8, cup_end="coupled")
    assert abs(cam.steps[-1].moments["residual_rel"]) < 1e-9
    assert cam.extra["cup_mode_matrices"][2][0][1] > 0  # the n = 2 coupling reached the ring
