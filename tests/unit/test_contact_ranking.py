"""The profile ranking leads with the contact-derived quantities when contact ran."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.fatigue.compare import WINDUP_CUP_REL, WINDUP_METHOD_REL, contact_ran, ranking_dict, rankings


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
    # errors sqrt(1 % ^ 2 + 1 % ^ 2 + 1.7 % ^ 2) of each value (the tooth stiffness's relative
    # error, the contact method's and the cup stand-in's): 2.2e3 + 4.4e3 << 1e5 apart
    assert stiff.best() == "B"
    expected = 1.0e5 * np.sqrt(0.01**2 + WINDUP_METHOD_REL**2 + WINDUP_CUP_REL**2)
    assert stiff.entries[0].error == pytest.approx(expected)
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


def test_windup_stiffnesses_closer_than_the_method_and_cup_are_not_ranked():
    # The default comparison's two CTCs (uniform cup): wind-up 1.19748e6 and 1.19795e6 N m/rad
    # (0.04 % apart) with tooth-stiffness errors of 0.02 % and 0.013 %.  Ranked on
    # discretisation alone they separated; the contact method agrees with CalculiX to 1 %, so
    # they must tie.  The s_tooth under the modal cup, 1.1513e6 (2.7 % below the CTC
    # 1.1824e6), ranked fourth with the method term alone (sum of errors 2.4e4 < 3.1e4); the
    # cup stand-in reorders profiles that close (held / free spans 3.3 % among them), so with
    # its 1.7 % it ties (4.6e4 > 3.1e4), while a profile 8 % lower still ranks last.
    rows = [
        _row("ctc_paper", kin=438.0, kin_err=5.0, contact=577.0, contact_err=14.3, windup=1.18244e6),
        _row("ctc_r0.38m", kin=145.0, kin_err=5.0, contact=194.3, contact_err=4.3, windup=1.18594e6),
        _row("s_tooth", kin=166.2, kin_err=5.0, contact=208.7, contact_err=3.4, windup=1.15134e6),
        _row("softer", kin=150.0, kin_err=5.0, contact=250.0, contact_err=3.0, windup=1.088e6),
    ]
    for r, rel in zip(rows, (0.000202, 0.000134, 0.000300, 0.0003), strict=True):
        r["tooth_stiffness_error_n_per_mm_um"] = rel * r["tooth_stiffness_n_per_mm_um"]
    stiff = next(r for r in rankings(rows) if r.quantity.startswith("wind-up stiffness from contact"))
    assert stiff.best() is None
    assert ("ctc_paper", "ctc_r0.38m") in stiff.ties or ("ctc_r0.38m", "ctc_paper") in stiff.ties
    assert ("ctc_paper", "s_tooth") in stiff.ties or ("s_tooth", "ctc_paper") in stiff.ties
    assert stiff.label("softer") == "4"
    # without the cup term the s_tooth would be ranked apart: the term is what ties it
    e_ctc = 1.18244e6 * np.hypot(0.000202, WINDUP_METHOD_REL)
    e_s = 1.15134e6 * np.hypot(0.0003, WINDUP_METHOD_REL)
    assert 1.18244e6 - 1.15134e6 > e_ctc + e_s
