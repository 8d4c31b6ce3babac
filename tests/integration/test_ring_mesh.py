"""The ring mesh built from rotated sector meshes is one conforming mesh of the ring."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree
from skfem import Basis, ElementTriP2

from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.geometry.segment import build_segment
from pipeline.mesh.ring_mesh import mesh_ring
from pipeline.mesh.segment_mesh import MeshSizes, mesh_segment
from pipeline.mesh.skfem_io import to_skfem

Z, M = 40, 0.5


@pytest.fixture(scope="module")
def ring():
    outline = generate_tooth(build_involute_rack(M), Z)
    sizes = MeshSizes(refine=2.0, coarse_factor=2.0)
    rm = mesh_ring(outline, 0.01 * M * Z * 2, sizes, (0, 1, Z - 1))
    return outline, rm, to_skfem(rm.mesh)


def test_copies_share_their_cut_nodes(ring):
    _, rm, mesh = ring
    tri = rm.mesh.cells[0].data
    used = np.unique(tri)
    pairs = cKDTree(rm.mesh.points[used, :2]).query_pairs(1e-9)
    assert not pairs  # every cut node merged: no two used nodes at one place
    # the only boundary left is the outline and the bore: no facet on the cut lines
    named = np.unique(np.concatenate(list(mesh.boundaries.values())))
    assert np.array_equal(np.sort(mesh.boundary_facets()), named)
    assert "cut_left" not in mesh.boundaries and "cut_right" not in mesh.boundaries


def test_area_and_groups_match_the_one_piece_gmsh_ring(ring):
    outline, rm, mesh = ring
    geom = build_segment(outline, Z, 0.01 * M * Z * 2)
    ref = to_skfem(mesh_segment(geom, MeshSizes(refine=2.0, roi_teeth=(0, 1, Z - 1), coarse_factor=2.0)).mesh)
    area = Basis(mesh, ElementTriP2()).dx.sum()
    area_ref = Basis(ref, ElementTriP2()).dx.sum()
    # the bore is a spline through 16 points per sector here and 4 Z points there: they
    # differ by ~2e-5 mm radially, 2e-5 of the area (observed); 1e-4 leaves room
    assert area == pytest.approx(area_ref, rel=1e-4)
    assert set(mesh.boundaries) == set(ref.boundaries) - {"cut_left", "cut_right"}
    for name in ("bore", "root_fillet_drive", "root_fillet_coast"):
        length = np.hypot(*np.diff(mesh.p[:, mesh.facets[:, mesh.boundaries[name]]], axis=1)[:, 0]).sum()
        length_ref = np.hypot(*np.diff(ref.p[:, ref.facets[:, ref.boundaries[name]]], axis=1)[:, 0]).sum()
        # chord sums of two meshes of the same curves: each is short of the arc by
        # ~h^2 / (24 rho^2) (0.3 % for h = 0.05 mm on the 0.19 mm fillet), so 1 %
        assert length == pytest.approx(length_ref, rel=0.01), name


def test_fine_teeth_are_finer_and_quality_is_kept(ring):
    _, rm, _ = ring
    fine, coarse = rm.sectors["fine"], rm.sectors["coarse"]
    assert len(fine.mesh.cells[0].data) > len(coarse.mesh.cells[0].data)
    # the worst triangle sits where a fine cut node meets the coarse root curve (15.5 deg
    # at this deliberately coarse size, 29.5 deg on the default ring, see the ring tests)
    assert rm.quality["min_angle_deg"] > 15.0
    assert rm.quality["triangles"] == 3 * len(fine.mesh.cells[0].data) + (Z - 3) * len(
        coarse.mesh.cells[0].data
    )
