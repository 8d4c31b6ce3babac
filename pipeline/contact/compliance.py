"""The compliance of an SPD stiffness on a chosen, growing set of DOFs: G = (K^-1)_cc.

One sparse factorisation of K (the free system: Dirichlet DOFs removed) serves every
back-solve.  The dense block G on the DOFs c that contact rows can touch is built

- with PARDISO (``backend`` "pardiso" or "auto" with pypardiso present): from the
  Schur complement S = K_cc - K_ci K_ii^-1 K_ic that PARDISO returns from one
  factorisation with the rows c marked (``iparm(36) = 1``); G = S^-1 (dense Cholesky
  inverse).  K^-1 restricted to c is exactly the inverse of the Schur complement onto c,
  so this is the same G as |c| back-solves at about the cost of one more factorisation
  plus O(|c|^3) dense work;
- otherwise, or when DOFs are added later (:meth:`Compliance.extend`), by blocked
  multi-right-hand-side back-solves K^-1 E with E the unit columns of the new DOFs,
  keeping only the rows on c (memory |c| x block, not N x |c|).

Counts of factorisations and back-solve right-hand sides are kept for the cost report.
"""

from __future__ import annotations

import ctypes
import logging
import time

import numpy as np
import scipy.sparse as sp

from pipeline.errors import SolverError
from pipeline.fe.solve import available_backends, factorize

logger = logging.getLogger(__name__)

#: right-hand sides per blocked back-solve (memory N x BLOCK doubles: 64 -> 360 MB at 700 k DOFs)
BLOCK = 32


def _resolve(backend: str) -> str:
    if backend != "auto":
        return backend
    have = available_backends()
    return next(b for b in ("pardiso", "cholmod", "superlu") if b in have)


def pardiso_schur(K: sp.csr_matrix, dofs: np.ndarray) -> np.ndarray:
    """Dense Schur complement of the SPD ``K`` onto ``dofs`` (PARDISO iparm(36) = 1)."""
    from pipeline.fe.solve import _new_pardiso_solver, _sorted

    n = K.shape[0]
    s = _new_pardiso_solver("mmd")
    U = _sorted(sp.triu(K, format="csr"))
    s.perm = np.zeros(n, np.int32)
    s.perm[dofs] = 1
    s.set_iparm(36, 1)
    ns = len(dofs)
    x = np.zeros(ns * ns)
    b = np.zeros(n)
    err = ctypes.c_int32(0)
    ip, dp = ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_double)
    ia = U.indptr.astype(np.int32) + 1
    ja = U.indices.astype(np.int32) + 1

    def call(phase):
        s._mkl_pardiso(
            s.pt.ctypes.data_as(ctypes.POINTER(s._pt_type[0])),
            ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(2)),
            ctypes.byref(ctypes.c_int32(phase)),
            ctypes.byref(ctypes.c_int32(n)),
            U.data.ctypes.data_as(dp),
            ia.ctypes.data_as(ip),
            ja.ctypes.data_as(ip),
            s.perm.ctypes.data_as(ip),
            ctypes.byref(ctypes.c_int32(1)),
            s.iparm.ctypes.data_as(ip),
            ctypes.byref(ctypes.c_int32(0)),
            b.ctypes.data_as(dp),
            x.ctypes.data_as(dp),
            ctypes.byref(err),
        )

    try:
        call(12)
        if err.value != 0:
            raise SolverError(f"PARDISO Schur complement failed (error {err.value})")
    finally:
        err2 = err.value
        call(-1)  # release every internal buffer of this solver
        err.value = err2
    # PARDISO orders the Schur block by increasing original index
    order = np.argsort(np.argsort(dofs))
    S = x.reshape(ns, ns)[np.ix_(order, order)]
    return 0.5 * (S + S.T)


def _spd_inverse(S: np.ndarray) -> np.ndarray:
    """Inverse of a dense SPD matrix by LAPACK potrf + potri (n^3 flops, not the
    7/3 n^3 of solving against the identity)."""
    from scipy.linalg import lapack

    c, info = lapack.dpotrf(S, lower=True, clean=True, overwrite_a=False)
    if info != 0:
        raise SolverError(f"the condensed stiffness is not positive definite (potrf info {info})")
    inv, info = lapack.dpotri(c, lower=True, overwrite_c=True)
    if info != 0:
        raise SolverError(f"inverting the condensed stiffness failed (potri info {info})")
    # potri fills the lower triangle; mirror it in place, a block of rows at a time
    # (np.tril copies of the whole matrix cost seconds and twice its memory)
    n = inv.shape[0]
    for i0 in range(0, n, 512):
        i1 = min(i0 + 512, n)
        inv[i0:i1, i1:] = inv[i1:, i0:i1].T
        blk = inv[i0:i1, i0:i1]
        low = np.tril(blk)
        inv[i0:i1, i0:i1] = low + np.tril(low, -1).T
    # LAPACK hands back Fortran order; the matrix is symmetric, so its transpose is the
    # same matrix in C order (sparse @ dense products would copy a Fortran array)
    return inv.T if not inv.flags.c_contiguous else inv


class Compliance:
    """G = (K^-1)_cc of the SPD free-system stiffness ``K`` on the DOFs ``c`` (free numbering)."""

    def __init__(self, K: sp.spmatrix, dofs: np.ndarray, backend: str = "auto", schur: bool = True) -> None:
        self.K = sp.csr_matrix(K)
        self.backend = _resolve(backend)
        t0 = time.perf_counter()
        self.solve_fn = factorize(self.K, self.backend)
        self.factorizations = 1
        self.back_solves = 0
        self.seconds = {"factorize_s": time.perf_counter() - t0, "condense_s": 0.0, "back_solve_s": 0.0}
        self.dofs = np.zeros(0, np.int64)
        self.pos = -np.ones(self.K.shape[0], np.int64)
        self.G = np.zeros((0, 0))
        self._low_rank = None
        dofs = np.unique(np.asarray(dofs, np.int64))
        if len(dofs) and schur and self.backend == "pardiso":
            t0 = time.perf_counter()
            S = pardiso_schur(self.K, dofs)
            self.factorizations += 1
            self.seconds["schur_s"] = time.perf_counter() - t0
            self.G = _spd_inverse(S)
            self.seconds["dense_inverse_s"] = time.perf_counter() - t0 - self.seconds["schur_s"]
            self.dofs = dofs
            self.pos[dofs] = np.arange(len(dofs))
            self.seconds["condense_s"] += time.perf_counter() - t0
            logger.info(
                "compliance on %d DOFs from the Schur complement: %.1f s", len(dofs), time.perf_counter() - t0
            )
        else:
            self.extend(dofs)

    def add_low_rank(self, U: sp.spmatrix, c: np.ndarray) -> None:
        """Make this the compliance of K + U diag(c) U^T (Woodbury), U's rows all in c.

        With A = U^T K^-1 U (= U_c^T G U_c, from G) and M = (I + diag(c) A)^-1 diag(c)
        (symmetric), (K + U C U^T)^-1 = K^-1 - K^-1 U M U^T K^-1: G takes the change at
        once, and each later solve is K^-1 (f - U M U^T K^-1 f), two back-solves of the
        one factorisation.  Used by the cup's modal edge stiffness (dense over the bore,
        low rank), which would make the sparse factorisation dense.  Once only.
        """
        if self._low_rank is not None:
            raise ValueError("add_low_rank: a low-rank term is already there")
        U = sp.csr_matrix(U)
        c = np.asarray(c, float)
        sup = np.unique(sp.coo_matrix(U).row)
        pos = self.pos[sup]
        if np.any(pos < 0):
            raise ValueError("add_low_rank: U has rows outside the condensed set")
        Us = U[sup].toarray()
        GU = self.G[:, pos] @ Us
        A = Us.T @ GU[pos]
        M = np.linalg.solve(np.eye(len(c)) + c[:, None] * A, np.diag(c))
        M = 0.5 * (M + M.T)
        self.G = self.G - GU @ M @ GU.T
        self.G = 0.5 * (self.G + self.G.T)
        self._low_rank = (U, M)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K^-1 rhs (vector or matrix), counted."""
        t0 = time.perf_counter()
        x = np.asarray(self.solve_fn(rhs))
        low = self._low_rank
        if low is not None:
            U, M = low
            x = np.asarray(self.solve_fn(rhs - U @ (M @ (U.T @ x))))
        self.back_solves += 1 if rhs.ndim == 1 else rhs.shape[1]
        self.seconds["back_solve_s"] += time.perf_counter() - t0
        return x.reshape(rhs.shape)

    def extend(self, dofs: np.ndarray) -> int:
        """Add the DOFs not yet in c (blocked back-solves); returns how many were added."""
        new = np.unique(np.asarray(dofs, np.int64))
        new = new[self.pos[new] < 0]
        if not len(new):
            return 0
        t0 = time.perf_counter()
        n_old, n_new = len(self.dofs), len(new)
        all_dofs = np.concatenate([self.dofs, new])
        cross = np.zeros((n_old + n_new, n_new))
        n = self.K.shape[0]
        for j0 in range(0, n_new, BLOCK):
            cols = new[j0 : j0 + BLOCK]
            E = np.zeros((n, len(cols)))
            E[cols, np.arange(len(cols))] = 1.0
            X = self.solve(E)
            cross[:, j0 : j0 + len(cols)] = X[all_dofs]
        G = np.empty((n_old + n_new, n_old + n_new))
        G[:n_old, :n_old] = self.G
        G[:, n_old:] = cross
        G[n_old:, :n_old] = cross[:n_old].T
        G[n_old:, n_old:] = 0.5 * (cross[n_old:] + cross[n_old:].T)
        self.G, self.dofs = G, all_dofs
        self.pos[new] = np.arange(n_old, n_old + n_new)
        self.seconds["condense_s"] += time.perf_counter() - t0
        logger.info("compliance extended by %d DOFs (now %d)", n_new, len(all_dofs))
        return n_new

    def row_compliance(self, B: sp.spmatrix, dofs: np.ndarray) -> np.ndarray:
        """C = B G B^T for rows ``B`` whose columns are the free DOFs ``dofs`` (all in c).

        B's columns are renumbered to G's order, so the product runs against the whole
        of G without copying the block on ``dofs`` (hundreds of MB on the default ring)."""
        pos = self.pos[np.asarray(dofs, np.int64)]
        if np.any(pos < 0):
            raise ValueError("row_compliance: DOFs outside the condensed set")
        Bu = sp.coo_matrix(B)
        Bc = sp.csr_matrix((Bu.data, (Bu.row, pos[Bu.col])), shape=(B.shape[0], len(self.dofs)))
        BG = np.asarray(Bc @ self.G)  # G is C-ordered: no copy of it here
        return np.asarray(Bc @ np.ascontiguousarray(BG.T))

    def restricted(self, dofs: np.ndarray) -> np.ndarray:
        """G on ``dofs`` (all already in c), in the given order."""
        p = self.pos[np.asarray(dofs, np.int64)]
        if np.any(p < 0):
            raise ValueError("restricted: DOFs outside the condensed set")
        return self.G[np.ix_(p, p)]


class BlockCompliance:
    """The compliance of a block-diagonal stiffness (bodies that touch only through contact
    rows: the flexspline ring and an elastic circular spline), one :class:`Compliance`
    per block.  K^-1 is block diagonal, so each block's dense G is condensed and inverted
    on its own (the cost is the sum of the blocks' cubes, not the cube of their sum) and
    B G B^T is the sum of the blocks' terms.  ``bounds`` are the blocks' free-DOF ranges
    [lo, hi) in order, covering 0..n."""

    def __init__(self, K: sp.spmatrix, dofs: np.ndarray, bounds, backend: str = "auto") -> None:
        K = sp.csr_matrix(K)
        dofs = np.unique(np.asarray(dofs, np.int64))
        self.bounds = [(int(lo), int(hi)) for lo, hi in bounds]
        if self.bounds[0][0] != 0 or self.bounds[-1][1] != K.shape[0]:
            raise ValueError("BlockCompliance: the blocks must cover the system")
        for (lo, hi), (lo2, _) in zip(self.bounds[:-1], self.bounds[1:], strict=True):
            if hi != lo2:
                raise ValueError("BlockCompliance: the blocks must be contiguous")
            if K[lo:hi, hi:].nnz:
                raise ValueError("BlockCompliance: the stiffness couples two blocks")
        self.blocks = [
            Compliance(K[lo:hi, lo:hi], dofs[(dofs >= lo) & (dofs < hi)] - lo, backend)
            for lo, hi in self.bounds
        ]

    @property
    def dofs(self) -> np.ndarray:
        return np.concatenate([b.dofs + lo for b, (lo, _) in zip(self.blocks, self.bounds, strict=True)])

    @property
    def factorizations(self) -> int:
        return sum(b.factorizations for b in self.blocks)

    @property
    def back_solves(self) -> int:
        return sum(b.back_solves for b in self.blocks)

    @property
    def seconds(self) -> dict:
        out: dict = {}
        for b in self.blocks:
            for k, v in b.seconds.items():
                out[k] = out.get(k, 0.0) + v
        return out

    def _split(self, dofs: np.ndarray):
        dofs = np.asarray(dofs, np.int64)
        for b, (lo, hi) in zip(self.blocks, self.bounds, strict=True):
            sel = (dofs >= lo) & (dofs < hi)
            yield b, lo, sel

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x = np.empty_like(np.asarray(rhs, float))
        for b, (lo, hi) in zip(self.blocks, self.bounds, strict=True):
            x[lo:hi] = b.solve(rhs[lo:hi])
        return x

    def add_low_rank(self, U: sp.spmatrix, c: np.ndarray) -> None:
        """:meth:`Compliance.add_low_rank` on the one block that holds all of U's rows."""
        rows = np.unique(sp.coo_matrix(U).row)
        for b, (lo, hi) in zip(self.blocks, self.bounds, strict=True):
            if len(rows) and rows.min() >= lo and rows.max() < hi:
                b.add_low_rank(sp.csr_matrix(U)[lo:hi], c)
                return
        raise ValueError("add_low_rank: U's rows span more than one block")

    def extend(self, dofs: np.ndarray) -> int:
        return sum(b.extend(np.asarray(dofs)[sel] - lo) for b, lo, sel in self._split(dofs))

    def row_compliance(self, B: sp.spmatrix, dofs: np.ndarray) -> np.ndarray:
        B = sp.csc_matrix(B)
        C = np.zeros((B.shape[0], B.shape[0]))
        for b, lo, sel in self._split(dofs):
            if sel.any():
                C += b.row_compliance(B[:, np.flatnonzero(sel)], np.asarray(dofs)[sel] - lo)
        return C
