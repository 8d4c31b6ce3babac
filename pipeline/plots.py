"""PNG plots of tool profiles and generated teeth (matplotlib, off screen)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pipeline import artifacts
from pipeline.families import registry
from pipeline.geometry.outline import ToothOutline
from pipeline.geometry.rack import RackProfile
from pipeline.layout import Margins, equal_aspect_height, row_of_axes

_COLORS = {
    "tip": "#1f77b4",
    "convex_arc": "#ff7f0e",
    "convex_addendum": "#ff7f0e",
    "straight_flank": "#2ca02c",
    "datum_flank": "#2ca02c",
    "involute": "#2ca02c",
    "concave_arc": "#9467bd",
    "concave_dedendum": "#9467bd",
    "dedendum_extension": "#8c564b",
    "root_fillet": "#d62728",
    "tip_round": "#e377c2",
    "tip_corner": "#e377c2",
    "root": "#7f7f7f",
    "clearance": "#bcbd22",
}


def _color(name: str) -> str:
    return _COLORS.get(name, "#17becf")


def _runs(points: np.ndarray, names) -> list[tuple[str, np.ndarray]]:
    out, start = [], 0
    for i in range(1, len(names) + 1):
        if i == len(names) or names[i] != names[start]:
            out.append((str(names[start]), points[start : min(i + 1, len(points))]))
            start = i
    return out


def _plot_runs(ax, points, names, labelled: set, lw=1.6) -> None:
    for name, run in _runs(points, names):
        label = None if name in labelled else name
        labelled.add(name)
        ax.plot(run[:, 0], run[:, 1], color=_color(name), lw=lw, label=label and label.replace("_", " "))


_SYMBOLS = {"theta": "θ", "alpha": "α", "rho": "ρ", "kappa": "κ"}


def param_label(key: str, value: float) -> str:
    """``theta_B_deg``, 126.87 -> ``θ_B 126.87°``; ``datum_shift_mm``, 4.5e-4 -> ``datum shift 0.45 µm``."""
    unit = "°" if key.endswith("_deg") else " mm" if key.endswith("_mm") else ""
    stem = key.rsplit("_", 1)[0] if unit else key
    head, *rest = stem.split("_")
    words = [_SYMBOLS.get(head, head)] + rest
    name = f"{words[0]}_{''.join(words[1:])}" if head in _SYMBOLS and len(rest) == 1 else " ".join(words)
    if unit == " mm" and 0 < abs(value) < 0.01:
        return f"{name} {1e3 * value:.3g} µm"
    return f"{name} {value:.5g}{unit}"


def plot_rack(path: Path, rack: RackProfile, title: str) -> None:
    """One tool pitch with segments coloured and construction points marked."""
    pts, names = rack.polyline(full=True)
    m = rack.module
    width = 6.4
    x_range = float(np.ptp(pts[:, 0])) + rack.pitch
    height = equal_aspect_height(width, 1.08 * x_range, 1.25 * float(np.ptp(pts[:, 1])))
    items = [
        param_label(k, v)
        for k, v in rack.params.items()
        if isinstance(v, float) and k.endswith(("_mm", "_deg"))
    ]
    params = "\n".join(", ".join(items[i : i + 3]) for i in range(0, len(items), 3))
    top = 0.2 + 0.15 * (1 + params.count("\n") + bool(params))  # title lines at 8 pt
    fig, (ax,) = row_of_axes([width], height, Margins(left=0.85, right=1.9, bottom=0.55, top=top))
    shown: set = set()
    for shift in (0.0, rack.pitch):
        _plot_runs(ax, pts + [shift, 0], names, shown)
    ax.axhline(0, color="k", lw=0.6, ls="--")
    ax.text(-np.pi * m / 2, 0.01 * m, "pitch line", fontsize=8)
    for key, p in rack.key_points.items():
        ax.plot(*p, "k+", ms=8)
        ax.annotate(key.replace("_", " "), p, textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_aspect("equal")
    ax.set_xlabel("x1 [mm] (rack pitch line)")
    ax.set_ylabel("y1 [mm] (tool body above)")
    ax.set_title(f"{title}: {rack.family} tool profile (m = {m:g} mm)\n{params}", fontsize=8, y=1.0)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    artifacts.write_figure(path, fig, dpi=130)


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, -s], [s, c]]).T


def plot_tooth(path: Path, fs: ToothOutline, cs: ToothOutline | None, title: str) -> None:
    """One FS tooth with its two neighbours, circles and (dashed) CS teeth meshed at the major axis."""
    half = 1.6 * np.pi * fs.module_mm
    y_lo, y_hi = fs.root_radius - 0.6 * fs.module_mm, fs.tip_radius_mm + 0.6 * fs.module_mm
    width = 7.0
    fig, (ax,) = row_of_axes(
        [width],
        equal_aspect_height(width, 2 * half, y_hi - y_lo),
        Margins(left=0.85, right=1.9, bottom=0.55, top=0.35),
    )
    pts, names = fs.full_tooth()
    shown: set = set()
    for k in (-1, 0, 1):
        _plot_runs(ax, _rotate(pts, -2 * np.pi * k / fs.z), names, shown)
    th = np.linspace(-1.6 * 2 * np.pi / fs.z, 1.6 * 2 * np.pi / fs.z, 200)
    for r, lab in ((fs.tip_radius_mm, "tip"), (fs.pitch_radius_mm, "pitch"), (fs.root_radius, "root")):
        ax.plot(r * np.sin(th), r * np.cos(th), "k:", lw=0.6)
        x = -0.98 * half  # inside the axes, on the left: clear of the legend outside on the right
        va = "top" if lab == "root" else "bottom"  # the root label below its circle, clear of the fillets
        ax.annotate(f"{lab} r = {r:.4g}", (x, np.sqrt(r**2 - x**2)), fontsize=7, ha="left", va=va)
    if cs is not None:
        # CS tooth spaces centred on the FS tooth, placed as at the WG major axis
        # (FS pitch circle pushed out to meet the CS pitch circle).
        cpts, _ = cs.full_tooth()
        shift = fs.pitch_radius_mm - cs.pitch_radius_mm
        for k in (-0.5, 0.5, 1.5, -1.5):
            q = _rotate(cpts, -2 * np.pi * k / cs.z) + [0, shift]
            ax.plot(
                q[:, 0], q[:, 1], color="0.4", lw=0.9, ls="--", label="CS (major axis)" if k == -0.5 else None
            )
    ax.set_aspect("equal")
    ax.set_xlim(-half, half)
    ax.set_ylim(y_lo, y_hi)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm] (tooth axis)")
    ax.set_title(
        f"{title}: generated flexspline tooth, Z = {fs.z}, m = {fs.module_mm:g} mm", fontsize=9, y=1.0
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    artifacts.write_figure(path, fig, dpi=130)


def plot_gear(path: Path, fs: ToothOutline, cs: ToothOutline | None, title: str) -> None:
    """Whole flexspline (and circular spline) with a zoom on the top teeth."""
    fig = Figure(figsize=(11, 5.5))
    ax, zoom = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.2]})
    # Overview: a few points per tooth are plenty at this scale; zoom: full resolution.
    ring = fs.gear()
    step = max(1, len(ring) // (fs.z * 40))
    ax.fill(ring[::step, 0], ring[::step, 1], color="#9ecae1", lw=0.3, ec="#08519c")
    w = 4 * np.pi * fs.module_mm

    def top(points: np.ndarray) -> np.ndarray:
        # The ring starts on the top tooth: roll it so the top run is contiguous.
        rolled = np.roll(points, len(points) // 2, axis=0)
        sel = (np.abs(rolled[:, 0]) < 1.3 * w) & (rolled[:, 1] > 0)
        return rolled[sel]

    zt = top(ring)
    low = fs.root_radius - 3 * fs.module_mm
    zpoly = np.vstack([zt, [[zt[-1, 0], low], [zt[0, 0], low]]])
    zoom.fill(zpoly[:, 0], zpoly[:, 1], color="#9ecae1", lw=0.3, ec="#08519c")
    if cs is not None:
        cring = cs.gear()
        ax.plot(cring[::step, 0], cring[::step, 1], color="0.3", lw=0.4)
        ct = top(cring)
        zoom.plot(ct[:, 0], ct[:, 1], color="0.3", lw=0.5)
    for a in (ax, zoom):
        a.set_aspect("equal")
    zoom.set_xlim(-w, w)
    zoom.set_ylim(fs.root_radius - 2 * fs.module_mm, fs.tip_radius_mm + 3 * fs.module_mm)
    ax.set_title(f"{title}: whole gear, Z_f = {fs.z}" + (f", Z_c = {cs.z}" if cs else ""), fontsize=9, y=1.0)
    zoom.set_title("zoom at the top (FS filled, CS outline; no WG deformation)", fontsize=9, y=1.0)
    for a in (ax, zoom):
        a.set_xlabel("x [mm]")
        a.set_ylabel("y [mm]")
    fig.tight_layout()
    artifacts.write_figure(path, fig, dpi=130)


def plot_overlay(path: Path, teeth: dict[str, ToothOutline], title: str) -> None:
    """Flexspline teeth of several cases overlaid in local (arc, height) coordinates."""
    fig = Figure(figsize=(7.5, 6))
    ax = fig.subplots()
    for i, (name, o) in enumerate(teeth.items()):
        pts, _ = o.full_tooth()
        r = np.hypot(pts[:, 0], pts[:, 1])
        ang = np.arctan2(pts[:, 0], pts[:, 1])
        color = registry.colour(o.family, f"C{i}")
        ls = "-" if list(teeth).index(name) < 3 else "--"
        ax.plot(
            ang * o.pitch_radius_mm,
            r - o.pitch_radius_mm,
            color=color,
            ls=ls,
            lw=1.5,
            label=f"{name} ({o.family})",
        )
    ax.axhline(0, color="k", lw=0.6, ls="--")
    ax.set_aspect("equal")
    ax.set_xlabel("arc length on the pitch circle [mm]")
    ax.set_ylabel("r - R2 [mm]")
    ax.set_title(title, fontsize=9, y=1.0)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    artifacts.write_figure(path, fig, dpi=130)
