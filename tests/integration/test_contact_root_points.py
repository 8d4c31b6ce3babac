"""The contact ring's fixed root points are material points: at no load (no circular
spline, prescribed bore) a column of its root table over the ring is the whole ring's
WG-only cycle at the tracked point, read by a different mesh builder and sampler
(:func:`pipeline.stages.ring._cycle`).  Z_f 40, m 1, coarse sizes: a few seconds."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import FEConfig, InvoluteProfile
from pipeline.config_contact import ContactConfig
from pipeline.contact.ring import solve_ring_contact
from pipeline.geometry.generate import generate_tooth
from pipeline.stages.geometry import build_rack
from pipeline.stages.ring import analyse_ring

Z = 40


@pytest.fixture(scope="module")
def both():
    rack = build_rack(InvoluteProfile(family="involute"), 1.0, 0.005)
    fs = generate_tooth(rack, Z)
    fe = FEConfig(rim_thickness_mm=2.0, boundary_coef=0.5, fillet_factor=0.5, floor_coef=0.01, torque_nm=0.0)
    cc = ContactConfig(enabled=True, bore="prescribed", roi_teeth=1, coarse_factor=1.0, torques_nm=(0.0,))
    res = solve_ring_contact(fs_outline=fs, cs_outline=None, fe_cfg=fe, contact_cfg=cc)
    ring = analyse_ring(fs, fe, roi_teeth=Z, coarse_factor=1.0, refine=1.0)  # every tooth fine
    return res, ring


@pytest.mark.parametrize("side", ["drive", "coast"])
def test_a_column_is_the_tracked_point_cycle(both, side):
    res, ring = both
    rs = res.steps[0].root_samples
    cyc = ring.cycle["wave_generator"][side]
    (p,) = [k for k in range(len(rs.side)) if rs.side[k] == side and rs.local[k] == cyc["local_point"]]
    col = np.asarray(rs.stress_mpa)[:, p][np.argsort(res.phi_deg)]  # the ring's cycle is sorted by phi
    ring_s = np.asarray(cyc["stress_mpa"])
    amp = 0.5 * (ring_s.max() - ring_s.min())
    # 2 % of the amplitude: two different meshes of the same sizes (the contact ring's sector
    # mesh without the coarse-fillet floor, the whole ring's with it) and two stress recoveries;
    # measured 0.64 % (drive) and 0.73 % (coast).
    assert np.max(np.abs(col - ring_s)) < 0.02 * amp
    # the columns tell points apart: the best match over the side's points is the tracked one
    # or a neighbour (the stress is flat near the root maximum: locals 231-236 match within
    # 0.6-0.8 % there), while a typical point along the root is off by half the amplitude
    cols = [k for k in range(len(rs.side)) if rs.side[k] == side]
    table = np.asarray(rs.stress_mpa)[np.argsort(res.phi_deg)]
    miss = np.array([np.max(np.abs(table[:, k] - ring_s)) for k in cols]) / amp
    assert abs(int(rs.local[cols[int(np.argmin(miss))]]) - cyc["local_point"]) <= 3
    assert np.median(miss) > 0.2
    # and the points were read where tooth 0's are, on every tooth (the mesh boundary's chord)
    assert np.max(rs.offset_mm) < 2e-3
