"""The contact stage's reductions on a hand-made contact result: rated-torque numbers,
wind-up secants, the fatigue load states, and what happens when the rated torque was
not solved or the solve failed."""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
import pytest

from pipeline.contact.ring import RingContactResult, TorqueStep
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
    )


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
    # rated: max over the ring of the per-tooth root maxima, min over the ring of them
    assert cyc["rated"].max_mpa[0] == pytest.approx(200.0) and cyc["rated"].min_mpa[0] == pytest.approx(20.0)
    assert cyc["no_load"].max_mpa[0] == pytest.approx(150.0)
    # peak: the smallest solved torque at or above the peak torque (20 for 15)
    assert cyc["peak"].max_mpa[0] == pytest.approx(100 + 3 * 50)
    assert "peak" not in contact_tooth_cycles(stage, peak_torque_nm=25.0)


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

    def fake_solve(*, fs_outline, cs_outline, fe_cfg, contact_cfg, mesh=None, drop_above_nm=None):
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
