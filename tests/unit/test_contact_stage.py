"""The contact stage's reductions on a hand-made contact result: rated-torque numbers,
wind-up secants, the fatigue load states at fixed root points, and what happens when the
rated torque was not solved or the solve failed."""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
import pytest

from pipeline.contact.ring import RingContactResult, RootSamples, TorqueStep
from pipeline.stages.contact import (
    ContactStage,
    contact_columns,
    contact_summary,
    contact_tooth_cycles,
)

Z = 8
PHI = np.degrees(np.angle(np.exp(-1j * np.arange(Z) * 2 * np.pi / Z)))


def _step(T, rot, scale):
    f = scale * np.array([5.0, 3.0, 0.0, 0.0, 4.0, 2.0, 0.0, 0.0])
    st = 100.0 + scale * np.array([50.0, 30.0, -20.0, -40.0, 45.0, 25.0, -25.0, -35.0])
    return TorqueStep(
        torque_nm=T,
        rotation_rad=rot,
        tooth_force_n=f,
        drive_force_n=f,
        coast_force_n=0 * f,
        tip_force_n=0 * f,
        teeth_drive=int(np.count_nonzero(f)),
        teeth_coast=0,
        peak_pressure_mpa=10.0 * scale,
        bore_pressure_mpa=np.array([1.0, 0.0, 2.0, 0.0]),
        moments={"teeth_nm": T, "cam_nm": 0.0, "output_nm": -T, "residual_rel": 1e-12},
        forces={"all_n": [0.0, 0.0]},
        outer=2,
        iterations=(3, 1),
        factorizations=4,
        seconds=0.1,
        root_stress_mpa=st,
        # two root points per tooth: the drive one carries the per-tooth maximum
        root_samples=_samples(np.column_stack([st, st - 5.0])),
    )


def _samples(table):
    z = table.shape[0]
    return RootSamples(table, ("drive", "coast"), np.array([0, 0]), np.array([10.0, 10.0]), np.zeros(z))


def _result(torques=(0.0, 5.0, 10.0, 20.0)):
    steps = tuple(_step(T, 1e-4 * T + 1e-6, 1.0 + T / 10) for T in torques)
    T = [s.torque_nm for s in steps]
    th = [s.rotation_rad for s in steps]
    return RingContactResult(
        physics="test physics",
        phi_deg=PHI,
        bore_angle_deg=np.zeros(4),
        steps=steps,
        cup_stiffness_nm_per_rad=1e5,
        windup={
            "torque_nm": T,
            "rotation_rad": th,
            "rotation_mesh_rad": [t - T_ * 1e3 / 1e8 for t, T_ in zip(th, T, strict=True)],
            "slope_nm_per_rad": list(np.diff(T) / np.diff(th)),
            "slope_mesh_nm_per_rad": list(np.diff(T) / np.diff(th)),
        },
        dofs=100,
        timings={"mesh_s": 0.1, "contact_s": 0.2, "root_stress_s": 0.05, "factorizations_wave_generator": 3},
        candidates=10,
    )


KIN = MappingProxyType({"teeth_loaded": 4, "max_tooth_force_n": 7.0, "max_root_stress_mpa": 180.0})


def test_rated_numbers_and_windup_secant():
    stage = ContactStage(_result(), 10.0, KIN, root_stress_error_mpa=2.0)
    s = contact_summary(stage)
    r = s["rated"]
    assert r["teeth_drive"] == 4 and r["peak_tooth_force_n"] == pytest.approx(5.0 * 2.0)
    assert r["max_root_stress_mpa"] == pytest.approx(100 + 2 * 50) and r["max_root_stress_tooth"] == 0
    # secant T / (theta(T) - theta(0)) = 10 / (1e-3) by construction of the rotations
    assert r["windup_secant_n_m_per_rad"] == pytest.approx(1e4, rel=1e-12)
    # slope over the range ending at the rated torque: 5 to 10 N m, 5 / 5e-4
    assert r["windup_slope_range_nm"] == [5.0, 10.0]
    assert r["windup_slope_n_m_per_rad"] == pytest.approx(1e4, rel=1e-12)
    assert s["factorizations_total"] == 3 + 4 * 4
    assert s["steps"][0]["bore"]["fraction_in_contact"] == 0.5
    cols = contact_columns(stage)
    assert cols["contact_max_root_stress_mpa"] == r["max_root_stress_mpa"]
    assert cols["contact_max_root_stress_error_mpa"] == 2.0
    assert cols["kinematic_max_tooth_force_n"] == 7.0


def test_fatigue_states_from_contact():
    stage = ContactStage(_result(), 10.0, KIN)
    cyc = contact_tooth_cycles(stage, peak_torque_nm=15.0)
    # rated (scale 2): the drive point's column 100 + 2 * (50 .. -40) over the ring
    assert cyc["rated"].side == ("drive", "coast")
    assert cyc["rated"].max_mpa[0] == pytest.approx(200.0) and cyc["rated"].min_mpa[0] == pytest.approx(20.0)
    assert cyc["rated"].max_mpa[1] == pytest.approx(195.0) and cyc["rated"].min_mpa[1] == pytest.approx(15.0)
    assert cyc["rated"].tooth.tolist() == [0, 0]
    assert cyc["no_load"].max_mpa[0] == pytest.approx(150.0)
    # peak: the smallest solved torque at or above the peak torque (20 for 15)
    assert cyc["peak"].max_mpa[0] == pytest.approx(100 + 3 * 50)
    assert "peak" not in contact_tooth_cycles(stage, peak_torque_nm=25.0)


# Hand-made root table (Z 8, one drive and one coast point per tooth) where the two
# cycle definitions differ.  Drive point A over the teeth, coast point B:
A = np.array([200.0, 150.0, 50.0, -20.0, 190.0, 140.0, 40.0, -30.0])
B = np.array([100.0, 180.0, 120.0, 60.0, 90.0, 170.0, 110.0, 50.0])


def _hand_stage():
    from dataclasses import replace

    res = _result((0.0, 10.0, 20.0))
    table = np.column_stack([A, B])
    steps = tuple(
        replace(s, root_stress_mpa=table.max(axis=1) * f, root_samples=_samples(table * f))
        for s, f in zip(res.steps, (0.5, 1.0, 2.0), strict=True)
    )
    return ContactStage(
        replace(res, steps=steps),
        10.0,
        KIN,
        roi_teeth=1,  # fine teeth 0 and 4 (both major-axis lobes), the rest coarse
        root_stress_relative_error=MappingProxyType({"fine": (0.01, "fine"), "coarse": (0.03, "coarse")}),
    )


def test_contact_verdict_follows_fixed_points_not_per_tooth_maxima():
    from pipeline.fatigue.config import FatigueConfig
    from pipeline.stages.fatigue import contact_verdict

    kin = {
        "peak_torque_nm": 20.0,
        "material": {"ultimate_strength_mpa": 1000.0, "yield_strength_mpa": 800.0},
        "endurance_limit_mpa": 100.0,
    }
    v = contact_verdict(kinematic_verdict=kin, contact=_hand_stage(), fatigue_cfg=FatigueConfig())
    # Goodman n = 1 / (sa / Se + sm / Su), Se 100, Su 1000 MPa.
    # Point A: max 200 (tooth 0), min -30 (tooth 7): sa 115, sm 85, n = 1 / 1.235 = 0.80972
    # Point B: max 180 (tooth 1), min 50 (tooth 7): sa 65, sm 115, n = 1 / 0.765 = 1.30719
    # Per-tooth maxima [200 180 120 60 190 170 110 50]: max 200, min 50: sa 75, sm 125,
    # n = 1 / 0.875 = 1.14286 (the old, unconservative reading)
    assert v["fatigue_safety"] == pytest.approx(1 / 1.235, rel=1e-12)
    assert v["points"] == 2 and v["states"]["rated"]["fatigue_safety"]["goodman"] == [v["fatigue_safety"]]
    assert v["states"]["no_load"]["max_mpa"] == [100.0]  # the same point (A) at no load: the table x 0.5
    from pipeline.fatigue.verdict import Strength, assess

    every = assess(contact_tooth_cycles(_hand_stage(), peak_torque_nm=20.0), Strength(100.0, 1000.0, 800.0))
    assert every.states["rated"].fatigue["goodman"] == pytest.approx([1 / 1.235, 1 / 0.765], rel=1e-12)
    old = v["per_tooth_maximum_cycle"]
    assert (old["max_mpa"], old["min_mpa"], old["alternating_mpa"]) == (200.0, 50.0, 75.0)
    assert old["fatigue_safety"] == pytest.approx(1 / 0.875, rel=1e-12)
    crit, point = v["critical"], v["critical_point"]
    assert (crit["tooth"], crit["side"], crit["phi_deg"]) == (0, "drive", 0.0)
    assert (crit["max_mpa"], crit["min_mpa"], crit["alternating_mpa"], crit["mean_mpa"]) == (
        200,
        -30,
        115,
        85,
    )
    assert (point["tooth_at_min"], point["phi_at_min_deg"]) == (7, pytest.approx(45.0))
    assert (point["max_mesh"], point["min_mesh"]) == ("fine", "coarse")
    # the min is read on a coarse tooth: the coarse error 3 %; da = 0.03 sa, dm = 0.03 sm
    assert v["stress_relative_error"] == 0.03
    n_lo = 1 / (1.03 * 115 / 100 + 1.03 * 85 / 1000)
    n_hi = 1 / (0.97 * 115 / 100 + 0.97 * 85 / 1000)
    assert v["fatigue_safety_error"] == pytest.approx(0.5 * (n_hi - n_lo), rel=1e-12)
    # yield at the peak torque (20 N m, the table x 2): largest |stress| 400 MPa, 800 / 400
    assert v["yield_safety"] == pytest.approx(2.0, rel=1e-12) and v["peak_torque_solved_nm"] == 20.0


def test_rated_torque_not_solved_and_failed_solve():
    stage = ContactStage(_result((0.0, 5.0, 20.0)), 10.0, KIN)
    s = contact_summary(stage)
    assert s["rated"] is None and "10 N m is not among" in s["rated_missing_reason"]
    assert "contact_max_root_stress_mpa" not in contact_columns(stage)
    assert contact_tooth_cycles(stage, peak_torque_nm=15.0) is None
    failed = ContactStage(None, 10.0, KIN, error="ContactError: not converged")
    assert contact_summary(failed)["status"] == "failed"
    assert contact_columns(failed)["contact_error"] == "ContactError: not converged"


def test_the_stage_lets_the_solver_drop_torques_above_rated(monkeypatch):
    # the solver is asked to keep going above the rated torque (drop_above_nm) and its
    # record of dropped torques reaches the summary; one solve, no second setup
    from dataclasses import replace
    from types import SimpleNamespace

    import pipeline.contact.ring as ring
    import pipeline.stages.contact as stage_mod
    from pipeline.config import FEConfig
    from pipeline.config_contact import ContactConfig
    from pipeline.contact.lcp import ContactError

    calls = []

    def fake_solve(
        *, fs_outline, cs_outline, fe_cfg, contact_cfg, mesh=None, drop_above_nm=None, progress=None
    ):
        calls.append((contact_cfg.torques_nm, drop_above_nm))
        if drop_above_nm is None or drop_above_nm < 10.0:
            raise ContactError("torque 10 N m: contact pairing not converged in 8 re-linearisations")
        kept = tuple(t for t in contact_cfg.torques_nm if abs(t) <= drop_above_nm)
        reason = "ContactError: torque 20 N m: contact pairing not converged in 8 re-linearisations"
        return replace(_result(kept), dropped={"torques_nm": [20.0], "reason": reason})

    monkeypatch.setattr(ring, "solve_ring_contact", fake_solve)
    monkeypatch.setattr(stage_mod, "kinematic_beside", lambda **kw: dict(KIN))
    cfg = SimpleNamespace(
        fe=FEConfig(torque_nm=10.0), contact=ContactConfig(enabled=True, torques_nm=(0.0, 5.0, 10.0, 20.0))
    )
    geometry = SimpleNamespace(flexspline=SimpleNamespace(z=Z), circular=None)
    st = stage_mod.analyse_contact(
        cfg=cfg,
        geometry=geometry,
        engagement=SimpleNamespace(kinematic=None),
        stiffness=None,
        ring=None,
        fe2d=None,
    )
    assert len(calls) == 1 and calls[0][1] == pytest.approx(10.0, rel=1e-6)
    s = contact_summary(st)
    assert s["status"] == "ok" and s["rated"]["torque_nm"] == 10.0
    assert s["dropped_torques"]["torques_nm"] == [20.0] and "not converged" in s["dropped_torques"]["reason"]


def test_root_points_summary_and_missing_samples():
    from dataclasses import replace

    stage = _hand_stage()
    rp = contact_summary(stage)["root_points"]
    assert (rp["per_tooth"], rp["drive"], rp["coast"]) == (2, 1, 1)
    assert rp["max_offset_fine_mm"] == 0.0 and rp["max_offset_coarse_mm"] == 0.0
    # a step without the fixed-point table cannot give the cycle: an error, not a silent bound
    bare = replace(stage.result, steps=tuple(replace(s, root_samples=None) for s in stage.result.steps))
    with pytest.raises(ValueError, match="no root samples"):
        contact_tooth_cycles(replace(stage, result=bare), peak_torque_nm=20.0)


def test_the_critical_tooth_of_two_tied_lobes_is_the_one_nearest_the_major_axis():
    # The two lobes load teeth 180 deg apart alike; round-off (1e-12) must not decide
    # which one a report names (it did: ctc_paper's critical tooth read 140 at 173 deg in
    # one run and 5 at -7 deg in the next, the stresses equal to 10 digits).  A real
    # difference (1e-6) still wins.
    from pipeline.stages.contact import tied_argmax, tied_argmin

    phi = np.array([-6.67, 40.0, 173.33, -120.0])
    for eps in (1e-12, -1e-12):
        v = np.array([577.0391184, 300.0, 577.0391184 * (1 + eps), 100.0])
        assert tied_argmax(v, phi) == 0
        assert tied_argmin(-v, phi) == 0
    v = np.array([577.0, 300.0, 577.0 * (1 + 1e-6), 100.0])
    assert tied_argmax(v, phi) == 2
    # three-way tie at equal |phi|: the lower index
    assert tied_argmax(np.array([1.0, 1.0, 1.0]), np.array([10.0, -10.0, 10.0])) == 0
