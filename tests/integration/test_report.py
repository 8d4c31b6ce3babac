"""The HTML report end to end: written by ``run``, rebuilt by ``report DIR``, self-contained,
showing the summary's numbers; not-converged and failed cases shown as such; bad input
is a one-line error with exit code 2.

One results folder per module: ``run configs/small.toml --no-ring`` (three families,
about 45 s), which also writes the report.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.cli.main import main
from pipeline.report.fmt import num
from pipeline.report.validation import rim_factor

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report") / "small"
    rc = main(["run", str(CONFIGS / "small.toml"), "--out", str(out), "--no-ring"])
    assert rc == 0  # every family of the small config runs (failed cases: the test below)
    return out


def _html(folder: Path) -> str:
    return (folder / "report.html").read_text(encoding="utf-8")


def _rows(folder: Path) -> list[dict]:
    return json.loads((folder / "summary.json").read_text(encoding="utf-8"))["cases"]


def _table(html: str, tid: str) -> str:
    m = re.search(rf'<table id="{tid}">(.*?)</table>', html, re.S)
    assert m, f"table {tid} missing"
    return m.group(1)


def test_run_writes_a_self_contained_report(results):
    html = _html(results)
    imgs = re.findall(r"<img\b[^>]*>", html)
    assert len(imgs) >= 8  # profiles, bars, 2 pictures per case, fillet, convergence, validation
    for tag in imgs:
        src = re.search(r'src="([^"]*)"', tag).group(1)
        assert src.startswith("data:image/png;base64,"), tag[:80]
    # Nothing fetched from anywhere: no remote src/href, stylesheet or script file.
    assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', html)
    assert "<link" not in html
    assert not re.search(r"<script[^>]*\bsrc=", html)


def test_report_shows_the_summary_numbers(results):
    html = _html(results)
    root = _table(html, "tab-root-stress")
    for r in _rows(results):
        assert r["case"] in root
        if r["status"] != "ok":
            assert "failed" in root
            continue
        for lc in ("wave_generator", "tooth_load", "combined"):
            v = r[f"{lc}_max_tension_mpa"]
            # A converged stress as a number, a not-converged one as words (never its finest value).
            assert (num(v, ".1f") in root) if v is not None else ("not converged" in root)
        assert num(r["lewis_stress_mpa"], ".1f") in html
        assert num(r["iso_sigma_F0_mpa"], ".1f") in html
        if r["fe_over_iso"] is not None:
            assert num(r["fe_over_iso"], ".3f") in html
        assert num(r["tooth_stiffness_n_per_mm_um"], ".4g") in _table(html, "tab-stiffness")
    for text in ("ISO 53:1998", "US 4,823,638", "ISO 6336-3:2006", "Shigley", "US 5,458,023"):
        assert text in html
    record = _table(html, "tab-manifest")  # written during `run`: the cases' outcome, not "running"
    assert "completed" in record and "running" not in record and "assembly + solve" in record
    paper = _table(html, "tab-paper")
    for r in _rows(results):  # the paper's C_r by its own definition, from each case's metrics.json
        if r["status"] != "ok":
            continue
        pcr = json.loads((results / r["case"] / "metrics.json").read_text(encoding="utf-8"))[
            "paper_contact_ratio"
        ]
        assert num(pcr["contact_ratio"], ".2f") in paper
    assert "--no-ring" in html  # the stress cycle says why it is missing
    for head in re.findall(r"<th>(.*?)</th>", _table(html, "tab-iso-lewis")):
        assert head == "case" or "[" in head  # units in every column header


def test_report_says_plainly_that_contact_was_off(results):
    # small.toml leaves [contact] enabled = false: the section is there and says so, and
    # the ranking rests on the kinematic model (no contact quantity is ranked)
    html = _html(results)
    i = html.index('id="contact"')
    assert "Contact was off" in html[i : i + 2000] and "[contact] enabled = false" in html[i : i + 2000]
    ranking = json.loads((results / "summary.json").read_text(encoding="utf-8"))["ranking"]
    assert not any("contact" in q["quantity"] for q in ranking["quantities"])
    assert ranking["basis"].startswith("kinematic")


def test_a_2d_only_run_has_no_3d_section(results):
    # The 3D section (table, fillet line, pictures) appears only with [fe3d] enabled
    # (test_report_3d.py); without it the report reads no 3D file and says nothing of it.
    html = _html(results)
    assert 'id="threed"' not in html and 'id="tab-3d"' not in html
    assert 'id="fig-3d' not in html and "fillet_line_3d.csv" not in html
    assert "solution_3d.vtu" not in html and "3D segment" not in html


def test_report_command_rebuilds_the_report_from_the_folder_alone(results, tmp_path, capsys):
    # A copy elsewhere, without the report: ``report DIR`` needs nothing but the folder.
    # The stress pictures come from each case's stress_images.npz, not from the FE
    # fields (left out here): every picture is rebuilt without solution.vtu, and a case
    # whose images are missing is said, not a failed build.
    folder = tmp_path / "copy"
    shutil.copytree(results, folder, ignore=shutil.ignore_patterns("solution.vtu", "mesh.msh", "report.html"))
    first = _rows(folder)[0]["case"]
    (folder / first / "stress_images.npz").unlink()
    assert main(["report", str(folder)]) == 0
    assert "report:" in capsys.readouterr().out
    new, old = _html(folder), _html(results)
    for tid in ("tab-root-stress", "tab-convergence", "tab-iso-lewis", "tab-paper"):
        assert _table(new, tid) == _table(old, tid)
    assert f"{first}: no pictures (no stress_images.npz)" in new
    # two pictures (combined, wave generator) fewer: those of the case without images
    assert new.count("data:image/png") == old.count("data:image/png") - 2
    assert (results / "report.html").stat().st_mtime < (folder / "report.html").stat().st_mtime


def test_not_converged_and_failed_cases_are_shown_not_hidden(results, tmp_path):
    folder = tmp_path / "variant"
    shutil.copytree(results, folder, ignore=shutil.ignore_patterns("solution.vtu", "mesh.msh", "report.html"))
    rows = _rows(folder)
    bad, gone = rows[0], rows[-1]
    metrics_path = folder / bad["case"] / "metrics.json"
    metrics = json.loads(metrics_path.read_text(encoding="utf-8"))
    entry = metrics["root_stress"]["combined"]
    finest = entry["max_tension_mpa_finest_level"]
    entry["max_tension_mpa"] = None
    entry["max_tension_mpa_error_estimate"] = None
    entry["max_tension_mpa_convergence"].update(
        converged=False, extrapolated=None, reason="TEST-REASON rising"
    )
    metrics_path.write_text(json.dumps(metrics), encoding="utf-8")
    rows[-1] = {
        "case": gone["case"],
        "family": gone["family"],
        "status": "failed",
        "error": "TEST-ERROR pointed",
    }
    (folder / "summary.json").write_text(json.dumps({"cases": rows}), encoding="utf-8")

    assert main(["report", str(folder)]) == 0
    html = _html(folder)
    root = _table(html, "tab-root-stress")
    assert "not converged" in root and "TEST-REASON rising" in html
    assert num(finest, ".1f") not in root
    assert "TEST-ERROR pointed" in html and "Failed cases" in html
    assert "failed" in root


@pytest.mark.parametrize("kind", ["missing", "empty", "corrupt"])
def test_bad_folder_is_a_one_line_error(tmp_path, capsys, kind):
    folder = tmp_path / "results"
    if kind != "missing":
        folder.mkdir()
    if kind == "corrupt":
        (folder / "summary.json").write_text("{not json", encoding="utf-8")
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err
    assert not (folder / "report.html").exists()


def test_bad_folder_exit_code_from_the_shell(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline", "report", str(tmp_path / "nope")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("error:") and proc.stderr.strip().count("\n") == 0


@pytest.mark.parametrize(
    ("s_r", "h_t", "expected"),
    [(1.5, 1.0, 1.0), (1.2, 1.0, 1.0), (0.4, 1.0, None), (1.0, 1.0, 1.6 * 0.80737)],
)
def test_rim_factor(s_r, h_t, expected):
    # ISO 6336-3: Y_B = 1.6 ln(2.242 h_t / s_R) for 0.5 < s_R/h_t < 1.2; ln(2.242) = 0.80737.
    got = rim_factor(s_r, h_t)
    assert got == expected if expected is None else got == pytest.approx(expected, rel=1e-4)


def test_typed_reader_reads_back_what_the_run_wrote(results):
    """Every number the summary row holds is found again through the typed record of the
    case's metrics.json: a field renamed on the writing side fails here."""
    from pipeline.report.data import read_run

    run = read_run(results)
    assert run.load_cases == ("wave_generator", "tooth_load", "combined")
    for case in run.ok_cases:
        rec, row = case.record, case.row
        assert rec.name == case.name and rec.analyses == ("2d",)
        for lc in run.load_cases:
            # exact: both are the same float written twice by pipeline.stages.summary
            assert rec.root_stress[lc].max_tension_mpa == row[f"{lc}_max_tension_mpa"]
            assert rec.root_stress[lc].max_tension_finest_mpa == row[f"{lc}_max_tension_finest_mpa"]
            assert rec.root_stress[lc].max_tension_at.radius_mm == row[f"{lc}_max_tension_radius_mm"]
        assert rec.estimates.iso_sigma_F0_mpa == row["iso_sigma_F0_mpa"]
        assert rec.stiffness.central_tooth_n_per_mm_um == row["tooth_stiffness_n_per_mm_um"]
        assert rec.cycle == {} and not rec.has_ring  # --no-ring
        # what the tables and charts read besides the row: convergence studies and levels
        m = case.metrics
        for lc in run.load_cases:
            conv = m["root_stress"][lc]["max_tension_mpa_convergence"]
            assert rec.root_stress[lc].convergence.levels == tuple(conv["levels"])
            assert rec.root_stress[lc].convergence.converged == conv["converged"]
        assert [lv.dofs for lv in rec.levels] == [lv["dofs"] for lv in m["levels"]] and len(rec.levels) == 3
        assert rec.physics == m["physics"] and rec.physics
        assert {t.tooth for t in rec.stiffness.teeth} == {t["tooth"] for t in m["stiffness"]["teeth"]}


def test_a_renamed_metrics_field_is_a_one_line_error(results, tmp_path):
    from pipeline.report.records import RecordError, case_record

    path = results / _rows(results)[0]["case"] / "metrics.json"
    metrics = json.loads(path.read_text(encoding="utf-8"))
    metrics["root_stress"]["combined"]["max_tension_mpa_finest"] = metrics["root_stress"]["combined"].pop(
        "max_tension_mpa_finest_level"
    )
    with pytest.raises(RecordError, match=r"root_stress\.combined\.max_tension_mpa_finest_level missing"):
        case_record(metrics, path)


def test_a_picture_redrawn_for_another_load_case_equals_a_fresh_one(results):
    # render_pictures keeps one figure per case and swaps images, titles and colour
    # range for the next load case (no axes or ticks rebuilt); the PNG must be the one
    # a figure of its own gives, byte for byte.
    from pipeline.report.data import read_run
    from pipeline.report.pictures import FIELD_SUFFIX, _case_figure, _CaseFigure, load_images

    case = read_run(results).ok_cases[0]
    imgs = load_images(case)
    first, second = (str(lc) for lc in imgs["load_cases"][:2])
    clims = {lc: tuple(imgs[f"{lc}{FIELD_SUFFIX}__range"]) for lc in (first, second)}
    reused = _CaseFigure(imgs, case, first, clims[first])
    assert reused.png(first, clims[first]) == _case_figure(imgs, case, first, clims[first])
    assert reused.png(second, clims[second]) == _case_figure(imgs, case, second, clims[second])


def test_figures_rendered_in_parallel_give_the_same_report(results, tmp_path):
    # The report's figures and pictures rendered by forked workers (the default: one per
    # core) or one after the other in this process: the same page byte for byte, apart
    # from the build's time stamp and timing line.
    from pipeline.report import parallel
    from pipeline.report.build import build_report, render_tasks
    from pipeline.report.data import read_run

    if not parallel.can_fork():
        pytest.skip("no fork here (or another thread is running)")
    pages = {}
    for jobs in (1, 2):
        folder = tmp_path / f"jobs{jobs}"
        shutil.copytree(
            results, folder, ignore=shutil.ignore_patterns("solution.vtu", "mesh.msh", "report.html")
        )
        build_report(folder, jobs=jobs)
        html = (folder / "report.html").read_text()
        assert f"on {jobs} process(es)" in html
        html = html.replace(str(folder), "FOLDER")
        pages[jobs] = re.sub(r"report built [^<]*", "", re.sub(r"[0-9.]+ s \(figures[^)]*\)", "", html))
    assert pages[1] == pages[2]
    # every picture and figure is a task: none is drawn again while the page is built
    tasks = render_tasks(read_run(results))
    n_png = pages[1].count("data:image/png")
    assert len(tasks) >= 10 and n_png >= len(tasks)
