"""Report figures from the case files (matplotlib, off screen), returned as base64 PNG.

Profiles and teeth overlaid (rack.csv, tooth.csv), root stress along the fillet
(root_stress.csv, ring_root_stress.csv) and the stress cycle over a WG revolution
(metrics.json ring.cycle).  Every case keeps one colour throughout the report.
"""

from __future__ import annotations

import base64
import io

import matplotlib
import matplotlib.colors
import numpy as np
from matplotlib.figure import Figure

from pipeline.fe.load_cases import COMBINED, TOOTH_LOAD, WAVE_GENERATOR
from pipeline.layout import adjust
from pipeline.report.data import LOAD_CASE_LABELS, CaseData, RunData, load_cases_of
from pipeline.report.parallel import prerendered

DPI = 110
_LOAD_STYLE = {COMBINED: "-", WAVE_GENERATOR: "--", TOOTH_LOAD: ":"}  # other load cases: dash-dot
_SIDE_COLOR = {"drive": "#b2182b", "coast": "#2166ac"}


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], dpi: float | None = None, **kw):
    """``(figure, axes)`` like ``pyplot.subplots``, on the object API: no backend is
    chosen and no figure is registered with pyplot (PNG output goes through Agg when
    the figure is saved)."""
    fig = Figure(figsize=figsize, dpi=dpi)
    return fig, fig.subplots(nrows, ncols, **kw)


def __getattr__(name: str):
    """``plt`` for code that still imports pyplot from here: the Agg backend is chosen
    only then, on first use, not when this module is imported (prefer :func:`subplots`)."""
    if name == "plt":
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        return plt
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def case_colors(run: RunData) -> dict[str, str]:
    """One colour per case (tab10, in summary order)."""
    cmap = matplotlib.colormaps["tab10"]
    return {c.name: matplotlib.colors.to_hex(cmap(i % 10)) for i, c in enumerate(run.cases)}


def to_base64(fig) -> str:
    """Close ``fig`` and return it as a base64-encoded PNG string."""
    buf = io.BytesIO()
    # zlib level 3: a third faster than the default 6 for a few % larger files
    fig.savefig(buf, format="png", dpi=DPI, pil_kwargs={"compress_level": 3})
    if getattr(fig.canvas, "manager", None) is not None:  # a pyplot figure: release it
        import matplotlib.pyplot as plt

        plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _module(case: CaseData) -> float:
    return float(case.geometry.module_mm) if case.geometry else 1.0


def _local(case: CaseData) -> np.ndarray:
    """Tooth outline in (arc on the pitch circle, r - R2) coordinates, mm."""
    r2 = case.geometry.pitch_radius_mm if case.geometry else None
    pts = case.tooth
    r = np.hypot(pts[:, 0], pts[:, 1])
    if r2 is None:
        r2 = float(np.median(r))
    return np.column_stack([np.arctan2(pts[:, 0], pts[:, 1]) * r2, r - r2])


@prerendered("fig_profiles")
def fig_profiles(run: RunData) -> str | None:
    """Tool profiles (a), generated flexspline teeth (b) and their roots (c) overlaid."""
    cases = [c for c in run.cases if c.rack is not None or c.tooth is not None]
    if not cases:
        return None
    colors = case_colors(run)
    fig, axes = subplots(1, 3, figsize=(15, 4.4), gridspec_kw={"width_ratios": [1.0, 1.0, 1.0]})
    ax_r, ax_t, ax_z = axes
    lows, m = [], _module(cases[0])
    for c in cases:
        lab = f"{c.name} ({c.family})"
        if c.rack is not None:
            ax_r.plot(c.rack[:, 0], c.rack[:, 1], color=colors[c.name], lw=1.4, label=lab)
        if c.tooth is not None:
            loc = _local(c)
            for ax in (ax_t, ax_z):
                ax.plot(loc[:, 0], loc[:, 1], color=colors[c.name], lw=1.4, label=lab)
            lows.append(loc[:, 1].min())
    for ax in axes:
        ax.axhline(0, color="k", lw=0.6, ls="--")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    ax_r.set_title("(a) tool (basic rack) profiles, one pitch", fontsize=10, y=1.0)
    ax_r.set_xlabel("x1 along the rack pitch line [mm]")
    ax_r.set_ylabel("y1 [mm] (tool body above)")
    ax_t.set_title("(b) generated flexspline teeth", fontsize=10, y=1.0)
    ax_t.set_xlabel("arc length on the pitch circle [mm]")
    ax_t.set_ylabel("r - R2 [mm]")
    if lows:
        # from below the deepest root to the deepest one's fillet, and at least 0.12 m above
        # the shallowest root: every profile's root in view (a window on the deepest alone
        # hid a DCA root 0.4 m shallower than an S-tooth's)
        ax_z.set_xlim(0.3 * np.pi * m, 0.52 * np.pi * m)
        ax_z.set_ylim(min(lows) - 0.03 * m, max(min(lows) + 0.36 * m, max(lows) + 0.12 * m))
    ax_z.set_title("(c) root fillets (drive side), enlarged", fontsize=10, y=1.0)
    ax_z.set_xlabel("arc length on the pitch circle [mm]")
    ax_z.set_ylabel("r - R2 [mm]")
    ax_r.legend(fontsize=8, loc="lower center")  # (b) and (c) share (a)'s colours
    adjust(fig, left=0.75, right=0.15, bottom=0.55, top=0.35, wspace=0.85)
    return to_base64(fig)


def fillet_curve(root: dict, tooth: int, side: str) -> tuple[np.ndarray, dict, np.ndarray]:
    """Arc length along one root side and the sample indices, ordered from the flank.

    Parameters
    ----------
    root : dict
        Columns of ``root_stress.csv``.
    tooth, side : int, str
        Tooth index in the model and ``drive`` / ``coast``.

    Returns
    -------
    s : ndarray, shape (k,)
        Arc length from the first root point on the lower flank, mm.
    idx : ndarray of int, shape (k,)
        Row indices into the columns, in that order.
    names : ndarray of str, shape (k,)
        Segment names along the path.
    """
    sel = np.flatnonzero((root["tooth"] == tooth) & (root["side"] == side))
    idx = sel[np.argsort(root["local"][sel], kind="stable")]
    xy = np.column_stack([root["x_mm"][idx], root["y_mm"][idx]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    return s, idx, root["segment"][idx]


def _converged(case: CaseData, load_case: str) -> bool:
    rs = case.record.root_stress
    return load_case in rs and rs[load_case].convergence.converged


@prerendered("fig_root_profiles")
def fig_root_profiles(run: RunData) -> str | None:
    """Max principal stress along the central tooth's root, drive and coast, per case."""
    cases = [c for c in run.ok_cases if c.root is not None]
    if not cases:
        return None
    ncol = 2 if len(cases) > 1 else 1
    nrow = int(np.ceil(len(cases) / ncol))
    fig, axes = subplots(nrow, ncol, figsize=(7.2 * ncol, 3.9 * nrow), squeeze=False)
    for ax, case in zip(axes.flat, cases, strict=False):
        tooth = case.record.root_stress[COMBINED].max_tension_at.tooth
        for side in ("drive", "coast"):
            s, idx, names = fillet_curve(case.root, tooth, side)
            for lc in load_cases_of([case]):
                ls = _LOAD_STYLE.get(lc, "-.")
                ax.plot(
                    s,
                    case.root[f"{lc}_s1"][idx],
                    color=_SIDE_COLOR[side],
                    ls=ls,
                    lw=1.3,
                    label=f"{side}, {LOAD_CASE_LABELS[lc]}",
                )
            if side == "drive":
                cuts = np.flatnonzero(names[1:] != names[:-1])
                for k in cuts:
                    ax.axvline(s[k + 1], color="0.6", lw=0.7)
                starts = np.concatenate([[0], cuts + 1])
                ends = np.concatenate([cuts + 1, [len(s) - 1]])
                for a, b in zip(starts, ends, strict=True):
                    ax.text(
                        0.5 * (s[a] + s[b]),
                        1.0,
                        str(names[a]),
                        transform=ax.get_xaxis_transform(),
                        ha="center",
                        va="bottom",
                        fontsize=7,
                        color="0.3",
                    )
        if case.ring_root is not None and (case.ring_root["tooth"] == 0).any():
            s, idx, _ = fillet_curve(case.ring_root, 0, "drive")
            ax.plot(
                s,
                case.ring_root[f"{COMBINED}_s1"][idx],
                color="k",
                lw=0.8,
                ls="-.",
                label="drive, combined, whole ring tooth 0",
            )
        note = (
            "" if _converged(case, COMBINED) else "\ncombined peak NOT CONVERGED: curves are the finest mesh"
        )
        ax.set_title(
            f"{case.name} ({case.family}), tooth {tooth} of the segment{note}",
            fontsize=9,
            color="k" if not note else "#b2182b",
            pad=14,
            y=1.0,
        )
        ax.set_xlabel("arc length along the root from the lower flank [mm]")
        ax.set_ylabel("max principal stress [MPa]")
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(cases) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    adjust(fig, left=0.75, right=0.15, bottom=0.95, top=0.55, wspace=0.8, hspace=1.15)  # legend below
    return to_base64(fig)


@prerendered("fig_cycle")
def fig_cycle(run: RunData) -> str | None:
    """Stress at the tracked root point over one WG revolution (whole-ring model)."""
    cases = [c for c in run.ok_cases if c.record.has_ring]
    if not cases:
        return None
    colors = case_colors(run)
    tracked = list(cases[0].record.cycle)  # the load cases the ring stage tracked
    fig, axes = subplots(2, len(tracked), figsize=(7 * len(tracked), 7.5), sharex=True, squeeze=False)
    skipped = []
    dashes = ("-", "--", "-.", ":")  # cases with near-equal cycles stay visible
    for k, case in enumerate(cases):
        trusted = _converged(case, COMBINED)
        if not trusted:
            skipped.append(case.name)
            continue
        for i, side in enumerate(("drive", "coast")):
            for j, lc in enumerate(tracked):
                c = case.record.cycle[lc][side]
                axes[i, j].plot(
                    c.phi_deg,
                    c.stress_mpa,
                    color=colors[case.name],
                    ls=dashes[k % len(dashes)],
                    lw=1.3 + 0.4 * (k % 2),
                    label=case.name,
                )
    for i, side in enumerate(("drive", "coast")):
        for j, lc in enumerate(tracked):
            ax = axes[i, j]
            ax.set_title(f"{side} side, {LOAD_CASE_LABELS[lc]}", fontsize=10, y=1.0)
            ax.axhline(0, color="k", lw=0.6)
            ax.grid(alpha=0.3)
            ax.set_ylabel("surface-tangent stress [MPa]")
            ax.set_xticks(np.arange(-180, 181, 45))
    for ax in axes[1]:
        ax.set_xlabel("tooth angle from the WG major axis phi [deg]")
    if skipped:
        axes[0, 0].text(
            0.01,
            0.02,
            f"not shown (root stress not converged): {', '.join(skipped)}",
            transform=axes[0, 0].transAxes,
            fontsize=8,
            color="#b2182b",
        )
    handles, labels = axes[0, -1].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=len(handles), fontsize=9, frameon=False)
    adjust(fig, left=0.8, right=0.15, bottom=0.9, top=0.35, wspace=0.8, hspace=0.45)  # legend below
    return to_base64(fig)
