"""The ring's stress cycle read on its coarse teeth against an all-fine ring.

The stress cycle (max, min, mean, amplitude of the root stress one tooth sees per
wave-generator revolution) is read at one material point on every tooth of the
whole-ring model, but only the region-of-interest teeth are meshed with the segment's
sizes; the others use every size times ``coarse_factor`` (2).  Reference: the same ring
with every tooth meshed fine (coarse_factor 1), same material point.  Observed
(involute, m 0.3, Z 270, 2026-12-14): the worst tooth within 2.1 / 1.3 % (WG, drive /
coast) and 2.4 / 1.3 % (combined) of the amplitude; the earlier rule (coarse fillets
floored at twice the boundary size) put the cycle maximum 2.7 % high and single teeth
up to 3.7 % of the amplitude off.
"""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import FEConfig
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.stages import ring as ring_mod


@pytest.mark.slow  # two rings, 0.47 M and 0.93 M DOFs: ~35 s
def test_cycle_on_coarse_teeth_matches_an_all_fine_ring():
    cfg = FEConfig()
    outline = generate_tooth(build_involute_rack(0.3), 270)
    coarse = ring_mod.analyse_ring(outline, cfg, refine=cfg.level_factors[1], coarse_factor=2.0)
    points = {s: coarse.cycle["combined"][s]["local_point"] for s in ("drive", "coast")}

    real = ring_mod._cycle

    def same_point(sol, samples, geom, c):  # read the fine ring at the coarse ring's point
        s = dict(samples)
        comb = np.full(len(samples["combined_s1"]), -np.inf)
        for side, local in points.items():
            on = (samples["side"] == side) & (samples["tooth"] == 0) & (samples["local"] == local)
            comb[on] = np.inf
        s["combined_s1"] = comb
        return real(sol, s, geom, c)

    ring_mod._cycle = same_point
    try:
        fine = ring_mod.analyse_ring(outline, cfg, refine=cfg.level_factors[1], coarse_factor=1.0)
    finally:
        ring_mod._cycle = real
    for case in ("wave_generator", "combined"):
        for side in ("drive", "coast"):
            a, b = coarse.cycle[case][side], fine.cycle[case][side]
            assert a["local_point"] == b["local_point"]
            x, y = np.array(a["stress_mpa"]), np.array(b["stress_mpa"])
            amp = b["amplitude_mpa"]
            # 3 % of the amplitude: the coarse teeth's fillets have twice the fillet rule's
            # element size (P2 stress error ~ h^2, ~4x the fine teeth's ~0.5 %); observed
            # up to 2.1 % at the critical point (the report quotes the cycle to this)
            err = np.abs(x - y).max() / amp
            print(f"{case} {side}: worst tooth {100 * err:.2f} % of the amplitude {amp:.1f} MPa")
            assert err <= 0.03, (case, side)
            for k in ("max_mpa", "min_mpa", "amplitude_mpa"):
                assert a[k] == pytest.approx(b[k], rel=0.025), (case, side, k)
