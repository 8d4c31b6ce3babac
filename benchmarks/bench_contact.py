"""Whole-ring contact: cost split and the load-sharing numbers of one config's cases.

Run: python benchmarks/bench_contact.py [CONFIG] [--case NAME ...] [--coarse F] [--roi N]
         [--solver condensed|factorize] [--cs rigid|elastic|both] [--no-kinematic] [--max-outer N] [--cup-sensitivity [F ...]]
         [--cup-modal [N_MAX ...] [--cup-held] [--cup-coupled] [--no-uniform]]
Per case and circular-spline model (rigid, elastic): ring DOFs, tooth candidates,
condensed DOFs, factorisations and back-solve right-hand sides, seconds by part (mesh,
assemble, factorise, condense, back-solves, LCP, recovery), CPU time and load; per torque (0, T/2, T, 2T with T = fe.torque_nm): teeth
in contact on the drive and coast sides, peak tooth force, peak contact pressure,
largest root stress of any tooth, the moment balance, and the wind-up slopes; beside
them the kinematic model (today's ring with the sine share): its largest root stress.
``--cup-sensitivity [F ...]`` instead solves each chosen case at its config's contact settings
with the cup stand-in's stiffness x 1, 0.1 and 10 (or the factors given) at 0, T/2 and T;
``--cup-modal [N ...]`` with the uniform cup and the modal cup (each wave number up to N its
own edge stiffness from the cup-wall FE; default N = 12 and 24), with ``--cup-held`` also the
modal cup whose open end is held round (the upper side of the cup's edge stiffness), with
``--cup-coupled`` the modal cup whose end moves radially with the bore (``--no-uniform``: no uniform cup).
Exit status 1 if any moment balance is off by more than 1e-6 (relative), or, for the
elastic CS, its support reaction does not balance the tooth forces on it to 1e-6.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time

import numpy as np


def _case(
    cfg,
    case,
    coarse: float,
    roi: int,
    solver: str = "condensed",
    cs_model: str = "rigid",
    kinematic: bool = True,
    max_outer: int = 8,
) -> bool:
    from pipeline.config_contact import ContactConfig
    from pipeline.contact.ring import solve_ring_contact
    from pipeline.stages.geometry import build_geometry
    from pipeline.stages.ring import analyse_ring

    g = build_geometry(case, cfg.generation, cfg.fe)
    T = cfg.fe.torque_nm
    cc = ContactConfig(
        enabled=True,
        torques_nm=(0.0, T / 2, T, 2 * T),
        roi_teeth=roi,
        coarse_factor=coarse,
        solver=solver,
        circular_spline=cs_model,
        max_outer=max_outer,
    )
    kin_root, t_kin = float("nan"), 0.0
    if kinematic:
        t0 = time.perf_counter()
        kin = analyse_ring(g.flexspline, cfg.fe, roi_teeth=roi, coarse_factor=coarse)
        t_kin = time.perf_counter() - t0
        kin_root = max(float(np.nanmax(v["stress_mpa"])) for v in kin.cycle["combined"].values())
    t0, c0 = time.perf_counter(), time.process_time()
    r = solve_ring_contact(fs_outline=g.flexspline, cs_outline=g.circular, fe_cfg=cfg.fe, contact_cfg=cc)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    z = g.flexspline.z
    tm = r.timings
    print(
        f"\n== {case.name} ({solver}, {cs_model} CS): Z {z}, {r.dofs} FS DOFs{', ' + str(r.extra.get('cs_dofs')) + ' CS DOFs' if r.extra.get('cs_dofs') else ''},"
        f" {r.candidates} tooth-surface corner nodes, {tm.get('condensed_dofs', 0)} condensed DOFs;"
        f" wall {wall:.1f} s, CPU {cpu:.1f} s, load {os.getloadavg()[0]:.1f}"
    )
    print(
        f"   {tm['factorizations']} factorisations, {tm['back_solves']} back-solve right-hand sides;"
        f" split [s]: mesh {tm['mesh_s']:.1f}, assemble {tm.get('assemble_s', 0):.1f}, factorise {tm.get('factorize_s', 0):.1f},"
        f" condense {tm.get('condense_s', 0):.1f} (Schur {tm.get('schur_s', 0):.1f}, dense inverse {tm.get('dense_inverse_s', 0):.1f}), back-solves {tm.get('back_solve_s', 0):.1f}, LCP {tm.get('lcp_s', 0):.1f},"
        f" contact total {tm['contact_s']:.1f}, recovery (root stress) {tm['root_stress_s']:.1f};"
        f" WG state {tm['factorizations_wave_generator']} factorisations; kinematic ring {t_kin:.1f} s"
    )
    ok = True
    for s in r.steps:
        ok &= s.moments["residual_rel"] < 1e-6
        print(
            f"   T {s.torque_nm:7.1f} N m: rot {s.rotation_rad * 1e3:8.4f} mrad, teeth drive {s.teeth_drive:3d} ({s.teeth_drive / z:.0%}) coast {s.teeth_coast:3d},"
            f" peak tooth force {s.tooth_force_n.max():9.1f} N, peak pressure {s.peak_pressure_mpa:9.0f} MPa,"
            f" root stress max {np.nanmax(s.root_stress_mpa):7.0f} MPa; moments teeth {s.moments['teeth_nm']:.4g} cam {s.moments['cam_nm']:.4g}"
            f" residual {s.moments['residual_rel']:.1e}; {s.factorizations} factorisations, {s.back_solves} back-solves, iterations {s.iterations}, {s.seconds:.1f} s"
        )
        if s.cs_reaction is not None:
            c = s.cs_reaction
            ok &= c["force_residual_rel"] < 1e-6 and c["moment_residual_rel"] < 1e-6
            print(
                f"      CS support: force {np.round(c['support_force_n'], 2).tolist()} N, moment {c['support_moment_nm']:.4g} N m;"
                f" against the tooth forces on the CS: residual force {c['force_residual_rel']:.1e}, moment {c['moment_residual_rel']:.1e}"
            )
    w = r.windup
    print(
        f"   wind-up slopes [N m/rad] incl. cup: {np.round(w['slope_nm_per_rad'], -2).tolist()}; mesh + rim (cup twist removed): "
        f"{np.round(w['slope_mesh_nm_per_rad'], -2).tolist()}; cup {r.cup_stiffness_nm_per_rad:.4g}"
    )
    print(
        f"   kinematic model (sine share over {cfg.fe.engaged_teeth:g} teeth, prescribed bore): largest ring root stress {kin_root:.0f} MPa at T {T:g} N m"
    )
    return bool(ok)


def _cup_sensitivity(cfg, case, variants) -> None:
    """The case at its config's contact settings with each cup stand-in of ``variants``
    ((label, ContactConfig update) pairs, the first the base): what the tangential-spring
    cup (docs/theory.md section 10) decides."""
    from pipeline.contact.ring import solve_ring_contact
    from pipeline.stages.geometry import build_geometry

    g = build_geometry(case, cfg.generation, cfg.fe)
    T = cfg.fe.torque_nm
    base = None
    print(f"\n== {case.name}: cup stand-ins, torques 0, T/2, T (T = {T:g} N m)")
    for label, update in variants:
        cc = cfg.contact.model_copy(update={**update, "torques_nm": (0.0, T / 2, T)})
        t0 = time.perf_counter()
        r = solve_ring_contact(fs_outline=g.flexspline, cs_outline=g.circular, fe_cfg=cfg.fe, contact_cfg=cc)
        s, w = r.steps[-1], r.windup
        root = float(np.nanmax(s.root_stress_mpa))
        if base is None:
            base = (s.tooth_force_n, root, w["slope_mesh_nm_per_rad"][-1])
        dF = np.abs(s.tooth_force_n - base[0]).max() / base[0].max()
        print(
            f"{label}: K_cup {r.cup_stiffness_nm_per_rad:.4g} N m/rad, rotation {s.rotation_rad * 1e3:.4f} mrad "
            f"(mesh + rim {w['rotation_mesh_rad'][-1] * 1e3:.4f}), teeth drive {s.teeth_drive} coast {s.teeth_coast}, "
            f"peak tooth force {s.tooth_force_n.max():.1f} N, root stress max {root:.1f} MPa ({root / base[1] - 1:+.1%}), "
            f"wind-up T/2->T incl. cup {w['slope_nm_per_rad'][-1]:.4g}, mesh + rim {w['slope_mesh_nm_per_rad'][-1]:.4g} N m/rad "
            f"({w['slope_mesh_nm_per_rad'][-1] / base[2]:.2f} x); largest tooth-force change {dF:.1%} of the peak "
            f"({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
        if "cup_mode_ratios" in r.extra:
            rho = r.extra["cup_mode_ratios"]
            print("   k_n / k_0, n = 0 ..:", " ".join(f"{v:.3g}" for v in rho), flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("config", nargs="?", default="configs/small.toml")
    p.add_argument("--case", action="append")
    p.add_argument("--coarse", type=float, default=3.0)
    p.add_argument("--roi", type=int, default=1)
    p.add_argument(
        "--cup-sensitivity",
        nargs="*",
        type=float,
        metavar="FACTOR",
        help="solve each case with the cup stiffness x these factors (default 1 0.1 10) instead",
    )
    p.add_argument(
        "--cup-modal",
        nargs="*",
        type=int,
        metavar="N_MAX",
        help="solve each case with the uniform cup and the modal cup up to these wave numbers (default 12 24) instead",
    )
    p.add_argument(
        "--cup-held", action="store_true", help="with --cup-modal: also the modal cup with its end held round"
    )
    p.add_argument(
        "--cup-coupled",
        action="store_true",
        help="with --cup-modal: also the modal cup whose end moves radially with the bore (cup_end = coupled)",
    )
    p.add_argument("--no-uniform", action="store_true", help="with --cup-modal: leave out the uniform cup")
    p.add_argument("--solver", choices=("condensed", "factorize"), default="condensed")
    p.add_argument("--cs", choices=("rigid", "elastic", "both"), default="both")
    p.add_argument("--max-outer", type=int, default=8, help="re-linearisations per torque")
    p.add_argument("--no-kinematic", action="store_true", help="skip the kinematic ring beside it")
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(name)s: %(message)s")
    logging.getLogger("pipeline.contact.ring").setLevel(logging.INFO)
    from pipeline.config import load_config

    cfg = load_config(a.config)
    if a.cup_sensitivity is not None or a.cup_modal is not None:
        if a.cup_modal is not None:
            variants = ([] if a.no_uniform else [("uniform cup", {"cup_model": "uniform"})]) + [
                (f"modal cup n <= {n}", {"cup_model": "modal", "cup_modes": n})
                for n in (a.cup_modal or (12, 24))
            ]
            if a.cup_held:
                n = (a.cup_modal or (12, 24))[-1]
                variants.append(
                    (
                        f"modal cup n <= {n}, end held",
                        {"cup_model": "modal", "cup_modes": n, "cup_end": "held"},
                    )
                )
            if a.cup_coupled:
                n = (a.cup_modal or (12, 24))[-1]
                variants.append(
                    (
                        f"modal cup n <= {n}, end coupled",
                        {"cup_model": "modal", "cup_modes": n, "cup_end": "coupled"},
                    )
                )
        else:
            variants = [
                (f"cup x {f:6g}", {"cup_stiffness_factor": f}) for f in a.cup_sensitivity or (1.0, 0.1, 10.0)
            ]
        for case in cfg.cases:
            if not a.case or case.name in a.case:
                _cup_sensitivity(cfg, case, variants)
        return 0
    ok = True
    for case in cfg.cases:
        if a.case and case.name not in a.case:
            continue
        for cs_model in ("rigid", "elastic") if a.cs == "both" else (a.cs,):
            ok &= _case(
                cfg,
                case,
                a.coarse,
                a.roi,
                a.solver,
                cs_model,
                kinematic=not a.no_kinematic and cs_model == "rigid",
                max_outer=a.max_outer,
            )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
