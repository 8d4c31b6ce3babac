"""One module writes the results folder: no file is written anywhere in ``pipeline/`` but
through :mod:`pipeline.artifacts` (house rule; issue 11 point 2).

The source is scanned line by line for the calls that write a file (open for writing,
``write_text``/``write_bytes``, csv into a file, ``savefig``, ``meshio.write``,
``numpy.save*``/``savetxt``, ``json.dump``, ``to_csv``/``to_parquet``, pyarrow's
``write_table``, ezdxf's ``saveas``, pyvista's ``screenshot``, gmsh's ``write``, copies,
renames and log files).  The few writes that are not a run's files are allowed below,
each with its reason; an allowance that no longer matches anything fails too, so the
list cannot go stale.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "pipeline"

#: what a direct write looks like in the source
WRITE = re.compile(
    r"""\bopen\([^)]*["'][wax]b?\+?["']"""  # open(path, "w") / Path.open("w")
    r"""|\.open\(\s*["'][wax]"""
    r"|(?<!artifacts)\.write_(text|bytes)\("  # artifacts.write_text is the way
    r"|\.savefig\("
    r"|\bmeshio\.write\("
    r"|\b(np|numpy)\.(save|savez|savez_compressed|savetxt)\("
    r"|\bjson\.dump\("
    r"|\.to_(csv|parquet|json|pickle)\("
    r"|\bpq\.write_table\(|\bparquet\.write_table\("
    r"|\.saveas\("
    r"|\.screenshot\("
    r"|\bgmsh\.write\("
    r"|\bshutil\.(copy|copyfile|copy2|copytree|move)\("
    r"|\bos\.(replace|rename)\("
    r"|\bFileHandler\("
)

#: (file, the line's text must contain) -> why this is not a results-folder write
ALLOWED = {
    ("pipeline/report/figures.py", "fig.savefig(buf"): "in-memory PNG (BytesIO) for the HTML, no file",
    ("pipeline/report/contact.py", "fig.savefig(buf"): "in-memory PNG (BytesIO) for the HTML, no file",
    ("pipeline/report/pictures3d.py", "screenshot(return_img=True)"): "in-memory image array, no file",
    ("pipeline/sweep/cache.py", "write_bytes(data)"): (
        "the result cache's own store (staged entry folder, renamed into place): not a results folder; "
        "a run reads it back through artifacts.copy_case_folder / write_case_files"
    ),
    ("pipeline/sweep/cache.py", 'write_text(text + "\\n"'): "the cache entry's index file (as above)",
    ("pipeline/sweep/cache.py", "os.rename("): "the cache entry's atomic rename (as above)",
    ("pipeline/verification/calculix.py", 'path.open("w")'): (
        "CalculiX input deck in the verification's own work folder (temporary or --keep), read by ccx"
    ),
    ("pipeline/verification/calculix.py", "np.savetxt("): "rows of the CalculiX deck (as above)",
    ("pipeline/verification/calculix_contact.py", 'path.open("w")'): "CalculiX contact deck (as above)",
    (
        "pipeline/verification/calculix_contact.py",
        "np.savetxt(",
    ): "rows of the CalculiX contact deck (as above)",
}


def _writes() -> list[tuple[str, int, str]]:
    out = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).as_posix()
        if rel == "pipeline/artifacts.py":
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            if WRITE.search(code):
                out.append((rel, n, line.strip()))
    return out


def _allowed(rel: str, line: str) -> tuple[str, str] | None:
    return next((k for k in ALLOWED if k[0] == rel and k[1] in line), None)


def test_no_file_is_written_outside_artifacts():
    bad = [f"{rel}:{n}: {line}" for rel, n, line in _writes() if _allowed(rel, line) is None]
    assert not bad, "write a run's files through pipeline.artifacts:\n" + "\n".join(bad)


def test_every_allowance_is_still_needed():
    used = {_allowed(rel, line) for rel, _n, line in _writes()}
    stale = [f"{k}: {why}" for k, why in ALLOWED.items() if k not in used]
    assert not stale, "allowances that match no write any more:\n" + "\n".join(stale)


@pytest.mark.parametrize(
    "line",
    [
        'with path.open("w", newline="") as fh:',
        "open(p, 'wb')",
        "p.write_text(html)",
        "fig.savefig(path, dpi=130)",
        'meshio.write(path, mesh, file_format="vtu")',
        "np.savez_compressed(path, **imgs)",
        "df.to_csv(path)",
        "pq.write_table(t, p)",
        "doc.saveas(path)",
        "p.screenshot(str(path))",
        "shutil.copyfile(a, b)",
        'logging.FileHandler(out / "run.log")',
    ],
)
def test_the_scan_sees_a_direct_write(line):
    # the scan must be able to fail: each form of a direct write is recognised
    assert WRITE.search(line)


@pytest.mark.parametrize(
    "line",
    [
        'with path.open(encoding="utf-8") as fh:',
        "json.dumps(data)",
        "np.load(p)",
        "artifacts.write_text(p, s)",
    ],
)
def test_the_scan_leaves_reads_alone(line):
    assert not WRITE.search(line)
