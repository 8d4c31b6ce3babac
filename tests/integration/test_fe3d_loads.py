"""3D loads and solver guards: WG through the face width, coning, line-load distributions,
the memory check, and a small stage run end to end (gmsh, P2, AMG-CG)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import FEConfig
from pipeline.config_fe3d import FE3DConfig
from pipeline.fe.flexspline import kinematic_displacement
from pipeline.fe.tooth_loads import segment_loads
from pipeline.fe3d.loads import coning_factor, face_width_weights, line_load, wg_displacement_3d
from pipeline.fe3d.memory import MemoryBudgetError, check_memory, estimate_gb
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.geometry.segment import build_segment
from pipeline.mesh.segment3d import mesh_segment_3d
from pipeline.mesh.segment_mesh import MeshSizes, load_patch_points
from pipeline.mesh.skfem_io3d import to_skfem_3d

B_MM = 0.6


@pytest.fixture(scope="module")
def outline():
    return generate_tooth(build_involute_rack(0.5), 100)


@pytest.mark.parametrize(
    "kw",
    [
        {"distribution": "uniform"},
        {"distribution": "linear", "slope": 0.6},
        {"distribution": "end_relieved", "relief_mm": 0.1, "relief_ratio": 0.3},
    ],
)
def test_face_width_weights_have_mean_one(kw):
    z = np.linspace(-B_MM / 2, B_MM / 2, 200001)
    q = face_width_weights(z, B_MM, **kw)
    assert np.trapezoid(q, z) / B_MM == pytest.approx(1.0, rel=1e-8)  # trapezoid of a piecewise-linear q
    assert q.min() >= 0


def test_coning_scales_the_ring_field_linearly():
    xyz = np.array([[0.0, 24.0, -0.3], [0.0, 24.0, 0.0], [0.0, 24.0, 0.3]])
    u = wg_displacement_3d(xyz, mean_radius_mm=24.2, w0_mm=0.5, phi_major_rad=np.pi / 2, cup_length_mm=30.0)
    ref = kinematic_displacement(xyz[:1, :2], 24.2, 0.5, np.pi / 2)[0]
    assert np.allclose(u[1], ref)  # w0 applies at the mid-plane
    assert np.allclose(u[:, 1] / ref[1], [1 - 0.01, 1.0, 1 + 0.01])  # diaphragm on the -z side
    assert coning_factor(np.array([-30.0]), 30.0)[0] == 0.0  # no deflection at the diaphragm


def test_line_load_resultant_and_moment_across_the_face_width(outline):
    fe = FEConfig(teeth=1, face_width_mm=B_MM, torque_nm=5.0, engaged_teeth=10)
    geom = build_segment(outline, 1)
    (ld,) = segment_loads(geom, fe, outline.z)
    extra = load_patch_points([ld], 3.0)  # the segment's patch rule at this refine
    mesh, _ = to_skfem_3d(mesh_segment_3d(geom, B_MM, MeshSizes(refine=3.0, extra_points=extra)).mesh)
    groups = [g for g in mesh.boundaries if g.endswith(("_drive", "_coast"))]
    from pipeline.fe3d.elasticity import node_coordinates

    z = node_coordinates(mesh)[:, 2]
    for kw, first_moment in (
        ({"distribution": "uniform"}, 0.0),
        ({"distribution": "linear", "slope": 0.5}, 0.5 / 6),
    ):
        f = line_load(mesh, groups, ld, B_MM, lambda zz, kw=kw: face_width_weights(zz, B_MM, **kw))
        F = np.array([f[0::3].sum(), f[1::3].sum(), f[2::3].sum()])
        # resultant exact by construction: F_n along the 2D flank normal, no axial part
        assert np.allclose(F, ld.force_n_per_mm * B_MM * np.r_[ld.direction, 0.0], rtol=1e-12, atol=1e-12)
        # first moment about the mid-plane / (F b): 0 uniform, k/6 linear. 2e-3 b: the square-root
        # ends of the elliptical patch integrated on unstructured faces leave ~1.6e-3 b (seen)
        fd = f[0::3] * ld.direction[0] + f[1::3] * ld.direction[1]  # signed: P2 vertex forces are negative
        mz = np.sum(z * fd) / (np.linalg.norm(F) * B_MM)
        assert mz == pytest.approx(first_moment, abs=2e-3)


def test_memory_check_refuses_with_one_line():
    est = estimate_gb(2_000_000, 1_500_000, 2, "direct")
    with pytest.raises(MemoryBudgetError) as err:
        check_memory(est["total_gb"], 1.0, "3D P2 mesh of 6000000 DOF (direct)")
    msg = str(err.value)
    assert "\n" not in msg and "max_memory_gb = 1" in msg and "GB" in msg
    assert estimate_gb(100_000, 70_000, 2, "amg")["total_gb"] < est["total_gb"]


def test_stage_runs_with_amg_and_reports_iterations(outline):
    from pipeline.stages.fe3d import analyse_segment_3d

    fe = FEConfig(teeth=1, face_width_mm=B_MM, torque_nm=5.0, engaged_teeth=10)
    res = analyse_segment_3d(outline, fe, FE3DConfig(size_factor=3.0, solver="amg", z_stations=5))
    rep = res.solution.report
    assert rep.solver == "amg" and all(0 < i < 200 for i in rep.iterations)
    assert max(rep.residuals) <= 1e-6
    s = res.summary["combined"]
    assert s["max_tension_mpa"] >= s["mid_plane_max_tension_mpa"] > 0
    assert set(res.samples["z_mm"].round(6)) == set(np.linspace(-B_MM / 2, B_MM / 2, 5).round(6))
    with pytest.raises(MemoryBudgetError):
        analyse_segment_3d(outline, fe, FE3DConfig(size_factor=3.0, solver="amg", max_memory_gb=1e-3))
