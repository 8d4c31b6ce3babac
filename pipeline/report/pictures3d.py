"""Off-screen pyvista pictures of the 3D segment's stress for the report.

:func:`render_pictures_3d` re-renders the max principal stress on the 3D surface
from ``solution_3d.vtu`` on one colour scale per load case shared by the profiles:
the whole segment, the root seen radially from outside across the face width, and a
close-up of the root maximum with the mesh edges.  Without ``solution_3d.vtu`` the 3D
stage's own ``stress_3d_<load case>.png`` are shown instead (each on its own scale).
"""

from __future__ import annotations

import base64
import logging

import matplotlib
import matplotlib.cm
import matplotlib.colors
import matplotlib.patches
import numpy as np
from matplotlib.figure import Figure

from pipeline.fe.load_cases import COMBINED
from pipeline.report.data import LOAD_CASE_LABELS, CaseData, RunData
from pipeline.report.figures import to_base64
from pipeline.report.pictures import CMAP, OVER, UNDER, clim_from, quiet_vtk
from pipeline.report.threed import cases_3d, critical_point_3d, load_cases_3d, max_3d

logger = logging.getLogger(__name__)


class _Scene3D:
    """One off-screen plotter per case: stress on the surface, feature and mesh edges."""

    def __init__(self, path):
        import pyvista as pv

        quiet_vtk()
        grid = pv.read(path)
        self.surface = grid.extract_surface(nonlinear_subdivision=2, algorithm="dataset_surface")
        self.bounds = np.array(self.surface.bounds)
        self.plotter = p = pv.Plotter(off_screen=True, window_size=[900, 640])
        p.set_background("white")
        self.actor = p.add_mesh(
            self.surface,
            scalars=self.surface.point_data.keys()[0],
            cmap=CMAP,
            above_color=OVER,
            below_color=UNDER,
            show_scalar_bar=False,
            lighting=False,
            ambient=0.7,
            diffuse=0.3,
            specular=0.0,
            n_colors=256,
        )
        sharp = self.surface.extract_feature_edges(
            feature_angle=35, boundary_edges=False, non_manifold_edges=False, manifold_edges=False
        )
        self.outline = p.add_mesh(sharp, color="black", line_width=1.2)
        # the tetrahedra's surface triangles (corner nodes): the mesh, for the close-up
        tri = grid.extract_surface(nonlinear_subdivision=0, algorithm="dataset_surface")
        self.edges = p.add_mesh(tri.extract_all_edges(), color="black", opacity=0.35, line_width=1)

    def field(self, name: str) -> np.ndarray:
        return np.asarray(self.surface.point_data[name])

    def _set(self, scalars: str, clim, size, edges: bool) -> None:
        """Field, range and window; mesh edges (close-ups) or feature edges."""
        self.plotter.window_size = list(size)
        self.actor.mapper.array_name = scalars
        self.actor.mapper.scalar_range = clim
        self.edges.SetVisibility(edges)
        self.outline.SetVisibility(not edges)

    def overview(self, scalars: str, clim, point) -> tuple[np.ndarray, tuple[float, float]]:
        """The whole segment in perspective, from outside, the +z end and the side of ``point``.

        Shaded lightly (ambient 0.7) so the shape reads.  Returns the image cut to its
        non-white part and ``point``'s pixel position in it (column, row from the top).
        """
        self._set(scalars, clim, (900, 640), edges=False)
        p, b = self.plotter, self.bounds
        centre = b[::2] / 2 + b[1::2] / 2
        # from outside (radial, so the tooth spaces do not hide their roots), tilted
        # towards the +z end and a little towards the side of the maximum
        r = np.array([centre[0], centre[1], 0.0]) / np.hypot(centre[0], centre[1])
        t = np.array([r[1], -r[0], 0.0])
        side = 1.0 if np.dot(point - centre, t) >= 0 else -1.0
        view = r + 0.3 * side * t + np.array([0.0, 0.0, 0.9])
        self.actor.prop.lighting = True
        p.disable_parallel_projection()
        p.camera.focal_point = tuple(centre)
        p.camera.position = tuple(centre + view * 10 * np.ptp(b))
        p.camera.up = tuple(r)
        p.reset_camera()
        p.camera.zoom(1.25)
        p.render()
        img = p.screenshot(return_img=True)
        self.actor.prop.lighting = False
        ren = p.renderer
        ren.SetWorldPoint(*(float(v) for v in point), 1.0)
        ren.WorldToDisplay()
        col, row_up, _ = ren.GetDisplayPoint()  # display origin: bottom left
        row = img.shape[0] - row_up
        img, (r0, c0) = _crop(img)
        return img, (col - c0, row - r0)

    def radial(self, scalars: str, clim, point, z0: float, half_height: float, size, edges: bool):
        """The surface seen from outside along the radius through ``point`` (parallel).

        Screen right is +z, screen up the in-plane tangent u = (r_y, -r_x); the view is
        centred on (``point`` x, y) at z = ``z0``.  Returns (image, extent [z0, z1, s0, s1]
        in mm, s measured along u from ``point``).
        """
        self._set(scalars, clim, size, edges=edges)
        p = self.plotter
        r = np.array([point[0], point[1], 0.0]) / np.hypot(point[0], point[1])
        focal = np.array([point[0], point[1], z0])
        p.enable_parallel_projection()
        p.camera.focal_point = tuple(focal)
        p.camera.position = tuple(focal + r * 4 * np.ptp(self.bounds))
        p.camera.up = (r[1], -r[0], 0.0)
        p.camera.parallel_scale = half_height
        p.reset_camera_clipping_range()
        p.render()
        img = p.screenshot(return_img=True)
        half_w = half_height * size[0] / size[1]
        return img, [z0 - half_w, z0 + half_w, -half_height, half_height]

    def close(self) -> None:
        self.plotter.close()


def _crop(img: np.ndarray, pad: int = 8) -> tuple[np.ndarray, tuple[int, int]]:
    """The image cut to its non-white part plus ``pad`` pixels, and the cut's (row, column)."""
    ink = (img[..., :3] < 250).any(axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if not len(rows):
        return img, (0, 0)
    r0, c0 = max(rows[0] - pad, 0), max(cols[0] - pad, 0)
    return img[r0 : rows[-1] + pad + 1, c0 : cols[-1] + pad + 1], (int(r0), int(c0))


def _strip_size(b: float, m: float) -> tuple[tuple[int, int], float]:
    """Window and half height of the face-width strip: all of b, at least +-0.6 m across."""
    width = 1400
    height = int(np.clip(width * 0.6 * m / (0.53 * b), 240, 700))
    return (width, height), max(0.6 * m, 0.53 * b * height / width)


def _case_figure_3d(scene: _Scene3D, case: CaseData, lc: str, clim, point) -> str:
    m = float(case.geometry.module_mm) if case.geometry else 1.0
    b = float(scene.bounds[5] - scene.bounds[4])
    key = f"{lc}_max_principal_mpa"
    over, at = scene.overview(key, clim, point)
    size, hh = _strip_size(b, m)
    strip = scene.radial(key, clim, point, 0.0, hh, size, edges=False)
    zoom = scene.radial(key, clim, point, float(point[2]), 0.25 * m, (520, 520), edges=True)
    aspect = size[0] / size[1]
    fig = Figure(figsize=(14, 4.6 + 10.5 / aspect))
    gs = fig.add_gridspec(2, 3, width_ratios=[1.45, 1, 0.05], height_ratios=[4.6, 10.5 / aspect])
    ax = fig.add_subplot(gs[0, 0])
    ax.imshow(over, interpolation="antialiased")
    ax.plot(*at, "o", mfc="none", mec="k", mew=1.5, ms=12)
    ax.set_axis_off()
    ax.set_title(f"(a) {case.name}: {LOAD_CASE_LABELS[lc]}, whole 3D segment", fontsize=9)
    panels = (
        (fig.add_subplot(gs[1, :2]), strip, "(b) root seen radially from outside, whole face width"),
        (fig.add_subplot(gs[0, 1]), zoom, "(c) close-up of the maximum (mesh edges)"),
    )
    for ax, (img, ext), title in panels:
        ax.imshow(img, extent=ext, origin="upper", interpolation="antialiased")
        ax.plot(point[2], 0.0, "o", mfc="none", mec="k", mew=1.2, ms=12)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("z [mm]")
        ax.set_ylabel("s across the root [mm]")
    ext = zoom[1]
    panels[0][0].add_patch(
        matplotlib.patches.Rectangle(
            (ext[0], ext[2]), ext[1] - ext[0], ext[3] - ext[2], fill=False, ec="k", lw=1
        )
    )
    panels[1][0].locator_params(axis="x", nbins=4)
    sm = matplotlib.cm.ScalarMappable(
        cmap=matplotlib.colormaps[CMAP].with_extremes(over=OVER, under=UNDER),
        norm=matplotlib.colors.Normalize(*clim),
    )
    fig.colorbar(sm, cax=fig.add_subplot(gs[:, 2]), extend="both", label="max principal stress [MPa]")
    fig.tight_layout()
    return to_base64(fig)


def _caption(case: CaseData, lc: str, clim) -> str:
    e = max_3d(case, lc)
    at = e.max_tension_at
    return (
        f"{case.name} ({case.family}), 3D segment, {LOAD_CASE_LABELS[lc]}: maximum principal stress [MPa] "
        f"on the surface (solution_3d.vtu), colour scale {clim[0]:g} to {clim[1]:g} MPa shared by all "
        "profiles for this load case (above it magenta, below it grey). Circle: the central "
        f"tooth's root maximum, {e.max_tension_mpa:.1f} MPa at z = {e.max_tension_z_mm:.2f} mm "
        f"({at.side} side, {at.segment}). (b) and (c) look along the radius through that point: "
        "z across the face width (0 = mid-plane), s the in-plane offset from the point at right "
        "angles to that radius (projected, mm)."
    )


def _stage_pictures(cases: list[CaseData], why: str) -> list[dict]:
    out = []
    for c in cases:
        for lc, path in c.pictures_3d.items():  # every picture the 3D stage wrote
            caption = (
                f"{c.name} ({c.family}), 3D segment, {LOAD_CASE_LABELS[lc]}: maximum principal stress [MPa], "
                f"the 3D stage's own picture {path.name} ({why}); its colour scale is this picture's own "
                "(1st to 99.9th percentile of the surface values), so it does not compare across profiles."
            )
            img = base64.b64encode(path.read_bytes()).decode("ascii")
            out.append({"case": c.name, "load_case": lc, "image": img, "caption": caption})
    return out


def render_pictures_3d(run: RunData) -> dict:
    """3D stress pictures of every case with a 3D segment.

    Returns
    -------
    dict
        ``clim``: load case -> (low, high) MPa (empty if not re-rendered); ``items``:
        list of dict with ``case``, ``load_case``, ``image`` (base64 PNG), ``caption``;
        ``notes``: list of str (cases without pictures and why).
    """
    cases = cases_3d(run)
    out: dict = {"clim": {}, "items": [], "notes": []}
    drawn = [c for c in cases if c.vtu_3d is not None]
    rest = [c for c in cases if c.vtu_3d is None]
    if rest:
        out["items"] += _stage_pictures(rest, "solution_3d.vtu is not in the folder")
        shown = {i["case"] for i in out["items"]}
        out["notes"] += [
            f"{c.name}: no 3D pictures (no solution_3d.vtu)." for c in rest if c.name not in shown
        ]
    if not drawn:
        return out
    try:
        scenes = {c.name: _Scene3D(c.vtu_3d) for c in drawn}
    except Exception as exc:  # no OpenGL context: fall back to the stage's own pictures
        logger.warning("3D stress pictures not rendered: %s", exc)
        out["notes"].append(f"3D stress pictures not rendered: {type(exc).__name__}: {exc}")
        out["items"] += _stage_pictures(drawn, "re-rendering failed")
        return out
    items = []
    try:
        for lc in load_cases_3d(drawn):  # every load case the 3D segment solved
            tops = [max_3d(c, lc).max_tension_mpa for c in drawn if max_3d(c, lc) is not None]
            fields = [s.field(f"{lc}_max_principal_mpa") for s in scenes.values()]
            clim = clim_from(tops, fields)
            out["clim"][lc] = clim
            for c in drawn:
                point = critical_point_3d(c, lc)
                if point is None:
                    out["notes"].append(f"{c.name}: 3D maximum not found in root_stress_3d.csv; no picture.")
                    continue
                img = _case_figure_3d(scenes[c.name], c, lc, clim, point)
                items.append(
                    {"case": c.name, "load_case": lc, "image": img, "caption": _caption(c, lc, clim)}
                )
    finally:
        for s in scenes.values():
            s.close()
    order = {c.name: i for i, c in enumerate(cases)}
    out["items"] = sorted(out["items"] + items, key=lambda i: (order[i["case"]], i["load_case"] != COMBINED))
    return out
