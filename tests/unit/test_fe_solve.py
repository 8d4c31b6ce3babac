"""Backends agree; several load cases share one factorisation; fallback to SuperLU."""

import numpy as np
import pytest
import scipy.sparse as sp
from skfem import Basis, ElementTriP2, ElementVector, MeshTri

from pipeline.fe import solve as solve_mod
from pipeline.fe.dofs import boundary_dofs, rigid_body_modes
from pipeline.fe.elasticity import assemble_stiffness
from pipeline.fe.solve import SolverError, available_backends, factorize, solve_static


def problem():
    mesh = MeshTri.init_tensor(np.linspace(0, 4, 9), np.linspace(0, 1, 4)).with_boundaries(
        {"left": lambda x: np.isclose(x[0], 0.0), "right": lambda x: np.isclose(x[0], 4.0)}
    )
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    K = assemble_stiffness(basis, 206000.0, 0.3)
    ux, uy = boundary_dofs(basis, "left")
    D = np.concatenate([ux, uy])
    rx, ry = boundary_dofs(basis, "right")
    f1 = np.zeros(basis.N)
    f1[ry] = -1.0
    f2 = np.zeros(basis.N)
    f2[rx] = 2.0
    return basis, K, D, [f1, f2, np.zeros(basis.N)]


@pytest.mark.parametrize("backend", available_backends())
def test_backends_agree_with_dense_solve(backend):
    basis, K, D, loads = problem()
    values = [np.zeros(D.size), np.zeros(D.size), np.full(D.size, 1e-3)]
    us = solve_static(K, loads, D, values, backend=backend, near_nullspace=rigid_body_modes(basis))
    free = np.setdiff1d(np.arange(basis.N), D)
    Kd = K.toarray()
    for u, f, g in zip(us, loads, values, strict=True):
        assert np.array_equal(u[D], g)
        ref = np.linalg.solve(Kd[np.ix_(free, free)], f[free] - Kd[np.ix_(free, D)] @ g)
        # 1e-8 relative: direct solvers reach ~1e-12; pyamg CG stops at residual 1e-10,
        # which with cond(K) ~ 1e4 bounds the error near 1e-6 .. 1e-8 of |u|
        tol = 1e-6 if backend == "pyamg" else 1e-8
        assert np.allclose(u[free], ref, rtol=0, atol=tol * np.abs(ref).max())


def test_auto_falls_back_to_superlu(monkeypatch):
    monkeypatch.setattr(solve_mod, "available_backends", lambda: ["superlu"])
    calls = []
    real = solve_mod._factor_superlu
    monkeypatch.setattr(solve_mod, "_factor_superlu", lambda A: calls.append(1) or real(A))
    x = factorize(sp.identity(3, format="csr") * 2.0)(np.ones(3))
    assert calls == [1] and np.allclose(x, 0.5)


def test_input_errors():
    _, K, D, loads = problem()
    with pytest.raises(ValueError):
        solve_static(K, loads, np.concatenate([D, D[:1]]))
    with pytest.raises(ValueError):
        solve_static(K, loads, D, [np.zeros(D.size)])
    with pytest.raises(ValueError):
        factorize(K, backend="nope")


@pytest.mark.parametrize("backend", [b for b in available_backends() if b != "pyamg"])
def test_free_rigid_mode_is_an_error(backend):
    basis, K, _, _ = problem()
    f = np.random.default_rng(0).standard_normal(basis.N)
    # only one node's x and y held: the rotation about it is free
    with pytest.raises(SolverError):
        solve_static(K, [f], np.array([0, 1]), backend=backend)


@pytest.mark.parametrize("vector", [True, False])
def test_condensed_assembly_equals_slicing_the_full_matrix(vector):
    """K_II (lower) and -K_ID g built from element matrices = slices of the assembled K."""
    from pipeline.fe.elasticity import assemble_condensed
    from pipeline.fe.solve import factorize_lower

    basis, K, D, loads = problem()
    if not vector:  # the scalar basis numbers the same DOFs 2 d + i
        basis = Basis(basis.mesh, ElementTriP2())
    g = np.random.default_rng(3).normal(size=(D.size, 2))
    system = assemble_condensed(basis, 206000.0, 0.3, D, g)
    free = np.ones(K.shape[0], bool)
    free[D] = False
    K_II, K_ID = K[free][:, free], K[free][:, D]
    scale = abs(K).max()
    # round-off only: the same element entries summed in another order
    assert abs(sp.tril(K_II) - system.lower).max() <= 1e-13 * scale
    assert abs(system.full() - K_II).max() <= 1e-13 * scale
    assert np.allclose(system.dirichlet_rhs, -(K_ID @ g), rtol=0, atol=1e-12 * scale)
    x = np.random.default_rng(4).normal(size=(int(free.sum()), 2))
    assert np.allclose(system.matvec(x), K_II @ x, rtol=0, atol=1e-12 * scale)
    for backend in available_backends():
        if backend == "pyamg":
            continue
        u = np.asarray(factorize_lower(system.lower, backend)(system.dirichlet_rhs))
        # direct solvers: relative residual ~1e-12 on this small well-posed problem
        assert np.linalg.norm(K_II @ u - system.dirichlet_rhs) <= 1e-9 * np.linalg.norm(system.dirichlet_rhs)
    with pytest.raises(ValueError, match="Dirichlet"):
        assemble_condensed(basis, 206000.0, 0.3, D, g[:-1])


def test_pcg_jacobi_solves_a_p2_mass_matrix_to_its_tolerance():
    """The stress recovery's mass solve: every column to 1e-10 relative residual."""
    from skfem import BilinearForm

    from pipeline.fe.solve import pcg_jacobi

    basis = Basis(MeshTri.init_circle(3), ElementTriP2())
    M = BilinearForm(lambda u, v, w: u * v).assemble(basis)
    B = np.random.default_rng(5).normal(size=(basis.N, 4))
    X, its = pcg_jacobi(M, B)
    assert 0 < its < 200  # diagonal scaling bounds cond(M) independently of h
    res = np.linalg.norm(M @ X - B, axis=0) / np.linalg.norm(B, axis=0)
    assert np.all(res <= 1e-10)
    from scipy.sparse.linalg import spsolve

    ref = spsolve(M.tocsc(), B)
    assert np.allclose(X, ref, rtol=0, atol=1e-7 * np.abs(ref).max())
    with pytest.raises(RuntimeError, match="did not converge"):
        pcg_jacobi(M, B, maxiter=2)


def test_pyamg_backend_ignores_and_keeps_the_global_random_state():
    """pyamg draws from numpy's global RNG; the backend seeds it and restores the caller's."""
    pytest.importorskip("pyamg")
    basis, K, D, loads = problem()
    free = np.setdiff1d(np.arange(basis.N), D)
    A = K[free][:, free]
    B = rigid_body_modes(basis)[free]
    out = []
    for seed in (1, 2):
        np.random.seed(seed)  # noqa: NPY002 - the state pyamg would otherwise draw from
        before = np.random.get_state()[1].copy()  # noqa: NPY002
        out.append(factorize(A, "pyamg", near_nullspace=B)(loads[0][free]))
        assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    assert np.array_equal(out[0], out[1])  # bit-identical whatever the caller's state
