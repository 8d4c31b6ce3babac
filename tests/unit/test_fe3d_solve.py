"""3D solver (pipeline.fe3d.solve): AMG-CG determinism, direct fallback, error messages.

A P1 cantilever bar on a structured tetrahedral grid (no gmsh): 8 x 1 x 1 mm, clamped
on x = 0, a transverse force on x = 8.
"""

from __future__ import annotations

import numpy as np
import pytest
from skfem import MeshTet1

from pipeline.fe.solve import SolverError
from pipeline.fe3d.elasticity import assemble_stiffness_3d, node_coordinates, rigid_body_modes_3d
from pipeline.fe3d.solve import solve_3d


@pytest.fixture(scope="module")
def bar():
    mesh = MeshTet1.init_tensor(np.linspace(0, 8, 33), np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    K = assemble_stiffness_3d(mesh, 206000.0, 0.3)
    xyz = node_coordinates(mesh)
    clamp = np.flatnonzero(xyz[:, 0] == 0.0)
    D = np.concatenate([3 * clamp + i for i in range(3)])
    f = np.zeros(K.shape[0])
    tip = np.flatnonzero(xyz[:, 0] == 8.0)
    f[3 * tip + 1] = -1.0 / tip.size
    return K, f, D, rigid_body_modes_3d(xyz)


def _solve(bar, **kw):
    K, f, D, B = bar
    return solve_3d(K, [f], D, [np.zeros(D.size)], near_nullspace=B, **kw)


def test_amg_cg_matches_direct_and_ignores_the_global_random_state(bar):
    (u_direct,), _ = _solve(bar, solver="direct")
    runs = []
    for seed in (1, 2):
        np.random.seed(seed)  # noqa: NPY002 - pyamg's spectral-radius estimate draws from it
        before = np.random.get_state()[1].copy()  # noqa: NPY002
        runs.append(_solve(bar, solver="amg"))
        # the caller's stream is left where it was
        assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    (u1,), rep1 = runs[0]
    (u2,), rep2 = runs[1]
    assert rep1.solver == "amg" and 0 < rep1.iterations[0] < 60
    # same hierarchy whatever the RNG held: bit-identical iterations and solution
    assert rep1.iterations == rep2.iterations and rep1.histories == rep2.histories
    assert np.array_equal(u1, u2)
    # rtol 1e-8 on the residual: the displacement agrees far better than 1e-5
    assert np.allclose(u1, u_direct, rtol=0, atol=1e-5 * np.abs(u_direct).max())
    assert len(rep1.histories[0]) == rep1.iterations[0] + 1 and rep1.histories[0][0] == pytest.approx(1.0)


def test_amg_cg_not_converged_falls_back_to_direct(bar):
    (u,), rep = _solve(bar, solver="amg", maxiter=2)
    assert rep.solver == "amg->direct" and rep.iterations == [2]
    assert max(rep.residuals) <= 1e-6


def test_amg_cg_not_converged_without_fallback_names_dofs_iterations_residual(bar):
    with pytest.raises(SolverError, match=r"AMG-CG did not converge on \d+ DOFs: .* after 2 iterations"):
        _solve(bar, solver="amg", maxiter=2, fallback_direct=False)


def test_fallback_that_does_not_fit_the_budget_is_a_solver_error(bar):
    with pytest.raises(SolverError, match="direct fallback does not fit"):
        _solve(bar, solver="amg", maxiter=2, max_memory_gb=1e-9)
