"""Contact as a stage of ``run``: its files, metrics, summary columns, stage times and report
section, all tracing to one ``contact/contact.json``.

One coarse run (``configs/small.toml`` scaled to Z_f 40, m 1, thick rim, coarse element
sizes, one CTC case, ``--no-ring``): about 25 s of CPU.  The pair is rack-generated and
interferes at no load (preloaded), which is what the contact model is for; the test is of
the plumbing and of numbers that must agree wherever they are shown, plus the statics
that hold whatever the mesh.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.report.fmt import num

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

TINY = f"""
extends = "{(CONFIGS / "small.toml").as_posix()}"
name = "tiny_contact"
[gear]
module_mm = 1.0
z_flexspline = 40
z_circular = 42
[fe]
teeth = 3
size_factor = 4.0
levels = 3
torque_nm = 20.0
face_width_mm = 5.0
engaged_teeth = 4
rim_thickness_mm = 2.0
fillet_factor = 0.5
boundary_coef = 0.5
floor_coef = 0.01
[contact]
enabled = true
torques_nm = [0.0, 10.0, 20.0, 40.0]
roi_teeth = 1
[[cases]]
name = "ctc"
[cases.profile]
family = "ctc"
tip_edge_radius_mm = 0.05
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("contact_run")
    cfg = tmp / "tiny.toml"
    cfg.write_text(TINY)
    out = tmp / "out"
    assert main(["run", str(cfg), "--out", str(out), "--no-ring", "--jobs", "1"]) == 0
    return out


def _json(p: Path) -> dict:
    return json.loads(p.read_text(encoding="utf-8"))


def test_contact_files_and_metrics_agree(run_dir):
    folder = run_dir / "ctc" / "contact"
    summary = _json(folder / "contact.json")
    assert summary["status"] == "ok"
    metrics = _json(run_dir / "ctc" / "metrics.json")
    assert metrics["contact"] == summary  # one source: metrics.json carries the same summary
    torques = [s["torque_nm"] for s in summary["steps"]]
    assert torques == [0.0, 10.0, 20.0, 40.0]
    with (folder / "contact_teeth.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * 40  # every tooth at every torque
    for s in summary["steps"]:
        f = np.array([float(r["force_n"]) for r in rows if float(r["torque_nm"]) == s["torque_nm"]])
        st = np.array([float(r["root_stress_mpa"]) for r in rows if float(r["torque_nm"]) == s["torque_nm"]])
        # the CSV is written at 10 significant digits
        assert f.max() == pytest.approx(s["peak_tooth_force_n"], rel=1e-9)
        assert st.max() == pytest.approx(s["max_root_stress_mpa"], rel=1e-9)
        # statics: the moments on the flexspline balance (Lagrange multipliers: exact up
        # to the linear solver's residual, 1e-6 relative as the contact tests state)
        assert s["moments"]["residual_rel"] < 1e-6
        assert s["moments"]["output_nm"] == pytest.approx(
            -s["torque_nm"], abs=1e-9 * max(1.0, s["torque_nm"])
        )
    with (folder / "contact_windup.csv").open() as fh:
        wu = list(csv.DictReader(fh))
    assert [float(r["torque_nm"]) for r in wu] == torques
    # the wind-up secant at the rated torque is T / (theta(T) - theta(0)) of that curve
    th = {float(r["torque_nm"]): float(r["rotation_mesh_rim_rad"]) for r in wu}
    assert summary["rated"]["windup_mesh_rim_secant_n_m_per_rad"] == pytest.approx(
        20.0 / (th[20.0] - th[0.0]), rel=1e-8
    )
    # the ranked stiffness: the slope over the range ending at the rated torque (10 to 20 N m)
    assert summary["rated"]["windup_slope_range_nm"] == [10.0, 20.0]
    assert summary["rated"]["windup_mesh_rim_slope_n_m_per_rad"] == pytest.approx(
        10.0 / (th[20.0] - th[10.0]), rel=1e-8
    )


def test_summary_row_and_stage_times_carry_the_contact_numbers(run_dir):
    rated = _json(run_dir / "ctc" / "contact" / "contact.json")["rated"]
    row = _json(run_dir / "summary.json")["cases"][0]
    assert row["contact_status"] == "ok"
    assert row["contact_teeth_drive"] == rated["teeth_drive"]
    assert row["contact_teeth_coast"] == rated["teeth_coast"]
    assert row["contact_peak_tooth_force_n"] == rated["peak_tooth_force_n"]
    assert row["contact_max_root_stress_mpa"] == rated["max_root_stress_mpa"]
    assert row["contact_windup_mesh_rim_stiffness_n_m_per_rad"] == rated["windup_mesh_rim_slope_n_m_per_rad"]
    assert row["kinematic_max_tooth_force_n"] > 0  # the kinematic model's value beside it
    stages = _json(run_dir / "manifest.json")["stage_times_s"]
    for key in ("contact.mesh", "contact.solve", "contact.stress_recovery", "outputs.contact"):
        assert key in stages and stages[key] >= 0, key
    ranking = _json(run_dir / "summary.json")["ranking"]
    assert ranking["quantities"][0]["quantity"].startswith("root stress from contact")


def _table(html: str, tid: str) -> str:
    m = re.search(rf'<table id="{tid}">(.*?)</table>', html, re.S)
    assert m, f"table {tid} missing"
    return m.group(1)


def test_report_contact_section_shows_the_contact_json_numbers(run_dir):
    html = (run_dir / "report.html").read_text(encoding="utf-8")
    assert 'id="contact"' in html and "Load sharing from contact" in html
    assert "Contact was off" not in html
    summary = _json(run_dir / "ctc" / "contact" / "contact.json")
    rated = summary["rated"]
    cells = re.findall(r"<td[^>]*>(.*?)</td>", _table(html, "tab-contact"), re.S)
    assert cells[0] == "ctc"
    assert f"{rated['teeth_drive']} / {rated['teeth_coast']}" in cells
    assert num(rated["peak_tooth_force_n"], ".0f") in cells
    assert any(c.startswith(num(rated["max_root_stress_mpa"], ".0f")) for c in cells)
    assert num(rated["windup_mesh_rim_slope_n_m_per_rad"], ".3g") in cells
    assert num(rated["windup_mesh_rim_secant_n_m_per_rad"], ".3g") in cells
    steps = re.findall(r"<td[^>]*>(.*?)</td>", _table(html, "tab-contact-steps"), re.S)
    for s in summary["steps"]:
        assert num(s["max_root_stress_mpa"], ".0f") in steps
    for fid in ("fig-contact-load", "fig-contact-per-torque", "fig-contact-teeth", "fig-contact-windup"):
        assert f'id="{fid}"' in html, fid
    # the run's cup stand-in (uniform here, the library default) is the one the report describes
    assert "The cup stand-in decides part of these numbers" in html
    assert "one stiffness for every tangential pattern" in summary["physics"]


def test_contact_fatigue_follows_fixed_root_points(run_dir):
    """The contact verdict reads one material point per column of the ring's root table:
    the point holding the ring's largest root stress has an amplitude at least the per-tooth-
    maximum cycle's (its min over the ring cannot exceed the smallest per-tooth maximum), so
    the worst point's factor is at most that cycle's (Goodman, S_e < S_u)."""
    metrics = _json(run_dir / "ctc" / "metrics.json")
    fc, contact = metrics["fatigue_contact"], metrics["contact"]
    with (run_dir / "ctc" / "contact" / "contact_teeth.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["torque_nm"]) == 20.0]
    per_tooth = np.array([float(r["root_stress_mpa"]) for r in rows])
    old = fc["per_tooth_maximum_cycle"]
    # the old cycle, rebuilt from the per-tooth CSV (10 significant digits)
    assert old["max_mpa"] == pytest.approx(per_tooth.max(), rel=1e-9)
    assert old["min_mpa"] == pytest.approx(per_tooth.min(), rel=1e-9)
    assert old["alternating_mpa"] == pytest.approx(0.5 * (per_tooth.max() - per_tooth.min()), rel=1e-9)
    assert old["fixed_point_alternating_at_ring_max_mpa"] >= old["alternating_mpa"] - 1e-9
    assert fc["fatigue_safety"] <= old["fixed_point_fatigue_safety_at_ring_max"] <= old["fatigue_safety"]
    crit, point = fc["critical"], fc["critical_point"]
    assert crit["side"] == point["side"] and crit["tooth"] == point["tooth_at_max"]
    assert crit["max_mpa"] <= per_tooth.max() + 1e-9  # a point's max is one of the ring's values
    assert crit["max_mpa"] - crit["min_mpa"] == pytest.approx(2 * crit["alternating_mpa"], rel=1e-12)
    # the same points on fine and coarse teeth: read within 1 µm of tooth 0's (the mesh's
    # root elements are 10 µm and more: floor_coef 0.01 x m 1 mm)
    rp = contact["root_points"]
    assert rp["drive"] == rp["coast"] > 0
    assert rp["max_offset_fine_mm"] < 1e-3 and rp["max_offset_coarse_mm"] < 1e-3
    row = _json(run_dir / "summary.json")["cases"][0]
    assert row["contact_fatigue_safety"] == fc["fatigue_safety"]
    assert (row["contact_critical_tooth"], row["contact_critical_side"]) == (crit["tooth"], crit["side"])
    html = (run_dir / "report.html").read_text(encoding="utf-8")
    assert "upper bound" not in html and f"on tooth {point['tooth_at_min']}" in html


def test_report_build_shows_its_parts_in_the_progress(run_dir):
    """The report is not one silent stage: its parts go to the progress display (and the
    run log, which always has the progress lines), in build order."""
    from pipeline.report.build import CONTEXT_PARTS

    log = (run_dir / "run.log").read_text(encoding="utf-8")
    parts = ["reading results", "figures and stress pictures", *CONTEXT_PARTS, "writing html"]
    at = [log.find(f"all: report: {p}") for p in parts]
    assert all(i >= 0 for i in at), dict(zip(parts, at, strict=True))
    assert at == sorted(at)


def test_typed_contact_record_reads_back_the_summary_row(run_dir):
    """The report's contact section reads contact.json through the typed record: the summary
    row's contact numbers are found again there, exactly (one float, written twice)."""
    from pipeline.report.data import read_run
    from pipeline.report.records import contact_record

    run = read_run(run_dir)
    (case,) = run.ok_cases
    rec, row = contact_record(case.folder, case.name), case.row
    assert rec.ok and rec.solved is not None
    rd, k = rec.rated, rec.summary.kinematic
    assert rd.teeth_drive == row["contact_teeth_drive"] and rd.teeth_coast == row["contact_teeth_coast"]
    assert rd.peak_tooth_force_n == row["contact_peak_tooth_force_n"]
    assert rd.max_root_stress_mpa == row["contact_max_root_stress_mpa"]
    assert rd.windup_mesh_rim_secant_n_m_per_rad == row["contact_windup_mesh_rim_secant_n_m_per_rad"]
    assert (
        k.teeth_loaded == row["kinematic_teeth_loaded"]
        and k.max_tooth_force_n == row["kinematic_max_tooth_force_n"]
    )
    assert [s.torque_nm for s in rec.solved.steps] == [0.0, 10.0, 20.0, 40.0]
    assert sorted(rec.teeth) == [0.0, 10.0, 20.0, 40.0] and all(
        len(v["force_n"]) == 40 for v in rec.teeth.values()
    )
    # the fatigue verdict on the contact cycle, through the case record
    fc = case.record.fatigue_contact
    assert fc is not None and fc.factors.fatigue_safety == row["contact_fatigue_safety"]


@pytest.mark.parametrize(
    ("field", "where"),
    [("teeth_drive", "steps.1.teeth_drive"), ("residual_rel", "steps.2.moments.residual_rel")],
)
def test_a_renamed_contact_field_is_a_one_line_error(run_dir, tmp_path, field, where):
    """A field renamed in contact.json fails the report's reader with one line naming it."""
    import shutil

    from pipeline.report.records import RecordError, contact_record

    case = tmp_path / "ctc"
    shutil.copytree(run_dir / "ctc" / "contact", case / "contact")
    path = case / "contact" / "contact.json"
    data = _json(path)
    step = data["steps"][int(where.split(".")[1])]
    d = step["moments"] if "moments" in where else step
    d[field + "_renamed"] = d.pop(field)
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(
        RecordError, match=rf"field {re.escape(where)} missing \(written by pipeline\.stages\.contact"
    ) as err:
        contact_record(case, "ctc")
    assert "\n" not in str(err.value)
