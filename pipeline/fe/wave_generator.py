"""Displacement a wave generator imposes on the flexspline bore (prescribed cosine bore).

Model (docs/theory.md section 4): the neutral line (mid-rim, radius r_m) is inextensible and
takes the shape

    w(phi) = w0 cos 2 phi          (radial, outward positive)
    v(phi) = -(w0 / 2) sin 2 phi   (tangential, positive towards increasing phi)

with phi measured from the wave-generator major axis. Inextensibility holds because the
membrane strain (v' + w) / r_m = 0. The curvature change is (w + w'') / r_m^2 in
magnitude 3 w0 cos 2 phi / r_m^2, so the rim faces see the bending stress
sigma_b = +- 3 E s w0 cos 2 phi / (2 r_m^2) (tension on the outer face at the major axis).

The bore is not the neutral line: a fibre at distance z from it (outward positive) moves
with the section (Kirchhoff, plane sections stay normal), i.e. radially by w and
tangentially by v - z psi, with the section rotation psi = (w' - v) / r_m and
w' = dw/dphi = -2 w0 sin 2 phi. On the bore z = -s/2, so

    u_r = w0 cos 2 phi
    u_t = v + (s / 2)(w' - v) / r_m = -(w0 / 2) sin 2 phi (1 + 3 s / (2 r_m)).

Prescribing both components on the whole bore also fixes the rigid rotation of the rim.
This is the standard first model of a cam + flexible-bearing generator, which in reality
contacts only part of the bore.
"""

from __future__ import annotations

import numpy as np


def bore_displacement(
    points_xy: np.ndarray, r_m: float, s: float, w0: float, phi_major: float = 0.0
) -> np.ndarray:
    """Cartesian displacement of bore points under the cosine wave-generator shape.

    Parameters
    ----------
    points_xy : ndarray, shape (n, 2)
        Bore points (radius r_m - s/2 about the origin) [mm]; only their polar angle is used.
    r_m : float
        Neutral-line (mid-rim) radius [mm].
    s : float
        Rim thickness, root circle to bore [mm].
    w0 : float
        Radial deflection of the neutral line at the major axis [mm] (w0 = m standard).
    phi_major : float
        Polar angle of the wave-generator major axis [rad].

    Returns
    -------
    ndarray, shape (n, 2)
        Displacements (u_x, u_y) [mm].
    """
    xy = np.atleast_2d(np.asarray(points_xy, dtype=np.float64))
    theta = np.arctan2(xy[:, 1], xy[:, 0])
    phi = theta - phi_major
    u_r = w0 * np.cos(2.0 * phi)
    u_t = -0.5 * w0 * np.sin(2.0 * phi) * (1.0 + 1.5 * s / r_m)
    c, sn = np.cos(theta), np.sin(theta)
    return np.column_stack([u_r * c - u_t * sn, u_r * sn + u_t * c])


def ring_bending_stress(E_mpa: float, r_m: float, s: float, w0: float) -> float:
    """Thin-ring bending stress amplitude on the rim faces, plane stress [MPa].

    sigma_b = 3 E s w0 / (2 r_m^2); divide by (1 - nu^2) for plane strain.

    Parameters
    ----------
    E_mpa : float
        Young's modulus [MPa].
    r_m, s, w0 : float
        Neutral-line radius, rim thickness and major-axis deflection [mm].
    """
    return 3.0 * E_mpa * s * w0 / (2.0 * r_m**2)
