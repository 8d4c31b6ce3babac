"""Sweep outputs: the table (CSV and Parquet), response plots and the multi-parameter view.

One row per (point, case): the swept values (columns named by config path), status,
error, whether it came from the cache, the cache key, then the case's summary row.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pipeline import artifacts

#: Responses plotted against each parameter when present: (column, axis label).
RESPONSES = (
    ("combined_max_tension_mpa", "combined root stress [MPa]"),
    ("tooth_load_max_tension_mpa", "tooth-load root stress [MPa]"),
    ("iso_sigma_F0_mpa", "ISO 6336-3 sigma_F0 [MPa]"),
    ("tooth_stiffness_n_per_mm_um", "tooth stiffness [N/(mm um)]"),
    ("engagement_backlash_min_mm", "min. backlash at no load [mm]"),
    ("engagement_interference_depth_mm", "interference depth at no load [mm]"),
    ("min_fillet_radius_mm", "min. root fillet radius [mm]"),
    ("iso_YFa", "ISO Y_Fa (load at tip)"),
    ("iso_YSa", "ISO Y_Sa (load at tip)"),
    ("fatigue_safety", "fatigue safety factor n [-]"),
    ("yield_safety", "yield safety factor at peak torque [-]"),
)


#: Columns that hold times (they differ between runs; everything else must not).
def is_timing_column(name: str) -> bool:
    """True for wall-clock columns (``wall_time_*``, ``finest_*_s``, ``*timings*``)."""
    return (
        name.startswith("wall_time_")
        or (name.startswith("finest_") and name.endswith("_s"))
        or "timing" in name
    )


def result_view(row: dict) -> dict:
    """The row without times and cache bookkeeping: what must be equal across backends."""
    return {k: v for k, v in row.items() if not is_timing_column(k) and k not in ("cached",)}


def write_table(rows: list[dict], folder: Path, stem: str = "table") -> tuple[Path, Path]:
    """``<stem>.csv`` and ``<stem>.parquet``: one row per (point, case), all columns."""
    import pyarrow as pa

    keys = list(dict.fromkeys(k for r in rows for k in r))
    csv_path, pq_path = folder / f"{stem}.csv", folder / f"{stem}.parquet"
    artifacts.write_dict_csv(csv_path, rows, fieldnames=keys)
    cols = {k: _column([r.get(k) for r in rows]) for k in keys}
    artifacts.write_parquet(pq_path, pa.table(cols))
    return csv_path, pq_path


def _column(values: list):
    """A typed Arrow array: bool, int64, float64 or string (anything else as JSON text)."""
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.int64())
    if present and all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())
    return pa.array(
        [None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in values],
        type=pa.string(),
    )


def _numeric(v) -> float | None:
    if isinstance(v, bool) or v is None:
        return None if v is None else float(v)
    if isinstance(v, int | float) and math.isfinite(v):
        return float(v)
    return None


def responses_present(rows: list[dict]) -> list[tuple[str, str]]:
    """The responses of :data:`RESPONSES` that some ok row has a number for."""
    ok = [r for r in rows if r.get("status") == "ok"]
    return [(c, lab) for c, lab in RESPONSES if any(_numeric(r.get(c)) is not None for r in ok)]


def plot_responses(rows: list[dict], params: list[str], folder: Path) -> list[Path]:
    """One PNG per parameter: each response against it, one marker series per case.

    With more than one parameter the other parameters vary too, so the points scatter
    (no lines are drawn through them).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    resp = responses_present(rows)
    if not resp:
        return []
    ok = [r for r in rows if r.get("status") == "ok"]
    cases = list(dict.fromkeys(r["case"] for r in ok))
    out = []
    for p in params:
        n = len(resp)
        ncol = min(3, n)
        nrow = math.ceil(n / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
        for ax, (col, label) in zip(axes.flat, resp, strict=False):
            for c in cases:
                pts = sorted(
                    (float(r[p]), _numeric(r.get(col)))
                    for r in ok
                    if r["case"] == c and _numeric(r.get(p)) is not None and _numeric(r.get(col)) is not None
                )
                if pts:
                    xs, ys = zip(*pts, strict=True)
                    ax.plot(xs, ys, "o-" if len(params) == 1 else "o", ms=4, label=c)
            ax.set_xlabel(p)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[n:]:
            ax.axis("off")
        axes.flat[0].legend(fontsize=8)
        fig.tight_layout()
        path = folder / f"response_{_safe(p)}.png"
        artifacts.write_figure(path, fig, dpi=110)
        plt.close(fig)
        out.append(path)
    return out


def plot_scatter_matrix(rows: list[dict], params: list[str], folder: Path) -> Path | None:
    """Scatter matrix of the parameters coloured by the first response present (> 2 parameters)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    resp = responses_present(rows)
    ok = [r for r in rows if r.get("status") == "ok" and all(_numeric(r.get(p)) is not None for p in params)]
    if len(params) < 3 or not resp or not ok:
        return None
    col, label = resp[0]
    colour = [_numeric(r.get(col)) for r in ok]
    keep = [i for i, c in enumerate(colour) if c is not None]
    d = len(params)
    fig, axes = plt.subplots(d, d, figsize=(2.4 * d + 1.2, 2.4 * d), squeeze=False)
    sc = None
    for i, pi in enumerate(params):
        for j, pj in enumerate(params):
            ax = axes[i, j]
            if i == j:
                ax.hist([float(ok[k][pi]) for k in keep], bins=10, color="#888")
            else:
                sc = ax.scatter(
                    [float(ok[k][pj]) for k in keep],
                    [float(ok[k][pi]) for k in keep],
                    c=[colour[k] for k in keep],
                    s=12,
                    cmap="viridis",
                )
            if i == d - 1:
                ax.set_xlabel(pj, fontsize=8)
            if j == 0:
                ax.set_ylabel(pi, fontsize=8)
            ax.tick_params(labelsize=7)
    if sc is not None:
        fig.colorbar(sc, ax=axes, label=label, shrink=0.8)
    path = folder / "scatter_matrix.png"
    artifacts.write_figure(path, fig, dpi=100)
    plt.close(fig)
    return path


def parallel_coordinates_data(rows: list[dict], params: list[str]):
    """(axis columns, minima, maxima, one list of values per row) for the parallel-coordinates
    view: the parameters then the responses present, over the ok rows that have every one of
    them; None with fewer than two parameters or two such rows."""
    resp = responses_present(rows)
    axes_cols = [*params, *(c for c, _ in resp)]
    ok = [
        r for r in rows if r.get("status") == "ok" and all(_numeric(r.get(c)) is not None for c in axes_cols)
    ]
    if len(params) < 2 or not resp or len(ok) < 2:
        return None
    data = [[_numeric(r.get(c)) for c in axes_cols] for r in ok]
    lo = [min(col) for col in zip(*data, strict=True)]
    hi = [max(col) for col in zip(*data, strict=True)]
    return axes_cols, lo, hi, data


def plot_parallel_coordinates(rows: list[dict], params: list[str], folder: Path) -> Path | None:
    """Parallel-coordinates view (two or more parameters): one line per ok row through the
    parameters and the responses present, each axis scaled to its own [min, max], the line
    coloured by the first response present.  Uses the object-oriented matplotlib API
    (no pyplot, no back-end)."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    resp = responses_present(rows)
    pc = parallel_coordinates_data(rows, params)
    if pc is None:
        return None
    axes_cols, lo, hi, data = pc
    colour_col = len(params)  # the first response
    norm = Normalize(
        lo[colour_col], hi[colour_col] if hi[colour_col] > lo[colour_col] else lo[colour_col] + 1
    )
    sm = ScalarMappable(norm=norm, cmap="viridis")
    fig = Figure(figsize=(1.5 * len(axes_cols) + 2.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    xs = list(range(len(axes_cols)))
    for row in data:
        ys = [_unit(v, a, b) for v, a, b in zip(row, lo, hi, strict=True)]
        ax.plot(xs, ys, color=sm.to_rgba(row[colour_col]), lw=1.0, alpha=0.8)
    for x, a, b in zip(xs, lo, hi, strict=True):
        ax.axvline(x, color="#444", lw=0.8)
        ax.text(x, -0.04, f"{a:.4g}", ha="center", va="top", fontsize=7)
        ax.text(x, 1.04, f"{b:.4g}", ha="center", va="bottom", fontsize=7)
    labels = {c: lab for c, lab in resp}
    ax.set_xticks(xs, [labels.get(c, c) for c in axes_cols], rotation=25, ha="right", fontsize=7)
    ax.set_yticks([])
    ax.set_ylim(-0.12, 1.12)
    ax.set_frame_on(False)
    fig.colorbar(sm, ax=ax, label=resp[0][1], shrink=0.85)
    path = folder / "parallel_coordinates.png"
    artifacts.write_figure(path, fig, dpi=100)
    return path


def _unit(v: float, lo: float, hi: float) -> float:
    """v on its axis scaled to [0, 1] (0.5 when the axis has one value)."""
    return (v - lo) / (hi - lo) if hi > lo else 0.5


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in name)
