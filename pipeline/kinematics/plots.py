"""PNG plots of the engagement: tooth path, clearance and backlash (matplotlib, off screen).

Unrolled coordinates: X = arc on the CS pitch circle from the centre of the tooth
space (clockwise positive, i.e. towards the drive side), Y = height above the CS pitch
circle; rack-approximation paths are drawn in the same coordinates.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from pipeline import artifacts
from pipeline.families import registry
from pipeline.kinematics.clearance import lateral_height
from pipeline.kinematics.engagement import EngagementResult, unrolled
from pipeline.layout import Margins, equal_aspect_height, row_of_axes

UM = 1e3  # µm per mm
DPI = 120


def _cs_unrolled(res: EngagementResult, pitches: int = 2) -> list[np.ndarray]:
    pts, _ = res.circular.full_tooth()
    u, h = lateral_height(pts, True)
    r_c, p = res.circular.pitch_radius_mm, 2 * np.pi / res.z_circular
    out = []
    for j in range(-pitches, pitches):
        axis = (j + 0.5) * p
        out.append(np.column_stack([r_c * (u + axis), h - r_c]))
    return out


def _fs_ghosts(res: EngagementResult, phis_deg: list[float]) -> list[tuple[float, np.ndarray]]:
    path = res.trajectory
    pl = path.placement
    pts, _ = res.flexspline.full_tooth()
    out = []
    for a in phis_deg:
        i = int(np.argmin(np.abs(np.degrees(pl.phi) - a)))
        out.append((float(np.degrees(pl.phi[i])), unrolled(res, pl.select(i).apply(pts)[0])))
    return out


def plot_trajectory(res: EngagementResult, path: Path) -> Path:
    """The classic trajectory plot: tooth outlines and tip path in the CS tooth space.

    The FS tooth outlines at a few tooth angles phi are coloured by phi (a colour bar
    instead of labels on the curves, which overlapped near the tip).
    """
    p = np.pi * res.module_mm
    top = res.circular.root_radius - res.circular.pitch_radius_mm + 0.1 * res.module_mm
    low = res.flexspline.root_radius - res.flexspline.pitch_radius_mm - res.w0_mm - 0.05
    width = 7.6
    height = equal_aspect_height(width, 2.2 * p, top - low, lo=2.0)
    fig, (ax, cax) = row_of_axes(
        [width, 0.14], height, Margins(left=0.8, right=0.75, bottom=0.55, top=0.5, gap=0.15)
    )
    for k, poly in enumerate(_cs_unrolled(res)):
        ax.fill_between(poly[:, 0], poly[:, 1], top, color="0.85", lw=0, label="CS tooth" if k == 0 else None)
        ax.plot(poly[:, 0], poly[:, 1], color="0.3", lw=1.0)
    angles = [-60, -45, -30, -20, -10, 0, 10, 20, 30, 45, 60]
    ghosts = _fs_ghosts(res, angles)
    cmap, norm = matplotlib.colormaps["viridis"], Normalize(-60, 60)  # no near-white colour
    for a, g in ghosts:
        ax.plot(g[:, 0], g[:, 1], color=cmap(norm(a)), lw=0.9)
    tip = unrolled(res, res.trajectory.tip)
    rack_tip = unrolled(res, res.rack_trajectory.tip, "rack")
    ax.plot(tip[:, 0], tip[:, 1], "k-", lw=1.6, label="tip centre path (ring kinematics)")
    ax.plot(
        rack_tip[:, 0],
        rack_tip[:, 1],
        "--",
        color="#ff7f0e",
        lw=1.2,
        label="tip centre path (rack approximation)",
    )
    st = res.trajectory
    bad = st.clearance.min(axis=1) < 0
    if bad.any():
        pts = unrolled(res, st.fs_point[np.arange(len(bad)), np.argmin(st.clearance, axis=1)][bad])
        ax.plot(pts[:, 0], pts[:, 1], ".", color="#d62728", ms=3, label="interference (deepest FS point)")
    ax.set_xlim(-1.1 * p, 1.1 * p)
    ax.set_ylim(low, top)
    ax.set_aspect("equal")
    ax.set_xlabel("arc on the CS pitch circle from the space centre [mm] (drive side +)")
    ax.set_ylabel("height above the CS pitch circle [mm]")
    ax.set_title(
        f"{res.family}: FS tooth path through the CS tooth space, m {res.module_mm:g}, "
        f"Z {res.z_flexspline}/{res.z_circular}, w0 {res.w0_mm:g} mm",
        fontsize=10,
        y=1.0,
    )
    ax.legend(loc="lower right", fontsize=8)
    cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax, ticks=[-60, -30, 0, 30, 60])
    cb.set_label("FS tooth outline at phi [deg]", fontsize=9)
    artifacts.write_figure(path, fig, dpi=DPI)
    return Path(path)


def plot_clearance(res: EngagementResult, path: Path) -> Path:
    """Flank clearance along the path (ring and rack) and the ring's teeth at WG angle 0."""
    fig, (ax,) = row_of_axes([8.0], 3.9, Margins(left=0.85, right=0.2, bottom=0.55, top=0.35))
    phi = np.degrees(res.trajectory.placement.phi)
    for k, (side, color) in enumerate((("drive", "#1f77b4"), ("coast", "#d62728"))):
        ax.plot(phi, UM * res.trajectory.clearance[:, k], color=color, lw=1.4, label=f"{side} flank (ring)")
        ax.plot(
            phi,
            UM * res.rack_trajectory.clearance[:, k],
            "--",
            color=color,
            lw=1.0,
            label=f"{side} (rack approx.)",
        )
        st = res.teeth[0]
        ax.plot(np.degrees(st.placement.phi), UM * st.clearance[:, k], ".", color=color, ms=3)
    tol = UM * res.tolerance_mm
    ax.axhline(tol, color="k", lw=0.8, ls=":", label=f"tolerance {tol:g} µm")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlim(-90, 90)
    ax.set_xlabel("tooth angle phi from the WG major axis [deg] (dots: ring teeth at the first WG angle)")
    ax.set_ylabel("signed normal clearance [µm] (negative = interference)")
    s = res.summary()
    ax.set_title(
        f"{res.family}: {s['teeth_engaged']} of {res.z_flexspline} teeth engaged (tol {tol:g} µm), "
        f"interference {UM * s['interference_depth_mm']:.3g} µm",
        y=1.0,
    )
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    artifacts.write_figure(path, fig, dpi=DPI)
    return Path(path)


def plot_backlash(res: EngagementResult, path: Path) -> Path:
    """Circumferential clearances and backlash along the engagement zone."""
    fig, (ax,) = row_of_axes([8.0], 3.9, Margins(left=0.85, right=0.2, bottom=0.55, top=0.35))
    st = res.trajectory
    phi = np.degrees(st.placement.phi)
    c = st.circumferential
    ax.plot(phi, UM * c.sum(axis=1), "k-", lw=1.6, label="backlash (drive + coast)")
    ax.plot(phi, UM * c[:, 0], color="#1f77b4", lw=1.0, label="drive, circumferential")
    ax.plot(phi, UM * c[:, 1], color="#d62728", lw=1.0, label="coast, circumferential")
    ax.plot(phi, UM * res.rack_trajectory.circumferential.sum(axis=1), "--", color="#ff7f0e", lw=1.0,
            label="backlash, rack approximation")  # fmt: skip
    ax.axhline(0, color="k", lw=0.8)
    finite = np.isfinite(c).all(axis=1)
    if finite.any():
        ax.set_xlim(phi[finite].min() - 2, phi[finite].max() + 2)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("tooth angle phi from the WG major axis [deg]")
    ax.set_ylabel("arc on the CS pitch circle [µm]")
    ax.set_title(
        f"{res.family}: backlash along the engagement zone (where the tooth reaches both CS flanks)", y=1.0
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    artifacts.write_figure(path, fig, dpi=DPI)
    return Path(path)


def plot_engagement_comparison(results: dict[str, EngagementResult], path: Path) -> Path:
    """Drive-flank clearance and backlash of several cases side by side."""
    fig = Figure(figsize=(12, 4.8))
    axes = fig.subplots(1, 2)
    for name, res in results.items():
        color = registry.colour(res.family)
        st = res.trajectory
        phi = np.degrees(st.placement.phi)
        axes[0].plot(phi, UM * st.clearance[:, 0], color=color, lw=1.3, label=name)
        axes[1].plot(phi, UM * st.circumferential.sum(axis=1), color=color, lw=1.3, label=name)
    tol = UM * next(iter(results.values())).tolerance_mm
    axes[0].axhline(tol, color="k", lw=0.8, ls=":", label=f"tolerance {tol:g} µm")
    for ax, label in zip(axes, ("drive-flank normal clearance [µm]", "backlash on the CS pitch circle [µm]"),
                         strict=True):  # fmt: skip
        ax.axhline(0, color="k", lw=0.8)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_xlim(-90, 90)
        ax.set_xlabel("tooth angle phi from the WG major axis [deg]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Engagement: drive-flank clearance and backlash along the tooth path")
    fig.tight_layout()
    artifacts.write_figure(path, fig, dpi=150)
    return Path(path)
