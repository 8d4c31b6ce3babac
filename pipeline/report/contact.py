"""The report section "Load sharing from contact": the contact stage's results beside the
kinematic load-sharing model.

Reads each case's ``contact/contact.json`` and ``contact/contact_teeth.csv`` (written by
:func:`pipeline.stages.outputs.write_contact`) through
:func:`pipeline.report.records.contact_record`, a typed record that fails with a one-line
:class:`~pipeline.report.records.RecordError` on a missing field.  One data function, :func:`contact_context`, feeds the template block
``contact.html.j2``.  Figures are drawn on :class:`matplotlib.figure.Figure` objects
(no pyplot, no backend chosen here) with a fixed layout.
"""

from __future__ import annotations

import base64
import functools
import io

import numpy as np

from pipeline.report.fmt import Table, num
from pipeline.report.parallel import prerendered
from pipeline.report.records import ContactRecord

DPI = 110

#: The kinematic load-sharing model as the report describes it.
KINEMATIC_TEXT = (
    "Kinematic model: the torque is shared by an assumed set of teeth (the sine share over fe.engaged_teeth per "
    "engagement zone, or the engagement's clearance-based shares with fe.distribution = 'kinematic'), each "
    "tooth loaded at the contact radius; the root stress is the whole ring's (or the segment's) combined case "
    "under the prescribed Kirchhoff bore."
)


def records(run) -> dict[str, ContactRecord]:
    """Contact records of the run's cases that ran (:attr:`RunData.contact_records`)."""
    return run.contact_records


def _colors(names: list[str]) -> dict[str, str]:
    from matplotlib import colormaps, colors

    cmap = colormaps["tab10"]
    return {n: colors.to_hex(cmap(i % 10)) for i, n in enumerate(names)}


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, pil_kwargs={"compress_level": 3})
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _rated_teeth(rec: ContactRecord) -> dict | None:
    rated = rec.rated
    return None if rated is None else rec.teeth.get(float(rated.torque_nm))


@prerendered("fig_load_distribution")
def fig_load_distribution(recs: dict[str, ContactRecord], colors: dict[str, str]) -> str | None:
    """Tooth force against the angle from the major axis at the rated torque, every profile
    (solid: contact; dotted: the kinematic model's share)."""
    from matplotlib.figure import Figure

    have = {n: r for n, r in recs.items() if _rated_teeth(r) is not None}
    if not have:
        return None
    fig = Figure(figsize=(9.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for n, r in have.items():
        t = _rated_teeth(r)
        ax.plot(t["phi_deg"], t["force_n"], "-", color=colors[n], lw=1.4, label=f"{n} (contact)")
        k = r.summary.kinematic
        phi, f = np.asarray(k.phi_deg), np.asarray(k.tooth_force_n)
        o = np.argsort(phi)
        ax.plot(phi[o], f[o], ":", color=colors[n], lw=1.2, label=f"{n} (kinematic)")
    ax.set_xlim(-180, 180)
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.set_xlabel("tooth angle from the WG major axis, ccw [deg]")
    ax.set_ylabel("tooth contact force [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    return _png(fig)


@prerendered("fig_per_torque")
def fig_per_torque(recs: dict[str, ContactRecord]) -> str | None:
    """Per profile (one panel each, fixed grid of 3 columns): tooth force vs angle at every torque."""
    from matplotlib.figure import Figure

    have = {n: r for n, r in recs.items() if r.ok and r.teeth}
    if not have:
        return None
    ncol = 3
    nrow = -(-len(have) // ncol)
    fig = Figure(figsize=(11.0, 3.0 * nrow), layout="constrained")
    axes = fig.subplots(nrow, ncol, squeeze=False)
    torques = sorted({t for r in have.values() for t in r.teeth})
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    tcol = {t: cmap(i / max(len(torques) - 1, 1)) for i, t in enumerate(torques)}
    for ax, (n, r) in zip(axes.flat, have.items(), strict=False):
        for t, v in r.teeth.items():
            ax.plot(v["phi_deg"], v["force_n"], color=tcol[t], lw=1.1, label=f"{t:g} N m")
        ax.set_title(n, fontsize=9)
        ax.set_xlim(-180, 180)
        ax.set_xticks(np.arange(-180, 181, 90))
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("angle from major axis [deg]", fontsize=8)
        ax.set_ylabel("tooth force [N]", fontsize=8)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(have) :]:
        ax.set_visible(False)
    return _png(fig)


@prerendered("fig_teeth_in_contact")
def fig_teeth_in_contact(recs: dict[str, ContactRecord], colors: dict[str, str]) -> str | None:
    """Teeth in contact against the torque: drive (solid) and coast (dashed) flanks."""
    from matplotlib.figure import Figure

    have = {n: r for n, r in recs.items() if r.ok}
    if not have:
        return None
    fig = Figure(figsize=(6.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for n, r in have.items():
        st = sorted(r.solved.steps, key=lambda s: s.torque_nm)
        T = [s.torque_nm for s in st]
        ax.plot(T, [s.teeth_drive for s in st], "o-", color=colors[n], label=f"{n} drive")
        ax.plot(T, [s.teeth_coast for s in st], "s--", color=colors[n], mfc="none", label=f"{n} coast")
    ax.set_xlabel("output torque [N m]")
    ax.set_ylabel("flexspline teeth in contact")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _png(fig)


@prerendered("fig_windup")
def fig_windup(recs: dict[str, ContactRecord], colors: dict[str, str]) -> str | None:
    """Torque against output rotation: with the cup stand-in's twist (solid) and mesh + rim only (dashed)."""
    from matplotlib.figure import Figure

    have = {n: r for n, r in recs.items() if r.ok}
    if not have:
        return None
    fig = Figure(figsize=(6.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for n, r in have.items():
        w = r.solved.windup
        T = np.asarray(w.torque_nm)
        ax.plot(1e3 * np.asarray(w.rotation_rad), T, "o-", color=colors[n], label=f"{n} incl. cup")
        ax.plot(
            1e3 * np.asarray(w.rotation_mesh_rim_rad),
            T,
            "s--",
            color=colors[n],
            mfc="none",
            label=f"{n} mesh + rim",
        )
    ax.set_xlabel("output rotation (clockwise, drive) [mrad]")
    ax.set_ylabel("output torque [N m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return _png(fig)


def comparison_table(run, recs: dict[str, ContactRecord]) -> Table:
    """Contact vs the kinematic share at the rated torque, one row per case."""
    t = Table(
        "Contact against the kinematic load-sharing model at the rated torque. Teeth: flexspline teeth with an "
        "active contact node (contact: drive / coast flanks) or with a torque share (kinematic). Root stress: the "
        "largest surface-tangent root stress of any tooth (contact) and the kinematic model's largest combined "
        "root stress; ± is the error estimate (the segment's discretisation error at the contact ring's element "
        "sizes). Stiffness: the contact wind-up slope over the torque range ending at the rated torque (from the "
        "solved torque below it; ranked), with the cup stand-in and for the mesh + rim alone, and the secant "
        "T / theta(T) from no load, which includes taking up the backlash; kinematic: the mesh torsional "
        "stiffness of section 4 (teeth only, no rim or cup). Fatigue: the chosen criterion's factor, "
        "kinematic (tracked root point of the ring) and from contact (see the note).",
        [
            "case",
            "teeth loaded, kinematic [-]",
            "teeth in contact, drive / coast [-]",
            "max tooth force, kinematic [N]",
            "max tooth force, contact [N]",
            "max root stress, kinematic [MPa]",
            "max root stress, contact [MPa]",
            "at tooth (phi [deg])",
            "mesh torsional K, kinematic [N m/rad]",
            "wind-up slope to rated, mesh + rim [N m/rad]",
            "wind-up slope to rated, incl. cup [N m/rad]",
            "wind-up secant from 0, mesh + rim [N m/rad]",
            "n fatigue, kinematic [-]",
            "n fatigue, contact [-]",
        ],
        tid="tab-contact",
    )
    for c in run.ok_cases:
        r = recs.get(c.name)
        if r is None:
            continue
        k = r.summary.kinematic
        fat, fat_c = c.record.fatigue, c.record.fatigue_contact
        n_kin = (
            num(fat.factors.fatigue_safety, ".2f")
            if fat is not None and fat.ok
            else (fat.status if fat else "not run")
        )
        if not r.ok:
            mark = t.note(f"{c.name}: contact failed: {r.summary.error}")
            t.rows.append(
                [
                    c.name,
                    str(k.teeth_loaded),
                    {"text": f"failed {mark}", "cls": "fail"},
                    num(k.max_tooth_force_n, ".0f"),
                    "",
                    num(k.max_root_stress_mpa, ".0f"),
                    "",
                    "",
                    num(k.mesh_torsional_stiffness_n_m_per_rad, ".3g"),
                    "",
                    "",
                    n_kin,
                    "",
                ]
            )
            continue
        rd = r.rated
        if rd is None:
            mark = t.note(f"{c.name}: {r.solved.rated_missing_reason}")
            t.rows.append([c.name, str(k.teeth_loaded), f"– {mark}", *[""] * 10])
            continue
        err = rd.max_root_stress_error_mpa
        stress = num(rd.max_root_stress_mpa, ".0f") + (f" ± {num(err, '.2g')}" if err is not None else "")
        if err is None:
            stress += " " + t.note(
                f"{c.name}: no error estimate ({rd.max_root_stress_error_basis}): not ranked"
            )
        nfc = "–"
        if fat_c is not None:
            nfc = num(fat_c.factors.fatigue_safety, ".2f")
            if fat_c.factors.fatigue_safety_error is not None:
                nfc += f" ± {num(fat_c.factors.fatigue_safety_error, '.2g')}"
        t.rows.append(
            [
                c.name,
                str(k.teeth_loaded),
                f"{rd.teeth_drive} / {rd.teeth_coast}",
                num(k.max_tooth_force_n, ".0f"),
                num(rd.peak_tooth_force_n, ".0f"),
                num(k.max_root_stress_mpa, ".0f"),
                stress,
                f"{rd.max_root_stress_tooth} ({num(rd.max_root_stress_phi_deg, '.1f')})",
                num(k.mesh_torsional_stiffness_n_m_per_rad, ".3g"),
                num(rd.windup_mesh_rim_slope_n_m_per_rad, ".3g"),
                num(rd.windup_slope_n_m_per_rad, ".3g"),
                num(rd.windup_mesh_rim_secant_n_m_per_rad, ".3g"),
                n_kin,
                nfc,
            ]
        )
    critical = []
    for c in run.ok_cases:
        fc = c.record.fatigue_contact
        p = None if fc is None else fc.critical_point
        if p is not None:
            cr = fc.factors.critical
            critical.append(
                f"{c.name}: {cr.side} root, r = {num(p.radius_mm, '.4g')} mm, sigma_max "
                f"{num(cr.max_mpa, '.0f')} MPa on tooth {p.tooth_at_max} (phi {num(p.phi_at_max_deg, '.1f')}°), "
                f"sigma_min {num(cr.min_mpa, '.0f')} MPa on tooth {p.tooth_at_min} "
                f"(phi {num(p.phi_at_min_deg, '.1f')}°)"
            )
    if critical:
        t.note(
            "n fatigue, contact: the stress cycle of every fixed root point of a tooth (both roots): every tooth "
            "is identical and the pairing repeats each CS pitch of WG rotation, so one point's largest and "
            "smallest value over the teeth of the ring are its cycle's; the factor is the worst point's, "
            "as the kinematic one follows its tracked point. Critical points: " + "; ".join(critical) + "."
        )
    return t


def steps_table(recs: dict[str, ContactRecord]) -> Table:
    """Every solved torque of every case: load sharing, pressures, balance and solver effort."""
    t = Table(
        "Contact solution at every torque (one wave-generator position). Fraction: teeth in contact over Z_f. Peak "
        "pressure: the largest nodal contact pressure on a tooth. Bore: the cam's largest pressure and the "
        "fraction of the bore in contact. Residual: |sum of the moments on the flexspline| over the sum of their "
        "sizes. Iterations: active-set iterations per re-linearisation; factorisations of the ring matrix.",
        [
            "case",
            "torque [N m]",
            "rotation [mrad]",
            "teeth drive (fraction)",
            "teeth coast (fraction)",
            "peak tooth force [N]",
            "peak pressure [MPa]",
            "max root stress [MPa]",
            "bore max pressure [MPa]",
            "bore in contact [-]",
            "moment residual [-]",
            "iterations",
            "factorisations",
        ],
        tid="tab-contact-steps",
    )
    for n, r in recs.items():
        if not r.ok:
            continue
        for s in r.solved.steps:
            t.rows.append(
                [
                    n,
                    num(s.torque_nm, "g"),
                    num(1e3 * s.rotation_rad, ".4f"),
                    f"{s.teeth_drive} ({num(100 * s.fraction_drive, '.0f')} %)",
                    f"{s.teeth_coast} ({num(100 * s.fraction_coast, '.0f')} %)",
                    num(s.peak_tooth_force_n, ".0f"),
                    num(s.peak_pressure_mpa, ".0f"),
                    num(s.max_root_stress_mpa, ".0f"),
                    num(s.bore.max_pressure_mpa, ".0f"),
                    num(s.bore.fraction_in_contact, ".2f"),
                    num(s.moments.residual_rel, ".1e"),
                    " ".join(str(i) for i in s.iterations),
                    str(s.factorizations),
                ]
            )
    return t


def windup_table(recs: dict[str, ContactRecord]) -> Table:
    """The wind-up curve's secant slopes between consecutive torques."""
    t = Table(
        "Wind-up slopes: secants between consecutive torques of the torque-rotation curve, with the cup stand-in "
        "and for the mesh + rim alone (the cup spring's twist T / k_cup removed).",
        [
            "case",
            "torque range [N m]",
            "slope incl. cup [N m/rad]",
            "slope mesh + rim [N m/rad]",
            "cup spring k_cup [N m/rad]",
        ],
        tid="tab-contact-windup",
    )
    for n, r in recs.items():
        if not r.ok:
            continue
        w = r.solved.windup
        T = w.torque_nm
        for i, (a, b) in enumerate(zip(w.slope_n_m_per_rad, w.slope_mesh_rim_n_m_per_rad, strict=True)):
            t.rows.append(
                [
                    n,
                    f"{T[i]:g} to {T[i + 1]:g}",
                    num(a, ".4g"),
                    num(b, ".4g"),
                    num(r.solved.cup_stiffness_nm_per_rad, ".4g"),
                ]
            )
    return t


def figure_tasks(run) -> list[tuple[str, object]]:
    """The section's figures as named tasks for :func:`pipeline.report.parallel.prerender`
    (the same calls :func:`contact_context` makes)."""
    recs = records(run)
    if not recs:
        return []
    colors = _colors(list(recs))
    return [
        ("fig_per_torque", functools.partial(fig_per_torque.draw, recs)),
        ("fig_load_distribution", functools.partial(fig_load_distribution.draw, recs, colors)),
        ("fig_teeth_in_contact", functools.partial(fig_teeth_in_contact.draw, recs, colors)),
        ("fig_windup", functools.partial(fig_windup.draw, recs, colors)),
    ]


def contact_context(run) -> dict:
    """Everything the section shows (``contact_*`` keys); says plainly when contact was off."""
    recs = records(run)
    cfg = (run.config or {}).get("contact", {})
    manifest_state = (run.manifest or {}).get("contact")
    if not recs:
        if manifest_state and "no-contact" in manifest_state:
            why = "contact was switched off for this run (run --no-contact)"
        elif not cfg.get("enabled"):
            why = "contact is off in the config ([contact] enabled = false)"
        else:
            why = "no case has contact results (a 3D-only run, or every case failed before the contact stage)"
        return {
            "contact_on": False,
            "contact_off_reason": (
                f"Load sharing from contact was not computed: {why}. The root stresses, stiffness and ranking in "
                "this report rest on the kinematic load-sharing model alone (an assumed load distribution)."
            ),
        }
    colors = _colors(list(recs))
    physics: dict[str, list[str]] = {}
    for n, r in recs.items():
        if r.ok:
            physics.setdefault(r.solved.physics, []).append(n)
    failed = [(n, r.summary.error or "") for n, r in recs.items() if not r.ok]
    dropped = [
        (
            n,
            ", ".join(f"{t:g}" for t in r.solved.dropped_torques.torques_nm),
            r.solved.dropped_torques.reason,
        )
        for n, r in recs.items()
        if r.ok and r.solved.dropped_torques
    ]
    first = next(iter(recs.values())).summary
    return {
        "contact_on": True,
        "contact_off_reason": "",
        "contact_torques": ", ".join(f"{t:g}" for t in cfg.get("torques_nm", [])),
        "contact_rated": num(first.rated_torque_nm, "g"),
        "contact_failed": failed,
        "contact_dropped": dropped,
        "contact_physics": [{"cases": ", ".join(v), "text": k} for k, v in physics.items()],
        "contact_smoothing": ", ".join(
            f"{n} {r.solved.cs_smoothing_deviation_um:.2f}"
            for n, r in recs.items()
            if r.ok and r.solved.cs_smoothing_deviation_um is not None
        ),
        "contact_stage_note": first.stage_note,
        "contact_kinematic_text": KINEMATIC_TEXT,
        "contact_leaves_out": first.windup_leaves_out,
        "contact_cup_modal": cfg.get("cup_model", "uniform") == "modal",
        "contact_cup_modes": cfg.get("cup_modes", 24),
        "contact_cup_end": {
            "free": "its open end moving radially freely",
            "held": "its open end held round",
            "coupled": "its open end moving radially with the rim's bore",
        }.get(cfg.get("cup_end", "free"), "its open end moving radially freely"),
        "t_contact": comparison_table(run, recs),
        "t_contact_steps": steps_table(recs),
        "t_contact_windup": windup_table(recs),
        "fig_contact_load": fig_load_distribution(recs, colors),
        "fig_contact_per_torque": fig_per_torque(recs),
        "fig_contact_teeth": fig_teeth_in_contact(recs, colors),
        "fig_contact_windup": fig_windup(recs, colors),
    }


def summary_lines(run) -> list[str]:
    """Lines for the report's summary: contact at the rated torque beside the kinematic model,
    or that contact was off."""
    recs = records(run)
    if not recs:
        return [contact_context(run)["contact_off_reason"]]
    parts = []
    for n, r in recs.items():
        if not r.ok:
            parts.append(f"{n} failed ({r.summary.error})")
            continue
        rd, k = r.rated, r.summary.kinematic
        if rd is None:
            parts.append(f"{n}: rated torque not solved")
            continue
        parts.append(
            f"{n} {rd.teeth_drive} teeth (drive), root stress {num(rd.max_root_stress_mpa, '.0f')} MPa "
            f"(kinematic {num(k.max_root_stress_mpa, '.0f')}), wind-up {num(rd.windup_mesh_rim_slope_n_m_per_rad, '.3g')} N m/rad"
        )
    first = next(iter(recs.values())).summary
    return [
        f"Load sharing from contact at the rated torque {num(first.rated_torque_nm, 'g')} N m: "
        + "; ".join(parts)
        + "."
    ]
