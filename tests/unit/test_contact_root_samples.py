"""The contact ring's root table: sample_root's rows arranged as (tooth, fixed point), and
each tooth's offset from tooth 0's points measured in its own frame."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.contact.ring import _root_layout
from pipeline.geometry.segment import rotate_polar

Z = 6
ANGLES = 2 * np.pi * np.arange(Z) / Z  # polar angles, clockwise from +y, as SegmentGeometry.tooth_angles


def _smp(shift_mm=0.0, shift_tooth=None):
    """sample_root-like rows: per side two local points, tooth-major within a side (as
    sample_root orders them), the drive points on the right of the tooth axis."""
    q0 = {"drive": np.array([[0.3, 9.0], [0.4, 9.2]]), "coast": np.array([[-0.3, 9.0], [-0.4, 9.2]])}
    cols = {k: [] for k in ("tooth", "side", "local", "x_mm", "y_mm", "r_mm", "st")}
    for side in ("drive", "coast"):
        for j in range(Z):
            q = rotate_polar(q0[side], ANGLES[j])
            if j == shift_tooth:
                q = q + shift_mm * np.array([1.0, 0.0])
            for loc in range(2):
                cols["tooth"].append(j)
                cols["side"].append(side)
                cols["local"].append(loc)
                cols["x_mm"].append(q[loc, 0])
                cols["y_mm"].append(q[loc, 1])
                cols["r_mm"].append(float(np.hypot(*q[loc])))
                cols["st"].append(100 * j + 10 * loc + (side == "coast"))
    return {k: np.array(v, dtype=object if k == "side" else float) for k, v in cols.items()}


def test_rows_are_one_material_point_per_column():
    smp = _smp()
    rows, side, local, radius, offset = _root_layout(smp, ANGLES)
    table = smp["st"][rows]
    assert side == ("coast", "coast", "drive", "drive") and local.tolist() == [0, 1, 0, 1]
    # value 100 j + 10 local + (coast): row j, column (side, local)
    want = 100 * np.arange(Z)[:, None] + np.array([1, 11, 0, 10])[None, :]
    assert np.array_equal(table, want)
    assert radius == pytest.approx(np.hypot([0.3, 0.4, 0.3, 0.4], [9.0, 9.2, 9.0, 9.2]))
    # identical points on every tooth, rotated: no offset (to round-off of the rotation)
    assert np.max(offset) < 1e-12


def test_offset_names_the_tooth_whose_points_moved():
    rows, *_, offset = _root_layout(_smp(shift_mm=2e-3, shift_tooth=4), ANGLES)
    assert offset[4] == pytest.approx(2e-3, rel=1e-9)
    assert np.max(np.delete(offset, 4)) < 1e-12


def test_a_tooth_missing_a_point_is_an_error():
    smp = _smp()
    keep = ~((smp["tooth"] == 2) & (smp["side"] == "drive") & (smp["local"] == 1))
    with pytest.raises(ValueError, match=r"teeth \[2\] lack"):
        _root_layout({k: v[keep] for k, v in smp.items()}, ANGLES)
