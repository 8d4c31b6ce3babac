"""Stress pictures of every case, coloured from the images its worker sampled.

For each case and load case: the whole FE segment and a close-up of the critical
root (the combined case's maximum, metrics.json root_stress.combined.max_tension_at),
plus a fillet detail sized on the smallest fillet radius (a few µm for a sharp tool
corner).  Each case's worker sampled the finest level's max principal stress at the
pixel centres of these views (``stress_images.npz``, :mod:`pipeline.fe.stress_images`);
here the images are placed in matplotlib axes with their true extent in mm and
coloured with one scale per load case shared by every case (values above it in
magenta, below it in grey), so the report neither reads ``solution.vtu`` nor renders
a scene.
"""

from __future__ import annotations

import functools
import logging

import matplotlib
import matplotlib.cm
import matplotlib.colors
import matplotlib.patches
import numpy as np
from matplotlib.figure import Figure

from pipeline.artifacts import STRESS_IMAGES_NPZ as STRESS_IMAGES
from pipeline.fe.stress_images import FIELD_SUFFIX
from pipeline.report.data import LOAD_CASE_LABELS, CaseData, RunData
from pipeline.report.figures import to_base64
from pipeline.report.parallel import take

logger = logging.getLogger(__name__)

CMAP = "turbo"
OVER = "magenta"
UNDER = "#808080"


def quiet_vtk() -> None:
    try:
        import vtk

        vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)
        vtk.vtkObject.GlobalWarningDisplayOff()
    except (ImportError, AttributeError):  # pragma: no cover - vtk always ships with pyvista
        pass


def common_clim(run: RunData, load_case: str, ranges: list) -> tuple[float, float]:
    """Colour range for one load case shared by all cases, MPa.

    Upper end: the largest converged central-tooth root stress of any case (a case
    that did not converge shows its peak in the over-range colour); if none
    converged, the largest 99.5th percentile of the field.  Lower end: the field's
    minimum over the cases, but no lower than -0.4 times the
    upper end (local compression under a contact patch would otherwise take most of
    the scale; values below it show in grey).
    """
    conv = [
        c.record.root_stress[load_case].max_tension_mpa
        for c in run.ok_cases
        if load_case in c.record.root_stress and c.record.root_stress[load_case].max_tension_mpa is not None
    ]
    return clim_from_ranges(conv, ranges)


def clim_from(tops: list[float], fields: list) -> tuple[float, float]:
    """Rounded colour range from the root maxima ``tops`` (MPa) and the fields shown.

    Upper end: the largest of ``tops``, or without any the largest 99.5th percentile
    of the fields; lower end: the fields' minimum, no lower than -0.4 times the upper end.
    """
    vals = [np.asarray(f) for f in fields]
    return clim_from_ranges(tops, [(float(v.min()), float(np.percentile(v, 99.5))) for v in vals])


def clim_from_ranges(tops: list[float], ranges: list) -> tuple[float, float]:
    """:func:`clim_from` from each field's (minimum, 99.5th percentile), MPa."""
    hi = max(tops) if tops else max(float(r[1]) for r in ranges)
    lo = max(min(float(r[0]) for r in ranges), -0.4 * hi)
    step = 10.0 ** np.floor(np.log10(max(hi - lo, 1e-9))) / 20
    return float(np.floor(lo / step) * step), float(np.ceil(hi / step) * step)


def load_images(case: CaseData) -> dict | None:
    """The case's ``stress_images.npz`` (see :mod:`pipeline.fe.stress_images`), or None."""
    path = case.folder / STRESS_IMAGES
    if not path.is_file():
        return None
    with np.load(path) as z:
        out = {k: z[k] for k in z.files}
    if "load_cases" not in out:  # written before the file listed them: read them off the keys
        tail = f"{FIELD_SUFFIX}__range"
        out["load_cases"] = np.array([k.removesuffix(tail) for k in out if k.endswith(tail)])
    return out


def _cmap():
    return matplotlib.colormaps[CMAP].with_extremes(over=OVER, under=UNDER, bad="white")


def _panel(ax, values, extent, clim, title):
    image = ax.imshow(
        values.astype(np.float32),
        extent=extent,
        origin="lower",
        cmap=_cmap(),
        norm=matplotlib.colors.Normalize(*clim),
        interpolation="antialiased",
    )
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_title(title, fontsize=9, y=1.0)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.locator_params(nbins=5)  # fewer ticks: each costs a few ms to build and draw
    return image


def _frame(ax, extent) -> None:
    ax.add_patch(
        matplotlib.patches.Rectangle(
            (extent[0], extent[2]), extent[1] - extent[0], extent[3] - extent[2], fill=False, ec="k", lw=1
        )
    )


def _polylines(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (n, k, 2) as one x and one y array with NaN breaks: a single path to draw."""
    e = np.asarray(edges, dtype=float)
    gaps = np.full((len(e), 1, 2), np.nan)
    xy = np.concatenate([e, gaps], axis=1).reshape(-1, 2)
    return xy[:, 0], xy[:, 1]


VIEWS = ("whole", "root", "fillet")


class _CaseFigure:
    """Whole segment, critical root (mesh edges) and fillet detail with one colour bar.

    The layout is fixed (inches), not computed by ``tight_layout``: the panels' sizes
    follow the images' aspect ratios, so the margins fit every case.  One figure serves
    every load case of a case (same views, extents, edges): :meth:`png` swaps the
    images, titles and colour range and draws again, which spares building the axes and
    their ticks per picture (the same pixels as a fresh figure; tested).
    """

    def __init__(self, imgs: dict, case: CaseData, lc: str, clim):
        self.imgs, self.case = imgs, case
        name = f"{lc}{FIELD_SUFFIX}"
        whole = imgs[f"{name}__whole"]
        aspect = whole.shape[1] / whole.shape[0]
        rho = case.geometry.min_fillet_radius_mm if case.geometry else None
        point = imgs["point"]
        # fixed layout in inches: panels of height 2.9, gaps for the y labels, colour bar
        ph, left, gap, bar, right, bottom, top = 2.9, 0.75, 0.85, 0.14, 0.85, 0.5, 0.35
        widths = [ph * aspect, ph, ph]
        fw = left + sum(widths) + 2 * gap + gap * 0.5 + bar + right
        fh = bottom + ph + top
        fig = Figure(figsize=(fw, fh))
        x = left
        axes = []
        for w in widths:
            axes.append(fig.add_axes((x / fw, bottom / fh, w / fw, ph / fh)))
            x += w + gap
        cax = fig.add_axes(((x - gap * 0.5) / fw, bottom / fh, bar / fw, ph / fh))
        ext = {v: list(imgs[f"extent__{v}"]) for v in VIEWS}
        edge_xy = _polylines(imgs["edges"])
        self.images = {"whole": _panel(axes[0], whole, ext["whole"], clim, self._whole_title(lc))}
        rho_txt = f"{1e3 * rho:.3g} µm" if rho else "n/a"
        titles = {"root": "critical root (mesh edges)", "fillet": f"fillet detail (min radius {rho_txt})"}
        host = axes[0]  # each view's frame is drawn on the previous, wider one
        for ax, view in zip(axes[1:], ("root", "fillet"), strict=True):
            _frame(host, ext[view])
            self.images[view] = _panel(ax, imgs[f"{name}__{view}"], ext[view], clim, titles[view])
            ax.plot(*edge_xy, color="k", alpha=0.25, lw=0.6)
            ax.plot(*point, "o", mfc="none", mec="k", mew=1.2, ms=10)
            ax.locator_params(axis="x", nbins=4)  # square panels: room for fewer x labels
            host = ax
        self.whole_ax = axes[0]
        self.mappable = matplotlib.cm.ScalarMappable(cmap=_cmap(), norm=matplotlib.colors.Normalize(*clim))
        fig.colorbar(self.mappable, cax=cax, extend="both", label="max principal stress [MPa]")
        self.fig, self.lc = fig, lc

    def _whole_title(self, lc: str) -> str:
        return f"{self.case.name}: {LOAD_CASE_LABELS[lc]}, whole segment"

    def png(self, lc: str, clim) -> str:
        """The picture of load case ``lc`` in colour range ``clim`` (base64 PNG)."""
        if lc != self.lc:
            name = f"{lc}{FIELD_SUFFIX}"
            for view, image in self.images.items():
                image.set_data(self.imgs[f"{name}__{view}"].astype(np.float32))
                image.set_norm(matplotlib.colors.Normalize(*clim))
            self.whole_ax.set_title(self._whole_title(lc), fontsize=9, y=1.0)
            self.mappable.set_norm(matplotlib.colors.Normalize(*clim))
            self.lc = lc
        return to_base64(self.fig)


def _case_figure(imgs: dict, case: CaseData, lc: str, clim) -> str:
    """One picture in a figure of its own (see :class:`_CaseFigure`)."""
    return _CaseFigure(imgs, case, lc, clim).png(lc, clim)


def picture_plan(run: RunData) -> tuple[dict, list, list[str], dict]:
    """(images by case, the cases with pictures, notes on the others, colour range by
    load case in the order the workers sampled them): what :func:`picture_tasks` and
    :func:`render_pictures` draw from, read once."""
    images = {c.name: load_images(c) for c in run.ok_cases}
    cases = [c for c in run.ok_cases if images[c.name] is not None]
    notes = [
        f"{c.name}: no pictures ({'failed' if not c.ok else f'no {STRESS_IMAGES}'})."
        for c in run.cases
        if c not in cases
    ]
    pictured: dict[str, None] = {}  # the load cases the workers sampled, in their order
    for c in cases:
        pictured.update(dict.fromkeys(str(lc) for lc in images[c.name]["load_cases"]))
    clims: dict = {}
    for lc in pictured:
        name = f"{lc}{FIELD_SUFFIX}"
        ranges = [images[c.name][f"{name}__range"] for c in cases if f"{name}__range" in images[c.name]]
        if not ranges:
            break
        clims[lc] = common_clim(run, lc, ranges)
    return images, cases, notes, clims


def _case_pngs(imgs: dict, case: CaseData, clims: dict) -> dict[str, str]:
    """One case's picture of every load case (base64 PNG by load case): one figure,
    redrawn for each (:class:`_CaseFigure`)."""
    out: dict[str, str] = {}
    fig = None
    for lc, clim in clims.items():
        if fig is None:
            fig = _CaseFigure(imgs, case, lc, clim)
        out[lc] = fig.png(lc, clim)
    return out


def picture_tasks(plan: tuple) -> list[tuple[str, object]]:
    """The per-case rendering of :func:`render_pictures` (from :func:`picture_plan`) as
    named tasks for :func:`pipeline.report.parallel.prerender`."""
    images, cases, _, clims = plan
    return [(f"pictures:{c.name}", functools.partial(_case_pngs, images[c.name], c, clims)) for c in cases]


def render_pictures(run: RunData, plan: tuple | None = None) -> dict:
    """Stress pictures of every finished case that has a stress_images.npz.

    Returns
    -------
    dict
        ``clim``: load case -> (low, high) MPa; ``items``: list of dict with ``case``,
        ``load_case``, ``image`` (base64 PNG); ``notes``: list of str (cases without
        pictures and why).  ``plan``: :func:`picture_plan` of ``run`` if already read.
    """
    images, cases, notes, clims = picture_plan(run) if plan is None else plan
    pngs = {
        c.name: take(f"pictures:{c.name}", functools.partial(_case_pngs, images[c.name], c, clims))
        for c in cases
    }
    items = [
        {"case": c.name, "load_case": lc, "label": LOAD_CASE_LABELS[lc], "image": pngs[c.name][lc]}
        for lc in clims
        for c in cases
    ]
    return {"clim": clims, "items": items, "notes": notes}
