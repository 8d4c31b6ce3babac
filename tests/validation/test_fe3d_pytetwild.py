"""The pytetwild surface path against the gmsh path on the same generated segment.

The segment (involute m 0.5, Z 100, one tooth, b = 0.5 mm) is meshed by gmsh (curved
P2) and, written as STL from gmsh's surface mesh, read back and tetrahedralised by
fTetWild (envelope 1e-3 of the 2.3 mm diagonal), tagged against the outline, its
lateral nodes snapped onto the outline (curved P2), and solved.  The brief's bar is 3 %
on the root stress.  Without the snapping fTetWild's surface, anywhere within the
envelope, read the wave-generator case 1.1 - 1.3 % high (3.0 % once) and the tooth
load up to 2.5 % high; with it, in 5 runs, WG -0.4 .. -0.1 %, tooth load -0.3 .. +0.5 %,
combined -1.2 .. -0.3 %, the rest being the stress recovery's point-to-point scatter
on two different meshes (0.65 % rms along the fillet).  fTetWild is multithreaded and not
repeatable, and takes about a minute here, hence slow.
"""

from __future__ import annotations

import pytest

from pipeline.config import FEConfig
from pipeline.fe.flexspline import CASES
from pipeline.fe3d.config import FE3DConfig
from pipeline.fe3d.stage import analyse_segment_3d
from pipeline.geometry.generate import generate_tooth
from pipeline.geometry.involute import build_involute_rack


@pytest.mark.slow
def test_tetwild_root_stress_matches_gmsh():
    outline = generate_tooth(build_involute_rack(0.5), 100)
    fe = FEConfig(teeth=1, face_width_mm=0.5, torque_nm=2.0, engaged_teeth=10)
    base = FE3DConfig(size_factor=1.0, z_stations=5)
    gm = analyse_segment_3d(outline, fe, base)
    tw = analyse_segment_3d(
        outline, fe, base.model_copy(update={"mesher": "pytetwild", "tetwild_epsilon": 1e-3})
    )
    assert tw.extra["mesh"]["tagging"] == "outline"
    for case in CASES:
        a = gm.summary[case]["mid_plane_max_tension_mpa"]
        b = tw.summary[case]["mid_plane_max_tension_mpa"]
        print(f"{case}: gmsh {a:.4g} tetwild {b:.4g} ({b / a - 1:+.2%})")
        assert b == pytest.approx(a, rel=0.03), case
