"""The report's typed reader of the fatigue verdict, on what the writer
(:func:`pipeline.fatigue.stage.case_verdict`) produces from a synthetic ring cycle: it reads
the numbers back exactly, and a renamed or mistyped field is a one-line RecordError naming
the field, never a blank on a page."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.config import FEConfig
from pipeline.fatigue.config import FatigueConfig
from pipeline.fatigue.stage import case_verdict
from pipeline.report.records import RecordError, fatigue_record

WHERE = Path("case/metrics.json")


def _verdict(ring: bool = True) -> dict:
    z = 40
    phi = np.sort(((-360.0 * np.arange(z) / z) + 180.0) % 360.0 - 180.0)
    wg = 100.0 * np.cos(2 * np.radians(phi))
    tooth = 30.0 * np.exp(-(((phi - 9.0) / 10.0) ** 2))
    cycle = {
        lc: {
            side: {"phi_deg": phi.tolist(), "stress_mpa": (wg + k * tooth).tolist()}
            for side, k in (("drive", 1.0 * f), ("coast", 0.5 * f))
        }
        for lc, f in (("wave_generator", 0.0), ("combined", 1.0))
    }
    converged = {
        "max_tension_mpa_convergence": {
            "converged": True,
            "levels": [100.0, 100.5, 100.6],
            "extrapolated": 100.7,
            "error_estimate": 0.1,
        }
    }
    v = case_verdict(
        ring_cycle=cycle if ring else None,
        root_combined=converged,
        rim_thickness_mm=2.0,
        fe_cfg=FEConfig(),
        cfg=FatigueConfig(),
        z=z,
    )
    return json.loads(json.dumps(v))  # as metrics.json holds it


def test_the_record_reads_back_what_the_writer_wrote():
    v = _verdict()
    assert v["status"] == "ok"
    rec = fatigue_record(v, WHERE)
    f = rec.factors
    # exact: the same floats, read back
    assert f.fatigue_safety == v["fatigue_safety"] and f.yield_safety == v["yield_safety"]
    assert f.fatigue_safety_error == v["fatigue_safety_error"]
    assert f.fatigue_safety_by_criterion == v["fatigue_safety_by_criterion"]
    assert (f.critical.tooth, f.critical.side, f.critical.phi_deg) == tuple(
        v["critical"][k] for k in ("tooth", "side", "phi_deg")
    )
    assert rec.material.ultimate_strength_mpa == v["material"]["ultimate_strength_mpa"]
    assert rec.endurance_limit_mpa == v["endurance_limit_mpa"] and rec.criterion == v["criterion"]
    assert set(f.states) == set(v["states"]) == {"no_load", "rated", "peak"}
    i = f.state_index()
    assert f.states["rated"].side[i] == f.critical.side
    assert f.states["rated"].alternating_mpa[i] == v["critical"]["alternating_mpa"]


def test_a_verdict_that_did_not_run_has_no_factors():
    v = _verdict(ring=False)
    rec = fatigue_record(v, WHERE)
    assert rec.status == "not run" and not rec.ok and rec.factors is None
    assert rec.reason == v["reason"] and "no whole-ring cycle" in rec.reason


@pytest.mark.parametrize(
    ("path", "writer"),
    [
        ("critical.tooth", "pipeline.fatigue.verdict"),
        ("fatigue_safety", "pipeline.fatigue.verdict"),
        ("states.rated.side", "pipeline.fatigue.verdict"),
        ("material.yield_strength_mpa", "pipeline.fatigue.stage"),
        ("endurance_factors.surface_ka", "pipeline.fatigue.stage"),
        ("life_hours", "pipeline.fatigue.stage"),
    ],
)
def test_a_renamed_field_is_a_one_line_error_naming_it(path, writer):
    v = _verdict()
    *outer, key = path.split(".")
    d = v
    for k in outer:
        d = d[k]
    d[key + "_renamed"] = d.pop(key)
    with pytest.raises(RecordError) as err:
        fatigue_record(v, WHERE)
    msg = str(err.value)
    assert msg == f"{WHERE}: field fatigue.{path} missing (written by {writer})"


def test_a_mistyped_field_is_a_one_line_error():
    v = _verdict()
    v["critical"]["phi_deg"] = "north"
    with pytest.raises(
        RecordError, match=r"field fatigue\.critical\.phi_deg input should be a valid number"
    ) as err:
        fatigue_record(v, WHERE)
    assert "\n" not in str(err.value)


def _engagement() -> dict:
    """engagement.json as the kinematics stage writes it, for a small CTC pair."""
    from pipeline.geometry.ctc import build_ctc_rack
    from pipeline.kinematics.engagement import analyse_engagement
    from pipeline.kinematics.summary import summarise

    res = analyse_engagement(build_ctc_rack(0.5), 40, 42, w0_mm=0.5, rim_thickness_mm=0.5)
    return json.loads(json.dumps(summarise(res)))


def test_the_engagement_record_reads_back_the_kinematics_summary():
    from pipeline.report.records import engagement_record

    e = _engagement()
    rec = engagement_record(e, Path("engagement.json"))
    assert rec.teeth_engaged == e["teeth_engaged"] and rec.tolerance_mm == e["tolerance_mm"]
    assert rec.backlash_by_phi_mm == e["backlash_by_phi_mm"] and rec.interference == e["interference"]
    assert rec.interference_per_tooth_mm == tuple(e["interference_per_tooth_mm"])
    e.pop("teeth_engaged_fraction")
    with pytest.raises(
        RecordError, match=r"field teeth_engaged_fraction missing \(written by pipeline\.kinematics"
    ):
        engagement_record(e, Path("engagement.json"))


def test_the_profile_record_reads_back_the_geometry_numbers(tmp_path):
    """profile.json as the geometry stage computes it and the run writes it."""
    from pipeline import artifacts
    from pipeline.config import load_config
    from pipeline.report.records import profile_record
    from pipeline.stages.geometry import build_geometry

    cfg = load_config(Path(__file__).resolve().parents[2] / "configs" / "small.toml")
    g = build_geometry(cfg.cases[1], cfg.generation, cfg.fe)  # the involute case
    numbers = json.loads(
        artifacts.write_json(tmp_path / "profile.json", g.numbers).read_text(encoding="utf-8")
    )
    rec = profile_record(numbers, Path("profile.json"))
    assert rec.module_mm == numbers["module_mm"] == 0.5
    assert rec.min_fillet_radius_mm == numbers["min_fillet_radius_mm"] and rec.iso_qs == numbers["iso_qs"]
    assert rec.undercut.present == numbers["undercut"]["present"]
    numbers["iso_rhoF"] = numbers.pop("iso_rhoF_mm")
    with pytest.raises(
        RecordError, match=r"field iso_rhoF_mm missing \(written by pipeline\.stages\.geometry"
    ):
        profile_record(numbers, Path("profile.json"))
