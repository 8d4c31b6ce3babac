"""Read a finished results folder (written by ``run``) into plain values for the report.

The report is rebuilt from the folder alone: ``summary.json`` (one row per case),
``resolved_config.json``, ``manifest.json`` and per case ``metrics.json``,
``profile.json``, ``rack.csv``, ``tooth.csv``, ``root_stress.csv``,
``ring_root_stress.csv`` (with the ring), ``solution.vtu``, where the kinematics
stage ran ``engagement.json`` / ``engagement.csv`` and, where the 3D segment ran
(``metrics.json`` has ``fe3d``), ``solution_3d.vtu``, ``root_stress_3d.csv``,
``fillet_line_3d.csv`` and the 3D stage's ``stress_3d_<load case>.png``.  Missing optional files leave
the matching part of the report empty with a note; a missing or unreadable
``summary.json`` is an error.  A case of a 3D-only run (``[fe3d] run_2d = false``:
``metrics.json`` has no ``root_stress``) has no 2D files, and none are expected.
"""

from __future__ import annotations

import csv
import functools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline import artifacts
from pipeline.errors import PipelineError
from pipeline.fe.load_cases import COMBINED, TOOTH_LOAD, WAVE_GENERATOR
from pipeline.report.records import (
    CaseRecord,
    ContactRecord,
    EngagementRecord,
    ProfileRecord,
    case_record,
    contact_record,
    engagement_record,
    profile_record,
)

#: What the report says in place of the 2D parts of a 3D-only run.
NOT_RUN_2D = "not run (3D-only run, fe3d.run_2d = false)"

#: Load cases in the order the report shows them (keys of metrics.json root_stress).
LOAD_CASES = (WAVE_GENERATOR, TOOTH_LOAD, COMBINED)


class _Labels(dict):
    """Report labels of the load cases; a case without one is shown by its name."""

    def __missing__(self, key: str) -> str:
        return key.replace("_", " ")


LOAD_CASE_LABELS = _Labels(
    {
        WAVE_GENERATOR: "WG only",
        TOOTH_LOAD: "tooth load only",  # any other case (combined) is shown by its name
    }
)


class ReportInputError(PipelineError):
    """The folder given to the report is missing, incomplete or unreadable."""


def load_cases_of(cases) -> tuple[str, ...]:
    """The 2D load cases the run solved (from the first case with 2D results), else the standard three."""
    for c in cases:
        if c.record is not None and c.record.load_cases:
            return c.record.load_cases
    return LOAD_CASES


@dataclass(frozen=True)
class CaseData:
    """Everything the report reads for one case.

    Attributes
    ----------
    name : str
        Case name (also its sub-folder).
    row : dict
        The case's summary row (``status`` ``ok`` or ``failed``; keys carry units).
    folder : Path
    metrics, profile : dict or None
        ``metrics.json``, ``profile.json`` (None if absent).
    engagement : EngagementRecord or None
        ``engagement.json`` through its typed record (None if absent).
    rack, tooth : ndarray, shape (n, 2), or None
        Tool profile (rack frame) and flexspline tooth (gear frame), mm.
    root, ring_root : dict of str -> ndarray, or None
        Columns of ``root_stress.csv`` and of the tooth-0 rows of
        ``ring_root_stress.csv`` (MPa, mm, deg).
    vtu : Path or None
        ``solution.vtu`` if present.
    root_3d, fillet_3d : dict of str -> ndarray, or None
        Columns of ``root_stress_3d.csv`` (every root point x section) and of
        ``fillet_line_3d.csv`` (per section z: the central tooth's largest root
        tension per load case and where it sits), MPa, mm; None without the 3D segment.
    vtu_3d : Path or None
        ``solution_3d.vtu`` if present.
    pictures_3d : dict of str -> Path
        Load case -> the 3D stage's own ``stress_3d_<load case>.png``, where present.
    missing : tuple of str
        Names of expected files that were not found.
    """

    name: str
    row: dict
    folder: Path
    metrics: dict | None = None
    profile: dict | None = None
    engagement: EngagementRecord | None = None
    has_engagement_csv: bool = False
    rack: np.ndarray | None = None
    tooth: np.ndarray | None = None
    root: dict | None = None
    ring_root: dict | None = None
    vtu: Path | None = None
    root_3d: dict | None = None
    fillet_3d: dict | None = None
    vtu_3d: Path | None = None
    pictures_3d: dict = field(default_factory=dict)
    missing: tuple[str, ...] = ()
    record: CaseRecord | None = None  # typed view of ``metrics`` (pipeline.report.records)
    geometry: ProfileRecord | None = None  # typed view of ``profile`` (pipeline.report.records)

    @property
    def ok(self) -> bool:
        """True if the run finished this case (summary status ``ok``)."""
        return self.row.get("status") == "ok"

    @property
    def family(self) -> str:
        return str(self.row.get("family", "?"))

    @property
    def has_2d(self) -> bool:
        """True if the case has 2D segment results (``metrics.json`` ``root_stress``)."""
        return self.metrics is not None and "root_stress" in self.metrics


@dataclass(frozen=True)
class RunData:
    """A whole results folder.

    Attributes
    ----------
    folder : Path
    summary : dict
        ``summary.json`` (``{"cases": [row, ...]}``).
    config : dict
        ``resolved_config.json`` (empty if missing).
    manifest : dict
        ``manifest.json`` (empty if missing).
    cases : tuple of CaseData
        In summary order; failed cases included.
    missing : tuple of str
        Run-level files that were not found.
    """

    folder: Path
    summary: dict
    config: dict
    manifest: dict
    cases: tuple[CaseData, ...]
    missing: tuple[str, ...] = field(default=())

    @property
    def ok_cases(self) -> tuple[CaseData, ...]:
        return tuple(c for c in self.cases if c.ok and c.metrics is not None)

    @functools.cached_property
    def contact_records(self) -> dict[str, ContactRecord]:
        """Contact records of the cases that ran (ok cases with a ``contact/`` folder), read
        once: the contact section, its figures and the summary all use them."""
        out = {}
        for c in self.ok_cases:
            r = contact_record(c.folder, c.name)
            if r is not None:
                out[c.name] = r
        return out

    @property
    def load_cases(self) -> tuple[str, ...]:
        """The 2D load cases the run solved, in order (see :func:`load_cases_of`)."""
        return load_cases_of(self.ok_cases)

    @property
    def two_d(self) -> bool:
        """False for a 3D-only run (``[fe3d] enabled = true, run_2d = false``), else True.

        Read from the cases that ran (none has 2D results); with none, from the
        resolved config.
        """
        if self.ok_cases:
            return any(c.has_2d for c in self.ok_cases)
        fe3d = self.config.get("fe3d", {})
        return not (fe3d.get("enabled") and fe3d.get("run_2d") is False)


def _read_json(path: Path, required: bool) -> dict | None:
    if not path.is_file():
        if required:
            raise ReportInputError(
                f"{path} not found: not a finished results folder (run `run CONFIG` first)"
            )
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportInputError(f"{path} cannot be read: {exc}") from None


def read_columns(path: Path, where: dict[str, str] | None = None) -> dict[str, np.ndarray]:
    """A CSV with a header row as columns; numeric columns become float arrays.

    Parameters
    ----------
    path : Path
        CSV file (``root_stress.csv``, ``tooth.csv`` ...).
    where : dict of str -> str, optional
        Keep only rows whose named columns hold exactly these strings (e.g.
        ``{"tooth": "0"}``: the whole-ring file holds every tooth, the report needs one).

    Returns
    -------
    dict of str -> ndarray
        One array per column, float where every entry parses, else str.
    """
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            head = next(reader, None)
            if head is None:
                raise ReportInputError(f"{path} is empty")
            if where:
                idx = [(head.index(k), v) for k, v in where.items() if k in head]
                body = [r for r in reader if all(j < len(r) and r[j] == v for j, v in idx)]
            else:
                body = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReportInputError(f"{path} cannot be read: {exc}") from None
    out = {}
    for j, key in enumerate(head):
        col = [r[j] if j < len(r) else "" for r in body]
        try:
            out[key] = np.array([float(v) for v in col])
        except ValueError:
            out[key] = np.array(col, dtype=object)
    return out


def _xy(path: Path) -> np.ndarray:
    cols = read_columns(path)
    if "x_mm" not in cols or "y_mm" not in cols:
        raise ReportInputError(f"{path}: expected columns x_mm, y_mm")
    return np.column_stack([cols["x_mm"], cols["y_mm"]])


def _read_3d(folder: Path, opt) -> dict:
    """The 3D segment's files of one case (``opt`` notes the missing ones)."""
    kw: dict = {"vtu_3d": opt(artifacts.SOLUTION_3D_VTU)}
    if (p := opt(artifacts.ROOT_STRESS_3D_CSV)) is not None:
        kw["root_3d"] = read_columns(p)
    if (p := opt(artifacts.FILLET_LINE_3D_CSV)) is not None:
        kw["fillet_3d"] = read_columns(p)
    kw["pictures_3d"] = {  # one per load case rendered: stress_3d_<load case>.png
        p.stem.removeprefix(artifacts.STRESS_3D_PNG_PREFIX): p
        for p in sorted(folder.glob(artifacts.stress_3d_png("*")))
    }
    return kw


def read_case(folder: Path, row: dict) -> CaseData:
    """One case folder; files of a failed case are read where they exist."""
    missing: list[str] = []

    def opt(name: str) -> Path | None:
        p = folder / name
        if p.is_file():
            return p
        missing.append(name)
        return None

    ok = row.get("status") == "ok"
    metrics = _read_json(folder / artifacts.METRICS, required=False) if folder.is_dir() else None
    if ok and metrics is None:
        raise ReportInputError(f"{folder / 'metrics.json'} not found although summary.json says the case ran")
    kw: dict = {"metrics": metrics}
    if ok and metrics is not None:
        kw["record"] = case_record(metrics, folder / artifacts.METRICS)
    if (p := opt(artifacts.PROFILE_JSON)) is not None:
        kw["profile"] = _read_json(p, required=True)
        kw["geometry"] = profile_record(kw["profile"], p)
    if (p := opt(artifacts.RACK_CSV)) is not None:
        kw["rack"] = _xy(p)
    if (p := opt(artifacts.TOOTH_CSV)) is not None:
        kw["tooth"] = _xy(p)
    if metrics is None or "root_stress" in metrics:  # not in a 3D-only run
        if (p := opt(artifacts.ROOT_STRESS_CSV)) is not None:
            kw["root"] = read_columns(p)
        kw["vtu"] = opt(artifacts.SOLUTION_VTU)
    if (folder / artifacts.RING_ROOT_STRESS_CSV).is_file():
        kw["ring_root"] = read_columns(folder / artifacts.RING_ROOT_STRESS_CSV, where={"tooth": "0"})
    if (folder / artifacts.ENGAGEMENT_JSON).is_file():
        kw["engagement"] = engagement_record(
            _read_json(folder / artifacts.ENGAGEMENT_JSON, required=True), folder / artifacts.ENGAGEMENT_JSON
        )
    kw["has_engagement_csv"] = (folder / artifacts.ENGAGEMENT_CSV).is_file()
    if metrics is not None and "fe3d" in metrics:
        kw.update(_read_3d(folder, opt))
    return CaseData(name=str(row["case"]), row=row, folder=folder, missing=tuple(missing) if ok else (), **kw)


#: A case name as the config allows it (pipeline.config.CaseConfig.name), minus "." and ".."
_CASE_NAME = re.compile(r"(?!\.{1,2}$)[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


def read_run(folder: str | Path) -> RunData:
    """Read a results folder.

    Parameters
    ----------
    folder : path
        A folder written by ``run`` (holds ``summary.json``).

    Returns
    -------
    RunData

    Raises
    ------
    ReportInputError
        The folder does not exist, has no readable ``summary.json``, or a case that
        ran has no ``metrics.json``.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ReportInputError(f"results folder {folder} does not exist")
    summary = _read_json(folder / artifacts.SUMMARY_JSON, required=True)
    rows = summary.get("cases") if isinstance(summary, dict) else None
    if not isinstance(rows, list) or not all(isinstance(r, dict) and "case" in r for r in rows):
        raise ReportInputError(f"{folder / 'summary.json'}: expected {{'cases': [{{'case': ...}}, ...]}}")
    for r in rows:  # names come from a file: never a path (no "..", "/", absolute names)
        name = r["case"]
        if not isinstance(name, str) or not _CASE_NAME.fullmatch(name):
            raise ReportInputError(
                f"{folder / 'summary.json'}: case = {name!r}: not a case name; allowed: "
                "letters, digits, '_', '.', '-' (1 to 64, starting with a letter or digit, not a path)"
            )
    missing = [n for n in (artifacts.RESOLVED_CONFIG, artifacts.MANIFEST) if not (folder / n).is_file()]
    config = _read_json(folder / artifacts.RESOLVED_CONFIG, required=False) or {}
    manifest = _read_json(folder / artifacts.MANIFEST, required=False) or {}
    cases = tuple(read_case(folder / str(r["case"]), r) for r in rows)
    return RunData(folder, summary, config, manifest, cases, tuple(missing))
