"""The report's no-load interference / clash-free table and its top-of-report warning (issue 13 point 1)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from pipeline.report.data import CaseData, RunData
from pipeline.report.engagement import clash_table, interfering_cases
from pipeline.report.records import engagement_record

#: the fields engagement.json always has (pipeline.kinematics.summary.summarise), no interference
BASE = {
    "module_mm": 0.3,
    "z_flexspline": 270,
    "z_circular": 272,
    "w0_mm": 0.3,
    "tolerance_mm": 0.005,
    "teeth_engaged": 80,
    "teeth_engaged_fraction": 80 / 270,
    "teeth_interfering": 0,
    "engaged_tooth_angles_deg": [-40.0, 40.0],
    "contact_ratio_drive": 9.0,
    "contact_ratio_paper_claim": None,
    "contact_ratio_definition": "d",
    "backlash_by_phi_mm": {"10": 0.001},
    "interference": False,
    "interference_depth_mm": 0.0,
}


def _run(*engagements: dict | None) -> RunData:
    cases = tuple(
        CaseData(
            f"c{i}",
            {"status": "ok"},
            Path("."),
            engagement=None if e is None else engagement_record(e, Path(f"c{i}/engagement.json")),
            geometry=SimpleNamespace(cs_generation="conjugate"),  # the one profile.json field the table reads
        )
        for i, e in enumerate(engagements)
    )
    return RunData(Path("."), {}, {}, {}, cases)


def test_interfering_pairs_are_named_with_their_depth():
    clean = BASE | {"interference_per_tooth_mm": [0.0, 0.0], "interference_max_per_tooth_mm": 0.0}
    bad = BASE | {"interference_per_tooth_mm": [0.03, 0.0], "interference_max_per_tooth_mm": 0.03}
    assert interfering_cases(_run(clean, bad, None)) == [("c1", 0.03)]


def test_clash_table_rows_and_unscanned_cases():
    scanned = BASE | {
        "interference_per_tooth_mm": [0.0, 0.0],
        "interference_max_per_tooth_mm": 0.0,
        "clash_free_kappa": [[0.9, 1.2]],
        "clash_free_w0_mm": [[0.27, 0.36]],
        "clash_free_engaging_kappa": [[0.95, 1.2]],
        "clash_scan_definition": "d",
    }
    plain = BASE | {"interference_per_tooth_mm": [0.02, 0.01], "interference_max_per_tooth_mm": 0.02}
    t = clash_table(_run(scanned, plain))
    assert t.rows[0][1:] == [
        "conjugate",
        "1",
        "0",
        "0.0",
        "0.900 to 1.200",
        "0.2700 to 0.3600",
        "0.950 to 1.200",
    ]
    assert t.rows[1][3:5] == ["2", "20.0"]
    assert t.rows[1][5] == "not scanned"
    assert clash_table(_run(None)) is None
