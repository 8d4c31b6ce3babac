"""The compliance of an SPD stiffness on a chosen, growing set of DOFs: G = (K^-1)_ww.

One sparse factorisation of K (the free system: Dirichlet DOFs removed) serves every
back-solve.  The dense block G on the DOFs w that contact rows touch is built

- with PARDISO (``backend`` "pardiso" or "auto" with pypardiso present): from the
  Schur complement S = K_cc - K_ci K_ii^-1 K_ic onto a condensed set c (the DOFs rows
  may touch) that PARDISO returns from one factorisation with the rows c marked
  (``iparm(36) = 1``), and its dense Cholesky factor S = L L^T.  K^-1 restricted to c
  is exactly S^-1, so this is the same G as |c| back-solves at about the cost of one
  more factorisation plus O(|c|^3) dense work.  G is formed up front only on the DOFs
  likely to be touched (``first``, ordered last in S: the inverse of L's trailing
  block); any other DOF of c gets its rows from two dense triangular solves with L
  when it is first touched;
- otherwise, and for DOFs outside c (:meth:`Compliance.extend`), by blocked
  multi-right-hand-side back-solves K^-1 E with E the unit columns of the new DOFs,
  keeping only the rows on w (memory |w| x block, not N x |w|).

Counts of factorisations, back-solve and dense-solve right-hand sides are kept for the
cost report.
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


def pardiso_schur(K: sp.csr_matrix, dofs: np.ndarray, symmetric: bool = True) -> np.ndarray:
    """Dense Schur complement of the SPD ``K`` onto ``dofs`` (PARDISO iparm(36) = 1), in
    the order of ``dofs``; ``symmetric=False`` skips the symmetrisation of its round-off
    (seconds on a 9000-DOF block) for callers that read one triangle only."""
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
    S = x.reshape(ns, ns)
    if not np.array_equal(order, np.arange(ns)):
        S = S[np.ix_(order, order)]
    if not symmetric:
        return S
    return 0.5 * (S + S.T)


def _mirror_lower(inv: np.ndarray) -> np.ndarray:
    """The symmetric matrix whose lower triangle potri filled, in C order."""
    # mirror it in place, a block of rows at a time (np.tril copies of the whole matrix
    # cost seconds and twice its memory)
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


def _cholesky(S: np.ndarray, overwrite: bool = False) -> np.ndarray:
    """Lower Cholesky factor of a dense SPD matrix (LAPACK potrf, Fortran order), read
    from S's lower triangle.  ``overwrite``: S may be destroyed; a C-ordered S is then
    factorised through its transpose (the same symmetric matrix in Fortran order, its
    lower triangle S's upper one), so no copy is made."""
    from scipy.linalg import lapack

    if overwrite and S.flags.c_contiguous:
        c, info = lapack.dpotrf(S.T, lower=True, clean=True, overwrite_a=True)
    else:
        c, info = lapack.dpotrf(S, lower=True, clean=True, overwrite_a=overwrite)
    if info != 0:
        raise SolverError(f"the condensed stiffness is not positive definite (potrf info {info})")
    return c


def _trailing_inverse(L: np.ndarray, k: int) -> np.ndarray:
    """(S^-1) on the last ``k`` positions of S = L L^T, from L alone.

    L^-1 is lower triangular, so (S^-1)_tt = (L^-T L^-1)_tt = (L_tt L_tt^T)^-1: potri
    on the trailing k x k block of the factor (2/3 k^3 flops instead of 2/3 n^3 for the
    whole inverse; LAPACK's potri is also slower per flop than potrf)."""
    from scipy.linalg import lapack

    n = L.shape[0]
    if k == 0:
        return np.zeros((0, 0))
    Ltt = np.array(L[n - k :, n - k :], order="F")
    inv, info = lapack.dpotri(Ltt, lower=True, overwrite_c=True)
    if info != 0:
        raise SolverError(f"inverting the condensed stiffness failed (potri info {info})")
    return _mirror_lower(inv)


class Compliance:
    """G = (K^-1)_ww of the SPD free-system stiffness ``K`` on a working set of DOFs w
    (free numbering), grown on demand by :meth:`extend`.

    With PARDISO the DOFs ``dofs`` (the condensed set c) are condensed at once: the
    Schur complement S onto c and its dense Cholesky factor L.  G is formed up front only
    on ``first`` (a subset of c; default all of c), ordered last in S so that G there is
    the inverse of L's trailing block; a DOF of c outside ``first`` gets its rows of G
    when :meth:`extend` asks for it, from two dense triangular solves with L (about
    2 |c|^2 flops, milliseconds, against a sparse back-solve of the whole ring's factor
    at about 0.1 s a DOF).  DOFs outside c are added by sparse back-solves.  Without
    PARDISO (or ``schur=False``) G on ``dofs`` comes from blocked back-solves.
    """

    def __init__(
        self,
        K: sp.spmatrix,
        dofs: np.ndarray,
        backend: str = "auto",
        schur: bool = True,
        first: np.ndarray | None = None,
    ) -> None:
        self.K = sp.csr_matrix(K)
        self.backend = _resolve(backend)
        n = self.K.shape[0]
        t0 = time.perf_counter()
        self.solve_fn = factorize(self.K, self.backend)
        self.factorizations = 1
        self.back_solves = 0
        self.dense_solves = 0
        self.seconds = {"factorize_s": time.perf_counter() - t0, "condense_s": 0.0, "back_solve_s": 0.0}
        self.dofs = np.zeros(0, np.int64)  # the working set w, in G's order
        self.pos = -np.ones(n, np.int64)  # DOF -> its row of G (-1: not in w)
        self.G = np.zeros((0, 0))
        self._low_rank = None
        # the condensed set (Schur path): c in S's order, DOF -> its position there, the factor
        self._c = np.zeros(0, np.int64)
        self._cidx = -np.ones(n, np.int64)
        self._L = None
        self._Uc, self._GU_c = None, None  # the low-rank term's U and K^-1 U on c (S's order)
        # DOFs outside c added by back-solves, DOF -> its position among them, and their
        # K^-1 columns on c (S's order) and on each other
        self._out = np.zeros(0, np.int64)
        self._opos = -np.ones(n, np.int64)
        self._X_out = np.zeros((0, 0))
        dofs = np.unique(np.asarray(dofs, np.int64))
        if len(dofs) and schur and self.backend == "pardiso":
            first = dofs if first is None else np.intersect1d(np.asarray(first, np.int64), dofs)
            later = np.setdiff1d(dofs, first)
            order = np.concatenate([later, first])
            t0 = time.perf_counter()
            S = pardiso_schur(self.K, order, symmetric=False)  # potrf reads one triangle
            self.factorizations += 1
            self.seconds["schur_s"] = time.perf_counter() - t0
            t1 = time.perf_counter()
            self._L = _cholesky(S, overwrite=True)
            del S
            self._c = order
            self._cidx[order] = np.arange(len(order))
            self._X_out = np.zeros((len(order), 0))
            self.G = _trailing_inverse(self._L, len(first))
            self.seconds["dense_inverse_s"] = time.perf_counter() - t1
            self.dofs = first
            self.pos[first] = np.arange(len(first))
            self.seconds["condense_s"] += time.perf_counter() - t0
            self.seconds["dense_solve_s"] = 0.0
            logger.info(
                "compliance: %d DOFs condensed (Schur complement), G formed on %d of them: %.1f s",
                len(dofs),
                len(first),
                time.perf_counter() - t0,
            )
        else:
            self.extend(dofs)

    @property
    def condensed_dofs(self) -> int:
        """DOFs condensed so far: the Schur set and those added by back-solves."""
        return len(self._c) + len(self._out) if self._L is not None else len(self.dofs)

    def add_low_rank(self, U: sp.spmatrix, c: np.ndarray) -> None:
        """Make this the compliance of K + U diag(c) U^T (Woodbury), U's rows all in c.

        With A = U^T K^-1 U and M = (I + diag(c) A)^-1 diag(c) (symmetric),
        (K + U C U^T)^-1 = K^-1 - K^-1 U M U^T K^-1: G takes the change at once (and
        every row :meth:`extend` adds later), and each later solve is
        K^-1 (f - U M U^T K^-1 f), two back-solves of the one factorisation.  Used by the
        cup's modal edge stiffness (dense over the bore, low rank), which would make the
        sparse factorisation dense.  Once only.
        """
        if self._low_rank is not None:
            raise ValueError("add_low_rank: a low-rank term is already there")
        U = sp.csr_matrix(U)
        c = np.asarray(c, float)
        sup = np.unique(sp.coo_matrix(U).row)
        Us = U[sup].toarray()
        if self._L is not None:
            if np.any(self._cidx[sup] < 0):
                raise ValueError("add_low_rank: U has rows outside the condensed set")
            self._Uc = np.zeros((len(self._c), U.shape[1]))
            self._Uc[self._cidx[sup]] = Us
            self._GU_c = self._dense_solve(self._Uc)  # K^-1 U on c: U lives on c
            A = self._Uc.T @ self._GU_c
            GU = self._gu(self.dofs)
        else:
            pos = self.pos[sup]
            if np.any(pos < 0):
                raise ValueError("add_low_rank: U has rows outside the condensed set")
            GU = self.G[:, pos] @ Us
            A = Us.T @ GU[pos]
        M = np.linalg.solve(np.eye(len(c)) + c[:, None] * A, np.diag(c))
        M = 0.5 * (M + M.T)
        self.G = self.G - GU @ M @ GU.T
        self.G = 0.5 * (self.G + self.G.T)
        self._low_rank = (U, M)

    def _dense_solve(self, R: np.ndarray) -> np.ndarray:
        """S^-1 R for R on c in S's order (two triangular solves with L), counted."""
        from scipy.linalg import lapack

        t0 = time.perf_counter()
        X, info = lapack.dpotrs(self._L, R, lower=True)
        if info != 0:
            raise SolverError(f"the condensed solve failed (potrs info {info})")
        self.dense_solves += R.shape[1]
        self.seconds["dense_solve_s"] += time.perf_counter() - t0
        return X

    def solve(self, rhs: np.ndarray, *, low_rank: bool = True) -> np.ndarray:
        """K^-1 rhs (vector or matrix), counted; with the low-rank term unless ``low_rank``
        is False."""
        t0 = time.perf_counter()
        x = np.asarray(self.solve_fn(rhs))
        low = self._low_rank if low_rank else None
        if low is not None:
            U, M = low
            x = np.asarray(self.solve_fn(rhs - U @ (M @ (U.T @ x))))
        self.back_solves += 1 if rhs.ndim == 1 else rhs.shape[1]
        self.seconds["back_solve_s"] += time.perf_counter() - t0
        return x.reshape(rhs.shape)

    def extend(self, dofs: np.ndarray) -> int:
        """Add the DOFs not yet in w; returns how many were added."""
        new = np.unique(np.asarray(dofs, np.int64))
        new = new[self.pos[new] < 0]
        if not len(new):
            return 0
        t0 = time.perf_counter()
        n_old, n_new = len(self.dofs), len(new)
        all_dofs = np.concatenate([self.dofs, new])
        cross = self._columns(new, all_dofs) if self._L is not None else self._back_solved(new, all_dofs)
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

    def _back_solved(self, new: np.ndarray, rows: np.ndarray, *, low_rank: bool = True) -> np.ndarray:
        """K^-1[rows, new] by blocked sparse back-solves of the unit columns of ``new``
        (with the low-rank term unless ``low_rank`` is False)."""
        cross = np.zeros((len(rows), len(new)))
        n = self.K.shape[0]
        for j0 in range(0, len(new), BLOCK):
            cols = new[j0 : j0 + BLOCK]
            E = np.zeros((n, len(cols)))
            E[cols, np.arange(len(cols))] = 1.0
            cross[:, j0 : j0 + len(cols)] = self.solve(E, low_rank=low_rank)[rows]
        return cross

    def _columns(self, new: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """G[rows, new] on the Schur path: DOFs of c by dense solves with L, the others by
        sparse back-solves of K (kept on c for later rows); the low-rank term applied."""
        nc = self._L.shape[0]
        cidx = self._cidx
        out = new[cidx[new] < 0]
        if len(out):  # K^-1 columns of the new outside DOFs, on c and on every outside DOF
            # rows: c (S's order), earlier outside DOFs, new ones
            X_new = self._back_solved(out, np.concatenate([self._c, self._out, out]), low_rank=False)
            n_prev = len(self._out)
            X_prev = np.zeros((nc + n_prev + len(out), n_prev))
            X_prev[: nc + n_prev] = self._X_out
            X_prev[nc + n_prev :] = X_new[nc : nc + n_prev].T  # symmetry: G0[new, prev]
            self._X_out = np.hstack([X_prev, X_new])
            self._opos[out] = np.arange(n_prev, n_prev + len(out))
            self._out = np.concatenate([self._out, out])
        # G0 (no low-rank term) on rows x new, by each row's and column's kind
        opos = self._opos
        cross = np.zeros((len(rows), len(new)))
        rc, ro = cidx[rows] >= 0, opos[rows] >= 0
        cc, co = cidx[new] >= 0, opos[new] >= 0
        if cc.any():
            R = np.zeros((nc, int(cc.sum())))
            R[cidx[new[cc]], np.arange(int(cc.sum()))] = 1.0
            Y = self._dense_solve(R)  # S^-1 on c
            cross[np.ix_(rc, cc)] = Y[cidx[rows[rc]]]
            # outside rows against c columns: G0[o, c] = X_out[c, o]^T
            cross[np.ix_(ro, cc)] = self._X_out[cidx[new[cc]]][:, opos[rows[ro]]].T
        if co.any():
            at = np.where(rc, cidx[rows], nc + opos[rows])[rc | ro]  # each row's row of X_out
            cross[np.ix_(rc | ro, co)] = self._X_out[at][:, opos[new[co]]]
        low = self._low_rank
        if low is not None:
            _, M = low
            cross -= self._gu(rows) @ M @ self._gu(new).T
        return cross

    def _gu(self, dofs: np.ndarray) -> np.ndarray:
        """Rows of K^-1 U (the low-rank term's columns) at ``dofs`` (in c or added)."""
        cidx = self._cidx
        out = np.zeros((len(dofs), self._GU_c.shape[1]))
        rc = cidx[dofs] >= 0
        out[rc] = self._GU_c[cidx[dofs[rc]]]
        if (~rc).any():  # G0[o, c] U_c = X_out[c, o]^T U_c
            out[~rc] = self._X_out[: len(self._c)][:, self._opos[dofs[~rc]]].T @ self._Uc
        return out

    def row_compliance(self, B: sp.spmatrix, dofs: np.ndarray) -> np.ndarray:
        """C = B G B^T for rows ``B`` whose columns are the free DOFs ``dofs`` (all in w).

        B's columns are renumbered to G's order, so the product runs against the whole
        of G without copying the block on ``dofs`` (hundreds of MB on the default ring)."""
        pos = self.pos[np.asarray(dofs, np.int64)]
        if np.any(pos < 0):
            raise ValueError("row_compliance: DOFs outside the condensed set")
        Bu = sp.coo_matrix(B)
        Bc = sp.csr_matrix((Bu.data, (Bu.row, pos[Bu.col])), shape=(B.shape[0], len(self.dofs)))
        BG = np.asarray(Bc @ self.G)  # G is C-ordered: no copy of it here
        # dense @ sparse^T: no transposed copy of BG (0.13 s against 0.18 s for 2500 rows
        # on 5500 DOFs)
        return np.asarray(BG @ Bc.T)

    def restricted(self, dofs: np.ndarray) -> np.ndarray:
        """G on ``dofs`` (all already in w), in the given order."""
        p = self.pos[np.asarray(dofs, np.int64)]
        if np.any(p < 0):
            raise ValueError("restricted: DOFs outside the condensed set")
        return self.G[np.ix_(p, p)]


def _summed(name: str) -> property:
    """A count of :class:`BlockCompliance`: the blocks' counts summed."""
    return property(
        lambda self: sum(getattr(b, name) for b in self.blocks), doc=f"{name}, summed over the blocks"
    )


class BlockCompliance:
    """The compliance of a block-diagonal stiffness (bodies that touch only through contact
    rows: the flexspline ring and an elastic circular spline), one :class:`Compliance`
    per block.  K^-1 is block diagonal, so each block's dense G is condensed and inverted
    on its own (the cost is the sum of the blocks' cubes, not the cube of their sum) and
    B G B^T is the sum of the blocks' terms.  ``bounds`` are the blocks' free-DOF ranges
    [lo, hi) in order, covering 0..n."""

    def __init__(
        self, K: sp.spmatrix, dofs: np.ndarray, bounds, backend: str = "auto", first: np.ndarray | None = None
    ) -> None:
        K = sp.csr_matrix(K)
        dofs = np.unique(np.asarray(dofs, np.int64))
        first = dofs if first is None else np.asarray(first, np.int64)
        self.bounds = [(int(lo), int(hi)) for lo, hi in bounds]
        if self.bounds[0][0] != 0 or self.bounds[-1][1] != K.shape[0]:
            raise ValueError("BlockCompliance: the blocks must cover the system")
        for (lo, hi), (lo2, _) in zip(self.bounds[:-1], self.bounds[1:], strict=True):
            if hi != lo2:
                raise ValueError("BlockCompliance: the blocks must be contiguous")
            if K[lo:hi, hi:].nnz:
                raise ValueError("BlockCompliance: the stiffness couples two blocks")
        self.blocks = [
            Compliance(
                K[lo:hi, lo:hi],
                dofs[(dofs >= lo) & (dofs < hi)] - lo,
                backend,
                first=first[(first >= lo) & (first < hi)] - lo,
            )
            for lo, hi in self.bounds
        ]

    @property
    def dofs(self) -> np.ndarray:
        return np.concatenate([b.dofs + lo for b, (lo, _) in zip(self.blocks, self.bounds, strict=True)])

    condensed_dofs = _summed("condensed_dofs")
    dense_solves = _summed("dense_solves")
    factorizations = _summed("factorizations")
    back_solves = _summed("back_solves")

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
