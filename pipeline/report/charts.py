"""Bar charts and convergence plots of the report (matplotlib), as base64 PNG.

A stress that did not converge gets no bar, only the label 'not converged'; a failed
case gets the label 'failed'.
"""

from __future__ import annotations

import matplotlib.ticker
import numpy as np

from pipeline.fe.load_cases import TOOTH_LOAD
from pipeline.layout import adjust
from pipeline.report.data import LOAD_CASE_LABELS, RunData, load_cases_of
from pipeline.report.figures import case_colors, subplots, to_base64
from pipeline.report.inputs import rim_thickness_mm
from pipeline.report.parallel import prerendered
from pipeline.report.validation import rim_factor


def _bar_or_label(ax, x, width, value, error, color, label, ymax_hint):
    if value is None:
        ax.text(
            x, 0.02 * ymax_hint, label, rotation=90, ha="center", va="bottom", fontsize=8, color="#b2182b"
        )
        return
    ax.bar(x, value, width, yerr=error or 0.0, capsize=3, color=color, edgecolor="k", lw=0.5)
    ax.text(x, value + (error or 0.0), f"{value:.0f}", ha="center", va="bottom", fontsize=7)


@prerendered("fig_root_bars")
def fig_root_bars(run: RunData) -> str | None:
    """Central-tooth root stress per case and load case, error bars from the error estimate."""
    if not run.cases:
        return None
    colors = case_colors(run)
    vals = []
    for case in run.cases:
        for lc in run.load_cases:
            if case.ok:
                vals.append(case.record.root_stress[lc].max_tension_mpa or 0.0)
    ymax = max(vals, default=1.0) or 1.0
    fig, ax = subplots(figsize=(11, 4.6))
    n = len(run.cases)
    width = 0.8 / n
    for i, case in enumerate(run.cases):
        for j, lc in enumerate(run.load_cases):
            x = j + (i - (n - 1) / 2) * width
            if not case.ok:
                _bar_or_label(ax, x, width, None, None, None, "failed", ymax)
                continue
            e = case.record.root_stress[lc]
            _bar_or_label(
                ax,
                x,
                width,
                e.max_tension_mpa,
                e.max_tension_error_mpa,
                colors[case.name],
                "not converged",
                ymax,
            )
        ax.bar(np.nan, np.nan, color=colors[case.name], label=case.name)
    ax.set_xticks(range(len(run.load_cases)), [LOAD_CASE_LABELS[c] for c in run.load_cases])
    ax.set_ylabel("central-tooth root stress, max principal [MPa]")
    ax.set_ylim(0, 1.15 * ymax)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    adjust(fig, left=0.75, right=0.15, bottom=0.4, top=0.15)
    return to_base64(fig)


@prerendered("fig_validation_bars")
def fig_validation_bars(run: RunData) -> str | None:
    """FE tooth-load root stress beside Lewis, ISO sigma_F0 and sigma_F0 Y_B per case."""
    cases = [c for c in run.ok_cases]
    if not cases:
        return None
    series = ("FE tooth load", "Lewis", "ISO sigma_F0", "ISO sigma_F0 Y_B")
    shades = ("#4d4d4d", "#92c5de", "#f4a582", "#ca0020")
    fig, ax = subplots(figsize=(11, 4.4))
    width = 0.8 / len(series)
    ymax = 1.0
    for i, case in enumerate(cases):
        tooth = case.record.root_stress[TOOTH_LOAD]
        fe = tooth.max_tension_mpa
        yb = rim_factor(rim_thickness_mm(run, case), case.geometry.tooth_height_mm if case.geometry else None)
        est = case.record.estimates
        iso = est.iso_sigma_F0_mpa
        vals = (fe, est.lewis_stress_mpa, iso, iso * yb if iso and yb else None)
        errs = (tooth.max_tension_error_mpa, 0, 0, 0)
        ymax = max([ymax, *(v for v in vals if v)])
        for k, (v, e) in enumerate(zip(vals, errs, strict=True)):
            x = i + (k - 1.5) * width
            label = "not converged" if k == 0 else "n/a"
            _bar_or_label(ax, x, width, v, e, shades[k], label, ymax)
    for k, name in enumerate(series):
        ax.bar(np.nan, np.nan, color=shades[k], label=name)
    ax.set_xticks(range(len(cases)), [c.name for c in cases])
    ax.set_ylabel("tooth-load root stress [MPa]")
    ax.set_ylim(0, 1.15 * ymax)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", ncol=4)
    adjust(fig, left=0.75, right=0.15, bottom=0.4, top=0.15)
    return to_base64(fig)


@prerendered("fig_convergence")
def fig_convergence(run: RunData) -> str | None:
    """Change of the central-tooth max principal stress per level, relative to the finest level.

    x: degrees of freedom (log); y: 100 (f_level / f_finest - 1) %.  The Richardson
    estimate of a converged stress is drawn as a star beyond the finest level.
    """
    cases = run.ok_cases
    if not cases:
        return None
    colors = case_colors(run)
    load_cases = load_cases_of(cases)
    fig, axes = subplots(1, len(load_cases), figsize=(5 * len(load_cases), 4.2), sharey=False, squeeze=False)
    for ax, lc in zip(axes[0], load_cases, strict=True):
        for case in cases:
            dofs = np.array([lv.dofs for lv in case.record.levels], float)
            conv = case.record.root_stress[lc].convergence
            vals = np.array(conv.levels, float)
            if len(dofs) != len(vals) or not len(vals) or vals[-1] == 0:
                continue
            rel = 100 * (vals / vals[-1] - 1)
            ok = conv.converged
            label = case.name if ok else f"{case.name} (not converged)"
            ax.plot(dofs, rel, "o-" if ok else "x--", color=colors[case.name], lw=1.2, label=label)
            if ok and conv.extrapolated is not None:
                ext = 100 * (conv.extrapolated / vals[-1] - 1)
                ax.plot([dofs[-1], 1.6 * dofs[-1]], [0, ext], ":", color=colors[case.name], lw=1)
                ax.plot(1.6 * dofs[-1], ext, "*", color=colors[case.name], ms=10)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title(f"{LOAD_CASE_LABELS[lc]} (star: Richardson estimate)", fontsize=10, y=1.0)
        ax.set_xlabel("degrees of freedom [-]")
        ax.set_ylabel("change relative to the finest level [%]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    adjust(fig, left=0.75, right=0.15, bottom=0.55, top=0.35, wspace=0.8)
    return to_base64(fig)
