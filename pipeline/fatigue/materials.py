"""Flexspline steels and the endurance-limit modifiers (Marin factors).

Every entry carries its source and its condition (heat treatment, size range),
because the strengths below are the standards' *minimum* values for that condition.
The rotating-beam endurance limit S_e' of these steels is not given by the standards:
it is Shigley's estimate for steels, S_e' = 0.5 S_ut for S_ut <= 1400 MPa and 700 MPa
above (Budynas & Nisbett, Shigley's Mechanical Engineering Design, 10th ed., eq. 6-8),
and each entry says so in ``endurance_basis``.  A measured value goes in the config's
user material.

The modified endurance limit of the part is S_e = k_a k_b k_c k_d k_e k_f S_e'
(Marin's equation, ibid. eq. 6-18).  All stresses MPa, lengths mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import ConfigError

ENDURANCE_ESTIMATE = "estimate: 0.5 S_ut, capped at 700 MPa above S_ut = 1400 MPa (Shigley eq. 6-8)"


def estimate_endurance_mpa(ultimate_mpa: float) -> float:
    """Rotating-beam endurance limit S_e' of a steel from its ultimate strength, MPa."""
    return 0.5 * ultimate_mpa if ultimate_mpa <= 1400.0 else 700.0


@dataclass(frozen=True)
class Material:
    """A steel in one condition; strengths MPa."""

    key: str
    designation: str
    condition: str
    source: str
    youngs_modulus_mpa: float
    poisson_ratio: float
    ultimate_strength_mpa: float
    yield_strength_mpa: float
    endurance_limit_mpa: float
    endurance_basis: str
    #: how S_ut and S_y were checked: "verified: <where>" when a copy of the standard's
    #: table (or a page quoting it) was read, else "NOT verified: ..." (then the values
    #: are the standard's as remembered and must be checked before a design decision)
    verification: str = "user value (its source as given; not checked by the pipeline)"

    @property
    def verified(self) -> bool:
        """True when the strengths were checked against a stored copy of their source."""
        return self.verification.startswith("verified")


def _steel(key, designation, condition, source, su, sy, *, verification, e=206000.0, nu=0.3) -> Material:
    return Material(
        key,
        designation,
        condition,
        source,
        e,
        nu,
        su,
        sy,
        estimate_endurance_mpa(su),
        ENDURANCE_ESTIMATE,
        verification,
    )


#: The built-in table (minimum strengths of the named standard and condition).
MATERIALS: dict[str, Material] = {
    m.key: m
    for m in (
        _steel(
            "40CrNiMoA",
            "40CrNiMoA (GB/T 3077)",
            "quenched 850 C oil, tempered 600 C; 25 mm test blank",
            "GB/T 3077-2015 Alloy structure steels, mechanical properties table: R_m >= 980, R_eL >= 835 MPa",
            980.0,
            835.0,
            verification="verified: R_m >= 980, R_eL >= 835 MPa, 25 mm blank, quench 850 C oil, temper 600 C, "
            "as quoted from GB/T 3077 (1988 and 1999 editions) at yanan.coovee.com/detail16553439.html and "
            "shzlgt99.com/en/product/productview.asp?id=291 (the 2015 edition itself was not read)",
        ),
        _steel(
            "SNCM439",
            "SNCM439 (JIS G 4053)",
            "quenched and tempered (quench 820-870 C oil, temper 580-680 C)",
            "JIS G 4053:2016 Low-alloyed steels for machine structural use: tensile >= 980, yield >= 885 MPa",
            980.0,
            885.0,
            verification="verified: SNCM439 quenched and tempered, yield 885, tensile 980 MPa, in Tsubakimoto's "
            "table of JIS G 4053 steels (tt-net.tsubakimoto.co.jp/tecs/engd/kpl/engd_kpl_zai.asp); "
            "the standard itself was not read",
        ),
        _steel(
            "AISI4340",
            "AISI 4340",
            "oil quenched from 845 C (1550 F), tempered 540 C (1000 F); 2 in. (51 mm) round",
            "bar stockists' tables of average properties (Summit Steel, Haskins Steel): 2 in. round, oil "
            "quenched 1550 F, tempered 1000 F: tensile 175-190 ksi, yield 155-170 ksi; the lower ends used, "
            "S_ut = 1207, S_y = 1069 MPa (typical ranges, not a standard's guaranteed minimum)",
            1207.0,
            1069.0,
            verification="verified: 1207 / 1069 MPa = 175 / 155 ksi, the lower ends of the 2 in. round OQ 1550 F, "
            "T 1000 F ranges in summitsteel.com/mechanical-properties/alloy-steel/ and "
            "haskinssteelinc.com/product.php?id=1&pid=64&subpage=2 (the same table; both say the figures are "
            "not guaranteed); metalmartusa.com/catalog.asp?id=165 gives 174 / 163 ksi for a 1 in. round at "
            "the same temper. Shigley Table A-21's 1172 / 1076 MPa, used before, was not read",
        ),
        _steel(
            "42CrMo4",
            "42CrMo4 (1.7225, EN ISO 683-2)",
            "+QT, 16 mm < d <= 40 mm",
            "EN ISO 683-2:2018 (formerly EN 10083-3) quenched and tempered: R_m 1000-1200, R_e >= 750 MPa",
            1000.0,
            750.0,
            verification="verified: +QT, 16 < d <= 40 mm: R_p0.2 >= 750, R_m 1000-1200 MPa in the Saarstahl "
            "42CrMo4 sheet (DIN EN 10083) and the Key to Metals EN 10083 table (scribd 301385379, 63788877); "
            "EN ISO 683-2:2018 itself was not read",
        ),
        _steel(
            "17-4PH",
            "17-4 PH (UNS S17400, ASTM A564 type 630)",
            "precipitation hardened H1025 (552 C, 4 h)",
            "ASTM A564/A564M, condition H1025: tensile >= 1070, yield (0.2 %) >= 1000 MPa; "
            "E = 197 GPa, nu = 0.27 (producers' data sheets)",
            1070.0,
            1000.0,
            verification="NOT verified: the stored AMS 5622 / ASTM A564 pages name condition H1025 (552 C, 4 h) "
            "but their strength rows were not readable; 1070 / 1000 MPa (155 / 145 ksi) is as remembered",
            e=197000.0,
            nu=0.27,
        ),
    )
}


def material(key: str) -> Material:
    """The table entry ``key``.

    Raises
    ------
    pipeline.errors.ConfigError
        Unknown key (the message lists the allowed ones).
    """
    if key not in MATERIALS:
        raise ConfigError(
            f"fatigue.material = {key!r}: not in the table; allowed {', '.join(MATERIALS)} or 'user'"
        )
    return MATERIALS[key]


#: Surface factor k_a = a S_ut^b (S_ut in MPa): Shigley Table 6-2.
SURFACE_FACTORS = {
    "ground": (1.58, -0.085),
    "machined": (4.51, -0.265),  # or cold-drawn
    "hot_rolled": (57.7, -0.718),
    "as_forged": (272.0, -0.995),
}


def surface_factor(finish: str, ultimate_mpa: float) -> float:
    """k_a = a S_ut^b for a surface finish (``SURFACE_FACTORS``), capped at 1."""
    a, b = SURFACE_FACTORS[finish]
    return min(1.0, a * ultimate_mpa**b)


def size_factor(height_mm: float, width_mm: float) -> float:
    """k_b for bending of a non-rotating rectangular section h x b (Shigley eqs. 6-20, 6-25).

    Equivalent diameter d_e = 0.808 sqrt(h b); k_b = (d_e / 7.62)^-0.107 for
    2.79 <= d_e <= 51 mm, 1.51 d_e^-0.157 up to 254 mm.  Below 2.79 mm (the fit's lower
    end) k_b = 1: no size benefit is claimed outside the data.
    """
    d = 0.808 * np.sqrt(height_mm * width_mm)
    if d < 2.79:
        return 1.0
    if d <= 51.0:
        return float((d / 7.62) ** -0.107)
    return float(1.51 * min(d, 254.0) ** -0.157)


def reliability_factor(reliability: float) -> float:
    """k_e = 1 - 0.08 z_a for a reliability (0.5 <= R < 1), Shigley eq. 6-29 / Table 6-5.

    The 0.08 is the 8 % standard deviation of endurance-limit scatter Shigley assumes.
    """
    # ndtri is the standard normal quantile scipy.stats.norm.ppf evaluates (same number);
    # imported here: scipy.stats costs about 1 s at the start of every command
    from scipy.special import ndtri

    return float(1.0 - 0.08 * ndtri(reliability))


@dataclass(frozen=True)
class EnduranceFactors:
    """Marin factors k_a ... k_f and the modified endurance limit."""

    surface_ka: float
    size_kb: float
    load_kc: float
    temperature_kd: float
    reliability_ke: float
    miscellaneous_kf: float
    unmodified_mpa: float

    @property
    def product(self) -> float:
        """k_a k_b k_c k_d k_e k_f."""
        return (
            self.surface_ka
            * self.size_kb
            * self.load_kc
            * self.temperature_kd
            * self.reliability_ke
            * self.miscellaneous_kf
        )

    @property
    def endurance_limit_mpa(self) -> float:
        """S_e = (product of the factors) S_e', MPa."""
        return self.product * self.unmodified_mpa


def endurance_factors(
    mat: Material,
    finish: str,
    section_height_mm: float,
    face_width_mm: float,
    reliability: float,
    temperature_factor: float = 1.0,
    shot_peening_factor: float = 1.0,
) -> EnduranceFactors:
    """The Marin factors for a tooth root bent in its plane.

    k_c = 1 (bending); k_d is given (1 at room temperature); the shot-peening factor
    enters as Shigley's miscellaneous-effects factor k_f: peening's benefit depends on
    intensity and coverage, so it is a user's tested value, 1 by default.
    """
    return EnduranceFactors(
        surface_ka=surface_factor(finish, mat.ultimate_strength_mpa),
        size_kb=size_factor(section_height_mm, face_width_mm),
        load_kc=1.0,
        temperature_kd=temperature_factor,
        reliability_ke=reliability_factor(reliability),
        miscellaneous_kf=shot_peening_factor,
        unmodified_mpa=mat.endurance_limit_mpa,
    )
