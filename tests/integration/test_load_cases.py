"""Load cases as data: a user list of cases solved on one factorisation (2D segment)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import FEConfig
from pipeline.fe.load_cases import CASES, LoadCase, standard_cases
from pipeline.fe.tooth_loads import segment_loads
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.geometry.segment import build_segment
from pipeline.mesh.segment_mesh import mesh_segment, segment_mesh_sizes
from pipeline.mesh.skfem_io import to_skfem
from pipeline.stages.fe2d import solve_config


@pytest.fixture(scope="module")
def segment():
    outline = generate_tooth(build_involute_rack(0.5), 100)
    cfg = FEConfig(levels=1, size_factor=3.0, teeth=3, torque_nm=20.0, face_width_mm=5.0, engaged_teeth=10)
    geom = build_segment(outline, cfg.teeth, cfg.rim_thickness_mm)
    loads = segment_loads(geom, cfg, outline.z)
    sizes = segment_mesh_sizes(cfg, outline.module_mm, loads)
    mesh = to_skfem(mesh_segment(geom, sizes).mesh)
    return mesh, geom, loads, cfg


def test_standard_cases_are_the_default(segment):
    mesh, geom, loads, cfg = segment
    sol = solve_config(mesh, geom, loads, cfg)
    assert tuple(sol.u) == CASES
    assert [c.name for c in sol.cases] == list(CASES)
    # combined is the sum of the other two to round-off (linear model, one operator)
    scale = np.abs(sol.u["combined"]).max()
    assert np.abs(sol.u["combined"] - sol.u["wave_generator"] - sol.u["tooth_load"]).max() <= 1e-12 * scale


def test_a_new_load_state_is_one_more_value_in_the_list(segment):
    """Half the WG with the tooth loads of the central tooth only: linear combination
    of unit solutions, so it must equal 0.5 u_WG + u_(central-tooth load) solved alone."""
    from pipeline.fe.flexspline import solve_cases

    mesh, geom, loads, cfg = segment
    centre = [ld for ld in loads if ld.tooth == len(geom.tooth_angles) // 2]
    cases = (
        *standard_cases(loads),
        LoadCase("half_wg_central", "half the WG, central tooth loaded", tuple(centre), 0.5),
        LoadCase("central_only", "central tooth load, boundary held", tuple(centre), 0.0),
    )
    groups = [g for g in mesh.boundaries if g.endswith(("_drive", "_coast"))]
    sol = solve_cases(
        mesh,
        geom,
        cases=cases,
        flank_groups=groups,
        w0_mm=geom.outline.module_mm,
        phi_major_rad=np.pi / 2,
        E_mpa=cfg.youngs_modulus_mpa,
        nu=cfg.poisson_ratio,
        plane=cfg.plane,
    )
    assert list(sol.u) == [c.name for c in cases]
    want = 0.5 * sol.u["wave_generator"] + sol.u["central_only"]
    # 1e-12: the two columns come from one factorisation; only round-off separates them
    assert np.abs(sol.u["half_wg_central"] - want).max() <= 1e-12 * np.abs(want).max()
    # the central tooth carries a share of the full torque, so its own load differs
    assert (
        np.abs(sol.u["central_only"] - sol.u["tooth_load"]).max() > 1e-3 * np.abs(sol.u["tooth_load"]).max()
    )
    # stresses follow the displacements (linear recovery)
    s = sol.fields["half_wg_central"].nodal.sxx
    s_want = 0.5 * sol.fields["wave_generator"].nodal.sxx + sol.fields["central_only"].nodal.sxx
    assert np.abs(s - s_want).max() <= 1e-9 * np.abs(s_want).max()


def test_repeated_names_are_refused():
    with pytest.raises(ValueError, match="repeated: a"):
        from pipeline.fe.load_cases import check_unique

        check_unique([LoadCase("a", "x"), LoadCase("a", "y")])
    with pytest.raises(ValueError, match="letters, digits"):
        LoadCase("bad name", "x")
