"""The profile ranking leads with the contact-derived quantities when contact ran."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.fatigue.compare import WINDUP_METHOD_REL, contact_ran, ranking_dict, rankings


def _row(name, *, kin, kin_err, contact=None, contact_err=None, windup=None):
    r = {
        "case": name,
        "status": "ok",
        "combined_max_tension_mpa": kin,
        "combined_max_tension_error_mpa": kin_err,
        "tooth_stiffness_n_per_mm_um": 20.0,
        "tooth_stiffness_error_n_per_mm_um": 0.2,  # 1 % relative
    }
    if contact is not None:
        r.update(
            {
                "contact_max_root_stress_mpa": contact,
                "contact_max_root_stress_error_mpa": contact_err,
                "contact_windup_mesh_rim_stiffness_n_m_per_rad": windup,
            }
        )
    return r


def test_ranking_uses_the_contact_root_stress_when_contact_ran():
    # kinematic model: A lower than B; contact: B lower than A, both beyond the errors
    rows = [
        _row("A", kin=300.0, kin_err=5.0, contact=500.0, contact_err=10.0, windup=1.0e5),
        _row("B", kin=400.0, kin_err=5.0, contact=420.0, contact_err=10.0, windup=2.0e5),
    ]
    assert contact_ran(rows)
    rks = rankings(rows)
    assert rks[0].quantity.startswith("root stress from contact")
    assert rks[0].best() == "B"  # 420 + 10 < 500 - 10
    stiff = next(r for r in rks if r.quantity.startswith("wind-up stiffness from contact"))
    # errors sqrt(1 % ^ 2 + 1 % ^ 2) of each value (the tooth stiffness's relative error and
    # the contact method's): 1.4e3 + 2.8e3 << 1e5 apart
    assert stiff.best() == "B"
    assert stiff.entries[0].error == pytest.approx(1.0e5 * np.hypot(0.01, WINDUP_METHOD_REL))
    kin = next(r for r in rks if r.quantity == "root stress, combined [MPa]")
    assert kin.best() == "A"  # the kinematic ranking stays beside it
    assert ranking_dict(rows)["basis"].startswith("contact")


def test_contact_root_stress_within_errors_is_no_ranking():
    rows = [
        _row("A", kin=300.0, kin_err=5.0, contact=430.0, contact_err=10.0, windup=1.0e5),
        _row("B", kin=400.0, kin_err=5.0, contact=420.0, contact_err=10.0, windup=1.0e5),
    ]
    rk = rankings(rows)[0]
    assert rk.best() is None
    assert ("A", "B") in rk.ties or ("B", "A") in rk.ties


def test_without_contact_the_kinematic_quantities_alone_are_ranked():
    rows = [_row("A", kin=300.0, kin_err=5.0), _row("B", kin=400.0, kin_err=5.0)]
    assert not contact_ran(rows)
    assert rankings(rows)[0].quantity == "root stress, combined [MPa]"
    assert ranking_dict(rows)["basis"].startswith("kinematic")


def test_windup_stiffnesses_closer_than_the_method_are_not_ranked():
    # The default comparison's two CTCs: wind-up 1.19748e6 and 1.19795e6 N m/rad (0.04 % apart)
    # with tooth-stiffness errors of 0.02 % and 0.013 %.  Ranked on discretisation alone they
    # separated; the contact method agrees with CalculiX to 1 %, so they must tie, while a
    # profile 2.6 % lower (the involute, 1.1671e6) still ranks below both.
    rows = [
        _row("ctc_paper", kin=438.0, kin_err=5.0, contact=604.0, contact_err=15.0, windup=1.19748e6),
        _row("ctc_r0.38m", kin=145.0, kin_err=5.0, contact=204.5, contact_err=4.5, windup=1.19795e6),
        _row("involute", kin=146.5, kin_err=5.0, contact=236.2, contact_err=3.6, windup=1.1671e6),
    ]
    for r, rel in zip(rows, (0.000202, 0.000134, 0.000381), strict=True):
        r["tooth_stiffness_error_n_per_mm_um"] = rel * r["tooth_stiffness_n_per_mm_um"]
    stiff = next(r for r in rankings(rows) if r.quantity.startswith("wind-up stiffness from contact"))
    assert stiff.best() is None
    assert ("ctc_paper", "ctc_r0.38m") in stiff.ties or ("ctc_r0.38m", "ctc_paper") in stiff.ties
    assert stiff.label("involute") == "3"
