"""Results outside the model's range carry a visible flag (issue 12 item 3).

``[fe] w0_mm = 1e6`` used to give status ok with 7.7e8 MPa and no remark.  The 2D
stage records the range numbers; the summary row, metrics.json and the report's
root-stress cells and findings flag the result.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from pipeline.config import FEConfig
from pipeline.fe.model_range import MAX_DEFLECTION_RATIO, MAX_STRAIN, model_range, range_text, with_yield
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.report.data import CaseData
from pipeline.report.fmt import Table
from pipeline.report.tables import case_stress
from pipeline.stages.fe2d import analyse_segment


def test_bounds_by_hand():
    # seed drive: w0 = m = 0.3 mm on r_m about 41.8 mm, 400 MPa: inside
    ok = model_range(
        w0_mm=0.3, module_mm=0.3, neutral_radius_mm=41.8, max_von_mises_mpa=400.0, youngs_modulus_mpa=206000.0
    )
    assert ok["flags"] == [] and ok["w0_over_radius"] == pytest.approx(0.3 / 41.8)
    assert ok["rim_rotation_rad"] == pytest.approx(1.5 * 0.3 / 41.8)  # theta = 1.5 w0 / r_m
    assert range_text(with_yield(ok, yield_strength_mpa=835.0)) == "ok"
    # just past each bound
    r = 41.8
    far = model_range(
        w0_mm=1.01 * MAX_DEFLECTION_RATIO * r,
        module_mm=0.3,
        neutral_radius_mm=r,
        max_von_mises_mpa=1.01 * MAX_STRAIN * 206000.0,
        youngs_modulus_mpa=206000.0,
    )
    assert len(far["flags"]) == 2
    assert any("small-strain" in f for f in far["flags"]) and any("small-rotation" in f for f in far["flags"])
    y = with_yield(ok, yield_strength_mpa=399.0, material="X")
    assert len(y["flags"]) == 1 and "yield strength 399 MPa of X" in y["flags"][0]
    assert ok["flags"] == []  # with_yield does not change its input


@pytest.fixture(scope="module")
def huge_w0():
    outline = generate_tooth(build_involute_rack(0.5), 100)
    cfg = FEConfig(
        levels=1, size_factor=4.0, teeth=3, w0_mm=1e6, torque_nm=20.0, face_width_mm=5.0, engaged_teeth=10
    )
    return analyse_segment(outline, cfg)


def test_w0_1e6_is_flagged_outside_the_range(huge_w0):
    rng = huge_w0.summary["model_range"]
    assert rng["max_von_mises_mpa"] > 1e8  # the linear model's answer (7.7e8 MPa in the issue)
    assert len(rng["flags"]) == 2  # strain and rotation
    text = range_text(with_yield(rng, yield_strength_mpa=835.0))
    assert text.startswith("OUTSIDE: ") and "yield" in text


def test_report_cell_shows_the_flag(huge_w0):
    rng = with_yield(huge_w0.summary["model_range"], yield_strength_mpa=835.0)
    wg = huge_w0.summary["wave_generator"]
    entry = {
        "max_tension_mpa": wg["max_tension_mpa_finest_level"],
        "max_tension_mpa_error_estimate": 1.0,
        "max_tension_mpa_convergence": {"converged": True},
    }
    # the report reads stresses through the typed record (report/records.py): a minimal one
    conv = SimpleNamespace(converged=True, reason="")
    stress = SimpleNamespace(
        max_tension_mpa=entry["max_tension_mpa"], max_tension_error_mpa=1.0, convergence=conv
    )
    case = CaseData(
        "big",
        {"status": "ok"},
        Path("."),
        metrics={"root_stress": {"wave_generator": entry}, "model_range": rng},
        record=SimpleNamespace(
            root_stress={"wave_generator": stress}, model_range_flags=tuple(rng.get("flags") or ())
        ),
    )
    t = Table("c", ["h"])
    cell = case_stress(t, case, "wave_generator")
    assert cell["cls"] == "nc" and "OUTSIDE model range" in cell["text"]
    assert any("yield" in n for n in t.notes)
