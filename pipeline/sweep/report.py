"""The sweep report page (``sweep.html``), in the style of the run report, via jinja2."""

from __future__ import annotations

import base64
import math
from pathlib import Path

from pipeline import artifacts
from pipeline.sweep.outputs import RESPONSES, is_timing_column

STAGE_TEXT = {
    "profile": "tool profile, generated flexspline and circular-spline teeth and their form factors "
    "(no engagement, no FE).",
    "kinematics": "geometry and the no-load engagement of all teeth in the circular spline "
    "(interference, backlash); no FE.",
    "fe2d": "geometry, engagement, Lewis / ISO estimates and the 2D FE segment on its mesh levels "
    "(as run --no-ring).",
    "full": "everything run does for a case, the whole ring included.",
}
PHYSICS = (
    "2D FE: linear elastic, small strain, plane stress unless fe.plane = strain, per unit face width; "
    "the wave generator a prescribed cosine bore, the tooth load on the drive flanks at the contact radius."
)
_SHOWN = 14  # result columns shown in the page's table (all are in table.csv)


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.5g}"
    return str(v)


def describe(p) -> str:
    """How a parameter's values were chosen, in words."""
    if p.values is not None:
        return ", ".join(_fmt(v) for v in p.values)
    if p.range is not None:
        s, e, n = p.range
        return f"{n} values from {_fmt(s)} to {_fmt(e)} ({'geometric' if p.log else 'even'} spacing)"
    return f"sampled in [{_fmt(p.low)}, {_fmt(p.high)}]{' (log-uniform)' if p.log else ''}" + (
        " (whole numbers)" if p.integer else ""
    )


def build_sweep_report(
    folder: Path, spec, rows: list[dict], figures: list[tuple[Path, str]], meta: dict
) -> Path:
    """Write ``folder/sweep.html`` from the rows and figure files; returns its path."""
    from jinja2 import Environment, PackageLoader, select_autoescape

    import pipeline

    env = Environment(loader=PackageLoader("pipeline.sweep", "templates"), autoescape=select_autoescape())
    params = [p.path for p in spec.parameters]
    resp = [c for c, _ in RESPONSES if any(r.get(c) is not None for r in rows)]
    fixed = ["point", "case", *params, "status", "cached"]
    extra = [c for c in resp if c not in fixed][:_SHOWN]
    header = fixed + extra
    body = []
    for r in rows:
        cells = []
        for h in header:
            cls = ""
            if h == "status":
                cls = "ok" if r.get(h) == "ok" else "fail"
            cells.append({"text": _fmt(r.get(h)), "cls": cls})
        body.append(cells)
    sample = spec.sample
    how = f"; {sample.method} sample of {sample.n} points (seed {sample.seed})" if sample else "; full grid"
    figs = [
        {"img": base64.b64encode(p.read_bytes()).decode(), "alt": p.stem, "caption": cap}
        for p, cap in figures
    ]
    problems = [r for r in rows if r.get("status") != "ok"]
    html = env.get_template("sweep.html.j2").render(
        version=pipeline.__version__,
        title=f"Sweep {meta['name']}",
        description=meta.get("description", ""),
        subtitle=f"{meta['start_utc']}, backend {meta['backend']} ({meta['workers']} workers){how}",
        parameters=[{"path": p.path, "how": describe(p)} for p in spec.parameters],
        stage=spec.stage,
        stage_text=STAGE_TEXT[spec.stage],
        physics=PHYSICS if spec.stage in ("fe2d", "full") else "",
        counts=(
            f"{len(rows)} tasks (points x cases): {meta['computed']} computed, {meta['cached']} from the cache, "
            f"{meta['invalid']} geometrically invalid, {meta['failed']} failed; wall time "
            f"{meta['wall_seconds']:.1f} s."
        ),
        figures=figs,
        header=header,
        rows=body,
        problems=problems,
        cache=meta["cache"],
        timing_note=any(is_timing_column(k) for k in rows[0]) if rows else False,
    )
    out = folder / "sweep.html"
    artifacts.write_text(out, html)
    return out
