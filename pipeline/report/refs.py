"""References the report lists: each profile family's module references plus the formulas'."""

from __future__ import annotations

from pipeline.families.registry import FAMILIES
from pipeline.geometry import iso6336_reference

#: family -> (heading, reference strings carried by the profile module), from the registry.
FAMILY_REFERENCES = {f.name: (f.heading, f.references()) for f in FAMILIES}

#: The seed paper, listed first in every report (section 7 compares with it).  Its
#: authors are not named on the published page (written in the first person), and a
#: search of the stored web pages for the title found no copy that names them.
SEED_PAPER = (
    "Seed paper",
    (
        "Parametric design and simulation of CTC tooth profile for harmonic drive gears (CTC "
        "arc-straight-arc flexspline tool by the generating method; contact ratios 1.5 / 1.8 / 1.9 and root "
        "stresses 150 / 120 / 110 MPa for involute / S-tooth / CTC), web article, "
        "https://airobotsight.com/parametric-design-and-simulation-of-ctc-tooth-profile-for-harmonic-drive-gears/; "
        "authors not named on the page and not found elsewhere (cited by title)",
    ),
)

FORMULA_REFERENCES = (
    (
        "Lewis form factor and equation",
        (
            "W. Lewis, Investigation of the strength of gear teeth, Proc. Engineers' Club of "
            "Philadelphia, 1893",
            "J. E. Shigley, R. G. Budynas, Mechanical Engineering Design, ch. 14 (Lewis equation; "
            "Table 14-2, Lewis form factor Y for 20 deg full-depth teeth)",
        ),
    ),
    (
        "ISO tooth-root stress (sigma_F0, Y_F, Y_S, 30 deg tangent, rim factor Y_B)",
        iso6336_reference.REFERENCES,
    ),
    (
        "Wave-generator deformation and thin-ring bending",
        (
            "Thin-ring theory of an inextensible ring under the cosine shape w = w0 cos 2phi, "
            "v = -(w0/2) sin 2phi: curvature change 3 w0 cos 2phi / r_m^2, rim-face stress "
            "3 E s w0 cos 2phi / (2 r_m^2) (docs/theory.md section 4)",
            "Rim thickness convention s = 0.01 m Z_f: Liu et al., Machines 2025, 13, 535",
        ),
    ),
    (
        "Fatigue and yield verdict, materials",
        (
            "R. G. Budynas, J. K. Nisbett, Shigley's Mechanical Engineering Design, 10th ed., ch. 6: endurance "
            "limit estimate (eq. 6-8), Marin factors (eqs. 6-18 to 6-29, Tables 6-2, 6-5), modified Goodman, "
            "Gerber, ASME-elliptic and Langer lines (Table 6-7)",
            "AISI 4340: Summit Steel, Average Physical Properties of Alloy Steel "
            "(summitsteel.com/mechanical-properties/alloy-steel/), 2 in. round OQ 1550 F, T 1000 F",
            "GB/T 3077-2015 Alloy structure steels (40CrNiMoA); JIS G 4053:2016 (SNCM439); EN ISO 683-2:2018 "
            "(42CrMo4 +QT); ASTM A564/A564M (17-4 PH, H1025)",
            "Seed paper's contact ratio C_r = (L_a + L_i + L_b) / p_b, evaluated as in docs/theory.md section 7",
        ),
    ),
    (
        "Orientation values (stiffness, published stresses)",
        (
            "Harmonic Drive HFUC catalogue: torsional stiffness K1-K3 of sizes 14-32 (docs/theory.md section 6)",
            "ISO 6336-1: single stiffness c' of solid steel spur gears, about 14 N/(mm µm)",
            "Hindawi Mathematical Problems in Engineering 2021, 5544251: cup flexspline, 143 MPa max "
            "equivalent stress with a standard elliptical WG",
        ),
    ),
)


def references(families: list[str]) -> list[dict]:
    """Reference groups for the families in the run, then the formulas.

    Parameters
    ----------
    families : list of str
        Profile families of the run's cases (order kept, duplicates dropped).

    Returns
    -------
    list of dict
        ``{"heading": str, "items": list[str]}`` per group.
    """
    out = [{"heading": SEED_PAPER[0], "items": list(SEED_PAPER[1])}]
    for fam in dict.fromkeys(families):
        if fam in FAMILY_REFERENCES:
            heading, items = FAMILY_REFERENCES[fam]
            items = [r for r in items if not r.startswith("Seed paper:")]  # listed first, once
            if items:
                out.append({"heading": heading, "items": items})
    for heading, items in FORMULA_REFERENCES:
        out.append({"heading": heading, "items": list(items)})
    return out
