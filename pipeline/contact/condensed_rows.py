"""One linearisation of the ring's contact, condensed onto the contact rows.

With the stiffness K (cup springs included; Dirichlet DOFs D removed) factorised once,
the displacement for contact forces lam on the rows g = g0 + B u and an output rotation
theta is

    u = u_a + theta u_b + K^-1 B^T lam,

u_a, u_b the responses to the fixed loads and to a unit output rotation.  The gaps are
g = q + theta b + C lam with q = g0 + B u_a, b = B u_b and C = B_c G B_c^T (G the
compliance on the row DOFs, :class:`pipeline.contact.compliance.Compliance`).  The output
torque is affine in (u, theta); its part in lam is -b^T lam (the cup springs' moment
of u = K^-1 B^T lam is -f_b^T K^-1 B^T lam = -(B u_b)^T lam; for a prescribed bore u_b is
the rigid rotation and the bore reaction's moment balances the contact forces', the same
-b^T lam), so the torque condition reads A + S theta - b^T lam = T.  theta is kept as
one more unknown, bordering the condensed system with the column b (the "extra column"
of the output rotation): eliminating it instead would divide by S, the torsional
stiffness of the ring without contact, which vanishes when the ring is held only by
the teeth and the cup (a free rotation).  Bilateral rows (a prescribed radial bore) are
always active with multipliers of either sign; the unilateral rows follow the
primal-dual active-set rule (:func:`bordered_pdas`).
The full displacement costs one back-solve (for the root stresses and the next
linearisation's search).
"""

from __future__ import annotations

import logging
import time

import numpy as np

from pipeline.contact.active_set import ActiveSetResult
from pipeline.contact.compliance import Compliance
from pipeline.contact.lcp import ContactError, solve_lcp
from pipeline.contact.rows import ContactRows

logger = logging.getLogger(__name__)


def solve_rows_condensed(
    comp: Compliance,
    fpos: np.ndarray,
    rows: ContactRows,
    u_a: np.ndarray,
    u_b: np.ndarray,
    *,
    equal: ContactRows | None = None,
    torque=None,
    target: float = 0.0,
    active0: np.ndarray | None = None,
    gap_tol_mm: float = 0.0,
    max_iter: int = 60,
) -> ActiveSetResult:
    """Solve one linearisation: unilateral ``rows`` (and bilateral ``equal``).

    ``fpos`` maps a full DOF to its free index (-1 on Dirichlet DOFs); ``u_a``, ``u_b``
    full displacement vectors (N,) [mm]; ``torque(u, theta)`` the affine output torque
    functional; ``target`` its value; no ``torque``: theta = 0.
    """
    N = len(u_a)
    ne = 0 if equal is None else len(equal)
    allr = rows if ne == 0 else _join(equal, rows)
    B = allr.matrix(N)
    used = np.unique(B.indices)  # CSR: the column (DOF) indices
    if np.any(fpos[used] < 0):
        raise ContactError("a contact row acts on a Dirichlet DOF")
    comp.extend(fpos[used])
    C = comp.row_compliance(B[:, used], fpos[used])
    C = 0.5 * (C + C.T)
    q = allr.g0 + B @ u_a
    b = B @ u_b
    A = S = 0.0
    if torque is not None:
        A = torque(u_a, 0.0)
        S = torque(u_b, 1.0) - torque(np.zeros(N), 0.0)
    t_lcp = time.perf_counter()
    try:
        lam, theta, iters = bordered_pdas(
            C,
            q,
            ne,
            b if torque is not None else None,
            S,
            target - A,
            active0=active0,
            gap_tol=gap_tol_mm,
            max_iter=max_iter,
        )
    except ContactError as err:
        # The full-step PDAS is not globally convergent (a large change of the active
        # set, e.g. from no load to the first torque, can cycle).  Without bilateral
        # rows and with a ring that resists turning on its own (S > 0: the cup
        # springs), theta = (target - A + b^T lam) / S eliminates the torque row and
        # leaves an LCP with the SPD matrix C + b b^T / S, which
        # :func:`pipeline.contact.lcp.solve_lcp` solves (PDAS from the same start,
        # then NNLS, which converges for any SPD matrix).
        if ne or (torque is not None and not S > 0):
            raise
        logger.info("%s; eliminating the torque row and solving the LCP (PDAS, then NNLS)", err)
        if torque is None:
            res = solve_lcp(C, q, active0=active0, max_iter=max_iter, gap_tol=gap_tol_mm)
            lam, theta = res.lam, 0.0
        else:
            Cp = C + np.outer(b, b) / S
            rhs_t = target - A
            res = solve_lcp(Cp, q + b * rhs_t / S, active0=active0, max_iter=max_iter, gap_tol=gap_tol_mm)
            lam = res.lam
            theta = float((rhs_t + b @ lam) / S)
        iters = max_iter + res.iterations
    t_lcp = time.perf_counter() - t_lcp
    # the full displacement: one back-solve with the contact forces
    rhs = np.zeros(int(np.sum(fpos >= 0)))
    f = B.T @ lam
    free = fpos >= 0
    rhs[fpos[free]] = f[free]
    u = u_a + theta * u_b
    u[free] += comp.solve(rhs)[fpos[free]]
    lam_u = lam[ne:]
    gap = rows.g0 + rows.matrix(N) @ u
    active = lam_u > 0
    gap = np.where(active, 0.0, gap)
    return ActiveSetResult(
        u,
        lam_u,
        lam[:ne],
        gap,
        float(theta),
        active,
        iters,
        (int(active.sum()),),
        t_lcp,  # the PDAS on the condensed system only
    )


def _spd_solve(A: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """A^-1 rhs for the SPD condensed compliance of the active rows (Cholesky); an LU
    when round-off leaves it indefinite (two rows on one node with parallel normals)."""
    from scipy.linalg import LinAlgError, cho_factor, cho_solve

    try:
        return cho_solve(cho_factor(A, lower=True, check_finite=False), rhs, check_finite=False)
    except LinAlgError:
        return np.linalg.solve(A, rhs)


def _join(a: ContactRows, b: ContactRows) -> ContactRows:
    return ContactRows(
        *(np.concatenate([getattr(a, f), getattr(b, f)]) for f in ContactRows.__dataclass_fields__)
    )


def bordered_pdas(
    C: np.ndarray,
    q: np.ndarray,
    ne: int,
    b: np.ndarray | None,
    S: float,
    rhs_t: float,
    *,
    active0: np.ndarray | None = None,
    gap_tol: float = 0.0,
    max_iter: int = 60,
) -> tuple[np.ndarray, float, int]:
    """Primal-dual active set on g = q + C lam + theta b with the torque row.

    Rows ``[:ne]`` are bilateral (always active, any sign), the rest unilateral
    (lam >= 0, g >= 0, lam g = 0).  With ``b`` the output rotation theta is one more
    unknown and -b^T lam + S theta = ``rhs_t`` (the torque condition) one more
    equation: each iteration solves the bordered system

        [C_AA   b_A] [lam_A]   [ -q_A ]
        [b_A^T  -S ] [theta] = [-rhs_t]

    (symmetric, indefinite; S may vanish: a ring held only by contact turns freely
    without it).  The next active set is {lam > 0} on the active rows and
    {g < -gap_tol} on the others (Hintermueller, Ito & Kunisch 2002; with exact solves
    independent of the complementarity constant).  Converged when the set repeats;
    a repeated earlier set (a cycle) or ``max_iter`` raises :class:`ContactError`.
    Returns (lam, theta, iterations).
    """
    n = len(q)
    uni = np.arange(n) >= ne
    act = np.zeros(n, bool)
    act[~uni] = True
    if active0 is not None:
        act[uni] = np.asarray(active0, bool)
    else:
        act[uni] = q[uni] < 0
    if b is not None and not act[uni].any() and rhs_t != 0:
        # nothing touches to start with: the turn alone, theta = rhs_t / S, is singular
        # for a ring held only by contact (S ~ 0, round-off of either sign) and overshoots
        # by orders of magnitude, which can make the active set cycle; if that turn (in
        # the torque's direction, S >= 0) closes a row, start from the row it closes first
        d = np.sign(rhs_t)
        th = d * (abs(rhs_t / S) if S > 1e-9 * abs(rhs_t) else np.inf)
        shut = uni & (b * d < 0)
        if np.isfinite(th):
            shut &= q + th * b < -gap_tol
        cand = np.flatnonzero(shut)
        if len(cand):
            act[cand[np.argmin(q[cand] / np.abs(b[cand]))]] = True
    seen: set[bytes] = set()
    for it in range(1, max_iter + 1):
        idx = np.flatnonzero(act)
        lam = np.zeros(n)
        theta = 0.0
        if b is None:
            if len(idx):
                lam[idx] = _spd_solve(C[np.ix_(idx, idx)], -q[idx][:, None])[:, 0]
        else:
            # the bordered system by its Schur complement on theta: with C_AA SPD,
            # lam = y1 - theta y2 (C_AA y1 = -q_A, C_AA y2 = b_A) and
            # theta = (b_A^T y1 + rhs_t) / (b_A^T y2 + S); one Cholesky, half the work
            # of an LU of the indefinite bordered matrix
            k = len(idx)
            if k:
                y = _spd_solve(C[np.ix_(idx, idx)], np.column_stack([-q[idx], b[idx]]))
                den = float(b[idx] @ y[:, 1]) + S
                num = float(b[idx] @ y[:, 0] + rhs_t)
            else:
                den, num = S, float(rhs_t)
            if not den > 0:
                if num != 0:
                    raise ContactError(
                        "condensed contact: the output rotation is free (no active row turns with it, "
                        "no cup stiffness) but a torque is asked"
                    )
                den = 1.0
            theta = num / den
            if k:
                lam[idx] = y[:, 0] - theta * y[:, 1]
        gap = q + C @ lam + (theta * b if b is not None else 0.0)
        new = act.copy()
        new[uni] = np.where(act[uni], lam[uni] > 0, gap[uni] < -gap_tol)
        if np.array_equal(new, act):
            return lam, theta, it
        key = new.tobytes()
        if key in seen:
            raise ContactError(f"condensed contact active set cycles after {it} iterations")
        seen.add(key)
        act = new
    raise ContactError(f"condensed contact active set not converged in {max_iter} iterations")
