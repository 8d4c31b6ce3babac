"""No-load interference per tooth and the range of w0 over which a tooth pair is clash-free.

A pair is clash-free at a deflection w0 when the least signed normal clearance g(w0)
of one flexspline (FS) tooth along its whole path through its circular-spline (CS)
space (phi = -90 .. 90 deg from the major axis; by the symmetry of
:mod:`.placement` that path is also every tooth of the ring at one WG angle) is not
below -``INTERFERENCE_EPS_MM`` (10 nm, the outline round-off of :mod:`.summary`).
It is also *engaging* when g(w0) is below the engagement tolerance (some flank
reaches the CS).

Method: g is evaluated on the deflection coefficient grid kappa = w0 / (m n)
(``kappa_grid``) with :func:`~pipeline.kinematics.evaluate.evaluate_teeth` on a path of
``path_samples`` samples, refined to 1/20 of a step around each flank's least
clearance (as the engagement path); every sign change of g + eps between grid points
is bisected to ``resolution`` in kappa.  Resolution: the bounds are exact to
``resolution`` x m n in w0 (1.5 um at m n = 0.3 mm for 0.005) given the path sampling;
the path sampling itself can miss a clearance minimum by about d^2 / (8 rho) with d
the refined step (below 1 nm here), so the bounds carry no further error of note.
Rigid kinematics, as the engagement analysis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.kinematics.evaluate import MeshPair, evaluate_teeth
from pipeline.kinematics.placement import RingKinematics
from pipeline.kinematics.summary import INTERFERENCE_EPS_MM

DEFAULT_KAPPA = tuple(np.round(np.arange(0.5, 1.51, 0.1), 3))


@dataclass(frozen=True)
class ClashFreeRange:
    """Least path clearance against kappa and the clash-free kappa intervals.

    Attributes
    ----------
    mn_mm : float, mm
        m (Z_c - Z_f) / 2; w0 = kappa mn.
    kappa : ndarray, shape (k,)
        Grid and bisection points, sorted.
    min_clearance_mm : ndarray, shape (k,), mm
        Least signed normal clearance along the path at each kappa (negative:
        interference depth).
    clash_free_kappa : list of [lo, hi]
        Intervals of kappa (within the scanned range) with g >= -eps; an end at the
        scan limit is open (the pair may be clash-free beyond it).
    resolution : float
        Bisection resolution in kappa.
    tolerance_mm : float, mm
        Engagement tolerance (g below it: the pair engages).
    """

    mn_mm: float
    kappa: np.ndarray
    min_clearance_mm: np.ndarray
    clash_free_kappa: list
    resolution: float
    tolerance_mm: float

    def summary(self) -> dict:
        """Numbers with units in the keys for the engagement JSON."""
        engaging = [
            [lo, hi]
            for lo, hi in self.clash_free_kappa
            if np.any((self.kappa >= lo) & (self.kappa <= hi) & (self.min_clearance_mm < self.tolerance_mm))
        ]
        return {
            "clash_free_kappa": [[float(a), float(b)] for a, b in self.clash_free_kappa],
            "clash_free_w0_mm": [
                [float(a * self.mn_mm), float(b * self.mn_mm)] for a, b in self.clash_free_kappa
            ],
            "clash_free_engaging_kappa": [[float(a), float(b)] for a, b in engaging],
            "clash_scan_kappa": [float(k) for k in self.kappa],
            "clash_scan_min_clearance_mm": [float(g) for g in self.min_clearance_mm],
            "clash_scan_resolution_kappa": self.resolution,
            "clash_scan_definition": (
                "clash-free: least normal clearance of one FS tooth along its path phi = -90..90 deg "
                f">= -{INTERFERENCE_EPS_MM:g} mm (rigid kinematics); kappa = w0 / (m n); bounds "
                f"bisected to {self.resolution:g} in kappa"
            ),
        }


def interference_per_tooth(clearance: np.ndarray) -> np.ndarray:
    """Interference depth of each tooth, (Z_f,) mm: max(0, -least flank clearance)."""
    return np.maximum(0.0, -np.asarray(clearance).min(axis=1))


def path_min_clearance(pair: MeshPair, z_f: int, z_c: int, w0: float, r_m: float, samples: int) -> float:
    """Least signed clearance of one tooth along phi = -90 .. 90 deg, mm."""
    ring = RingKinematics(z_f, z_c, float(w0), r_m)
    phi = np.linspace(-np.pi / 2, np.pi / 2, samples)
    st = evaluate_teeth(pair, ring.place(*ring.single_tooth(phi)), least_only=True)
    step = phi[1] - phi[0]
    centres = phi[np.argmin(st.clearance, axis=0)]
    fine = np.concatenate([np.linspace(c - step, c + step, 41) for c in centres])
    fine = fine[np.abs(fine) <= np.pi / 2]
    st2 = evaluate_teeth(pair, ring.place(*ring.single_tooth(fine)), least_only=True)
    return float(min(st.clearance.min(), st2.clearance.min()))


def scan_clash_free(
    pair: MeshPair,
    z_f: int,
    z_c: int,
    module_mm: float,
    r_m: float,
    tolerance_mm: float,
    kappa_grid: tuple[float, ...] = DEFAULT_KAPPA,
    resolution: float = 0.005,
    path_samples: int = 361,
) -> ClashFreeRange:
    """Scan kappa and bisect the clash-free bounds (see the module docstring)."""
    mn = module_mm * (z_c - z_f) / 2
    eps = INTERFERENCE_EPS_MM
    seen: dict[float, float] = {}

    def g(k: float) -> float:
        if k not in seen:
            seen[k] = path_min_clearance(pair, z_f, z_c, k * mn, r_m, path_samples)
        return seen[k]

    grid = sorted(float(k) for k in kappa_grid)
    ok = [g(k) >= -eps for k in grid]
    edges = []
    for a, b, oa, ob in zip(grid[:-1], grid[1:], ok[:-1], ok[1:], strict=True):
        if oa == ob:
            continue
        lo, hi = a, b  # ok(lo) == oa, ok(hi) == ob
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            if (g(mid) >= -eps) == oa:
                lo = mid
            else:
                hi = mid
        edges.append((lo, hi, oa))
    intervals = []
    start = grid[0] if ok[0] else None
    for lo, hi, was_ok in edges:
        if was_ok:  # leaving the clash-free set: its last clash-free point is lo
            intervals.append([start, lo])
            start = None
        else:
            start = hi
    if start is not None:
        intervals.append([start, grid[-1]])
    kappa = np.array(sorted(seen))
    return ClashFreeRange(
        mn, kappa, np.array([seen[k] for k in kappa]), intervals, float(resolution), float(tolerance_mm)
    )
