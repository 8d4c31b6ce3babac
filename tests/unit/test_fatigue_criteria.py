"""Mean-stress criteria and Marin factors against hand calculations and Shigley's examples."""

import numpy as np
import pytest

from pipeline.errors import ConfigError
from pipeline.fatigue import criteria
from pipeline.fatigue.materials import (
    MATERIALS,
    estimate_endurance_mpa,
    material,
    reliability_factor,
    size_factor,
    surface_factor,
)

# Hand case: S_e = 300, S_ut = 1000, S_y = 800 MPa; sigma_a = 150, sigma_m = 200 MPa.
SE, SUT, SY, SA, SM = 300.0, 1000.0, 800.0, 150.0, 200.0


def test_goodman_hand():
    # 1 / (150/300 + 200/1000) = 1 / 0.7
    assert criteria.goodman(SA, SM, SE, SUT) == pytest.approx(1 / 0.7, rel=1e-12)  # closed form, round-off


def test_gerber_hand():
    # 0.5 (1000/200)^2 (150/300) (-1 + sqrt(1 + 0.8^2)) = 6.25 (sqrt(1.64) - 1)
    n = float(criteria.gerber(SA, SM, SE, SUT))
    assert n == pytest.approx(6.25 * (np.sqrt(1.64) - 1), rel=1e-12)  # closed form, round-off
    assert n * SA / SE + (n * SM / SUT) ** 2 == pytest.approx(1.0, rel=1e-12)  # lies on the parabola


def test_asme_elliptic_hand():
    # 1 / sqrt(0.5^2 + 0.25^2) = 1 / sqrt(0.3125)
    assert criteria.asme_elliptic(SA, SM, SE, SUT, SY) == pytest.approx(1 / np.sqrt(0.3125), rel=1e-12)


def test_order_of_criteria():
    # Goodman is the most conservative line below S_y; Gerber and ASME close to each other
    g, ge, a = (float(criteria.fatigue_factor(c, SA, SM, SE, SUT, SY)) for c in criteria.CRITERIA)
    assert g < ge and g < a


@pytest.mark.parametrize("crit", criteria.CRITERIA)
def test_compressive_mean_uses_amplitude_only(crit):
    # sigma_m <= 0: n = S_e / sigma_a for every criterion (Shigley's convention)
    assert criteria.fatigue_factor(crit, 150.0, -100.0, SE, SUT, SY) == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("crit", criteria.CRITERIA)
def test_points_on_the_line_have_factor_one(crit):
    sm, sa = criteria.criterion_line(crit, SE, SUT, SY, n=50)
    sm, sa = sm[1:-1], sa[1:-1]  # the ends have sigma_a = 0 (Goodman/Gerber) or sigma_m = 0
    np.testing.assert_allclose(criteria.fatigue_factor(crit, sa, sm, SE, SUT, SY), 1.0, rtol=1e-9)


def test_yield_factor_and_langer():
    # cycle 350 / 50 MPa: S_y / 350
    assert criteria.yield_factor(SM + SA, SM - SA, SY) == pytest.approx(SY / 350.0, rel=1e-12)
    # a compressive peak counts by its magnitude
    assert criteria.yield_factor(100.0, -400.0, SY) == pytest.approx(2.0, rel=1e-12)
    sm, sa = criteria.langer_line(SY)
    assert sm[-1] == SY and sa[0] == SY


def test_zero_amplitude_is_finite_for_gerber():
    assert criteria.gerber(0.0, 500.0, SE, SUT) == pytest.approx(SUT / 500.0)  # the parabola's S_ut end


def test_shigley_example_surface_factor():
    # Shigley 10th ed. Example 6-3: machined, S_ut = 520 MPa -> k_a = 0.860 (3 digits printed)
    assert surface_factor("machined", 520.0) == pytest.approx(0.860, abs=5e-4)


def test_shigley_example_size_factor():
    # Shigley Example 6-4: d = 32 mm in bending -> k_b = (32/7.62)^-0.107 = 0.858 (3 digits);
    # a square h = b with 0.808 h = 32 has d_e = 32
    h = 32 / 0.808
    assert size_factor(h, h) == pytest.approx(0.858, abs=5e-4)
    assert size_factor(1.0, 10.0) == 1.0  # d_e = 2.6 mm, below the fit's range: no size benefit claimed


@pytest.mark.parametrize(
    "r, ke", [(0.5, 1.0), (0.9, 0.897), (0.95, 0.868), (0.99, 0.814), (0.999, 0.753), (0.9999, 0.702)]
)
def test_reliability_factor_table(r, ke):
    # Shigley Table 6-5, printed to 3 digits
    assert reliability_factor(r) == pytest.approx(ke, abs=6e-4)


def test_endurance_estimate_and_table():
    assert estimate_endurance_mpa(1000.0) == 500.0
    assert estimate_endurance_mpa(2000.0) == 700.0  # Shigley's cap above 1400 MPa
    for m in MATERIALS.values():
        assert m.yield_strength_mpa < m.ultimate_strength_mpa
        assert m.source and m.condition
    with pytest.raises(ConfigError, match="fatigue.material = 'x'"):
        material("x")


def test_material_strengths_say_whether_they_were_checked():
    # issue 14: strengths written from the standards as remembered are marked as such.
    # Checked against stored copies (materials.py gives where): 40CrNiMoA, SNCM439,
    # 42CrMo4, AISI 4340 (stockists' 2 in. round table); not found: 17-4PH H1025
    # (the stored AMS 5622 / ASTM A564 pages stop before their strength rows).
    status = {k: m.verified for k, m in MATERIALS.items()}
    assert status == {"40CrNiMoA": True, "SNCM439": True, "AISI4340": True, "42CrMo4": True, "17-4PH": False}
    for m in MATERIALS.values():
        assert m.verification.startswith(("verified: ", "NOT verified: ")), m.key
        if m.verified:  # the checked values are the ones the note quotes
            assert (
                f"{m.yield_strength_mpa:g}" in m.verification
                and f"{m.ultimate_strength_mpa:g}" in m.verification
            )
