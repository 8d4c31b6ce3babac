"""Verification of the FE core against closed-form solutions (rows for ``verify``).

Each function meshes a simple shape, solves with the same kernels the flexspline
model uses (vector P2, :func:`~pipeline.fe.elasticity.assemble_stiffness`,
:func:`~pipeline.fe.solve.solve_static`, P2-projected stresses sampled with
:func:`~pipeline.fe.probe.sample_boundary`) and returns
:class:`pipeline.verification.check.Check` rows, each with its tolerance and the reason
for it.  The tests in ``tests/validation`` and ``tests/integration`` assert
``check.passed``; ``harmonic-fea verify`` prints the same rows.

Cases (all plane stress, unit thickness, E = 206000 MPa, nu = 0.3 unless noted):

- :func:`cantilever`, :func:`cantilever_convergence`: end-loaded cantilever against
  the exact elasticity solution (Timoshenko & Goodier 1970, sec. 21; in the form of
  Augarde & Deeks 2008, Finite Elem. Anal. Des. 44:595);
- :func:`plate_with_hole`: stress concentration at a circular hole (Kirsch 1898;
  Heywood's finite-width formula, Peterson's Stress Concentration Factors, ch. 4);
- :func:`thin_ring`: toothless ring under the wave-generator deformation (docs/theory.md
  section 4, sigma_b = 3 E s w0 / (2 r_m^2));
- :func:`rigid_motion`: a rigid-body motion of the bore must leave the body stress-free.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector

from pipeline.fe.dofs import boundary_dofs, merge_dirichlet, prescribed_displacement
from pipeline.fe.elasticity import Plane, assemble_stiffness
from pipeline.fe.loads import traction_load
from pipeline.fe.probe import sample_boundary
from pipeline.fe.solve import solve_static
from pipeline.fe.stress import StressField, stresses
from pipeline.fe.wave_generator import bore_displacement, ring_bending_stress
from pipeline.mesh.shapes import mesh_quarter_plate_with_hole, mesh_rectangle, mesh_ring
from pipeline.mesh.skfem_io import to_skfem
from pipeline.verification.check import Check

E_MPA, NU = 206000.0, 0.3

# Cantilever [0, L] x [-D/2, D/2] [mm], end shear resultant P [N per mm thickness].
BEAM_L, BEAM_D, BEAM_P = 10.0, 1.0, 100.0
BEAM_I = BEAM_D**3 / 12.0  # mm^4 per mm thickness
# Plate with a hole: remote stress [MPa], hole radius [mm].
PLATE_S0, HOLE_A = 100.0, 1.0
# Thin ring of docs/theory.md section 4 [mm]: s / r_m = 0.025, sigma_b = 76.0 MPa.
RING_RM, RING_S, RING_W0 = 40.64, 1.0, 0.4064
# Rigid motion: translation [mm] and small rotation [rad] (linearised).
RIGID_C, RIGID_THETA = (0.01, -0.02), 1e-3


def _p2(mesh) -> Basis:
    return Basis(to_skfem(mesh), ElementVector(ElementTriP2()))


# --- cantilever ------------------------------------------------------------------


def beam_exact_displacement(xy: np.ndarray) -> np.ndarray:
    """Exact displacement (n, 2) [mm] of the end-loaded cantilever at points (n, 2) [mm].

    Zero displacement and rotation of the axis at x = 0; the shear traction on x = L is
    parabolic with resultant P (plane stress).
    """
    x, y = xy[:, 0], xy[:, 1]
    L, D, P, J = BEAM_L, BEAM_D, BEAM_P, BEAM_I  # J: second moment of area [mm^4 per mm]
    ux = -P * y / (6 * E_MPA * J) * ((6 * L - 3 * x) * x + (2 + NU) * (y**2 - D**2 / 4))
    uy = P / (6 * E_MPA * J) * (3 * NU * y**2 * (L - x) + (4 + 5 * NU) * D**2 * x / 4 + (3 * L - x) * x**2)
    return np.column_stack([ux, uy])


def _end_shear(x: np.ndarray) -> np.ndarray:
    return np.array([np.zeros_like(x[0]), BEAM_P / (2 * BEAM_I) * (BEAM_D**2 / 4 - x[1] ** 2)])


def solve_cantilever(size_mm: float) -> tuple[Basis, np.ndarray]:
    """Solve the cantilever on a uniform mesh of size ``size_mm`` [mm].

    The exact solution is imposed as the displacement of the whole wall x = 0, so the FE
    problem has exactly that solution: no clamping singularity, and the reference
    includes shear deflection (0.7 % of the tip deflection at L/D = 10).

    Returns
    -------
    basis : skfem.Basis
        Vector P2 basis.
    u : ndarray, shape (N,)
        Displacements [mm].
    """
    basis = _p2(mesh_rectangle(BEAM_L, BEAM_D, size_mm))
    K = assemble_stiffness(basis, E_MPA, NU, "stress")
    f = traction_load(basis, "right", _end_shear)
    dofs, values = prescribed_displacement(basis, "left", beam_exact_displacement)
    (u,) = solve_static(K, [f], dofs, [values])
    return basis, u


def _top_fibre_stress(basis: Basis, u: np.ndarray, x: np.ndarray) -> np.ndarray:
    field = stresses(basis, u, E_MPA, NU, "stress")
    pts = np.column_stack([x, np.full_like(x, BEAM_D / 2)])
    return sample_boundary(field, "top", pts).stress.sxx


def cantilever(size_mm: float = 0.25) -> list[Check]:
    """Tip deflection and top-fibre bending stress of the cantilever against the exact solution.

    Parameters
    ----------
    size_mm : float
        Element size [mm]; the default puts 4 P2 elements through the depth.

    Returns
    -------
    list of Check
        Tip deflection (with shear deflection) and the worst of the top-fibre
        sigma_xx = -M y / I at x = 0, L/4, L/2, 3L/4.
    """
    L, D, P, J = BEAM_L, BEAM_D, BEAM_P, BEAM_I  # J: second moment of area [mm^4 per mm]
    basis, u = solve_cantilever(size_mm)
    _, uy = basis.split_indices()
    k = np.argmin(np.hypot(basis.doflocs[0, uy] - L, basis.doflocs[1, uy]))
    tip_ref = P * L**3 / (3 * E_MPA * J) + (4 + 5 * NU) * P * D**2 * L / (24 * E_MPA * J)
    x = np.array([0.0, 0.25, 0.5, 0.75]) * L
    sigma_ref = -P * (L - x) * (D / 2) / J  # top fibre, sigma_xx = -M y / J
    sigma = _top_fibre_stress(basis, u, x)
    worst = int(np.argmax(np.abs(sigma / sigma_ref - 1)))
    case = f"cantilever, end shear, L/D = {L / D:g}: Timoshenko exact (h = {size_mm:g} mm)"
    return [
        Check(
            case,
            "tip deflection incl. shear [mm]",
            tip_ref,
            float(u[uy[k]]),
            5e-3,
            "0.5 %: the project's acceptance level for this check; P2 gives ~1e-6 here, so this catches e.g. a plane-strain "
            "modulus (9 % stiffer)",
        ),
        Check(
            case,
            f"top-fibre sigma_xx, worst of x/L = 0..0.75 (x = {x[worst]:g}) [MPa]",
            float(sigma_ref[worst]),
            float(sigma[worst]),
            5e-3,
            "0.5 %: P2-projected stress incl. the wall corner x = 0 (0.16 % there, ~2e-5 mid-span)",
        ),
    ]


def cantilever_convergence(sizes_mm: tuple[float, ...] = (0.5, 0.25, 0.125)) -> Check:
    """Observed order of the top-fibre stress error at the wall (x = 0) under mesh halving.

    Parameters
    ----------
    sizes_mm : tuple of float
        Element sizes [mm], coarse to fine.

    Returns
    -------
    Check
        The smallest observed order against the theoretical order 2 of P2 stresses.
    """
    L, D, P, J = BEAM_L, BEAM_D, BEAM_P, BEAM_I  # J: second moment of area [mm^4 per mm]
    ref = -P * L * D / 2 / J
    errors = []
    for h in sizes_mm:
        basis, u = solve_cantilever(h)
        errors.append(abs(_top_fibre_stress(basis, u, np.array([0.0]))[0] / ref - 1))
    h = np.asarray(sizes_mm)
    rates = np.log(np.array(errors[:-1]) / errors[1:]) / np.log(h[:-1] / h[1:])
    return Check(
        f"cantilever, wall stress error for h = {', '.join(f'{s:g}' for s in sizes_mm)} mm",
        "observed convergence order (smallest step) [-]",
        2.0,
        float(rates.min()),
        0.25,
        "P2 stresses converge at O(h^2) in the smooth case; 25 % (order >= 1.5) leaves room "
        "for the pre-asymptotic first step (observed 1.7 and 2.1)",
    )


# --- plate with a hole -----------------------------------------------------------


def kirsch_stress(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cartesian (sxx, syy, sxy) [MPa] of the Kirsch solution at x (2, ...) [mm], tension along x."""
    r, th = np.hypot(x[0], x[1]), np.arctan2(x[1], x[0])
    q2, q4 = (HOLE_A / r) ** 2, (HOLE_A / r) ** 4
    s0 = PLATE_S0
    srr = s0 / 2 * (1 - q2) + s0 / 2 * (1 - 4 * q2 + 3 * q4) * np.cos(2 * th)
    stt = s0 / 2 * (1 + q2) - s0 / 2 * (1 + 3 * q4) * np.cos(2 * th)
    srt = -s0 / 2 * (1 + 2 * q2 - 3 * q4) * np.sin(2 * th)
    c, s = np.cos(th), np.sin(th)
    return (
        srr * c * c + stt * s * s - 2 * srt * s * c,
        srr * s * s + stt * c * c + 2 * srt * s * c,
        (srr - stt) * s * c + srt * (c * c - s * s),
    )


def hole_peak_stress(
    half_width_mm: float, half_height_mm: float, load: Literal["kirsch", "uniform"]
) -> float:
    """Peak max principal stress [MPa] on the hole edge of a quarter plate model.

    Symmetry u_x = 0 on x = 0 and u_y = 0 on y = 0; element size on the hole edge 0.1 a
    (the project's fillet size rule), 2 a far away.  ``load="kirsch"`` applies the exact
    infinite-plate traction on the outer edges (the finite model then has the Kirsch
    solution exactly); ``"uniform"`` a uniform tension S0 on the edge x = W/2.
    """
    basis = _p2(mesh_quarter_plate_with_hole(half_width_mm, half_height_mm, HOLE_A, 0.1 * HOLE_A, 2.0))
    K = assemble_stiffness(basis, E_MPA, NU, "stress")
    if load == "kirsch":
        f = traction_load(basis, "right", lambda x: np.array([kirsch_stress(x)[0], kirsch_stress(x)[2]]))
        f += traction_load(basis, "top", lambda x: np.array([kirsch_stress(x)[2], kirsch_stress(x)[1]]))
    elif load == "uniform":
        f = traction_load(basis, "right", lambda x: np.array([np.full_like(x[0], PLATE_S0), 0 * x[0]]))
    else:
        raise ValueError(f"load must be 'kirsch' or 'uniform', not {load!r}")
    ux0, _ = boundary_dofs(basis, "sym_x0")
    _, uy0 = boundary_dofs(basis, "sym_y0")
    dofs, values = merge_dirichlet((ux0, np.zeros(ux0.size)), (uy0, np.zeros(uy0.size)))
    (u,) = solve_static(K, [f], dofs, [values])
    field = stresses(basis, u, E_MPA, NU, "stress")
    th = np.linspace(0.0, np.pi / 2, 181)
    pts = HOLE_A * np.column_stack([np.cos(th), np.sin(th)])
    return float(sample_boundary(field, "hole", pts, 1e-3 * HOLE_A).stress.max_principal.max())


def plate_with_hole(load: Literal["kirsch", "uniform"] = "kirsch") -> Check:
    """Stress concentration factor Kt at a circular hole under uniaxial tension.

    Parameters
    ----------
    load : {"kirsch", "uniform"}
        "kirsch": plate 20 a x 20 a with the exact Kirsch traction, Kt = 3.0 exactly.
        "uniform": plate W = 40 a, H = 2 W in plain tension against Heywood's
        Kt_net = 2 + (1 - d/W)^3, gross Kt = Kt_net W / (W - d) = 3.008.
    """
    if load == "kirsch":
        kt = hole_peak_stress(10.0, 10.0, "kirsch") / PLATE_S0
        return Check(
            "plate with a hole, Kirsch traction on the edges (h = 0.1 r at the hole)",
            "Kt = max sigma_1 / S0 [-]",
            3.0,
            kt,
            0.01,
            "1 %: the project's acceptance level for this check; the reference is exact here and P2 at h = 0.1 r gives 0.04 %",
        )
    d_over_w = 2 * HOLE_A / 40.0
    kt_ref = (2 + (1 - d_over_w) ** 3) / (1 - d_over_w)
    kt = hole_peak_stress(20.0, 40.0, "uniform") / PLATE_S0
    return Check(
        "plate with a hole, uniform tension, d/W = 0.05: Heywood (Peterson ch. 4)",
        "Kt (gross section) [-]",
        kt_ref,
        kt,
        0.01,
        "1 %: Heywood's fit is good to about 0.5 % and the plate is finite in length (H = 2 W); "
        "observed +0.36 %",
    )


# --- thin ring under the wave generator ------------------------------------------


def _hoop_stress(field: StressField, radius: float, name: str, phi: np.ndarray) -> np.ndarray:
    pts = radius * np.column_stack([np.cos(phi), np.sin(phi)])
    st = sample_boundary(field, name, pts, 1e-3).stress
    c, s = np.cos(phi), np.sin(phi)
    return st.sxx * s * s + st.syy * c * c - 2 * st.sxy * s * c


def thin_ring(size_mm: float = 0.25) -> list[Check]:
    """Toothless thin ring with the Kirchhoff wave-generator displacement on its bore.

    Quarter ring r_m = 40.64, s = 1.0 (s/r_m = 0.025) with symmetry on both cuts, the
    bore displacement of :func:`pipeline.fe.wave_generator.bore_displacement`
    prescribed, outer surface free.  The hoop stress on the faces must follow
    +-sigma_b cos 2 phi, sigma_b = 3 E s w0 / (2 r_m^2) = 76.0 MPa.

    Parameters
    ----------
    size_mm : float
        Element size [mm]; the default puts 4 P2 elements through the rim.

    Returns
    -------
    list of Check
        Outer-fibre and bore hoop stress at the major axis, and the worst deviation
        from the cos 2 phi shape over 0..90 deg on both faces (absolute, in units of
        sigma_b).
    """
    r_m, s, w0 = RING_RM, RING_S, RING_W0
    basis = _p2(mesh_ring(r_m - s / 2, r_m + s / 2, size_mm))
    K = assemble_stiffness(basis, E_MPA, NU, "stress")
    ux0, _ = boundary_dofs(basis, "sym_x0")
    _, uy0 = boundary_dofs(basis, "sym_y0")
    dofs, values = merge_dirichlet(
        prescribed_displacement(basis, "bore", lambda xy: bore_displacement(xy, r_m, s, w0)),
        (ux0, np.zeros(ux0.size)),
        (uy0, np.zeros(uy0.size)),
    )
    (u,) = solve_static(K, [np.zeros(basis.N)], dofs, [values])
    field = stresses(basis, u, E_MPA, NU, "stress")
    sigma_b = ring_bending_stress(E_MPA, r_m, s, w0)
    phi = np.linspace(0.0, np.pi / 2, 19)
    outer = _hoop_stress(field, r_m + s / 2, "outer", phi)
    inner = _hoop_stress(field, r_m - s / 2, "bore", phi)
    shape = np.cos(2 * phi)
    deviation = max(np.abs(outer - sigma_b * shape).max(), np.abs(inner + sigma_b * shape).max()) / sigma_b
    case = f"thin ring s/r_m = {s / r_m:.3g}, cosine WG bore: sigma_b = 3 E s w0 / (2 r_m^2)"
    reason = (
        "2 %: thin-ring theory ignores the rim curvature across s; it makes the outer fibre "
        "about s / (2 r_m) ~ 1.2 % lower (observed -1.26 %, mesh-converged to 0.2 %)"
    )
    return [
        Check(
            case, "outer-fibre hoop stress at the major axis [MPa]", sigma_b, float(outer[0]), 0.02, reason
        ),
        Check(case, "bore hoop stress at the major axis [MPa]", -sigma_b, float(inner[0]), 0.02, reason),
        Check(
            case,
            "max |sigma_hoop -+ sigma_b cos 2phi| / sigma_b, 0..90 deg [-]",
            0.0,
            float(deviation),
            0.02,
            reason,
            absolute=True,
        ),
    ]


# --- rigid-body motion -----------------------------------------------------------


def rigid_displacement(xy: np.ndarray) -> np.ndarray:
    """Linearised rigid motion u = c + theta (-y, x) at points (n, 2) [mm], (n, 2) [mm]."""
    cx, cy = RIGID_C
    return np.column_stack([cx - RIGID_THETA * xy[:, 1], cy + RIGID_THETA * xy[:, 0]])


def rigid_motion(plane: Plane = "stress") -> list[Check]:
    """A rigid translation + rotation of the bore must move the whole body stress-free.

    Quarter ring r = 4..5 mm, the rigid field prescribed on the bore only (the outer
    surface and the cuts are free), so the solve itself has to reproduce the rigid
    motion.  Absolute checks: the stress scale is E theta, the stress of a strain as
    large as the rotation.

    Parameters
    ----------
    plane : {"stress", "strain"}
        2D idealisation.

    Returns
    -------
    list of Check
        max |sigma| / (E theta) over quadrature-point and smoothed nodal stresses, and
        max |u - u_rigid| / (theta r_outer) over all DOFs.
    """
    r_out = 5.0
    basis = _p2(mesh_ring(4.0, r_out, 0.5, quarter=True))
    K = assemble_stiffness(basis, E_MPA, NU, plane)
    dofs, values = prescribed_displacement(basis, "bore", rigid_displacement)
    (u,) = solve_static(K, [np.zeros(basis.N)], dofs, [values])
    field = stresses(basis, u, E_MPA, NU, plane)
    s_max = max(np.max(np.abs([s.sxx, s.syy, s.sxy, s.szz])) for s in (field.qp, field.nodal))
    ix, iy = basis.split_indices()
    expected = rigid_displacement(basis.doflocs[:, ix].T)
    u_err = max(np.abs(u[ix] - expected[:, 0]).max(), np.abs(u[iy] - expected[:, 1]).max())
    case = f"rigid translation + rotation {RIGID_THETA:g} rad of the bore (plane {plane})"
    return [
        Check(
            case,
            "max |sigma| / (E theta) [-]",
            0.0,
            float(s_max / (E_MPA * RIGID_THETA)),
            1e-9,
            "1e-9 absolute: round-off of the solve (cond(K) ~ 1e6 times machine epsilon) and of "
            "differentiating a field of size theta r",
            absolute=True,
        ),
        Check(
            case,
            "max |u - u_rigid| / (theta r_outer) [-]",
            0.0,
            float(u_err / (RIGID_THETA * r_out)),
            1e-9,
            "1e-9 absolute: P2 contains linear fields, so only solver round-off remains",
            absolute=True,
        ),
    ]


def all_checks() -> list[Check]:
    """Every closed-form verification case of the FE core (a few seconds)."""
    checks = cantilever()
    checks.append(cantilever_convergence())
    checks.append(plate_with_hole("kirsch"))
    checks.append(plate_with_hole("uniform"))
    checks += thin_ring()
    checks += rigid_motion("stress")
    checks += rigid_motion("strain")
    return checks
