"""The one module that owns the results folder: its layout (file names), its folders, and
every write into it.

Output folders are created whole or not at all and never overwritten: a run folder is
new (:func:`create_run_folder`), a ``profile`` folder is staged and renamed
(:func:`staged_folder`); the manifest carries the run's status and is written atomically.

Other modules compute a file's content and hand it here to be written: text, CSV rows,
JSON, bytes, or an object a library writes itself (a matplotlib figure, a meshio mesh,
NumPy arrays, an ezdxf document, a pyvista plotter's screenshot), each through one
function below, which times the write and logs its size (debug level).
:func:`pipeline.stages.outputs.write_case` says which files a case holds;
tests/unit/test_artifacts_writes.py fails on a write anywhere else in ``pipeline/``.
The report reads a run back through :mod:`pipeline.report.data` and the typed records
of :mod:`pipeline.report.records`.

This is a bottom layer: it imports nothing of the pipeline but its errors and the
summary-table formatter, so every layer may call it.
"""

from __future__ import annotations

import contextlib
import csv
import json
import logging
import math
import os
import secrets
import shutil
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.errors import OutputError

logger = logging.getLogger(__name__)


def check_new(out: Path) -> None:
    """Raise OutputError if ``out`` exists already or its parent cannot hold a new folder."""
    out = Path(out)
    try:
        exists = out.exists() or out.is_symlink()
    except (OSError, ValueError) as exc:
        raise OutputError(f"--out {str(out)!r}: cannot be used ({exc})") from None
    if exists:
        raise OutputError(f"output folder {out} exists already; choose a new --out (nothing is overwritten)")
    parent = out.parent
    while not parent.exists() and parent != parent.parent:  # the nearest existing ancestor
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"--out {out}: {parent} is not a folder; give a path inside a writable folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"--out {out}: folder {parent} is not writable; give a path inside a writable folder"
        )


def _mkdir(path: Path, *, parents: bool, out: Path | None = None) -> None:
    """mkdir with every OS failure (read-only, /proc, name too long) as one OutputError line."""
    try:
        path.mkdir(parents=parents)
    except FileExistsError:
        raise OutputError(f"output folder {path} exists already; nothing is overwritten") from None
    except OSError as exc:
        raise OutputError(f"--out {out or path}: cannot create {path} ({exc.strerror or exc})") from None


@contextlib.contextmanager
def staged_folder(out: Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``out``; rename it to ``out`` on success.

    On any exception the temporary folder is removed, so a failed command leaves
    nothing behind; an existing ``out`` is never touched.
    """
    out = Path(out)
    check_new(out)
    if not out.parent.is_dir():
        _mkdir(out.parent, parents=True, out=out)
    # a plain mkdir (not tempfile.mkdtemp, which makes it 0700): the folder gets the
    # umask's permissions, like a run folder
    tmp = out.parent / f".{out.name}.{secrets.token_hex(6)}.partial"
    _mkdir(tmp, parents=False, out=out)
    try:
        yield tmp
        check_new(out)
        os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


# ---- writing one file: every write of a results folder goes through these -----------------


@contextlib.contextmanager
def _writing(path: Path) -> Iterator[Path]:
    """Time one file's write; its size and time at debug level."""
    t0 = time.perf_counter()
    yield Path(path)
    if logger.isEnabledFor(logging.DEBUG):
        size = Path(path).stat().st_size if Path(path).is_file() else 0
        logger.debug("wrote %s (%d bytes, %.3f s)", path, size, time.perf_counter() - t0)


def write_text(path: Path, text: str) -> Path:
    """A UTF-8 text file."""
    with _writing(path) as p:
        p.write_text(text, encoding="utf-8")
    return p


def write_bytes(path: Path, data: bytes) -> Path:
    """A file of the given bytes."""
    with _writing(path) as p:
        p.write_bytes(data)
    return p


def write_text_atomic(path: Path, text: str) -> Path:
    """A UTF-8 text file through a temporary sibling and a rename (a reader never sees half a
    file; an older file of the name, e.g. a rebuilt report, is replaced whole)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    with _writing(path):
        try:
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
    return path


def write_csv(path: Path, header: Sequence[Any], rows: Iterable[Sequence[Any]]) -> Path:
    """A CSV file: the header row, then ``rows`` (cells as given, ``csv`` quoting)."""
    with _writing(path) as p, p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return p


def write_dict_csv(path: Path, rows: list[dict], *, fieldnames: Sequence[str] | None = None) -> Path:
    """Rows of dicts as a CSV file (header: ``fieldnames``, default the first row's keys;
    a missing key is an empty cell)."""
    with _writing(path) as p, p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) if fieldnames is None else list(fieldnames))
        w.writeheader()
        w.writerows(rows)
    return p


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, data: dict) -> Path:
    """JSON with NaN/inf written as null (strict JSON), numpy scalars as plain numbers."""
    return write_text(path, json.dumps(_clean(data), indent=2, allow_nan=False) + "\n")


def write_figure(path: Path, fig, **savefig_kw) -> Path:
    """A matplotlib figure (``savefig_kw``: dpi, format ... as :meth:`Figure.savefig` takes)."""
    with _writing(path) as p:
        fig.savefig(p, **savefig_kw)
    return p


def write_mesh(path: Path, mesh, **meshio_kw) -> Path:
    """A meshio mesh (``meshio_kw``: file_format, binary, compression ... as ``meshio.write``)."""
    import meshio

    with _writing(path) as p:
        meshio.write(p, mesh, **meshio_kw)
    return p


def write_npz(path: Path, **arrays) -> Path:
    """NumPy arrays, compressed (``numpy.savez_compressed``)."""
    with _writing(path) as p:
        np.savez_compressed(p, **arrays)
    return p


def write_parquet(path: Path, table) -> Path:
    """A pyarrow table as Parquet."""
    import pyarrow.parquet as pq

    with _writing(path) as p:
        pq.write_table(table, p)
    return p


def write_dxf(path: Path, doc) -> Path:
    """An ezdxf document."""
    with _writing(path) as p:
        doc.saveas(p)
    return p


def write_screenshot(path: Path, plotter) -> Path:
    """A pyvista plotter's off-screen picture."""
    with _writing(path) as p:
        plotter.screenshot(str(p))
    return p


def copy_file(src: Path, dest: Path) -> Path:
    """A copy of ``src`` (e.g. the config as given)."""
    with _writing(dest) as p:
        shutil.copyfile(src, p)
    return p


def make_folder(path: Path) -> Path:
    """A sub-folder of a case folder (kept if it exists: a case folder's parts are new with it)."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


def log_handler(path: Path, *, mode: str = "a") -> logging.FileHandler:
    """The logging handler that writes a folder's ``run.log``."""
    return logging.FileHandler(Path(path), mode=mode, encoding="utf-8")


# ---- the run folder: what is written where ---------------------------------------------
#
# <run>/config.toml (the input as given), resolved_config.json, manifest.json (status
# written last, atomically), run.log, summary.json, summary.csv, timings.csv, report/ ...; one folder
# per case holding its geometry files, engagement files, the 2D segment's solution.vtu,
# mesh.msh, root_stress.csv and stress_images.npz (the report's stress pictures, sampled
# here in the worker), the ring's ring_root_stress.csv, contact/ (with [contact] enabled:
# contact_teeth.csv, contact_windup.csv, contact.json), the 3D files and metrics.json
# (written last).

MANIFEST = "manifest.json"
CONFIG_COPY = "config.toml"
RESOLVED_CONFIG = "resolved_config.json"
RUN_LOG = "run.log"
SUMMARY_JSON = "summary.json"
SUMMARY_CSV = "summary.csv"
TIMINGS_CSV = "timings.csv"
METRICS = "metrics.json"
SOLUTION_VTU = "solution.vtu"
MESH_MSH = "mesh.msh"
ROOT_STRESS_CSV = "root_stress.csv"
STRESS_IMAGES_NPZ = "stress_images.npz"
RING_ROOT_STRESS_CSV = "ring_root_stress.csv"
CONTACT_DIR = "contact"
CONTACT_TEETH_CSV = "contact_teeth.csv"
CONTACT_WINDUP_CSV = "contact_windup.csv"
CONTACT_JSON = "contact.json"
REPORT_HTML = "report.html"
# the geometry stage's files (pipeline.export)
PROFILE_JSON = "profile.json"
RACK_CSV = "rack.csv"
TOOTH_CSV = "tooth.csv"
CS_TOOTH_CSV = "cs_tooth.csv"
TOOTH_DXF = "tooth.dxf"
RACK_PNG = "rack.png"
TOOTH_PNG = "tooth.png"
GEAR_PNG = "gear.png"
# the engagement stage's files (pipeline.kinematics.outputs)
ENGAGEMENT_CSV = "engagement.csv"
TRAJECTORY_CSV = "trajectory.csv"
ENGAGEMENT_JSON = "engagement.json"
TRAJECTORY_PNG = "trajectory.png"
CLEARANCE_PNG = "clearance.png"
BACKLASH_PNG = "backlash.png"
# the 3D segment's files (pipeline.fe3d.outputs)
SOLUTION_3D_VTU = "solution_3d.vtu"
ROOT_STRESS_3D_CSV = "root_stress_3d.csv"
FILLET_LINE_3D_CSV = "fillet_line_3d.csv"
STRESS_3D_PNG_PREFIX = "stress_3d_"  # + load case + ".png"


def stress_3d_png(load_case: str) -> str:
    """The 3D stage's own stress picture of one load case."""
    return f"{STRESS_3D_PNG_PREFIX}{load_case}.png"


def create_run_folder(out: Path) -> Path:
    """Create the (new) run folder; OutputError if it exists (nothing is overwritten)."""
    out = Path(out)
    check_new(out)
    _mkdir(out, parents=True)
    return out


def write_json_atomic(path: Path, data: dict) -> None:
    """Write JSON through a temporary file and a rename (a reader never sees half a file)."""
    path = Path(path)
    tmp = path.with_suffix(".json.tmp")
    with _writing(path):
        tmp.write_text(json.dumps(data, indent=2, default=str) + "\n", encoding="utf-8")
        os.replace(tmp, path)


def write_manifest(out: Path, manifest: dict) -> None:
    """The run's manifest.json (atomically: it carries the run's status)."""
    write_json_atomic(Path(out) / MANIFEST, manifest)


def write_run_inputs(out: Path, config_path: Path, resolved: dict) -> None:
    """The input config as given and the resolved (validated, defaults filled) config."""
    copy_file(config_path, Path(out) / CONFIG_COPY)
    write_json(Path(out) / RESOLVED_CONFIG, resolved)


def make_case_folders(out: Path, names: list[str]) -> dict[str, Path]:
    """One new folder per case, by name."""
    folders = {n: Path(out) / n for n in names}
    for f in folders.values():
        f.mkdir()
    return folders


def write_summary(out: Path, rows: list[dict], *, ranking: dict | None = None) -> None:
    """summary.json (every column at full precision, and the profile ranking when given)
    and the rounded tables summary.csv (results) and timings.csv (times)."""
    data: dict = {"cases": rows}
    if ranking is not None:
        data["ranking"] = ranking
    write_json(Path(out) / SUMMARY_JSON, data)
    write_summary_tables(out, rows)


def write_summary_tables(folder: Path, rows: list[dict]) -> tuple[Path, Path]:
    """Write ``summary.csv`` (results, 5 significant digits, one not-converged marker) and
    ``timings.csv`` (case, status and times to 0.01 s); columns: the union, first-seen order."""
    from pipeline.summary_table import cell, is_timing

    def seconds(v) -> str:
        return "" if v is None else f"{v:.2f}"

    keys = list(dict.fromkeys(k for r in rows for k in r))
    res_keys = [k for k in keys if not is_timing(k)]
    time_keys = ["case", "status"] + [k for k in keys if is_timing(k)]
    out = []
    for name, cols, fmt in (
        (SUMMARY_CSV, res_keys, lambda r, k: cell(r, k)),
        (TIMINGS_CSV, time_keys, lambda r, k: cell(r, k) if k in ("case", "status") else seconds(r.get(k))),
    ):
        out.append(write_csv(Path(folder) / name, cols, ([fmt(r, k) for k in cols] for r in rows)))
    return out[0], out[1]


def write_metrics(folder: Path, metrics: dict) -> None:
    """A case's metrics.json (written last: its presence means the case's files are complete)."""
    write_json(Path(folder) / METRICS, metrics)


def write_case_files(folder: Path, files: Mapping[str, bytes]) -> None:
    """A case's files as computed elsewhere (a sweep task's, by path relative to the case
    folder) into ``folder``; metrics.json, if among them, last."""
    folder = Path(folder)
    for rel in sorted(files, key=lambda r: r == METRICS):
        dest = folder / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        write_bytes(dest, files[rel])


def copy_case_folder(src: Path, folder: Path) -> None:
    """A stored case (a cache entry's ``case/`` folder) into the case folder ``folder``."""
    shutil.copytree(src, folder, dirs_exist_ok=True)
