"""Stress pictures from each case's solution.vtu, rendered off screen with pyvista.

For each case and load case: the whole FE segment and a close-up of the critical
root (the combined case's maximum, metrics.json root_stress.combined.max_tension_at),
plus a fillet detail sized on the smallest fillet radius (a few um for a sharp tool corner).
The renders are framed with parallel projection, so a pixel maps to a known length:
they are placed in matplotlib axes with their true extent in mm, with one colour
scale per load case shared by every case (values above it in magenta).
"""

from __future__ import annotations

import logging

import numpy as np

from pipeline.report.data import LOAD_CASE_LABELS, CaseData, RunData
from pipeline.report.figures import plt, to_base64

logger = logging.getLogger(__name__)

PICTURE_CASES = ("combined", "wave_generator")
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


def common_clim(run: RunData, load_case: str, fields: list) -> tuple[float, float]:
    """Colour range for one load case shared by all cases, MPa.

    Upper end: the largest converged central-tooth root stress of any case (a case
    that did not converge shows its peak in the over-range colour); if none
    converged, the largest 99.5th percentile of the field.  Lower end: the field's
    minimum over the cases, but no lower than -0.4 times the
    upper end (local compression under a contact patch would otherwise take most of
    the scale; values below it show in grey).
    """
    conv = [
        c.metrics["root_stress"][load_case]["max_tension_mpa"]
        for c in run.ok_cases
        if c.metrics["root_stress"][load_case].get("max_tension_mpa") is not None
    ]
    return clim_from(conv, fields)


def clim_from(tops: list[float], fields: list) -> tuple[float, float]:
    """Rounded colour range from the root maxima ``tops`` (MPa) and the fields shown.

    Upper end: the largest of ``tops``, or without any the largest 99.5th percentile
    of the fields; lower end: the fields' minimum, no lower than -0.4 times the upper end.
    """
    vals = [np.asarray(f) for f in fields]
    hi = max(tops) if tops else max(float(np.percentile(v, 99.5)) for v in vals)
    lo = max(min(float(v.min()) for v in vals), -0.4 * hi)
    step = 10.0 ** np.floor(np.log10(max(hi - lo, 1e-9))) / 20
    return float(np.floor(lo / step) * step), float(np.ceil(hi / step) * step)


def critical_point(case: CaseData) -> np.ndarray | None:
    """(x, y) of the combined case's maximum on the central tooth root, mm."""
    at = case.metrics["root_stress"]["combined"]["max_tension_at"]
    r = case.root
    if r is None:
        return None
    sel = np.flatnonzero(
        (r["tooth"] == at["tooth"]) & (r["side"] == at["side"]) & (r["segment"] == at["segment"])
    )
    if not len(sel):
        return None
    i = sel[np.argmin(np.abs(r["r_mm"][sel] - at["radius_mm"]) - 1e-9 * r["combined_s1"][sel])]
    return np.array([r["x_mm"][i], r["y_mm"][i]])


class _Scene:
    """One off-screen plotter per case: surface, mesh edges and a reusable camera.

    The whole-segment view draws the surface with each curved (P2) triangle split in
    four; the close-ups draw only the cells within ``local_mm`` of ``point``, split
    in sixteen and with their edges, so the software renderer does not rasterise
    every edge of the mesh for a view that shows a few hundred of them.
    """

    def __init__(self, path, point=None, local_mm: float | None = None, size=(1500, 420)):
        import pyvista as pv

        quiet_vtk()
        grid = pv.read(path)
        self.surface = grid.extract_surface(nonlinear_subdivision=1, algorithm="dataset_surface")
        self.bounds = self.surface.bounds
        self.plotter = pv.Plotter(off_screen=True, window_size=list(size))
        self.plotter.set_background("white")
        style = {
            "cmap": CMAP,
            "above_color": OVER,
            "below_color": UNDER,
            "show_scalar_bar": False,
            "lighting": False,
            "n_colors": 256,
        }
        name = self.surface.point_data.keys()[0]
        self.actor = self.plotter.add_mesh(self.surface, scalars=name, **style)
        if point is not None and local_mm:
            x, y = float(point[0]), float(point[1])
            box = (x - local_mm, x + local_mm, y - local_mm, y + local_mm, -1.0, 1.0)
            near = grid.extract_cells(grid.find_cells_within_bounds(box))
            local = near.extract_surface(nonlinear_subdivision=2, algorithm="dataset_surface")
        else:
            near, local = grid, grid.extract_surface(nonlinear_subdivision=2, algorithm="dataset_surface")
        self.local = self.plotter.add_mesh(local, scalars=name, **style)
        self.edges = self.plotter.add_mesh(
            near.extract_all_edges(), color="black", opacity=0.25, line_width=1
        )
        self.plotter.view_xy()
        self.plotter.enable_parallel_projection()

    def field(self, name: str) -> np.ndarray:
        return np.asarray(self.surface.point_data[name])

    def shot(self, scalars: str, clim, centre, half_height: float, size, edges: bool):
        """Render; returns (image, extent [x0, x1, y0, y1] in mm)."""
        p = self.plotter
        p.window_size = list(size)
        for actor in (self.actor, self.local):
            actor.mapper.array_name = scalars
            actor.mapper.scalar_range = clim
        self.actor.SetVisibility(not edges)  # close-ups: the fine local surface and its edges
        self.local.SetVisibility(edges)
        self.edges.SetVisibility(edges)
        cx, cy = float(centre[0]), float(centre[1])
        p.camera.focal_point = (cx, cy, 0.0)
        p.camera.position = (cx, cy, 10.0)
        p.camera.up = (0.0, 1.0, 0.0)
        p.camera.parallel_scale = half_height
        p.render()  # apply the camera and window changes before grabbing the image
        img = p.screenshot(return_img=True)
        half_w = half_height * size[0] / size[1]
        return img, [cx - half_w, cx + half_w, cy - half_height, cy + half_height]

    def close(self) -> None:
        self.plotter.close()


def _panel(ax, img, extent, title):
    ax.imshow(img, extent=extent, origin="upper", interpolation="antialiased")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")


def _case_figure(scene: _Scene, case: CaseData, lc: str, clim, point) -> str:
    b = scene.bounds
    m = float(case.profile.get("module_mm", 1.0)) if case.profile else 1.0
    w, h = b[1] - b[0], b[3] - b[2]
    size = (1200, int(np.clip(1200 * h / w * 1.08, 200, 720)))
    whole = scene.shot(
        f"{lc}_max_principal_mpa",
        clim,
        ((b[0] + b[1]) / 2, (b[2] + b[3]) / 2),
        0.53 * max(h, w * size[1] / size[0]),
        size,
        edges=False,
    )
    rho = (case.profile or {}).get("min_fillet_radius_mm") or m
    zooms = (0.3 * m, min(0.08 * m, max(8 * rho, 0.003 * m)))
    shots = [scene.shot(f"{lc}_max_principal_mpa", clim, point, z, (480, 480), edges=True) for z in zooms]
    aspect = size[0] / size[1]
    fig = plt.figure(figsize=(3.3 * aspect + 8.4, 3.9))
    gs = fig.add_gridspec(1, 4, width_ratios=[aspect, 1, 1, 0.06])
    ax = fig.add_subplot(gs[0, 0])
    _panel(ax, *whole, f"{case.name}: {LOAD_CASE_LABELS[lc]}, whole segment")
    titles = ("critical root (mesh edges)", f"fillet detail (min radius {1e3 * rho:.3g} µm)")
    host = ax  # each view's frame is drawn on the previous, wider one
    for k, ((img, ext), what) in enumerate(zip(shots, titles, strict=True)):
        host.add_patch(
            plt.Rectangle((ext[0], ext[2]), ext[1] - ext[0], ext[3] - ext[2], fill=False, ec="k", lw=1)
        )
        host = fig.add_subplot(gs[0, 1 + k])
        _panel(host, img, ext, what)
        host.plot(*point, "o", mfc="none", mec="k", mew=1.2, ms=10)
        host.locator_params(axis="x", nbins=4)
    cax = fig.add_subplot(gs[0, 3])
    sm = plt.cm.ScalarMappable(
        cmap=plt.get_cmap(CMAP).with_extremes(over=OVER, under=UNDER), norm=plt.Normalize(*clim)
    )
    fig.colorbar(sm, cax=cax, extend="both", label="max principal stress [MPa]")
    fig.tight_layout()
    return to_base64(fig)


def render_pictures(run: RunData) -> dict:
    """Stress pictures of every case that has a solution.vtu.

    Returns
    -------
    dict
        ``clim``: load case -> (low, high) MPa; ``items``: list of dict with ``case``,
        ``load_case``, ``image`` (base64 PNG); ``notes``: list of str (cases without
        pictures and why).
    """
    cases = [c for c in run.ok_cases if c.vtu is not None]
    notes = [
        f"{c.name}: no pictures ({'failed' if not c.ok else 'no solution.vtu'})."
        for c in run.cases
        if c not in cases
    ]
    out: dict = {"clim": {}, "items": [], "notes": notes}
    if not cases:
        return out
    try:
        scenes = {}
        for c in cases:  # the close-ups (at most 0.3 m half height) need cells within ~0.45 m
            m = float(c.profile.get("module_mm", 1.0)) if c.profile else 1.0
            scenes[c.name] = _Scene(c.vtu, critical_point(c), 0.45 * m)
    except Exception as exc:  # no OpenGL context: the report goes on without pictures
        logger.warning("stress pictures not rendered: %s", exc)
        out["notes"].append(f"stress pictures not rendered: {type(exc).__name__}: {exc}")
        return out
    try:
        for lc in PICTURE_CASES:
            clim = common_clim(run, lc, [s.field(f"{lc}_max_principal_mpa") for s in scenes.values()])
            out["clim"][lc] = clim
            for case in cases:
                point = critical_point(case)
                if point is None:
                    out["notes"].append(
                        f"{case.name}: critical point not found in root_stress.csv; no close-up."
                    )
                    continue
                img = _case_figure(scenes[case.name], case, lc, clim, point)
                out["items"].append(
                    {"case": case.name, "load_case": lc, "label": LOAD_CASE_LABELS[lc], "image": img}
                )
    finally:
        for s in scenes.values():
            s.close()
    return out
