"""Load sharing from contact: the whole flexspline ring against the circular spline.

Model (2D, linear elastic, small strain, plane stress by default, per unit face width
b; P2 triangles on the sector-built ring mesh of :mod:`pipeline.mesh.ring_mesh`):

- Circular spline (CS), ``circular_spline``: ``"rigid"`` (default) rigid and fixed, its
  generated outline repeated round the ring with a tooth space centred on the major axis
  (+y), smoothed first (:func:`smoothed_cs`: the envelope of sampled poses is scalloped,
  slope jumps of 2-3 deg every 6-10 um, on which a pressed node has no normal and the
  pairing cycled) and given continuous vertex normals; ``"elastic"`` the CS ring meshed (:func:`pipeline.mesh.cs_ring_mesh.mesh_cs_ring`,
  P2, outer radius ``cs_outer_radius_coef`` x its root radius unless given) and held on
  its outer circle, its tooth surface (tips, both flanks, roots) the elastic master.
- Wave generator (``bore``): ``"cam"`` a rigid cam (cosine r_b + w0 cos 2phi, or an
  ellipse) in frictionless unilateral contact with every bore node; ``"radial"`` the
  radial part of the cosine bore prescribed, tangential free; ``"prescribed"`` today's
  full Kirchhoff bore (both components; the output rotation turns it rigidly).
- Cup (``cam`` and ``radial``): tangential bore springs to the output rotation
  (:mod:`pipeline.contact.cup`); with them the ring stiffness is SPD (they hold the two
  translations and the rotation), so no mode is left free.
- Teeth: frictionless unilateral contact of every FS tooth-surface node (flanks,
  fillets, tips, both sides) that lies within the search distance of the CS, node to
  segment, gap measured in the WG-deformed configuration x + u_ref and linearised about
  it (:mod:`pipeline.contact.rows`).
- Output torque T (positive loads the drive flanks; the cup turns the FS clockwise):
  met exactly in every linearisation.

Formulation: Lagrange multipliers (penalty-free, so there is no penalty to study), one
per contact row, solved per linearisation by the primal-dual active-set (PDAS) method
(Hintermueller, Ito & Kunisch 2002; a semismooth Newton method that with exact solves
does not depend on its complementarity constant).  ``solver``:

- ``"condensed"`` (default): the stiffness of the ring (and of the elastic CS, a
  separate block) is factorised once per case and condensed onto the DOFs the rows can
  touch (every bore node, the tooth nodes predicted near the CS by the ideal wave, the
  CS surface nodes near them): G = (K^-1)_cc from PARDISO's Schur complement and its
  dense Cholesky factor (:mod:`pipeline.contact.compliance`), formed up front on the bore
  and the nearest tooth nodes only, the rest of c from the factor when a row first
  touches it, DOFs outside c by blocked back-solves; each linearisation is a dense PDAS on B G B^T bordered by the
  output rotation (:mod:`pipeline.contact.condensed_rows`) plus one back-solve for the
  full displacement.  Two factorisations per case (the plain one for the back-solves,
  the Schur one).
- ``"factorize"``: each PDAS iteration refactorises the ring with the active rows as
  rotated Dirichlet conditions (:mod:`pipeline.contact.active_set`; rigid CS only).

The two solve the same problem and agree to round-off (tests/integration/
test_contact_ring.py).  Convergence: per linearisation, the active set repeats (no
inactive row penetrates by more than ``gap_tol_mm``, no active one pulls) with the
linear residual of the direct solves below :data:`pipeline.fe.solve.RESIDUAL_TOL`;
per torque, the pairing is re-searched about each solution until the active set
repeats and no contact force changes by more than ``force_rtol`` of the largest (a
stalled pairing is re-linearised about the mean of reference and solution,
``relax_ratio``).  The iterations per linearisation are kept in
``TorqueStep.iterations`` (their number is the linearisations per torque), the
factorisations and back-solve right-hand sides per torque and per case in
``TorqueStep.factorizations`` / ``back_solves`` and ``RingContactResult.timings``.

Entry point :func:`solve_ring_contact` maps frozen inputs to a frozen
:class:`RingContactResult`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from pipeline.config_contact import ContactConfig
from pipeline.contact.active_set import ActiveSetResult, solve_active_set
from pipeline.contact.cam import cam_polyline
from pipeline.contact.compliance import BlockCompliance, Compliance
from pipeline.contact.condensed_rows import solve_rows_condensed
from pipeline.contact.cup import cup_torsional_stiffness, spring_line_stiffness
from pipeline.contact.lcp import ContactError
from pipeline.contact.master import Segments, _readonly, project, rigid_polyline
from pipeline.contact.rows import ContactRows, build_rows
from pipeline.contact.weights import boundary_weights

logger = logging.getLogger(__name__)

MAJOR = np.pi / 2  # math angle of the WG major axis: FS tooth 0 (on +y) sits on it


@dataclass(frozen=True)
class RootSamples:
    """Surface-tangent root stress of every FS tooth at the same root points of each tooth.

    The points are :func:`pipeline.fe.tooth_loads.root_points`: the same outline points
    (fillet, root land, lower flank of both roots) rotated onto every tooth, so column p
    names one material point of the tooth's root whatever tooth it is read on; the FE
    value is read where that point projects onto the mesh boundary
    (:func:`pipeline.fe.root_sampling.sample_root`).

    Attributes
    ----------
    stress_mpa : ndarray, shape (Z, P), MPa
        Signed surface-tangent stress of tooth j at point p.
    side : tuple of str, length P
        ``"drive"`` or ``"coast"`` root of each point.
    local : ndarray, shape (P,), int
        Index of the point along its side's root region (sample_root's ``local``).
    radius_mm : ndarray, shape (P,), mm
        Radius of the point on tooth 0 (undeformed).
    offset_mm : ndarray, shape (Z,), mm
        Per tooth, the largest distance between where its points were read (projected
        onto its mesh boundary, brought into tooth 0's frame) and where tooth 0's were:
        how far "the same point" is from the same on the fine and the coarse teeth.
    """

    stress_mpa: np.ndarray
    side: tuple[str, ...]
    local: np.ndarray
    radius_mm: np.ndarray
    offset_mm: np.ndarray

    def __post_init__(self) -> None:
        for k in ("stress_mpa", "local", "radius_mm", "offset_mm"):
            object.__setattr__(self, k, _readonly(np.asarray(getattr(self, k))))
        z, n = self.stress_mpa.shape
        if not (len(self.side) == len(self.local) == len(self.radius_mm) == n and len(self.offset_mm) == z):
            raise ValueError(
                "RootSamples: stress_mpa (Z, P), side/local/radius_mm (P,), offset_mm (Z,) disagree"
            )


@dataclass(frozen=True)
class TorqueStep:
    """One solved torque.  Per FS tooth arrays have shape (Z,); forces in N (whole
    face width), pressures MPa, stresses MPa."""

    torque_nm: float
    rotation_rad: float  # output rotation, clockwise positive (drive)
    tooth_force_n: np.ndarray
    drive_force_n: np.ndarray
    coast_force_n: np.ndarray
    tip_force_n: np.ndarray
    teeth_drive: int
    teeth_coast: int
    peak_pressure_mpa: float
    bore_pressure_mpa: np.ndarray  # (n_bore,) at bore_angle_deg
    moments: dict  # N m, ccw on the FS: teeth, cam, output; relative residual
    forces: dict  # N: resultant of all forces on the FS and its relative size
    outer: int
    iterations: tuple[int, ...]  # active-set iterations per linearisation
    factorizations: int
    seconds: float
    root_stress_mpa: np.ndarray | None = None  # (Z,) max surface-tangent root stress
    root_samples: RootSamples | None = None  # every tooth at the same root points (fatigue cycle)
    back_solves: int = 0  # right-hand sides solved with the case's factorisation (condensed)
    cs_reaction: dict | None = None  # elastic CS: its outer-boundary reaction against the tooth forces


@dataclass(frozen=True)
class RingContactResult:
    """Contact solution of the ring at every configured torque (the first is 0)."""

    physics: str
    phi_deg: np.ndarray  # (Z,) tooth angle from the WG major axis, ccw
    bore_angle_deg: np.ndarray
    steps: tuple[TorqueStep, ...]
    cup_stiffness_nm_per_rad: float
    windup: dict
    dofs: int
    timings: dict
    candidates: int
    extra: dict = field(default_factory=dict)
    dropped: dict = field(default_factory=dict)  # torques not solved (``drop_above_nm``) and why


def physics_text(cfg: ContactConfig, plane: str, b: float, w0: float) -> str:
    bore = {
        "cam": f"rigid {cfg.cam} cam (w0 = {w0:g} mm, interference {cfg.cam_interference_mm:g} mm) in frictionless unilateral contact with the bore",
        "radial": f"radial part of the cosine bore prescribed (w0 = {w0:g} mm), tangential free",
        "prescribed": f"full Kirchhoff cosine bore prescribed (w0 = {w0:g} mm), turned rigidly by the output rotation",
    }[cfg.bore]
    cup = (
        ""
        if cfg.bore == "prescribed"
        else "; cup: tangential bore springs (thin-tube torsion) to the output rotation about the ideal wave's tangential motion"
        + (
            f", each wave number n <= {cfg.cup_modes} of the bore's tangential pattern with the cup's own edge "
            f"stiffness (FE of the cup wall per wave number, exact round the cup, clamped at the diaphragm, radial end {cfg.cup_end})"
            if cfg.cup_model == "modal"
            else ", one stiffness for every tangential pattern"
        )
    )
    cs_text = (
        "Circular spline elastic (P2 ring held on its outer circle)"
        if cfg.circular_spline == "elastic"
        else "Circular spline rigid and fixed, its surface the generated outline smoothed (the envelope's "
        "sub-micron scallops removed, corners kept; deviation stated with the results) with normals "
        "continuous from segment to segment"
    )
    solver = (
        "ring factorised once and condensed onto the contact rows"
        if cfg.solver == "condensed"
        else "one factorisation per active-set iteration"
    )
    return (
        f"2D, linear elastic, small strain, plane {plane}, per unit face width (b = {b:g} mm), P2. "
        f"{cs_text}; FS-CS frictionless unilateral node-to-segment contact on every tooth surface "
        f"(flanks, fillets, tips, both sides), gaps in the WG-deformed configuration, linearised, pairing re-searched. "
        f"Wave generator: {bore}{cup}. Lagrange multipliers by a primal-dual active-set iteration ({solver})."
    )


def _ring_mesh(fs, fe_cfg, cfg: ContactConfig):
    from pipeline.geometry.segment import build_segment
    from pipeline.mesh.ring_mesh import mesh_ring
    from pipeline.mesh.segment_mesh import MeshSizes
    from pipeline.mesh.skfem_io import to_skfem

    z, m = fs.z, fs.module_mm
    geom = build_segment(fs, z, fe_cfg.rim_thickness_mm)
    half = cfg.roi_teeth // 2
    roi = tuple(
        sorted({j % z for j in range(-half, half + 1)} | {(j + z // 2) % z for j in range(-half, half + 1)})
    )
    sizes = MeshSizes(
        fillet_factor=fe_cfg.fillet_factor,
        floor_mm=fe_cfg.floor_coef * m,
        boundary_mm=fe_cfg.boundary_coef * m,
        refine=1.0,
        coarse_factor=cfg.coarse_factor,
    )
    rm = mesh_ring(fs, geom.rim_thickness, sizes, roi)
    return geom, to_skfem(rm.mesh), rm


# The rigid circular spline's contact surface: the generated outline smoothed
# (:func:`pipeline.contact.master.smooth_outline`) with these settings, multiples of m:
# scallop depth of the default 1441-pose envelope about 0.05 um at m 0.3 (slope jumps of
# 2-3 deg every 6-10 um, read off the outline), so sigma 1.7e-4 m; segments of at most
# 0.008 m (2.4 um, a third of the finest flank node spacing of the ring mesh) and 0.25 deg.
CS_SMOOTH_SIGMA_COEF = 1.7e-4
# The condensed set's tooth nodes: those the ideal wave brings within
# max(PRESET_COEF m, PRESET_FACTOR x the search distance) of the CS.  The set only decides
# what is condensed up front (the Schur complement grows with it); a node outside it that
# comes within the search distance is added by back-solves (about 0.05-0.1 s a DOF on the
# default ring), so the results do not depend on it.  Of these, the G block is formed up
# front only on every bore node and the tooth nodes within max(FIRST_COEF m, FIRST_FACTOR x
# the search distance); the rest get their rows of G from the condensed factor when a row
# first touches them (:class:`~pipeline.contact.compliance.Compliance`, ``first``: two
# dense triangular solves, milliseconds a DOF), so forming G costs the cube of what the
# rows use, not of the preset.  compare.toml, one case alone on the quiet 2-core machine,
# preset / first [m] -> contact wall: ctc_r0.38m 0.2 / all 43.0 s, 0.2 / 0.1 37.0 s, 0.2 /
# 0.06 31.6 s, 0.2 / 0.04 31.6 s, 0.2 / 0.02 34.1 s (2084 DOFs from the factor),
# 0.12 / 0.06 28.9 s, 0.08 / 0.06 29.6 s (84 more back-solves); involute_iso53a 0.2 / 0.06
# 41.8 s, 0.12 / 0.06 33.2 s; dca_liu2025_r0.3m 0.2 / 0.06 33.7 s, 0.12 / 0.06 30.4 s.
# Rotations and root stresses equal to 1e-10 throughout.
PRESET_COEF = 0.12
PRESET_FACTOR = 3.0
FIRST_COEF = 0.06
FIRST_FACTOR = 1.5
# The elastic CS's surface nodes condensed up front: within max(CS_PRESET_COEF m,
# CS_PRESET_FACTOR x the search distance) (plus two CS segments) of the tooth nodes within
# max(CS_NEAR_COEF m, 2 x the search distance) of the CS under the ideal wave.  They
# are a block of their own in the compliance
# (:class:`~pipeline.contact.compliance.BlockCompliance`), so their cost is their own cube:
# on ctc_r0.38m of compare.toml 0.2 m gave 9958 CS nodes, 0.1 m gives 8374 (16 748 DOFs; the
# full-size elastic solve at 0 / 54 / 108 / 216 N m then took 146 s)
CS_PRESET_COEF = 0.1
CS_PRESET_FACTOR = 1.0
CS_NEAR_COEF = 0.2
# Of them, G formed up front on those within CS_FIRST_COEF m (plus two CS segments) of the
# tooth nodes formed up front; the rest from the factor when touched.  compare_elastic_cs,
# ctc_r0.38m alone: 0.1 / 0.06 / 0.04 / 0 m -> G on 16 680 / 15 996 / 15 716 / 15 012 DOFs,
# contact 89.7 / 87.9 / 84.3 / 83.0 s (all of the preset up front, before: 170 s in the
# run), rotation and root stress equal to 1e-12.
CS_FIRST_COEF = 0.04
CS_SMOOTH_STEP_COEF = 0.008


def smoothed_cs(cs):
    """(outline with the smoothed half tooth, largest deviation from the generated one, mm)."""
    from scipy.spatial import cKDTree

    from pipeline.contact.master import smooth_outline

    m = cs.module_mm
    pts, dev = smooth_outline(cs.points, sigma_mm=CS_SMOOTH_SIGMA_COEF * m, step_mm=CS_SMOOTH_STEP_COEF * m)
    pts[0, 0] = 0.0  # the tip middle stays on the tooth axis (the mirror joins there)
    names = cs.names[cKDTree(cs.points).query(pts)[1]]
    return replace(cs, points=pts, names=names), dev


def _cs_master(cs) -> tuple[Segments, float]:
    """The rigid CS surface round the ring and the smoothing's largest deviation [mm]."""
    from pipeline.geometry.segment import rotate_polar

    sm, dev = smoothed_cs(cs)
    return rigid_polyline(rotate_polar(sm.gear(), np.pi / cs.z), "inside", smooth_normals=True), dev


def solve_ring_contact(
    *,
    fs_outline,
    cs_outline,
    fe_cfg,
    contact_cfg: ContactConfig,
    mesh=None,
    drop_above_nm: float | None = None,
    progress=None,
) -> RingContactResult:
    """Solve the ring's contact at every torque of ``contact_cfg.torques_nm``.

    Parameters
    ----------
    fs_outline, cs_outline : ToothOutline
        Generated flexspline (external) and circular-spline (internal) teeth;
        ``cs_outline=None`` leaves the circular spline out (wave generator and cup only).
    fe_cfg : FEConfig
        Material, plane, face width, rim thickness, w0, mesh size rules, backend.
    contact_cfg : ContactConfig
        The ``[contact]`` table.
    mesh : tuple (geometry, skfem mesh), optional
        A ring mesh to reuse (tests); default: meshed from the size rules.
    drop_above_nm : float, optional
        A torque of magnitude above this (the rated one, say) whose contact does not
        converge ends the torque loop instead of failing the case: it and the larger
        torques are listed in ``RingContactResult.dropped`` with the reason, the
        torques below keep their results.  None: any failure raises.
    progress : callable(str), optional
        Told each part as it starts (mesh, condensation, wave generator, each torque,
        root stresses), for a progress display.
    """
    say = progress or (lambda _s: None)
    from skfem import Basis, ElementTriP2

    from pipeline.fe.elasticity import assemble_stiffness

    cfg = contact_cfg
    t_start = time.perf_counter()
    fs, cs = fs_outline, cs_outline
    z, m = fs.z, fs.module_mm
    E, nu, b = fe_cfg.youngs_modulus_mpa, fe_cfg.poisson_ratio, fe_cfg.face_width_mm
    w0 = fe_cfg.w0_mm if fe_cfg.w0_mm is not None else m
    say("ring mesh")
    geom, mesh_sk = mesh if mesh is not None else _ring_mesh(fs, fe_cfg, cfg)[:2]
    t_mesh = time.perf_counter() - t_start
    basis = Basis(mesh_sk, ElementTriP2())
    locs = basis.doflocs
    t_asm = time.perf_counter()
    K = assemble_stiffness(basis, E, nu, fe_cfg.plane)
    t_asm = time.perf_counter() - t_asm
    N = K.shape[0]
    r_b = geom.bore_radius
    r_m = r_b + geom.rim_thickness / 2
    # bore nodes, their weights and frames
    bore, w_bore = boundary_weights(basis, mesh_sk.boundaries["bore"], corners_only=True)
    xb = locs[:, bore].T
    th_b = np.arctan2(xb[:, 1], xb[:, 0])
    rb = np.hypot(xb[:, 0], xb[:, 1])
    t_b = np.column_stack([-np.sin(th_b), np.cos(th_b)])
    e_r = np.column_stack([np.cos(th_b), np.sin(th_b)])
    f_a, f_b = np.zeros(N), np.zeros(N)
    D = np.zeros(0, np.int64)
    va = vb = np.zeros(0)
    equal = None
    cup_wall = cfg.cup_wall_mm or geom.rim_thickness
    cup_length = cfg.cup_length_mm or 0.8 * 2 * fs.pitch_radius_mm
    k_cup = cup_torsional_stiffness(E, nu, r_m, cup_wall, cup_length) * cfg.cup_stiffness_factor
    if cfg.bore == "prescribed":
        from pipeline.fe.flexspline import kinematic_displacement

        g = kinematic_displacement(xb, r_m, w0, MAJOR)
        D = np.concatenate([2 * bore, 2 * bore + 1])
        W_cup, cup_extra = None, {}
        va = np.concatenate([g[:, 0], g[:, 1]])
        vb = np.concatenate([-xb[:, 1], xb[:, 0]])  # unit ccw rotation

        def torque(u, theta):  # ccw moment of the bore reactions on the FS [N mm / mm]
            r = K[D] @ u
            return float(np.sum(xb[:, 0] * r[len(bore) :] - xb[:, 1] * r[: len(bore)]))
    else:
        from pipeline.fe.flexspline import kinematic_displacement

        k_line = spring_line_stiffness(k_cup, b, r_b)
        k = k_line * w_bore
        g_kin = kinematic_displacement(xb, r_m, w0, MAJOR)  # the ideal wave at the bore nodes
        ut_kin, ur_kin = np.sum(g_kin * t_b, axis=1), np.sum(g_kin * e_r, axis=1)
        idx = np.concatenate([2 * bore, 2 * bore + 1])
        tt = np.concatenate([t_b[:, 0], t_b[:, 1]])
        kk = np.concatenate([k, k])
        blk = sp.csr_matrix(
            (kk * tt * np.concatenate([t_b[:, 0], t_b[:, 0]]), (idx, np.concatenate([2 * bore, 2 * bore]))),
            shape=(N, N),
        )
        blk = blk + sp.csr_matrix(
            (
                kk * tt * np.concatenate([t_b[:, 1], t_b[:, 1]]),
                (idx, np.concatenate([2 * bore + 1, 2 * bore + 1])),
            ),
            shape=(N, N),
        )
        K = (K + blk).tocsr()
        if cfg.cup_model == "modal":
            # the cup's own stiffness per wave number: uniform springs in K, the change to
            # the modal ones a low-rank term on the condensed compliance (below)
            from pipeline.contact.cup_modes import edge_stiffness_ratios, modal_correction

            if cfg.cup_end == "coupled":
                from pipeline.contact.cup_modes import coupled_correction, edge_stiffness_matrices

                mats = edge_stiffness_matrices(E, nu, r_m, cup_wall, cup_length, cfg.cup_modes)
                W_cup, c_cup = coupled_correction(th_b, w_bore, mats, k_line)
                rho = [m[1][1] for m in mats]
                cup_extra = {"cup_mode_ratios": rho, "cup_mode_matrices": [list(map(list, m)) for m in mats]}
            else:
                rho = edge_stiffness_ratios(E, nu, r_m, cup_wall, cup_length, cfg.cup_modes, cfg.cup_end)
                V_t, c_cup = modal_correction(th_b, w_bore, rho, k_line)
                W_cup = np.vstack([np.zeros_like(V_t), V_t])  # tangential components only
                cup_extra = {"cup_mode_ratios": list(rho)}
        else:
            W_cup, c_cup = np.zeros((2 * len(bore), 0)), np.zeros(0)
            cup_extra = {}
        nb = len(bore)

        def spring_force(dr, dt):
            """(radial, tangential) spring force on each bore node for the bore's motion
            (dr, dt) short of the reference (the ideal wave, turned by the output) [N / mm]:
            the uniform tangential springs and the cup's modal term (W diag(c) W^T)."""
            q = W_cup @ (c_cup * (W_cup.T @ np.concatenate([dr, dt])))
            return q[:nb], k * dt + q[nb:]

        def nodal(fr, ft):  # x components of every bore node, then y
            return np.concatenate([fr * e_r[:, 0] + ft * t_b[:, 0], fr * e_r[:, 1] + ft * t_b[:, 1]])

        np.add.at(f_a, idx, nodal(*spring_force(ur_kin, ut_kin)))
        np.add.at(f_b, idx, nodal(*spring_force(np.zeros(nb), rb)))

        def torque(u, theta):  # ccw spring moment on the FS [N mm / mm]
            un = u.reshape(-1, 2)[bore]
            dr = ur_kin - np.sum(e_r * un, axis=1)
            dt = ut_kin + rb * theta - np.sum(t_b * un, axis=1)
            return float(np.sum(rb * spring_force(dr, dt)[1]))

        if cfg.bore == "radial":
            ur = w0 * np.cos(2 * (th_b - MAJOR)) + cfg.cam_interference_mm
            equal = ContactRows(
                bore,
                e_r,
                -ur,
                -np.ones((len(bore), 2), np.int64),
                np.zeros(len(bore)),
                np.zeros(len(bore), np.int64),
                w_bore,
            )
    cam = None
    if cfg.bore == "cam":
        cam = rigid_polyline(cam_polyline(cfg.cam, r_b, w0, cfg.cam_interference_mm, MAJOR), "outside")
    # tooth-surface nodes
    tooth_facets = np.concatenate([f for n, f in mesh_sk.boundaries.items() if n != "bore"])
    tnodes, w_t = boundary_weights(basis, tooth_facets, corners_only=True)
    xt = locs[:, tnodes].T
    pitch = 2 * np.pi / z
    ang_cw = np.arctan2(xt[:, 0], xt[:, 1])
    tooth_of = np.mod(np.round(ang_cw / pitch).astype(int), z)
    loc_x = xt[:, 0] * np.cos(tooth_of * pitch) - xt[:, 1] * np.sin(tooth_of * pitch)  # x in the tooth frame
    tip_facets = mesh_sk.boundaries.get("tip", np.zeros(0, int))
    tip_nodes = np.unique(basis.get_dofs(tip_facets).all()) if len(tip_facets) else np.zeros(0, int)
    is_tip = np.isin(tnodes, tip_nodes)
    cs_master, cs_dev = (None, None) if cs is None else _cs_master(cs)
    search = cfg.search_distance_coef * m
    # the system the contact acts on: the FS ring alone, or FS and elastic CS side by side
    n_fs = N
    K_all, f_a_all, f_b_all, D_all, va_all, vb_all, locs_all = K, f_a, f_b, D, va, vb, locs
    cs_body = None
    if cs is not None and cfg.circular_spline == "elastic":
        cs_body = _cs_body(cs, fe_cfg, cfg, n_fs // 2)
        cs_master, cs_dev = cs_body.master, None
        K_all = sp.block_diag([K, cs_body.K], format="csr")
        n_cs = cs_body.K.shape[0]
        f_a_all, f_b_all = np.concatenate([f_a, np.zeros(n_cs)]), np.concatenate([f_b, np.zeros(n_cs)])
        D_all = np.concatenate([D, n_fs + cs_body.dirichlet])
        va_all = np.concatenate([va, np.zeros(len(cs_body.dirichlet))])
        vb_all = np.concatenate([vb, np.zeros(len(cs_body.dirichlet))])
        locs_all = np.hstack([locs, cs_body.locs])
    N_all = K_all.shape[0]

    def torque_all(u, theta):
        return torque(u[:n_fs], theta)

    def tooth_projection(un):
        """Every tooth-surface node at the nodal displacements ``un`` (n, 2) projected on the CS."""
        return project(cs_master.moved(un), xt + un[tnodes])

    def rows_about(u_ref):
        """Cam and tooth rows linearised about u_ref (tooth candidates re-searched)."""
        un = u_ref.reshape(-1, 2)
        if cs_master is None:
            cand = np.zeros(0, np.int64)
            tooth = _empty_rows()
        else:
            pr = tooth_projection(un)
            # nodes within the search distance; if none is, those within it of the nearest
            # (a torque turns the ring until teeth touch: without rows it would be ignored);
            # where the reference penetrates, the search grows by the deepest penetration (the
            # nodes move by about that much, and a short search made a deeply interfering
            # pair's pairing converge too slowly)
            gmin = float(pr.gap.min()) if len(pr.gap) else 0.0
            cut = gmin + search if gmin > search else search + max(0.0, -gmin)
            cand = np.flatnonzero(pr.gap < cut)
            tooth = build_rows(locs_all, tnodes[cand], w_t[cand], cs_master, u_ref)
        if cam is None:
            return tooth, cand, 0
        camr = build_rows(locs_all, bore, w_bore, cam, u_ref)
        joined = ContactRows(
            *(np.concatenate([getattr(camr, f), getattr(tooth, f)]) for f in ContactRows.__dataclass_fields__)
        )
        return joined, cand, len(bore)

    def missed_contacts(u, cand) -> int:
        """Tooth nodes that penetrate the CS at ``u`` but had no row (they were beyond the
        search distance at the reference): a converged pairing must have none, whatever
        the search distance, so the result does not depend on it."""
        if cs_master is None:
            return 0
        pen = np.flatnonzero(tooth_projection(u.reshape(-1, 2)).gap < -cfg.gap_tol_mm)
        return int(np.count_nonzero(~np.isin(pen, cand)))

    fpos = comp = u_a = u_b = None
    setup_s = 0.0
    lcp_s = [0.0]
    if cfg.solver == "condensed":
        t0 = time.perf_counter()
        free = np.ones(N_all, bool)
        free[D_all] = False
        fpos = np.where(free, np.cumsum(free) - 1, -1)
        Kf = K_all[free][:, free]
        # the DOFs the rows can touch: every bore node (cam / radial bore) and the tooth
        # nodes predicted near the CS by the ideal wave's motion (2 x the search
        # distance), with the CS surface nodes near them (elastic CS); later
        # candidates are added by back-solves (Compliance.extend)
        pre = [bore] if cfg.bore != "prescribed" else []
        first = list(pre)
        if cs_master is not None:
            from scipy.spatial import cKDTree

            from pipeline.fe.flexspline import kinematic_displacement

            x_kin = xt + kinematic_displacement(xt, r_m, w0, MAJOR)
            pr0 = project(cs_master, x_kin)
            pre_cut = max(PRESET_COEF * m, PRESET_FACTOR * search)
            near = pr0.gap < pre_cut
            pre.append(tnodes[near])
            near_first = pr0.gap < min(max(FIRST_COEF * m, FIRST_FACTOR * search), pre_cut)
            first.append(tnodes[near_first])
            # the CS nodes near the tooth nodes the old 0.2 m preset took (measured so); G
            # up front on those near the tooth nodes formed up front
            cs_near = pr0.gap < max(CS_NEAR_COEF * m, 2.0 * search)
            if cs_body is not None and cs_near.any():
                mn = np.unique(cs_master.nodes)
                reach = max(CS_PRESET_COEF * m, CS_PRESET_FACTOR * search) + 2.0 * cs_body.seg_mm
                d, _ = cKDTree(x_kin[cs_near]).query(locs_all[:, mn].T)
                pre.append(mn[d < reach])
                if near_first.any():
                    d, _ = cKDTree(x_kin[near_first]).query(locs_all[:, mn].T)
                    first.append(mn[d < min(reach, CS_FIRST_COEF * m + 2.0 * cs_body.seg_mm)])
        nodes0 = np.unique(np.concatenate(pre)) if pre else np.zeros(0, np.int64)
        logger.info(
            "condensed set: %d bore nodes, %d tooth nodes near the CS (of %d; %d of them formed up front), "
            "%d nodes in all",
            len(pre[0]) if cfg.bore != "prescribed" else 0,
            int(np.count_nonzero(near)) if cs_master is not None else 0,
            len(tnodes),
            int(np.count_nonzero(near_first)) if cs_master is not None else 0,
            len(nodes0),
        )
        say(f"condensing the ring onto {2 * len(nodes0)} contact DOFs")
        dofs0 = fpos[np.concatenate([2 * nodes0, 2 * nodes0 + 1])]
        first0 = np.unique(np.concatenate(first)) if first else np.zeros(0, np.int64)
        first0 = fpos[np.concatenate([2 * first0, 2 * first0 + 1])]
        if cs_body is None:
            comp = Compliance(Kf, dofs0, fe_cfg.backend, first=first0)
        else:  # two bodies, coupled only by the rows: each condensed and inverted on its own
            n_fs_free = int(np.count_nonzero(free[:n_fs]))
            comp = BlockCompliance(
                Kf, dofs0, [(0, n_fs_free), (n_fs_free, Kf.shape[0])], fe_cfg.backend, first=first0
            )
        if W_cup is not None and W_cup.shape[1]:
            t_cup = time.perf_counter()
            # (free DOFs, r): each mode's weighted pattern along the bore nodes' normals and tangents
            Wr, Wt = W_cup[: len(bore)], W_cup[len(bore) :]
            U = sp.coo_matrix(
                np.vstack([Wr * e_r[:, :1] + Wt * t_b[:, :1], Wr * e_r[:, 1:] + Wt * t_b[:, 1:]])
            )
            rows_x = np.concatenate([fpos[2 * bore], fpos[2 * bore + 1]])
            U = sp.csr_matrix((U.data, (rows_x[U.row], U.col)), shape=(Kf.shape[0], U.shape[1]))
            comp.add_low_rank(U, c_cup)
            logger.info(
                "modal cup: %d modes added to the compliance in %.2f s",
                U.shape[1],
                time.perf_counter() - t_cup,
            )
        ua_v, ub_v = np.zeros(N_all), np.zeros(N_all)
        ua_v[D_all], ub_v[D_all] = va_all, vb_all
        KfD = K_all[free][:, D_all]
        rhs = np.column_stack([f_a_all[free] - KfD @ va_all, f_b_all[free] - KfD @ vb_all])
        sol = comp.solve(rhs)
        ua_v[free], ub_v[free] = sol[:, 0], sol[:, 1]
        u_a, u_b = ua_v, ub_v
        setup_s = time.perf_counter() - t0

    def solve(rows, target, active0):
        """(result, factorisations) of one linearisation."""
        if comp is not None:
            res = solve_rows_condensed(
                comp,
                fpos,
                rows,
                u_a,
                u_b,
                equal=equal,
                torque=None if target is None else torque_all,
                target=target or 0.0,
                active0=active0,
                gap_tol_mm=cfg.gap_tol_mm,
            )
            lcp_s[0] += res.seconds
            return res, 0
        res = solve_active_set(
            K,
            rows,
            f_a,
            f_b,
            D,
            va,
            vb,
            equal=equal,
            torque=None if target is None else torque,
            target=target or 0.0,
            active0=active0,
            gap_tol_mm=cfg.gap_tol_mm,
            max_iter=cfg.max_iterations,
            backend=fe_cfg.backend,
        )
        return res, res.iterations

    # 1. the wave generator alone (no tooth rows), re-linearised to a fixed point
    say("wave generator state")
    u_ref = np.zeros(N_all)
    wg_iters, facts = [], 0
    if cam is not None:
        lam_prev, act = None, None
        for _ in range(cfg.max_outer):
            camr = build_rows(locs_all, bore, w_bore, cam, u_ref)
            # output held at theta = 0: without teeth the ring's rotation on a frictionless
            # cam is neutral (a rigid turn of the deformed state costs no energy)
            res, nfac = solve(camr, None, act)
            wg_iters.append(res.iterations)
            facts += nfac
            if (
                lam_prev is not None
                and np.array_equal(res.active, act)
                and _change(res.lam, lam_prev) <= cfg.force_rtol
            ):
                break
            lam_prev, act, u_ref = res.lam, res.active, res.u
        else:
            raise ContactError(f"wave-generator contact not converged in {cfg.max_outer} re-linearisations")
        u_ref = res.u
    else:
        res, nfac = solve(_empty_rows(), None, None)
        facts += nfac
        u_ref = res.u
    logger.info("wave generator state: %d factorisations %s", facts, wg_iters)
    # 2. torques, ascending in magnitude from the no-load state
    torques = sorted(set((0.0, *cfg.torques_nm)), key=abs) if cs_master is not None else [0.0]
    steps, u_states, prev_active_nodes = [], [], None
    dropped: dict = {}
    for T in torques:
        say(f"{T:g} N m")
        try:
            t0 = time.perf_counter()
            bs0 = comp.back_solves if comp is not None else 0
            target = -T * 1000.0 / b  # ccw moment on the FS per unit face width [N mm / mm]
            lam_prev, act_nodes, iters, nf = None, prev_active_nodes, [], 0
            ref = u_ref
            changes, relaxed = [], False
            for _ in range(cfg.max_outer):
                rows, cand, ncam = rows_about(ref)
                key = _node_keys(rows, ncam)
                active0 = None if act_nodes is None else np.isin(key, act_nodes)
                # no load: with no tooth touching at theta = 0 the ring (and the output) turns
                # freely (on the frictionless cam, or with a prescribed bore), the torque row
                # is singular and an undetermined turn let the no-load pairing drift: the
                # rotation is defined as 0, as in the wave-generator state; if a tooth touches
                # at theta = 0 the torque row fixes theta as at any torque
                free_turn = T == 0.0 and len(cand) > 0
                res, nfac = solve(rows, None if free_turn else (target if len(cand) else None), active0)
                if free_turn and res.active[ncam:].any():
                    res, nfac2 = solve(rows, target, active0)
                    nfac += nfac2
                iters.append(res.iterations)
                nf += nfac
                new_nodes = key[res.active]
                lam_map = dict(zip(key[res.active], res.lam[res.active], strict=True))
                logger.info(
                    "torque %g N m, linearisation %d: %d rows, %d active (%d before), force change %.2e",
                    T,
                    len(iters),
                    len(rows),
                    len(new_nodes),
                    -1 if act_nodes is None else len(act_nodes),
                    np.inf if lam_prev is None else _change_map(lam_map, lam_prev),
                )
                if lam_prev is not None and logger.isEnabledFor(logging.DEBUG):
                    sw = set(new_nodes) ^ set(act_nodes)
                    worst = max(lam_map, key=lambda k: abs(lam_map[k] - lam_prev.get(k, 0.0)), default=None)
                    logger.debug(
                        "  switched rows %d (largest force among them %.3g of the max); largest change at key %s "
                        "(%s), %.4g -> %.4g",
                        len(sw),
                        max((max(lam_map.get(k, 0.0), lam_prev.get(k, 0.0)) for k in sw), default=0.0)
                        / max(max(lam_map.values(), default=1.0), 1e-300),
                        worst,
                        "cam"
                        if worst is not None and worst < 0
                        else "tooth %s"
                        % (
                            tooth_of[np.flatnonzero(tnodes == worst)[0]]
                            if worst is not None and worst >= 0 and np.any(tnodes == worst)
                            else "?"
                        ),
                        lam_prev.get(worst, 0.0) if worst is not None else 0.0,
                        lam_map.get(worst, 0.0) if worst is not None else 0.0,
                    )
                    if worst is not None:
                        r_w = np.flatnonzero(key == worst)
                        if len(r_w):
                            r_w = int(r_w[0])
                            logger.debug(
                                "  that row: segment %d, t %.4f, normal (%.5f, %.5f), gap at the reference %.3e mm",
                                rows.segment[r_w],
                                rows.t[r_w],
                                rows.normal[r_w, 0],
                                rows.normal[r_w, 1],
                                rows.g0[r_w] + float((rows.matrix(len(ref))[r_w] @ ref)[0]),
                            )
                if (
                    lam_prev is not None
                    and set(new_nodes) == set(act_nodes)
                    and _change_map(lam_map, lam_prev) <= cfg.force_rtol
                ):
                    missed = missed_contacts(res.u, cand)
                    if not missed:
                        break
                    logger.info(
                        "torque %g N m: %d tooth nodes without a row penetrate the CS at the solution; re-searched",
                        T,
                        missed,
                    )
                changes.append(np.inf if lam_prev is None else _change_map(lam_map, lam_prev))
                # a pairing that does not contract (a slave alternating between neighbouring
                # master segments, or tooth pairs switching) is re-linearised about the
                # mean of the last reference and the new solution (under-relaxation 1/2);
                # the fixed point, and so the converged result, is the same
                # (kept for the rest of this torque once it happened: relaxing only every
                # other step let an oscillating pairing bounce back, 0.75 per two steps)
                relaxed = relaxed or (len(changes) >= 2 and changes[-1] > cfg.relax_ratio * changes[-2])
                lam_prev, act_nodes = lam_map, new_nodes
                ref = 0.5 * (ref + res.u) if relaxed else res.u
            else:
                raise ContactError(
                    f"torque {T:g} N m: contact pairing not converged in {cfg.max_outer} re-linearisations"
                )
            outer = len(iters)
            prev_active_nodes = new_nodes
            u_ref = res.u if T == 0.0 else u_ref
            steps.append(
                _step(
                    T,
                    res,
                    rows,
                    ncam,
                    cand,
                    tnodes,
                    tooth_of,
                    loc_x,
                    is_tip,
                    locs_all,
                    b,
                    w_bore,
                    th_b,
                    torque_all,
                    z,
                    outer,
                    tuple(iters),
                    nf,
                    time.perf_counter() - t0,
                )
            )
            if comp is not None:
                steps[-1] = replace(steps[-1], back_solves=comp.back_solves - bs0)
            if cs_body is not None:
                steps[-1] = replace(steps[-1], cs_reaction=cs_body.reaction(res, rows, ncam, b))
            u_states.append(res.u[:n_fs])
            logger.info(
                "torque %g N m: %d outer, active-set iterations %s, %.2f s",
                T,
                outer,
                iters,
                time.perf_counter() - t0,
            )
        except ContactError as exc:
            # a torque above ``drop_above_nm`` that does not converge costs only itself and
            # the larger ones: the solved steps (and the setup) are kept
            if drop_above_nm is None or abs(T) <= drop_above_nm * (1 + 1e-9):
                raise
            dropped = {
                "torques_nm": [t for t in torques if abs(t) >= abs(T)],
                "reason": f"{type(exc).__name__}: {exc}",
            }
            logger.warning("contact at %g N m not solved (%s); kept the torques below it", T, exc)
            break
    t_solve = time.perf_counter() - t_start - t_mesh
    t1 = time.perf_counter()
    say("root stresses")
    steps = _root_stresses(steps, u_states, basis, geom, E, nu, fe_cfg.plane)
    t_post = time.perf_counter() - t1
    phi_deg = np.degrees(np.angle(np.exp(-1j * np.arange(z) * pitch)))
    windup = _windup(steps, k_cup)
    return RingContactResult(
        physics_text(cfg, fe_cfg.plane, b, w0),
        _readonly(phi_deg),
        _readonly(np.degrees(np.angle(np.exp(1j * (th_b - MAJOR))))),
        tuple(steps),
        k_cup / 1000.0,
        windup,
        N,
        {
            "mesh_s": t_mesh,
            "contact_s": t_solve,
            "root_stress_s": t_post,
            "factorizations_wave_generator": facts,
            **_cost(cfg.solver, comp, steps, facts),
            **({"setup_s": setup_s} if comp is not None else {}),
            "assemble_s": t_asm + (cs_body.assemble_s if cs_body is not None else 0.0),
            "lcp_s": lcp_s[0],
        },
        len(tnodes),
        {
            **cup_extra,
            **(
                ({} if cs_dev is None else {"cs_smoothing_deviation_mm": cs_dev})
                if cs_body is None
                else {
                    "cs_dofs": cs_body.dofs,
                    "cs_outer_radius_mm": cs_body.outer_radius_mm,
                    "cs_segments": len(cs_master.p0),
                }
            ),
        },
        dropped,
    )


def _cs_body(cs, fe_cfg, cfg: ContactConfig, node_offset: int):
    """The elastic circular spline: P2 ring mesh (tooth space centred on +y, as the
    rigid one), its stiffness, the held outer boundary, and its tooth surface as
    elastic master segments (scalar node numbers after the FS's ``node_offset``)."""
    from types import SimpleNamespace

    from skfem import Basis, ElementTriP2

    from pipeline.contact.master import elastic_boundary
    from pipeline.fe.elasticity import assemble_stiffness
    from pipeline.geometry.segment import rotate_polar
    from pipeline.mesh.cs_ring_mesh import mesh_cs_ring
    from pipeline.mesh.skfem_io import to_skfem

    outer = cfg.cs_outer_radius_mm or cfg.cs_outer_radius_coef * cs.root_radius
    seg = cfg.cs_tooth_size_coef * cs.module_mm
    ring = mesh_cs_ring(smoothed_cs(cs)[0], outer, tooth_size_mm=seg)  # the surface the rigid CS uses
    msh = ring.mesh
    msh.points[:, :2] = rotate_polar(msh.points[:, :2], np.pi / cs.z)
    sk = to_skfem(msh)
    basis = Basis(sk, ElementTriP2())
    E = cfg.cs_youngs_modulus_mpa or fe_cfg.youngs_modulus_mpa
    t0 = time.perf_counter()
    K = assemble_stiffness(basis, E, fe_cfg.poisson_ratio, fe_cfg.plane).tocsr()
    t_asm = time.perf_counter() - t0
    held = np.unique(basis.get_dofs(sk.boundaries["cs_outer"]).all())
    dirichlet = np.sort(np.concatenate([2 * held, 2 * held + 1]))
    facets = np.concatenate(
        [sk.boundaries[g] for g in ("cs_tip", "cs_flank_drive", "cs_flank_coast", "cs_root")]
    )
    ms = elastic_boundary(basis, facets, smooth_normals=True)
    master = Segments(ms.p0, ms.p1, ms.normal, ms.nodes + node_offset, ms.vertex_normal)
    n_fs = 2 * node_offset
    K_D = K[dirichlet]
    x_held = basis.doflocs[:, held].T

    def reaction(res, rows, ncam, b_mm):
        """CS equilibrium: the support reaction at the outer boundary against the contact
        forces on the CS teeth (B_cs^T lam, at the CS nodes): force and moment [N, N m]."""
        u_cs = res.u[n_fs:]
        r = (K_D @ u_cs).reshape(-1, 2)  # held nodes: (x, y) pairs in DOF order 2 s, 2 s + 1
        f_r = r.sum(axis=0)
        m_r = float(np.sum(x_held[:, 0] * r[:, 1] - x_held[:, 1] * r[:, 0]))
        tooth = ContactRows(*(getattr(rows, f)[ncam:] for f in ContactRows.__dataclass_fields__))
        f_c = (tooth.matrix(len(res.u)).T @ res.lam[ncam:])[n_fs:].reshape(-1, 2)
        xc = basis.doflocs.T
        f_cs = f_c.sum(axis=0)
        m_cs = float(np.sum(xc[:, 0] * f_c[:, 1] - xc[:, 1] * f_c[:, 0]))
        scale_f = max(float(np.abs(f_c).sum()), np.finfo(float).tiny)
        scale_m = max(
            float(np.sum(np.abs(xc[:, 0] * f_c[:, 1]) + np.abs(xc[:, 1] * f_c[:, 0]))), np.finfo(float).tiny
        )
        return {
            "support_force_n": (f_r * b_mm).tolist(),
            "support_moment_nm": m_r * b_mm / 1000.0,
            "teeth_force_n": (f_cs * b_mm).tolist(),
            "teeth_moment_nm": m_cs * b_mm / 1000.0,
            "force_residual_rel": float(np.linalg.norm(f_r + f_cs)) / scale_f,
            "moment_residual_rel": abs(m_r + m_cs) / scale_m,
        }

    logger.info("elastic CS: %d DOFs, %d held, %d master segments", K.shape[0], len(dirichlet), len(ms.p0))
    return SimpleNamespace(
        K=K,
        dirichlet=dirichlet,
        locs=basis.doflocs,
        master=master,
        seg_mm=seg,
        reaction=reaction,
        dofs=K.shape[0],
        assemble_s=t_asm,
        outer_radius_mm=outer,
    )


def _cost(solver: str, comp, steps, facts_wg: int) -> dict:
    """Factorisations, back-solves and the seconds split of the linear algebra."""
    if comp is None:
        return {
            "solver": solver,
            "factorizations": facts_wg + sum(s.factorizations for s in steps),
            "back_solves": 0,
        }
    return {
        "solver": solver,
        "factorizations": comp.factorizations,
        "back_solves": comp.back_solves,
        "condensed_dofs": comp.condensed_dofs,
        "compliance_dofs": len(comp.dofs),
        "dense_solves": comp.dense_solves,
        **comp.seconds,
    }


def _empty_rows() -> ContactRows:
    shapes = (((), int), ((2,), float), ((), float), ((2,), int), ((), float), ((), int), ((), float))
    return ContactRows(*(np.zeros((0, *s), dt) for s, dt in shapes))


def _node_keys(rows: ContactRows, ncam: int) -> np.ndarray:
    """A node id per row that survives re-linearisation (bore and tooth nodes distinct)."""
    key = rows.slave.astype(np.int64).copy()
    key[:ncam] = -1 - key[:ncam]
    return key


def _change(lam, lam_prev) -> float:
    return float(np.max(np.abs(lam - lam_prev))) / max(float(np.max(np.abs(lam))), np.finfo(float).tiny)


def _change_map(new: dict, old: dict) -> float:
    scale = max(max(new.values(), default=0.0), np.finfo(float).tiny)
    return max((abs(v - old.get(k, 0.0)) for k, v in new.items()), default=0.0) / scale


def _step(
    T,
    res: ActiveSetResult,
    rows,
    ncam,
    cand,
    tnodes,
    tooth_of,
    loc_x,
    is_tip,
    locs,
    b,
    w_bore,
    th_b,
    torque,
    z,
    outer,
    iters,
    nf,
    secs,
) -> TorqueStep:
    lam = res.lam
    x = locs[:, rows.slave].T
    F = lam[:, None] * rows.normal  # force on the FS per unit face width [N/mm]
    mom = x[:, 0] * F[:, 1] - x[:, 1] * F[:, 0]
    lt = lam[ncam:]
    tid = tooth_of[cand]
    drive = loc_x[cand] > 0
    tip = is_tip[cand]
    Ft = F[ncam:]

    def per_tooth(mask):
        v = np.zeros((z, 2))
        np.add.at(v, tid[mask], Ft[mask])
        return np.linalg.norm(v, axis=1) * b

    tooth_force = per_tooth(np.ones(len(lt), bool))
    drive_f, coast_f, tip_f = per_tooth(drive & ~tip), per_tooth(~drive & ~tip), per_tooth(tip)
    on = lt > 0
    p = lt / rows.weight[ncam:]
    bore_p = np.zeros(len(w_bore))
    if ncam:
        bore_p = lam[:ncam] / w_bore
    elif len(res.lam_equal):
        bore_p = res.lam_equal / w_bore
    m_teeth, m_cam = float(mom[ncam:].sum()), float(mom[:ncam].sum())
    m_out = torque(res.u, res.theta)
    # radial-bore reactions act through the axis (no moment); a prescribed bore's
    # reactions are the output itself (m_out)
    # relative to the sum of the moments' sizes: at no load the net tooth moment is a
    # near-cancellation of large preload moments, so it is no scale for round-off
    scale = max(abs(m_out), float(np.abs(mom).sum()), np.finfo(float).tiny)
    F_all = F.sum(axis=0)
    return TorqueStep(
        torque_nm=T,
        rotation_rad=-res.theta,
        tooth_force_n=_readonly(tooth_force),
        drive_force_n=_readonly(drive_f),
        coast_force_n=_readonly(coast_f),
        tip_force_n=_readonly(tip_f),
        teeth_drive=int(len(np.unique(tid[on & drive]))),
        teeth_coast=int(len(np.unique(tid[on & ~drive]))),
        peak_pressure_mpa=float(p.max()) if len(p) else 0.0,
        bore_pressure_mpa=_readonly(bore_p),
        moments={
            "teeth_nm": m_teeth * b / 1000.0,
            "cam_nm": m_cam * b / 1000.0,
            "output_nm": m_out * b / 1000.0,
            "residual_rel": abs(m_out + m_teeth + m_cam) / scale,
        },
        forces={
            "teeth_n": (Ft.sum(axis=0) * b).tolist(),
            "cam_n": (F[:ncam].sum(axis=0) * b).tolist(),
            "all_n": (F_all * b).tolist(),
        },
        outer=outer,
        iterations=iters,
        factorizations=nf,
        seconds=secs,
    )


def _root_stresses(steps, u_states, basis, geom, E, nu, plane):
    """Surface-tangent root stress of every tooth at the same root points, at every torque
    (P2 recovery): :class:`RootSamples` and its per-tooth maximum ``root_stress_mpa``."""
    from dataclasses import replace

    from pipeline.fe.flexspline import Solution
    from pipeline.fe.load_cases import COMBINED
    from pipeline.fe.root_sampling import sample_root
    from pipeline.fe.stress import stresses_many

    fields = stresses_many(basis, u_states, E, nu, plane)
    z = len(geom.tooth_angles)
    out, layout = [], None
    for step, u, fld in zip(steps, u_states, fields, strict=True):
        # sample_root samples the cases of ``sol.u``: the contact state is one combined case
        sol = Solution(basis, {COMBINED: u}, {COMBINED: fld}, basis.N * 2, {})
        smp = sample_root(sol, geom)
        if layout is None:
            layout = _root_layout(smp, geom.tooth_angles)
        rows, side, local, radius, offset = layout
        table = np.asarray(smp[f"{COMBINED}_st"], float)[rows]  # (Z, P)
        samples = RootSamples(table, side, local, radius, offset)
        out.append(replace(step, root_stress_mpa=_readonly(table.max(axis=1)), root_samples=samples))
    if out:
        logger.info(
            "root samples: %d points per tooth on %d teeth, largest point offset from tooth 0's %.3g um",
            len(layout[1]),
            z,
            1e3 * float(np.max(layout[4])),
        )
    return out


def _root_layout(smp: dict, tooth_angles: np.ndarray):
    """Row indices of ``sample_root``'s table as (Z, P) by (tooth, side, local), the points'
    side / local / radius, and each tooth's largest offset from tooth 0's points.

    Raises ValueError when a tooth lacks one of tooth 0's points (the teeth must share
    their root points for a column to be one material point)."""
    tooth = smp["tooth"].astype(int)
    keys = list(zip(smp["side"], smp["local"].astype(int), strict=True))
    z = len(tooth_angles)
    ref = sorted({k for k, t in zip(keys, tooth, strict=True) if t == 0})
    col = {k: p for p, k in enumerate(ref)}
    rows = np.full((z, len(ref)), -1, dtype=int)
    for r, (k, t) in enumerate(zip(keys, tooth, strict=True)):
        if k in col:
            rows[t, col[k]] = r
    if np.any(rows < 0):
        bad = sorted(set(np.flatnonzero(np.any(rows < 0, axis=1)).tolist()))
        raise ValueError(f"root samples: teeth {bad[:5]} lack some of tooth 0's {len(ref)} root points")
    # each tooth's read points brought into tooth 0's frame: tooth j is tooth 0 turned
    # clockwise by angle_j - angle_0 (geometry.segment.rotate_polar), so turn it back
    x, y = smp["x_mm"][rows], smp["y_mm"][rows]
    a = (np.asarray(tooth_angles, float) - tooth_angles[0])[:, None]
    c, s = np.cos(a), np.sin(a)
    xr, yr = c * x - s * y, s * x + c * y
    offset = np.max(np.hypot(xr - xr[0], yr - yr[0]), axis=1)
    side = tuple(str(k[0]) for k in ref)
    local = np.array([k[1] for k in ref], dtype=int)
    return rows, side, local, np.asarray(smp["r_mm"], float)[rows[0]], offset


def _windup(steps, k_cup_nmm: float) -> dict:
    """Torque vs output rotation and its secant slopes; the mesh part removes the cup twist."""
    T = np.array([s.torque_nm for s in steps])
    th = np.array([s.rotation_rad for s in steps])
    order = np.argsort(T)
    T, th = T[order], th[order]
    th_mesh = th - T * 1000.0 / k_cup_nmm
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.diff(T) / np.diff(th)
        slope_mesh = np.diff(T) / np.diff(th_mesh)
    return {
        "torque_nm": T.tolist(),
        "rotation_rad": th.tolist(),
        "rotation_mesh_rad": th_mesh.tolist(),
        "slope_nm_per_rad": slope.tolist(),
        "slope_mesh_nm_per_rad": slope_mesh.tolist(),
    }
