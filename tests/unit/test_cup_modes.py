"""The cup's tangential edge stiffness per wave number (pipeline/contact/cup_modes.py) and the
low-rank modal springs it puts on the ring's condensed compliance."""

import numpy as np
import pytest
import scipy.sparse as sp
from skfem import Basis, ElementHex2, ElementVector, asm
from skfem.models.elasticity import lame_parameters, linear_elasticity

from pipeline.config_contact import ContactConfig
from pipeline.contact.compliance import Compliance
from pipeline.contact.cup_modes import (
    _cylinder_mesh,
    _elasticity_blocks,
    cup_edge_stiffness,
    membrane_edge_stiffness,
    modal_correction,
    torsion_edge_stiffness,
)

# the default comparison's cup: m 0.3, Z 270 (R = mid-rim radius), wall = rim 0.81 mm, L = 0.8 d
CUP = dict(E_mpa=206000.0, nu=0.3, radius_mm=39.7, wall_mm=0.81, length_mm=64.8)


@pytest.fixture(scope="module")
def coarse():
    # 32 round, 16 along, 1 through: 3 s; about 10 elements a wave for n <= 3
    return cup_edge_stiffness(**CUP, waves=(0, 1, 2, 3), n_theta=32, n_x=16)


def test_einsum_assembly_is_skfems_linear_elasticity():
    # the same bilinear form assembled two ways: equal to round-off
    mesh = _cylinder_mesh(10.0, 1.0, 5.0, 6, 2, 1)
    vb = Basis(mesh, ElementVector(ElementHex2()))
    lam, mu = lame_parameters(200e3, 0.3)
    K_ref = asm(linear_elasticity(lam, mu), vb).tocsr()
    perm = np.concatenate(vb.split_indices())
    K = _elasticity_blocks(Basis(mesh, ElementHex2()), 200e3, 0.3)
    diff = abs(K - K_ref[perm][:, perm]).max()
    assert diff < 1e-10 * abs(K_ref).max()


def test_uniform_twist_is_the_exact_tube_torsion(coarse):
    # n = 0 is St Venant torsion of a circular tube, which quadratic hexahedra on the exact
    # cylinder reproduce (the field is linear in r round a circle): measured 1e-6 at 48 x 20,
    # 0.1 % allowed on this coarse mesh
    assert coarse[0] == pytest.approx(torsion_edge_stiffness(**CUP), rel=1e-3)


def test_one_wave_is_the_timoshenko_cantilever_tube(coarse):
    # n = 1 bends the cup as a cantilever with its end free to rotate; the Timoshenko tube
    # (shear coefficient 1/2) leaves out the end's shear lag: the converged FE is 2.1 % above
    # it (96 x 40 x 1 and 96 x 40 x 3 within 0.07 % of each other), 4 % allowed here
    k1 = membrane_edge_stiffness(**CUP, n=1)
    assert coarse[1] / k1 - 1 == pytest.approx(0.021, abs=0.02)


def test_two_waves_softer_than_the_twist_and_stiffening_beyond(coarse):
    # the pattern of the converged table (docs/theory.md section 10): k_2 / k_0 = 0.562,
    # k_3 / k_0 = 0.866 (shell bending over the membrane values 0.42 / 0.25); this coarse
    # mesh with one element through the wall is stiff by 1.8 / 5.1 % (measured), allowed
    # 3 / 7 %
    rho = coarse / coarse[0]
    assert rho[2] == pytest.approx(0.562, rel=0.03)
    assert rho[3] == pytest.approx(0.866, rel=0.07)
    assert rho[2] < rho[1] < 1.0 and rho[3] > rho[2]


def test_short_cups_tend_to_the_membrane_solution():
    # a short cup carries an n = 2 pattern by membrane shear, bending confined to the clamp's
    # edge zone: the FE over the membrane value falls towards 1 as L / R shrinks (measured
    # 1.059 / 1.043 / 1.015 at L = R / 4, R / 8, R / 16, the same to 0.1 % with 2 elements
    # through the wall and twice the elements round), allowed 2 % at R / 16
    ratio = []
    for f in (4, 8, 16):
        short = dict(CUP, length_mm=CUP["radius_mm"] / f)
        k = cup_edge_stiffness(**short, waves=(2,), n_theta=24, n_x=8)[0]
        ratio.append(k / membrane_edge_stiffness(**short, n=2))
    assert ratio[0] > ratio[1] > ratio[2] > 1.0
    assert ratio[2] < 1.02


def test_modal_correction_scales_each_wave_by_its_ratio():
    # uniformly spaced nodes: the weighted cosines are discretely orthogonal, so the uniform
    # springs plus the correction give exactly rho_n k_line w cos(n theta) for n < N / 2
    n_nodes, k_line = 64, 3.0
    th = 2 * np.pi * np.arange(n_nodes) / n_nodes
    w = np.full(n_nodes, 2 * np.pi * 10.0 / n_nodes)
    rho = np.array([1.0, 0.7, 0.5, 2.0, 6.0])
    V, c = modal_correction(th, w, rho, k_line)
    for n in range(1, 5):
        du = np.cos(n * th + 0.3)
        f = k_line * w * du + V @ (c * (V.T @ du))
        np.testing.assert_allclose(f, rho[n] * k_line * w * du, atol=1e-12 * k_line)
    # modes above n_max and n = 0 keep the uniform stiffness
    for du in (np.ones(n_nodes), np.cos(7 * th)):
        np.testing.assert_allclose(V @ (c * (V.T @ du)), 0.0, atol=1e-12)


def test_low_rank_compliance_is_the_inverse_of_the_updated_stiffness():
    # Woodbury on the condensed compliance against a dense inverse of K + U C U^T, with
    # softening (c < 0) and stiffening terms: equal to round-off
    rng = np.random.default_rng(3)
    n = 60
    A = sp.random(n, n, density=0.1, random_state=4)
    K = (A @ A.T + 5.0 * sp.eye(n)).tocsr()
    dofs = np.arange(10, 40)
    comp = Compliance(K, dofs, backend="superlu")
    U = np.zeros((n, 4))
    U[dofs] = rng.normal(size=(len(dofs), 4))
    c = np.array([0.5, -0.05, 2.0, -0.02])
    comp.add_low_rank(sp.csr_matrix(U), c)
    Km = K.toarray() + U @ np.diag(c) @ U.T
    assert np.linalg.eigvalsh(Km).min() > 0
    inv = np.linalg.inv(Km)
    np.testing.assert_allclose(comp.restricted(dofs), inv[np.ix_(dofs, dofs)], atol=1e-12 * np.abs(inv).max())
    f = rng.normal(size=(n, 2))
    np.testing.assert_allclose(comp.solve(f), inv @ f, atol=1e-10 * np.abs(inv @ f).max())
    comp.extend(np.arange(0, 10))  # later DOFs come from the corrected back-solves
    np.testing.assert_allclose(
        comp.restricted(np.arange(0, 40)), inv[:40, :40], atol=1e-12 * np.abs(inv).max()
    )
    with pytest.raises(ValueError, match="already"):
        comp.add_low_rank(sp.csr_matrix(U), c)


def test_modal_cup_needs_the_condensed_solver():
    with pytest.raises(ValueError, match="cup_model = 'modal' needs solver = 'condensed'"):
        ContactConfig(cup_model="modal", solver="factorize")
    with pytest.raises(ValueError, match="cup_model = 'modal'"):
        ContactConfig(cup_model="modal", bore="prescribed")
    with pytest.raises(ValueError, match="cup_modes"):
        ContactConfig(cup_modes=1)


def test_held_end_bounds_the_free_end_from_above(coarse):
    # holding the open end round removes admissible fields for the same prescribed tangential
    # data, so its minimum strain energy (its k_n) can only be larger; in pure torsion the tube
    # has no radial motion anyway (n = 0 the same to round-off)
    held = cup_edge_stiffness(**CUP, waves=(0, 1, 2, 3), n_theta=32, n_x=16, radial_end="held")
    assert held[0] == pytest.approx(coarse[0], rel=1e-9)
    assert np.all(held[1:] >= coarse[1:])
    with pytest.raises(ValueError, match="radial_end"):
        cup_edge_stiffness(**CUP, waves=(0,), n_theta=8, n_x=2, radial_end="clamped")


def test_fourier_meridian_model_is_the_3d_model_exact_in_theta():
    # the same cup, boundary data and meridian mesh (20 along, 2 through the wall): the 3D
    # hexahedra discretise theta, the per-harmonic model has it exact, so the 3D values must
    # approach it as the elements round shrink (measured on the default cup at 96 / 192 round,
    # n <= 24: 4.7e-3 / 3.1e-4).  Here 16 along, one through, n <= 3 at 24 / 48 round:
    # measured 3.3e-2 / 2.3e-3 (n = 3 the largest), 14x a halving (the energy converges as h^4)
    from pipeline.contact.cup_modes import cup_edge_stiffness_fourier

    waves = (0, 1, 2, 3)
    kf = cup_edge_stiffness_fourier(**CUP, waves=waves, n_x=16, n_r=1)
    d = [np.abs(cup_edge_stiffness(**CUP, waves=waves, n_theta=nt, n_x=16) / kf - 1).max() for nt in (24, 48)]
    assert d[1] < d[0] / 8  # measured 14x: 8x allowed
    assert d[1] < 3e-3


def test_fourier_model_torsion_and_the_held_end_bound():
    # n = 0 is exact tube torsion (the P2 field in r and x holds the linear-in-r twist):
    # round-off; holding the end round can only stiffen (minimum energy over fewer fields)
    from pipeline.contact.cup_modes import cup_edge_stiffness_fourier

    free = cup_edge_stiffness_fourier(**CUP, waves=(0, 1, 2, 3, 8), n_x=20, n_r=2)
    held = cup_edge_stiffness_fourier(**CUP, waves=(0, 1, 2, 3, 8), n_x=20, n_r=2, radial_end="held")
    assert free[0] == pytest.approx(torsion_edge_stiffness(**CUP), rel=1e-9)
    assert held[0] == pytest.approx(free[0], rel=1e-9)
    assert np.all(held[1:] > free[1:])
    with pytest.raises(ValueError, match="radial_end"):
        cup_edge_stiffness_fourier(**CUP, waves=(0,), radial_end="clamped")


def test_run_ratios_are_converged_and_keep_the_converged_table():
    # edge_stiffness_ratios (the run's values, FOURIER_MESH): within 2e-4 of a twice finer
    # meridian (160 x 8 against 60 x 8 measured 1.7e-4 at n = 4), and the converged table of
    # docs/theory.md section 10: k_n / k_0 = 0.760, 0.562, 0.864, 1.90 at n = 1-4
    from pipeline.contact.cup_modes import cup_edge_stiffness_fourier, edge_stiffness_ratios

    rho = np.array(edge_stiffness_ratios(*CUP.values(), 4))
    fine = cup_edge_stiffness_fourier(**CUP, waves=range(5), n_x=160, n_r=8)
    assert np.abs(rho / (fine / fine[0]) - 1).max() < 3e-4
    assert rho[1:] == pytest.approx([0.760, 0.562, 0.864, 1.90], rel=2e-3)


def test_coupled_edge_matrices_hold_the_held_and_free_ends():
    # M_n's tangential entry is the held end's k_n (the same meridian model, radial amplitude
    # 0); eliminating the radial amplitude (the end free to move radially, but as one through
    # the wall) gives k_tt - k_rt^2 / k_rr, which can only lie above the free end's k_n (that
    # one lets the radial motion vary through the wall: more freedom, less energy) and close
    # to it (measured +0.05 % at n = 3, +0.9 % at n = 24; 1.5 % allowed)
    from pipeline.contact.cup_modes import edge_stiffness_matrices, edge_stiffness_ratios

    mats = np.array(edge_stiffness_matrices(*CUP.values(), 24))
    free = np.array(edge_stiffness_ratios(*CUP.values(), 24))
    held = np.array(edge_stiffness_ratios(*CUP.values(), 24, "held"))
    np.testing.assert_allclose(mats[:, 1, 1], held, rtol=1e-9)
    schur = mats[:, 1, 1] - mats[:, 0, 1] ** 2 / mats[:, 0, 0]
    assert np.all(schur >= free * (1 - 1e-9))
    assert np.all(schur <= free * 1.015)
    assert np.all(np.linalg.eigvalsh(mats) > 0)  # the cup end's energy is positive
    assert mats[0, 0, 1] == pytest.approx(0.0, abs=1e-9)  # a uniform expansion does not twist


def test_coupled_correction_gives_each_pattern_its_line_forces():
    # a bore pattern (a cos 3 theta, b sin 3 theta) and its turn on 360 equal nodes: the term
    # W diag(c) W^T gives line forces k_line (M_3 - diag(0, 1)) [a, b] in the same shapes
    # (exact for a harmonic below half the node count: the weighted sums are exact quadratures)
    from pipeline.contact.cup_modes import coupled_correction

    nb, r_b, k_line = 360, 40.0, 7.0
    th = 2 * np.pi * np.arange(nb) / nb
    w = np.full(nb, 2 * np.pi * r_b / nb)
    mats = [
        ((0.3, 0.0), (0.0, 1.0)),
        ((0.2, 0.1), (0.1, 0.8)),
        ((0.3, 0.4), (0.4, 1.5)),
        ((0.5, 0.7), (0.7, 2.6)),
    ]
    W, c = coupled_correction(th, w, mats, k_line)
    a, b = 0.7, -1.3
    dM = np.array(mats[3]) - np.diag([0.0, 1.0])
    fa, fb = k_line * dM @ [a, b]
    for q_r, q_t, s_r, s_t in (
        (a * np.cos(3 * th), b * np.sin(3 * th), np.cos(3 * th), np.sin(3 * th)),
        (a * np.sin(3 * th), -b * np.cos(3 * th), np.sin(3 * th), -np.cos(3 * th)),
    ):
        F = W @ (c * (W.T @ np.concatenate([q_r, q_t])))
        np.testing.assert_allclose(F[:nb], w * fa * s_r, atol=1e-12 * abs(fa) * w[0])
        np.testing.assert_allclose(F[nb:], w * fb * s_t, atol=1e-12 * abs(fb) * w[0])
    F0 = W @ (c * (W.T @ np.concatenate([np.ones(nb), np.zeros(nb)])))  # uniform expansion
    np.testing.assert_allclose(F0[:nb], w * k_line * 0.3, rtol=1e-12)


def test_coupled_end_needs_the_modal_cup():
    with pytest.raises(ValueError, match="cup_end = 'coupled' needs cup_model = 'modal'"):
        ContactConfig(cup_end="coupled")
