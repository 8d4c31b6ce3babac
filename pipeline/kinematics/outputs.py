"""Write one case's engagement results into a folder (CSV, JSON, PNG)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from pipeline import artifacts
from pipeline.kinematics.engagement import EngagementResult
from pipeline.kinematics.plots import plot_backlash, plot_clearance, plot_trajectory


def _clean(value):
    """JSON-safe value: inf/nan become strings, numpy scalars plain Python."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def write_csv(path: Path, rows: list[dict]) -> Path:
    """Rows with identical keys as a CSV file (header from the first row)."""
    return artifacts.write_dict_csv(Path(path), rows)


def write_engagement_outputs(result: EngagementResult, folder: str | Path) -> dict[str, Path]:
    """Write ``engagement.csv``, ``trajectory.csv``, ``engagement.json`` and the PNGs.

    Parameters
    ----------
    result : EngagementResult
    folder : path
        Existing case folder (created if missing); files of these names are replaced.

    Returns
    -------
    dict of str -> Path
        The written files by role.
    """
    out = Path(folder)
    out = artifacts.make_folder(out)
    files = {
        "engagement_csv": write_csv(out / artifacts.ENGAGEMENT_CSV, result.engagement_rows()),
        "trajectory_csv": write_csv(out / artifacts.TRAJECTORY_CSV, result.trajectory_rows()),
    }
    summary = out / artifacts.ENGAGEMENT_JSON
    artifacts.write_text(summary, json.dumps(_clean(result.summary()), indent=2) + "\n")
    files["summary_json"] = summary
    files["trajectory_png"] = plot_trajectory(result, out / artifacts.TRAJECTORY_PNG)
    files["clearance_png"] = plot_clearance(result, out / artifacts.CLEARANCE_PNG)
    files["backlash_png"] = plot_backlash(result, out / artifacts.BACKLASH_PNG)
    return files
