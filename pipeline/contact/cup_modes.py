"""The cup's tangential edge stiffness per wave number, from finite-element models of the cup wall.

The 2D ring stands in for the cup with tangential bore springs (:mod:`pipeline.contact.cup`)
whose line stiffness is that of a uniform twist for every tangential pattern of the bore.
Whether a real cup resists a pattern of n waves round its open end more or less stiffly
than a uniform twist is measured here, on the cup wall alone: a thin cylinder of mean
radius R, wall h and length L (linear elastic, small strain), clamped at the diaphragm
end (x = 0), its open end (x = L) given the tangential displacement

    u_theta(r, theta) = V (r / R) sin(n theta)         (n = 0: u_theta = V r / R)

with the radial and axial motion of the open end free (the cup adds no radial restraint
to the rim, as in the 2D stand-in).  The edge stiffness is the amplitude of the edge's
shear flow per unit displacement amplitude, from the strain energy W of the solution:

    k_n = 2 W / (c_n R V^2)  [N / mm^2],  c_0 = 2 pi, c_n = pi (n >= 1).

References it is checked against (tests/unit/test_cup_modes.py): n = 0, the tube in
torsion, k_0 = G J / (2 pi R^3 L) with J = pi (R_o^4 - R_i^4) / 2, exact; n = 1, the
Timoshenko cantilever tube with its end free to rotate, 1 / k_1 = pi R (L^3 / (3 E I) +
L / (kappa G A)), I = pi R^3 h, A = 2 pi R h, kappa = 1/2; and for n >= 2 the membrane
solution of the same problem (N_theta = 0, the end's N_x = 0), 1 / k_n = L / (G h) +
n^2 L^3 / (3 E h R^2), which the wall's bending stiffens as n grows.

Two discretisations of the same problem: :func:`cup_edge_stiffness`, 27-node hexahedra
(quadratic geometry on the exact cylinder), ``n_theta`` round, ``n_x`` along (graded towards
both ends) and ``n_r`` through the wall; and :func:`cup_edge_stiffness_fourier`, one 2D
meridian model per wave number (the pattern is a single harmonic of an axisymmetric body, so
the theta dependence is exact), which the run uses.  The two agree to 3e-4 for n <= 24 at
192 hexahedra round on the same meridian mesh, and their difference shrinks as the
hexahedra round do (4.7e-3 at 96); the 3D model stays as the independent check.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementHex2, MeshHex, MeshHex2
from skfem.models.elasticity import lame_parameters

from pipeline.fe.solve import factorize


def _cylinder_mesh(radius_mm: float, wall_mm: float, length_mm: float, n_theta: int, n_x: int, n_r: int):
    """Periodic hexahedral mesh of the tube, quadratic nodes placed on the exact cylinder."""
    s = np.linspace(0.0, 1.0, n_x + 1)
    xs = length_mm * (0.5 - 0.5 * np.cos(np.pi * s))  # graded towards both ends
    rs = np.linspace(radius_mm - wall_mm / 2, radius_mm + wall_mm / 2, n_r + 1)
    it, ir, ix = np.meshgrid(np.arange(n_theta), np.arange(n_r + 1), np.arange(n_x + 1), indexing="ij")

    def node(a, b, c):
        return (np.mod(a, n_theta) * (n_r + 1) + b) * (n_x + 1) + c

    th = 2 * np.pi * it.ravel() / n_theta
    p = np.vstack([rs[ir.ravel()] * np.cos(th), rs[ir.ravel()] * np.sin(th), xs[ix.ravel()]])
    a, b, c = np.meshgrid(np.arange(n_theta), np.arange(n_r), np.arange(n_x), indexing="ij")
    a, b, c = a.ravel(), b.ravel(), c.ravel()
    # skfem's hexahedron vertex order (MeshHex.init_tensor) in (r, theta, x), a right-handed frame
    offsets = ((0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1))
    t = np.vstack([node(a + dt, b + dr, c + dx) for dr, dt, dx in offsets])
    m1 = MeshHex(p, t, sort_t=False)
    m2 = MeshHex2.from_mesh(m1)
    d = m2.doflocs.copy()
    # from_mesh puts the mid nodes on the facets; move each on to its radius
    # (the mean of its element's vertex radii in r) at its angle
    r_now = np.hypot(d[0], d[1])
    phi = np.arctan2(d[1], d[0])
    step = 2 * np.pi / n_theta
    half = np.abs(np.mod(phi / (step / 2) + 0.5, 2.0) - 0.5) > 0.25  # odd half-steps
    r_new = np.where(half, r_now / np.cos(step / 2), r_now)
    # face/centre nodes of a radial-circumferential face lie half-way in r too: r_now already
    # averages the two radii before the chord factor, so dividing restores the arc
    d[0], d[1] = r_new * np.cos(phi), r_new * np.sin(phi)
    return MeshHex2(d, m2.t, sort_t=False)


def _elasticity_blocks(basis: Basis, E_mpa: float, nu: float) -> sp.csr_matrix:
    """Isotropic stiffness of a scalar basis's three displacement components, block-ordered.

    The unknowns are (u_x on every node, u_y, u_z).  With A_ab = int d_a phi_j d_b phi_i
    (row i the test function, column j the trial function), the block of test component i
    and trial component k of lambda div u div v + 2 mu eps(u) : eps(v) is
    lambda A_ki + mu delta_ik sum_j A_jj + mu A_ik.  This is skfem's ``linear_elasticity``
    assembled with batched matrix products instead of 81 x 81 kernel calls (the same matrix:
    tests/unit/test_cup_modes.py).
    """
    lam, mu = lame_parameters(E_mpa, nu)
    G = np.array([basis.basis[i][0].grad for i in range(basis.Nbfun)])  # (nb, 3, nel, nq)
    dx = basis.dx  # (nel, nq)
    dofs = basis.element_dofs  # (nb, nel)
    n = basis.N
    rows = np.broadcast_to(dofs[:, None, :], (basis.Nbfun, basis.Nbfun, dofs.shape[1])).ravel()
    cols = np.broadcast_to(dofs[None, :, :], (basis.Nbfun, basis.Nbfun, dofs.shape[1])).ravel()
    Gt = np.ascontiguousarray(G.transpose(1, 2, 0, 3))  # (3, nel, nb, nq)
    A = [[None] * 3 for _ in range(3)]
    for a in range(3):
        for b in range(3):
            # local[e, i, j] = sum_q G_b[e, i, q] dx[e, q] G_a[e, j, q]: batched BLAS products
            local = np.matmul(Gt[b] * dx[:, None, :], Gt[a].transpose(0, 2, 1))
            A[a][b] = sp.coo_matrix((local.transpose(1, 2, 0).ravel(), (rows, cols)), shape=(n, n)).tocsr()
    trace = A[0][0] + A[1][1] + A[2][2]
    blocks = [
        [lam * A[k][i] + mu * A[i][k] + (mu * trace if i == k else 0 * trace) for k in range(3)]
        for i in range(3)
    ]
    return sp.bmat(blocks, format="csr")


def cup_edge_stiffness(
    *,
    E_mpa: float,
    nu: float,
    radius_mm: float,
    wall_mm: float,
    length_mm: float,
    waves: tuple[int, ...] | np.ndarray,
    n_theta: int = 96,
    n_x: int = 40,
    n_r: int = 1,
    radial_end: str = "free",
) -> np.ndarray:
    """Tangential edge stiffness k_n [N/mm^2] of the open end of a clamped cylinder, per wave number.

    Parameters
    ----------
    E_mpa, nu : float
        Young's modulus [MPa] and Poisson's ratio [-].
    radius_mm, wall_mm, length_mm : float
        Mean radius R, wall thickness h and length L of the cup wall [mm].
    waves : sequence of int
        Wave numbers n >= 0 of the imposed tangential pattern.
    n_theta, n_x, n_r : int
        Elements round, along and through the wall.
    radial_end : {"free", "held"}
        Whether the open end moves radially freely (the 2D stand-in's assumption: the rim,
        not the cup, sets the radial shape) or is held radially (an upper bound: the cam
        holding the rim round in every direction).

    Returns
    -------
    ndarray, shape (len(waves),)
        k_n: edge shear-flow amplitude per unit tangential displacement amplitude [N/mm^2].
    """
    mesh = _cylinder_mesh(radius_mm, wall_mm, length_mm, n_theta, n_x, n_r)
    basis = Basis(mesh, ElementHex2())
    K = _elasticity_blocks(basis, E_mpa, nu)
    n_node = basis.N
    loc = basis.doflocs
    tol = 1e-9 * length_mm
    base = np.flatnonzero(loc[2] < tol)
    edge = np.flatnonzero(loc[2] > length_mm - tol)
    th = np.arctan2(loc[1, edge], loc[0, edge])
    r = np.hypot(loc[0, edge], loc[1, edge])
    # at the open end the unknowns are (u_r, u_theta) instead of (u_x, u_y): u = T u_local
    n_dof = 3 * n_node
    ex, ey = edge, n_node + edge
    others = np.setdiff1d(np.arange(n_dof), np.concatenate([ex, ey]))
    c, s = np.cos(th), np.sin(th)
    T = sp.coo_matrix(
        (
            np.concatenate([np.ones(others.size), c, -s, s, c]),
            (np.concatenate([others, ex, ex, ey, ey]), np.concatenate([others, ex, ey, ex, ey])),
        ),
        shape=(n_dof, n_dof),
    ).tocsr()
    Kl = (T.T @ K @ T).tocsr()
    if radial_end not in ("free", "held"):
        raise ValueError(f"radial_end = {radial_end!r}: allowed are 'free' and 'held'")
    fixed = [base, n_node + base, 2 * n_node + base, ey] + ([ex] if radial_end == "held" else [])
    fixed = np.concatenate(fixed)
    free = np.setdiff1d(np.arange(n_dof), fixed)
    K_ff = Kl[free][:, free]
    K_fd = Kl[free][:, ey]
    K_dd = Kl[ey][:, ey]
    solve = factorize(K_ff)
    waves = np.asarray(waves, int)
    V = (r / radius_mm)[:, None] * np.where(waves == 0, 1.0, np.sin(np.outer(th, waves)))  # (n_edge, n_waves)
    U_f = np.asarray(solve(-(K_fd @ V))).reshape(-1, len(waves))  # every pattern in one multi-RHS solve
    # strain energy of each solution; with u_f the minimiser, W = (v K_dd v + v K_df u_f) / 2
    W = 0.5 * (np.sum(V * (K_dd @ V), axis=0) + np.sum(V * (K_fd.T @ U_f), axis=0))
    return 2 * W / (np.where(waves == 0, 2 * np.pi, np.pi) * radius_mm)


def cup_edge_stiffness_fourier(
    *,
    E_mpa: float,
    nu: float,
    radius_mm: float,
    wall_mm: float,
    length_mm: float,
    waves: tuple[int, ...] | np.ndarray,
    n_x: int = 40,
    n_r: int = 4,
    radial_end: str = "free",
) -> np.ndarray:
    """k_n of :func:`cup_edge_stiffness` with the exact harmonic in theta: a 2D model per wave.

    The cup is axisymmetric and the imposed pattern is one harmonic, so the solution is

        u_r = a(r, x) cos(n theta),  u_theta = b(r, x) sin(n theta),  u_x = c(r, x) cos(n theta)

    (n = 0: u_theta = b, the twist).  With it the strains are

        e_rr = a_r,  e_tt = (a + n b) / r,  e_xx = c_x,  g_rx = a_x + c_r        (x cos),
        g_rt = b_r - (b + n a) / r,  g_tx = b_x - n c / r                         (x sin),

    and the strain energy is c_n / 2 times the 2D form
    int [lambda tr(e)^2 + 2 mu (e_rr^2 + e_tt^2 + e_xx^2) + mu (g_rt^2 + g_tx^2 + g_rx^2)] r dr dx
    (c_n = int cos^2 = int sin^2 = pi, 2 pi for n = 0), so k_n = 2 W / (c_n R V^2) is that
    form of the solution over R V^2.  The meridian (r, x) is meshed with 9-node
    quadrilaterals (``n_r`` through the wall, ``n_x`` along, graded towards both ends as
    the 3D mesh); boundary data as :func:`cup_edge_stiffness` (x = 0 clamped; at x = L,
    b = V r / R, a free or held, c free).  Exact in theta, so it is the limit of the 3D
    model as its elements round shrink (tests/unit/test_cup_modes.py compares the two), at
    a few hundred DOFs a wave instead of 10^5.
    """
    if radial_end not in ("free", "held"):
        raise ValueError(f"radial_end = {radial_end!r}: allowed are 'free' and 'held'")
    model = _Meridian(E_mpa, nu, radius_mm, wall_mm, length_mm, n_x, n_r)
    edge = (0.0, 1.0) if radial_end == "held" else (None, 1.0)
    return np.array([model.edge_energy(int(n), *edge) for n in np.asarray(waves, int)])


class _Meridian:
    """The cup wall's meridian (r, x) model of :func:`cup_edge_stiffness_fourier`, its
    stiffness K(n) = K0 + n K1 + n^2 K2 (the form is quadratic in n) from three assemblies."""

    def __init__(self, E_mpa, nu, radius_mm, wall_mm, length_mm, n_x, n_r) -> None:
        from skfem import BilinearForm, ElementQuad2, ElementVector, MeshQuad

        lam, mu = lame_parameters(E_mpa, nu)
        s_ = np.linspace(0.0, 1.0, n_x + 1)
        xs = length_mm * (0.5 - 0.5 * np.cos(np.pi * s_))
        rs = np.linspace(radius_mm - wall_mm / 2, radius_mm + wall_mm / 2, n_r + 1)
        basis = Basis(MeshQuad.init_tensor(rs, xs), ElementVector(ElementQuad2(), 3))  # (a, b, c)

        def strains(u, n, r):
            (a, b, c), (da, db, dc) = (u[0], u[1], u[2]), u.grad  # grad[i] = (d/dr, d/dx)
            return (
                da[0],
                (a + n * b) / r,
                dc[1],
                da[1] + dc[0],
                db[0] - (b + n * a) / r,
                db[1] - n * c / r,
            )

        @BilinearForm
        def form(u, v, w):
            r = w.x[0]
            e, f = strains(u, w.n, r), strains(v, w.n, r)
            tr_e, tr_f = e[0] + e[1] + e[2], f[0] + f[1] + f[2]
            normal = e[0] * f[0] + e[1] * f[1] + e[2] * f[2]
            shear = e[3] * f[3] + e[4] * f[4] + e[5] * f[5]
            return (lam * tr_e * tr_f + 2 * mu * normal + mu * shear) * r

        self.R, self.N = radius_mm, basis.N
        self.loc = basis.doflocs  # (2, N): (r, x) of every DOF
        comp = np.arange(basis.N) % 3  # ElementVector interleaves the components per node
        tol = 1e-9 * length_mm
        self.base = np.flatnonzero(self.loc[1] < tol)
        end = self.loc[1] > length_mm - tol
        self.end_r = np.flatnonzero(end & (comp == 0))
        self.end_t = np.flatnonzero(end & (comp == 1))
        K0, Ka, Kb = (form.assemble(basis, n=float(n)) for n in (0, 1, 2))
        self.K2 = 0.5 * (Kb - 2 * Ka + K0)
        self.K1 = Ka - K0 - self.K2
        self.K0 = K0

    def _solve(self, n: int, held_r: bool, edge: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix]:
        """Solutions (N, k) of K(n) for k sets of open-end data ``edge`` (N, k) (zero off the
        end; the end's b always prescribed, its a too when ``held_r``), x = 0 clamped: one
        factorisation for all k."""
        D = np.unique(np.concatenate([self.base, self.end_t] + ([self.end_r] if held_r else [])))
        free = np.setdiff1d(np.arange(self.N), D)
        K = (self.K0 + n * self.K1 + (n * n) * self.K2).tocsr()
        Kf = K[free]
        u = edge.copy()
        u[free] = np.asarray(factorize(Kf[:, free])(-(Kf[:, D] @ edge[D]))).reshape(len(free), -1)
        return u, K

    def _edge(self, v_r: float, v_t: float) -> np.ndarray:
        """Open-end data b = v_t r / R, a = v_r (the same through the wall), (N,)."""
        x = np.zeros(self.N)
        x[self.end_t] = v_t * self.loc[0, self.end_t] / self.R
        x[self.end_r] = v_r
        return x

    def edge_energy(self, n: int, v_r: float | None, v_t: float) -> float:
        """u^T K(n) u / R of the solution with the open end's b = v_t r / R and a = v_r
        (the same through the wall; None: a free), the rest of the end free, x = 0 clamped."""
        u, K = self._solve(n, v_r is not None, self._edge(v_r or 0.0, v_t)[:, None])
        return float(u[:, 0] @ (K @ u[:, 0])) / self.R

    def edge_matrix(self, n: int) -> np.ndarray:
        """[[k_rr, k_rt], [k_rt, k_tt]] of harmonic n for the end's (a, b) amplitudes
        (a uniform through the wall, b = V r / R): u_i^T K u_j / R of the unit radial and
        unit tangential solutions (one factorisation, both end components prescribed)."""
        u, K = self._solve(n, True, np.column_stack([self._edge(1.0, 0.0), self._edge(0.0, 1.0)]))
        k = u.T @ (K @ u) / self.R
        return 0.5 * (k + k.T)


def membrane_edge_stiffness(
    *, E_mpa: float, nu: float, radius_mm: float, wall_mm: float, length_mm: float, n
):
    """Membrane-theory k_n [N/mm^2] (N_theta = 0, free end N_x = 0); n = 1 is the Timoshenko cantilever."""
    G = E_mpa / (2 * (1 + nu))
    n = np.asarray(n, float)
    return 1.0 / (length_mm / (G * wall_mm) + n**2 * length_mm**3 / (3 * E_mpa * wall_mm * radius_mm**2))


def torsion_edge_stiffness(
    *, E_mpa: float, nu: float, radius_mm: float, wall_mm: float, length_mm: float
) -> float:
    """Exact k_0 of the tube in torsion: G J / (2 pi R^3 L), J = pi (R_o^4 - R_i^4) / 2 [N/mm^2]."""
    G = E_mpa / (2 * (1 + nu))
    ro, ri = radius_mm + wall_mm / 2, radius_mm - wall_mm / 2
    J = np.pi * (ro**4 - ri**4) / 2
    return G * J / (2 * np.pi * radius_mm**3 * length_mm)


#: meridian mesh of :func:`edge_stiffness_ratios` (9-node quadrilaterals along x, through the
#: wall): every k_n / k_0, n <= 24, of the default cup within 1.7e-4 of 160 x 8 (measured;
#: 20 x 2, the 3D model's meridian, is 1.4 % stiff at n = 4, 40 x 4 0.18 %)
FOURIER_MESH = (60, 8)


@functools.lru_cache(maxsize=16)
def edge_stiffness_ratios(
    E_mpa: float,
    nu: float,
    radius_mm: float,
    wall_mm: float,
    length_mm: float,
    n_max: int,
    radial_end: str = "free",
) -> tuple[float, ...]:
    """rho_n = k_n / k_0 for n = 0 .. n_max, from :func:`cup_edge_stiffness_fourier`.

    One 2D meridian model per wave (``FOURIER_MESH``), exact in theta: about 1 s for
    n <= 24, where the 3D model (:func:`cup_edge_stiffness`, kept as its independent check)
    took 13 s on a mesh 1.4 % coarser in the wall.  Cached per cup.
    """
    n_x, n_r = FOURIER_MESH
    k = cup_edge_stiffness_fourier(
        E_mpa=E_mpa,
        nu=nu,
        radius_mm=radius_mm,
        wall_mm=wall_mm,
        length_mm=length_mm,
        waves=tuple(range(n_max + 1)),
        n_x=n_x,
        n_r=n_r,
        radial_end=radial_end,
    )
    return tuple(float(v) for v in k / k[0])


@functools.lru_cache(maxsize=16)
def edge_stiffness_matrices(
    E_mpa: float, nu: float, radius_mm: float, wall_mm: float, length_mm: float, n_max: int
) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
    """The cup end's radial-tangential stiffness per harmonic over k_0, n = 0 .. n_max.

    M_n = [[k_rr, k_rt], [k_rt, k_tt]] / k_0 (:meth:`_Meridian.edge_matrix`): the energy of
    the end moving u_r = a cos(n theta) (the same through the wall) and u_theta = b (r / R)
    sin(n theta) is (c_n R / 2) [a b] M_n k_0 [a b]^T.  k_tt is the held end's k_n; the
    free end's k_n is close to k_tt - k_rt^2 / k_rr, which lets a vary through the wall
    (tests/unit/test_cup_modes.py).  For the cup coupled to the rim (``cup_end =
    "coupled"``), whose bore moves radially as the ring solution says.  Cached per cup.
    """
    model = _Meridian(E_mpa, nu, radius_mm, wall_mm, length_mm, *FOURIER_MESH)
    mats = [model.edge_matrix(n) for n in range(n_max + 1)]
    k0 = mats[0][1, 1]
    return tuple(tuple(tuple(float(v) for v in row) for row in m / k0) for m in mats)


def modal_correction(
    theta: np.ndarray, weights_mm: np.ndarray, ratios: tuple[float, ...] | np.ndarray, k_line: float
) -> tuple[np.ndarray, np.ndarray]:
    """Low-rank change of the uniform bore springs into the cup's modal edge stiffness.

    The uniform stand-in gives bore node j the tangential force k_line w_j du_j (w_j its
    share of the bore length), the same line stiffness for every pattern.  The modal one
    gives a tangential pattern du(theta) = sum_n a_n cos(n theta) + b_n sin(n theta) the
    line force k_line sum_n rho_n (a_n cos + b_n sin); with a_n = sum_j w_j du_j cos(n
    theta_j) / (pi r_b) it is the uniform one plus

        dS = sum_{n = 1}^{n_max} (rho_n - 1) k_line / (pi r_b) (v_n v_n^T + s_n s_n^T),

    v_n = w cos(n theta), s_n = w sin(n theta): returns V (n_bore, 2 n_max) and the
    coefficients c (2 n_max,) of dS = V diag(c) V^T (tangential components).  n = 0 keeps
    the uniform stiffness (rho_0 = 1: the thin-tube torsion the cup's twist is sized by),
    and modes above n_max keep it too.
    """
    theta = np.asarray(theta, float)
    w = np.asarray(weights_mm, float)
    rho = np.asarray(ratios, float)
    r_b = np.sum(w) / (2 * np.pi)
    n = np.arange(1, len(rho))
    V = np.hstack([w[:, None] * np.cos(np.outer(theta, n)), w[:, None] * np.sin(np.outer(theta, n))])
    c = np.tile((rho[1:] - 1.0) * k_line / (np.pi * r_b), 2)
    return V, c


def coupled_correction(
    theta: np.ndarray, weights_mm: np.ndarray, matrices, k_line: float
) -> tuple[np.ndarray, np.ndarray]:
    """Low-rank change of the uniform tangential bore springs into the cup coupled to the rim.

    ``matrices``: :func:`edge_stiffness_matrices` (M_n = [[rho_rr, rho_rt], [rho_rt, rho_tt]],
    n = 0 .. n_max).  The cup end moves with the bore, radially (u_r) and tangentially (u_t):
    a pattern of n waves (u_r, u_t) = (a cos n theta, b sin n theta), or its turn (a sin,
    -b cos), gets the line forces k_line M_n [a, b] in the same shapes.  Against the uniform
    springs (k_line on u_t alone, every pattern) the change per n >= 1 and shape is
    k_line (M_n - diag(0, 1)), per unit amplitude; with P the two patterns' weighted shapes
    and Q Lambda Q^T that change, the term is (P Q) diag(Lambda k_line / (pi r_b)) (P Q)^T;
    n = 0 adds the uniform expansion's radial stiffness (its twist keeps the uniform springs;
    rho_rt = 0 there).  Returns W (2 n_bore, rank), rows the bore nodes' radial components
    then their tangential ones, and c (rank,): the term is W diag(c) W^T.
    """
    theta = np.asarray(theta, float)
    w = np.asarray(weights_mm, float)
    r_b = np.sum(w) / (2 * np.pi)
    zero = np.zeros_like(w)
    cols, coef = [np.concatenate([w, zero])], [matrices[0][0][0] * k_line / (2 * np.pi * r_b)]
    for n in range(1, len(matrices)):
        dM = np.array(matrices[n], float) - np.diag([0.0, 1.0])
        lam, Q = np.linalg.eigh(dM)
        cn, sn = np.cos(n * theta), np.sin(n * theta)
        for shape_r, shape_t in ((w * cn, w * sn), (w * sn, -w * cn)):
            P = np.column_stack([np.concatenate([shape_r, zero]), np.concatenate([zero, shape_t])])
            cols.extend((P @ Q).T)
            coef.extend(lam * k_line / (np.pi * r_b))
    return np.column_stack(cols), np.asarray(coef)
