"""Condensed whole-ring contact: the compliance on chosen DOFs and the bordered PDAS."""

import numpy as np
import pytest
import scipy.sparse as sp

from pipeline.contact.compliance import Compliance
from pipeline.contact.condensed_rows import bordered_pdas
from pipeline.contact.lcp import _nnls
from pipeline.fe.solve import available_backends


def _laplacian(n1=40, shift=1e-2):
    L1 = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n1, n1))
    return (sp.kron(sp.eye(n1), L1) + sp.kron(L1, sp.eye(n1)) + shift * sp.eye(n1 * n1)).tocsr()


@pytest.mark.parametrize("schur", [True, False])
def test_compliance_is_the_inverse_on_the_chosen_dofs(schur):
    if schur and "pardiso" not in available_backends():
        pytest.skip("PARDISO's Schur complement needs pypardiso")
    K = _laplacian()
    rng = np.random.default_rng(3)
    c = rng.choice(K.shape[0], 60, replace=False)
    comp = Compliance(K, c, backend="pardiso" if schur else "superlu", schur=schur)
    ref = np.linalg.inv(K.toarray())
    # the same matrix by two exact routes: a dense inverse and a sparse Cholesky /
    # Schur complement; differences are round-off (condition number ~ 1e3 here)
    np.testing.assert_allclose(comp.restricted(c), ref[np.ix_(c, c)], rtol=0, atol=1e-12 * np.abs(ref).max())
    # extending by back-solves keeps the earlier block and adds the new rows and columns
    more = rng.choice(np.setdiff1d(np.arange(K.shape[0]), c), 17, replace=False)
    assert comp.extend(np.concatenate([more, c[:5]])) == 17
    both = np.concatenate([c, more])
    np.testing.assert_allclose(
        comp.restricted(both), ref[np.ix_(both, both)], rtol=0, atol=1e-12 * np.abs(ref).max()
    )
    assert comp.factorizations == (2 if schur else 1)
    assert comp.back_solves == 17 + (0 if schur else 60)


@pytest.mark.parametrize("low_rank_first", [True, False])
def test_deferred_rows_of_the_condensed_set_are_the_inverse(low_rank_first):
    # G formed up front on part of the condensed set only: the other DOFs of c get their
    # rows from the dense factor (no sparse back-solve), DOFs outside c from back-solves,
    # and a low-rank term (the modal cup) applies to every row whenever it is added.
    # Against a dense inverse of K + U C U^T: round-off only (condition number ~ 1e3).
    if "pardiso" not in available_backends():
        pytest.skip("PARDISO's Schur complement needs pypardiso")
    K = _laplacian()
    n = K.shape[0]
    rng = np.random.default_rng(3)
    c = rng.choice(n, 80, replace=False)
    first = c[:30]
    U = np.zeros((n, 3))
    U[first[:10]] = rng.normal(size=(10, 3))
    cu = np.array([0.5, -0.05, 2.0])
    ref = np.linalg.inv(K.toarray() + U @ np.diag(cu) @ U.T)
    comp = Compliance(K, c, backend="pardiso", first=first)
    assert len(comp.dofs) == 30 and comp.condensed_dofs == 80
    if low_rank_first:
        comp.add_low_rank(sp.csr_matrix(U), cu)
    out = rng.choice(np.setdiff1d(np.arange(n), c), 7, replace=False)
    assert comp.extend(np.concatenate([c[30:50], out[:3], first[:4]])) == 23
    if not low_rank_first:
        comp.add_low_rank(sp.csr_matrix(U), cu)
    assert comp.extend(np.concatenate([c[50:], out[3:]])) == 34
    every = np.concatenate([c, out])
    tol = 1e-12 * np.abs(ref).max()
    np.testing.assert_allclose(comp.restricted(every), ref[np.ix_(every, every)], rtol=0, atol=tol)
    assert comp.back_solves == 7  # only the DOFs outside c
    assert comp.dense_solves == 50 + 3  # the deferred DOFs of c and the three low-rank columns
    assert comp.condensed_dofs == 87
    f = rng.normal(size=(n, 2))
    np.testing.assert_allclose(comp.solve(f), ref @ f, rtol=0, atol=1e-10 * np.abs(ref @ f).max())


@pytest.mark.parametrize("seed", range(4))
def test_bordered_pdas_without_rotation_is_the_lcp(seed):
    rng = np.random.default_rng(seed)
    n = 30
    A = rng.normal(size=(n, n))
    C = A @ A.T + n * np.eye(n)
    q = rng.normal(size=n)
    lam, theta, it = bordered_pdas(C, q, 0, None, 0.0, 0.0)
    ref = _nnls(C, q, float(np.max(np.diag(C))), float(np.max(np.abs(q))), 1e-10)
    # one solution of an SPD LCP: the two methods agree to round-off
    np.testing.assert_allclose(lam, ref.lam, atol=1e-10 * np.abs(ref.lam).max())
    assert theta == 0.0 and it >= 1


@pytest.mark.parametrize("S", [0.0, 5.0])
def test_bordered_pdas_meets_the_torque_and_complementarity(S):
    # rows 0-1 bilateral, the rest unilateral; the output rotation theta with the
    # torque condition -b.lam + S theta = t; S = 0: the body turns freely without contact
    rng = np.random.default_rng(7)
    n = 25
    A = rng.normal(size=(n, n))
    C = A @ A.T + n * np.eye(n)
    q = rng.normal(size=n)
    b = rng.normal(size=n)
    t = 3.0
    lam, theta, _ = bordered_pdas(C, q, 2, b, S, t)
    g = q + C @ lam + theta * b
    scale = np.abs(q).max() + np.abs(C).max() * np.abs(lam).max()
    # the KKT conditions, exact up to the dense solves' round-off
    assert abs(-b @ lam + S * theta - t) < 1e-10 * (abs(t) + np.abs(b).max() * np.abs(lam).sum())
    np.testing.assert_allclose(g[:2], 0.0, atol=1e-10 * scale)
    u = slice(2, n)
    assert lam[u].min() >= 0 and g[u].min() >= -1e-10 * scale
    assert np.abs(lam[u] * g[u]).max() <= 1e-10 * scale * np.abs(lam).max()


def test_block_compliance_equals_the_whole_on_a_block_diagonal_system():
    # two bodies coupled only by contact rows: the blocks' compliances, condensed on their
    # own, give the same B G B^T, back-solves and extension as one compliance of the
    # whole (the route the elastic circular spline takes); round-off only
    import scipy.sparse as sp

    from pipeline.contact.compliance import BlockCompliance

    K1, K2 = _laplacian(), 2.0 * _laplacian()
    K = sp.block_diag([K1, K2], format="csr")
    n1, n = K1.shape[0], K.shape[0]
    rng = np.random.default_rng(5)
    c = np.sort(rng.choice(n, 80, replace=False))
    whole = Compliance(K, c, backend="superlu", schur=False)
    block = BlockCompliance(K, c, [(0, n1), (n1, n)], backend="superlu")
    rows = rng.choice(c, (25, 2))
    B = sp.csr_matrix((rng.normal(size=50), (np.repeat(np.arange(25), 2), rows.ravel())), shape=(25, n))
    used = np.unique(B.indices)
    scale = np.abs(np.linalg.inv(K.toarray())).max()
    np.testing.assert_allclose(
        block.row_compliance(B[:, used], used),
        whole.row_compliance(B[:, used], used),
        rtol=0,
        atol=1e-12 * scale,
    )
    rhs = rng.normal(size=(n, 2))
    np.testing.assert_allclose(
        block.solve(rhs), whole.solve(rhs), rtol=0, atol=1e-10 * np.abs(whole.solve(rhs)).max()
    )
    more = rng.choice(np.setdiff1d(np.arange(n), c), 9, replace=False)
    assert block.extend(more) == whole.extend(more) == 9
    B2 = sp.csr_matrix((np.ones(9), (np.arange(9), more)), shape=(9, n))
    np.testing.assert_allclose(
        block.row_compliance(B2[:, np.sort(more)], np.sort(more)),
        whole.row_compliance(B2[:, np.sort(more)], np.sort(more)),
        rtol=0,
        atol=1e-12 * scale,
    )
    with pytest.raises(ValueError, match="couples"):
        BlockCompliance(
            K + sp.csr_matrix(([1e-3], ([0], [n - 1])), shape=(n, n)), c, [(0, n1), (n1, n)], "superlu"
        )
