"""The segment mesh-size rule, written once (pipeline.mesh.segment_mesh.segment_mesh_sizes)."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from pipeline.config import FEConfig
from pipeline.mesh.segment_mesh import load_patch_points, patch_size_mm, segment_mesh_sizes

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("refine", [0.5, 1.0, 2.0])
def test_patch_size_is_a_quarter_of_the_patch_up_to_refine_2(refine):
    # The rule every caller used before it was moved: w/4 (equal at the default size_factor 2).
    assert patch_size_mm(0.08, refine) == 0.08 / 4


@pytest.mark.parametrize("refine", [3.0, 4.0, 8.0, 16.0])
def test_coarse_levels_keep_facets_inside_the_patch(refine):
    # Scaled by refine, the size is w/2 (two elements across the patch) however coarse the level.
    w = 0.08
    assert patch_size_mm(w, refine) == pytest.approx(w / (2 * refine), rel=1e-15)
    assert patch_size_mm(w, refine) * refine == pytest.approx(w / 2, rel=1e-15)


def test_segment_sizes_follow_the_fe_fields():
    cfg = FEConfig(size_factor=8.0, fillet_factor=0.2, floor_coef=1e-3, boundary_coef=0.1)
    loads = [
        SimpleNamespace(point=(0.1, 40.0), patch_width_mm=0.04),
        SimpleNamespace(point=(-0.1, 40.1), patch_width_mm=0.06),
    ]
    s = segment_mesh_sizes(cfg, 0.3, loads)
    assert (s.fillet_factor, s.refine) == (0.2, 8.0)
    assert s.floor_mm == pytest.approx(3e-4, rel=1e-15) and s.boundary_mm == pytest.approx(0.03, rel=1e-15)
    assert s.extra_points == ((0.1, 40.0, 0.04 / 16), (-0.1, 40.1, 0.06 / 16))
    assert load_patch_points(loads, 2.0) == ((0.1, 40.0, 0.01), (-0.1, 40.1, 0.015))


def test_the_stage_uses_the_rule():
    from pipeline.geometry.generate import generate_tooth
    from pipeline.geometry.involute import build_involute_rack
    from pipeline.stages.fe2d import segment_sizes

    cfg = FEConfig(size_factor=16.0)
    loads = [SimpleNamespace(point=(0.0, 40.0), patch_width_mm=0.05)]
    outline = generate_tooth(build_involute_rack(0.3), 270)
    assert segment_sizes(outline, cfg, loads) == segment_mesh_sizes(cfg, 0.3, loads)


def test_no_caller_writes_the_patch_rule_again():
    # The rule diverged when it was written in three places (w/4 against the capped rule
    # above size_factor 2); any new copy of "patch_width_mm / 4" fails here.
    pattern = re.compile(r"patch_width_mm\s*/\s*4")
    rule = ROOT / "pipeline" / "mesh" / "segment_mesh.py"
    hits = [
        f"{p.relative_to(ROOT)}:{i}"
        for folder in ("pipeline", "benchmarks", "tests")
        for p in sorted((ROOT / folder).rglob("*.py"))
        if p != rule and p != Path(__file__).resolve()
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert not hits, hits
