"""The ring's stress cycle read on its coarse teeth against an all-fine ring.

The stress cycle (max, min, mean, amplitude of the root stress one tooth sees per
wave-generator revolution) is read at one material point on every tooth of the
whole-ring model, but only the region-of-interest teeth are meshed with the segment's
sizes; the others use every size times ``coarse_factor`` (2).  Reference: the same ring
with every tooth meshed fine (coarse_factor 1), same material point.  Observed
(involute, m 0.3, Z 270, 2026-12-14, sector-built ring): the worst tooth within 1.1 /
0.5 % (WG, drive / coast) and 1.3 / 0.6 % (combined) of the amplitude (2.1 - 2.4 % with
the one-piece gmsh ring and the same sizes; the earlier rule, coarse fillets floored at
twice the boundary size, put the cycle maximum 2.7 % high).  A second test checks the
sector-built ring against the one-piece gmsh ring.
"""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import FEConfig
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack
from pipeline.stages import ring as ring_mod


@pytest.mark.slow  # two rings, 0.5 M and 0.9 M DOFs: ~20 s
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
            # up to 1.3 % (the report quotes the cycle to 1.5 %)
            err = np.abs(x - y).max() / amp
            print(f"{case} {side}: worst tooth {100 * err:.2f} % of the amplitude {amp:.1f} MPa")
            assert err <= 0.03, (case, side)
            for k in ("max_mpa", "min_mpa", "amplitude_mpa"):
                assert a[k] == pytest.approx(b[k], rel=0.025), (case, side, k)


@pytest.mark.slow  # two rings of ~0.5 M DOFs: ~20 s
def test_sector_built_ring_matches_the_one_piece_gmsh_ring():
    """Same sizes, two meshers: tooth 0 (fine) and the cycle extremes agree."""
    cfg = FEConfig()
    outline = generate_tooth(build_involute_rack(0.3), 270)
    a = ring_mod.analyse_ring(outline, cfg, refine=cfg.level_factors[1], mesher="sectors")
    b = ring_mod.analyse_ring(outline, cfg, refine=cfg.level_factors[1], mesher="gmsh")
    for case in ("wave_generator", "tooth_load", "combined"):
        sa = a.samples[f"{case}_s1"][a.samples["tooth"] == 0].max()
        sb = b.samples[f"{case}_s1"][b.samples["tooth"] == 0].max()
        # two different meshes of the same fine tooth at the same sizes: within the
        # segment's error estimate (~0.5 %); observed 0.01 - 0.23 %
        assert sa == pytest.approx(sb, rel=0.01), case
    for case in ("wave_generator", "combined"):
        for side in ("drive", "coast"):
            for k in ("max_mpa", "min_mpa"):
                # coarse teeth at the same nominal sizes, graded differently near the cuts
                # (the sector ring's are the more accurate, see the test above); observed 0.4 %
                assert a.cycle[case][side][k] == pytest.approx(b.cycle[case][side][k], rel=0.02)
