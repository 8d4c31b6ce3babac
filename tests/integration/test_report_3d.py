"""The report's 3D section: a run with ``[fe3d] enabled = true`` shows the 2D-vs-3D table,
the root stress along the fillet line across the face width and the 3D stress pictures
(re-rendered from solution_3d.vtu on a common colour scale); rebuilt without
solution_3d.vtu, it shows the 3D stage's own pictures instead and says so.

One results folder per module: the involute case of configs/small.toml with the
coarsest 3D settings (b = 2 mm, 3 teeth, fe3d.size_factor 16, 5 sections; about 20 s
for the run and its report).  The 2D-only side (no 3D section at all) is checked in
test_report.py.
"""

from __future__ import annotations

import base64
import io
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pipeline.cli.main import main

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

CONFIG = f"""\
extends = "{(CONFIGS / "small.toml").as_posix()}"
description = "Report 3D check: one involute case, coarsest 3D segment"

[fe]
face_width_mm = 2.0
torque_nm = 21.6  # 108 N m x 2 mm / 10 mm: the force per unit width of small.toml
levels = 2  # the 2D convergence is not under test here

[fe3d]
enabled = true
teeth = 3
size_factor = 16.0
z_stations = 5

[[cases]]
name = "involute"
[cases.profile]
family = "involute"
"""


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("report3d")
    (base / "small_3d.toml").write_text(CONFIG, encoding="utf-8")
    out = base / "run"
    assert main(["run", str(base / "small_3d.toml"), "--out", str(out), "--no-ring"]) == 0
    return out


def _html(folder: Path) -> str:
    return (folder / "report.html").read_text(encoding="utf-8")


def _row(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text(encoding="utf-8"))["cases"][0]


def _figure(html: str, fid: str) -> tuple[str, str]:
    """(base64 PNG, caption text) of the figure with id ``fid``."""
    m = re.search(
        rf'<figure[^>]*id="{re.escape(fid)}"><img src="data:image/png;base64,([^"]+)"[^>]*>\s*'
        r"<figcaption>(.*?)</figcaption>",
        html,
        re.S,
    )
    assert m, f"figure {fid} missing"
    return m.group(1), m.group(2)


def _picture(b64: str) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(b64))).convert("RGB"))


def test_fillet_line_figure_marks_the_3d_maximum(results):
    html = _html(results)
    assert 'id="threed"' in html and 'id="tab-3d"' in html
    img, caption = _figure(html, "fig-3d-fillet-line")
    row = _row(results)
    top, z = row["fe3d_combined_max_tension_mpa"], row["fe3d_combined_max_tension_z_mm"]
    assert f"involute {top:.1f} MPa at z = {z:.2f} mm" in caption
    assert "[MPa]" in caption and "plane stress" in caption
    assert _picture(img).shape[1] > 1000  # three panels side by side


@pytest.mark.parametrize("load_case", ["combined", "tooth_load"])
def test_3d_pictures_are_rendered_on_a_stated_colour_scale(results, load_case):
    html = _html(results)
    img, caption = _figure(html, f"fig-3d-involute-{load_case}")
    top = _row(results)[f"fe3d_{load_case}_max_tension_mpa"]
    assert f"{top:.1f} MPa at z =" in caption and "solution_3d.vtu" in caption
    m = re.search(r"colour scale (\S+) to (\S+) MPa shared by all profiles", caption)
    assert m, caption
    lo, hi = float(m.group(1)), float(m.group(2))
    # Upper end: the 3D root maximum rounded up to a twentieth of a decade of the range.
    assert lo < 0 < top <= hi < top + 0.05 * (hi - lo) + 1e-9
    pic = _picture(img)
    assert pic.shape[0] > 400 and pic.shape[1] > 1000
    # Not blank: the colour map covers a good share of the picture (white is background).
    coloured = (pic.max(axis=2) - pic.min(axis=2)) > 60
    assert coloured.mean() > 0.15
    assert "3D maximum not found" not in html and "not rendered" not in html


def test_rebuilt_without_the_3d_vtu_it_shows_the_stage_pictures(results, tmp_path):
    folder = tmp_path / "copy"
    ignore = shutil.ignore_patterns("solution.vtu", "solution_3d.vtu", "mesh.msh", "report.html")
    shutil.copytree(results, folder, ignore=ignore)
    assert main(["report", str(folder)]) == 0
    html = _html(folder)
    assert "involute/solution_3d.vtu" in html  # listed among the files not found
    _, caption = _figure(html, "fig-3d-involute-combined")
    assert "stress_3d_combined.png" in caption and "this picture's own" in caption.replace("&#39;", "'")
    assert "does not compare across profiles" in caption
    _figure(html, "fig-3d-fillet-line")  # read from fillet_line_3d.csv, still there


def test_typed_3d_record_reads_back_the_summary_row(results):
    """The report's 3D block reads metrics.json fe3d through the typed record: every 3D
    number of the summary row is found again there (a renamed field fails here)."""
    from pipeline.report.data import read_run

    run = read_run(results)
    (case,) = run.ok_cases
    f3, row = case.record.fe3d, case.row
    assert f3 is not None and case.record.has_fe3d and f3.is_configured_segment
    assert f3.dofs == row["fe3d_dofs"] and f3.physics.startswith("3D")
    assert tuple(f3.root_stress) == run.load_cases  # the 3D segment solved the 2D load cases, in order
    for lc, e in f3.root_stress.items():
        # exact: the same floats written twice by pipeline.fe3d.outputs
        assert e.mid_plane_max_tension_mpa == row[f"fe3d_{lc}_mid_plane_max_tension_mpa"]
        assert e.max_tension_mpa == row[f"fe3d_{lc}_max_tension_mpa"]
        assert e.max_tension_z_mm == row[f"fe3d_{lc}_max_tension_z_mm"]
        assert e.max_tension_at.side in ("drive", "coast")


@pytest.mark.parametrize(
    ("block", "field"),
    [
        ("root_stress.combined", "max_tension_z_mm"),
        ("root_stress.tooth_load.max_tension_at", "radius_mm"),
        ("", "dofs"),
    ],
)
def test_a_renamed_3d_field_is_a_one_line_error(results, block, field):
    """A field renamed on the writing side is a RecordError naming it, not a blank cell."""
    from pipeline.report.records import RecordError, case_record

    path = results / "involute" / "metrics.json"
    metrics = json.loads(path.read_text(encoding="utf-8"))
    d = metrics["fe3d"]
    for k in filter(None, block.split(".")):
        d = d[k]
    d[field + "_renamed"] = d.pop(field)
    where = ".".join(filter(None, ["fe3d", block, field]))
    with pytest.raises(
        RecordError, match=rf"field {re.escape(where)} missing \(written by pipeline.fe3d"
    ) as err:
        case_record(metrics, path)
    assert "\n" not in str(err.value)


def test_a_3d_mesh_that_cannot_fit_is_refused_before_meshing_and_2d_results_stand(tmp_path, monkeypatch):
    """The tetrahedron count is estimated from the size rule before gmsh meshes in 3D; over
    the memory budget the 3D stage stops with one line and the case keeps its 2D results."""
    import gmsh

    generate = gmsh.model.mesh.generate

    def generate_2d_only(dim=3):  # refused before meshing: gmsh must never mesh the volume
        assert dim < 3, "gmsh meshed in 3D although the size estimate refuses the mesh"
        return generate(dim)

    monkeypatch.setattr(gmsh.model.mesh, "generate", generate_2d_only)

    cfg = tmp_path / "tight.toml"
    cfg.write_text(
        CONFIG.replace("z_stations = 5\n", "z_stations = 5\nmax_memory_gb = 0.01\n"), encoding="utf-8"
    )
    assert "max_memory_gb = 0.01" in cfg.read_text(encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", str(cfg), "--out", str(out), "--no-ring", "--jobs", "1"]) == 0
    row = json.loads((out / "summary.json").read_text(encoding="utf-8"))["cases"][0]
    assert row["status"] == "ok" and row["combined_max_tension_finest_mpa"] > 0  # 2D stands
    assert "estimated before meshing" in row["fe3d_error"] and "GB" in row["fe3d_error"]
    assert not (out / "involute" / "solution_3d.vtu").exists()
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "3D not computed" in html and "estimated before meshing" in html
