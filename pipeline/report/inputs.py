"""Inputs and modelling-assumption tables of the report (from resolved_config.json)."""

from __future__ import annotations

import os

from pipeline.report.data import RunData
from pipeline.report.fmt import Table, label, num, value_text

#: What the 2D model leaves out (docs/theory.md sections 1, 4, 6); shown as a list.
OMITTED = (
    "The flexible wave-generator bearing and cam: the bore shape is prescribed (cosine, w0), "
    "so the bearing's partial contact with the bore and its own compliance are not modelled.",
    "The cup (or hat) of the flexspline: the 2D section is the rim of an infinitely long ring; "
    "the coning of a real cup along the face width and the diaphragm are absent.",
    "Circular-spline compliance: the CS is rigid; tooth forces are applied as prescribed "
    "pressures on the flexspline flanks.",
    "Contact nonlinearity: the load share between teeth (sine shape over the engaged teeth) and "
    "the contact point and patch are assumed, not found from a contact solution with backlash.",
    "3D effects: plane stress (or strain) per unit face width; no face-width load distribution, "
    "edge effects or helix/coning.",
    "Residual, thermal and dynamic stresses, friction and wear; the material is linear elastic.",
)

#: :data:`OMITTED` for a 3D-only run (``[fe3d] run_2d = false``): the items on the 2D
#: section's idealisation replaced by the 3D segment's.
OMITTED_3D = (
    OMITTED[0],
    "The cup (or hat) of the flexspline: the 3D segment is a slice of a ring over the face width; "
    "the diaphragm is absent, and coning enters only as the prescribed bore tilt when "
    "fe3d.coning_cup_length_mm is set.",
    OMITTED[2],
    OMITTED[3],
    "Mesh convergence: the 3D segment is solved on one mesh level (no refinement study), so its "
    "stresses carry no error estimate; the tooth load's spread across the face width is prescribed "
    "(fe3d.load_distribution), not found from contact.",
    OMITTED[5],
)


def rim_thickness_mm(run: RunData, case) -> float | None:
    """Rim thickness s the run used (config value or the default 0.01 m Z_f), mm."""
    fe = run.config.get("fe", {})
    if fe.get("rim_thickness_mm") is not None:
        return float(fe["rim_thickness_mm"])
    g = case_config(run, case.name).get("gear", {})
    if "module_mm" in g and "z_flexspline" in g:
        return 0.01 * g["module_mm"] * g["z_flexspline"]
    return None


def w0_mm(run: RunData, case) -> float | None:
    """Radial wave-generator deflection w0 the run used (default w0 = m), mm."""
    fe = run.config.get("fe", {})
    if fe.get("w0_mm") is not None:
        return float(fe["w0_mm"])
    return case_config(run, case.name).get("gear", {}).get("module_mm")


def case_config(run: RunData, name: str) -> dict:
    """The resolved config entry of one case (empty if absent)."""
    for c in run.config.get("cases", []):
        if c.get("name") == name:
            return c
    return {}


def gear_table(run: RunData) -> Table:
    """Gear data per case: m, Z_f, Z_c, ratio, pitch diameter, rim thickness, w0."""
    t = Table(
        "Gear data per case (w0 and s as used by the run: defaults w0 = m, s = 0.01 m Z_f).",
        [
            "case",
            "family",
            "module m [mm]",
            "Z_f [-]",
            "Z_c [-]",
            "ratio i = Z_f/(Z_c - Z_f) [-]",
            "pitch diameter m Z_f [mm]",
            "rim thickness s [mm]",
            "WG deflection w0 [mm]",
        ],
        tid="tab-gear",
    )
    for case in run.cases:
        g = case_config(run, case.name).get("gear", {})
        m, zf, zc = g.get("module_mm"), g.get("z_flexspline"), g.get("z_circular")
        ratio = zf / (zc - zf) if zf and zc and zc != zf else None
        t.rows.append(
            [
                case.name,
                case.family,
                num(m, ".4g"),
                num(zf, ".0f"),
                num(zc, ".0f"),
                num(ratio, ".4g"),
                num(m * zf if m and zf else None, ".4g"),
                num(rim_thickness_mm(run, case), ".4g"),
                num(w0_mm(run, case), ".4g"),
            ]
        )
    return t


_FE_ROWS = (
    ("plane", "2D idealisation (plane stress / strain)"),
    ("generator", "wave-generator model"),
    ("youngs_modulus_mpa", "Young's modulus E"),
    ("poisson_ratio", "Poisson ratio nu"),
    ("torque_nm", "output torque T"),
    ("face_width_mm", "face width b"),
    ("engaged_teeth", "engaged teeth per zone (sine share, two zones)"),
    ("zone_offset_deg", "engagement zone offset from the major axis"),
    ("position_deg", "central tooth angle from the WG major axis"),
    ("contact_radius_mm", "contact radius of the tooth load (default: pitch radius)"),
    ("patch_width_coef", "contact patch width / m"),
    ("teeth", "teeth in the FE segment"),
    ("size_factor", "element size factor of the coarsest level (x the sizing rules)"),
    ("levels", "refinement levels (coarse to fine)"),
    ("fillet_factor", "fillet element size / local fillet radius"),
    ("floor_coef", "smallest element size / m"),
    ("boundary_coef", "boundary element size / m"),
    ("backend", "linear solver backend"),
)


def fe_table(run: RunData) -> Table:
    """FE settings of the run, one row per setting with its unit."""
    fe = run.config.get("fe", {})
    t = Table(
        "FE model settings (resolved config).", ["setting", "config key", "value", "unit"], tid="tab-fe"
    )
    known = dict(_FE_ROWS)
    for key in [k for k, _ in _FE_ROWS if k in fe] + [k for k in fe if k not in known]:
        unit = label(key).rsplit("[", 1)[1].rstrip("]")
        t.rows.append([known.get(key, key.replace("_", " ")), key, value_text(fe[key]), unit])
    gen = run.config.get("generation", {})
    for key, value in gen.items():
        t.rows.append([f"generation check: {key.replace('_', ' ')}", key, value_text(value), "-"])
    return t


def profile_table(run: RunData) -> Table:
    """Tool-profile inputs per case (union of the families' config keys)."""
    profiles = {c.name: case_config(run, c.name).get("profile", {}) for c in run.cases}
    keys = list(dict.fromkeys(k for p in profiles.values() for k in p if k != "family"))
    t = Table(
        "Tool (basic rack) inputs per case; 'default' = the family's standard value, '·' = not a "
        "parameter of that family. Coefficients are multiples of m.",
        ["case", "family", *(label(k) for k in keys)],
        tid="tab-profile-inputs",
    )
    for case in run.cases:
        p = profiles[case.name]
        t.rows.append([case.name, case.family, *(value_text(p[k]) if k in p else "·" for k in keys)])
    return t


_GEOMETRY = (
    ("tip_radius_mm", ".5g"),
    ("pitch_radius_mm", ".5g"),
    ("root_radius_mm", ".5g"),
    ("tooth_height_mm", ".4g"),
    ("thickness_pitch_mm", ".4g"),
    ("thickness_root_circle_mm", ".4g"),
    ("min_fillet_radius_mm", ".3g"),
    ("lewis_Y", ".4g"),
    ("iso_YFa", ".4g"),
    ("iso_YSa", ".4g"),
    ("iso_rhoF_mm", ".3g"),
    ("iso_qs", ".3g"),
)


def geometry_table(run: RunData) -> Table:
    """Generated flexspline tooth numbers per case (profile.json)."""
    head = ["case", *(label(k) for k, _ in _GEOMETRY), "smallest-radius segment", "undercut"]
    head[head.index("lewis Y [-]")] = "Lewis Y, load at tip [-]"
    head[head.index("iso YFa [-]")] = "ISO Y_Fa [-]"
    head[head.index("iso YSa [-]")] = "ISO Y_Sa [-]"
    head[head.index("iso rhoF [mm]")] = "ISO rho_F at 30° [mm]"
    head[head.index("iso qs [-]")] = "ISO q_s [-]"
    t = Table(
        "Generated flexspline teeth (profile.json). Lewis and ISO factors with the load at the tip; "
        "q_s = s_Fn / (2 rho_F) is inside ISO's validity range 1 <= q_s < 8 only where marked.",
        head,
        tid="tab-geometry",
    )
    for case in run.cases:
        p = case.geometry
        if p is None:
            t.rows.append([case.name, *(["–"] * (len(head) - 1))])
            continue
        cells = [case.name, *(num(getattr(p, k), spec) for k, spec in _GEOMETRY)]
        if not p.iso_qs_in_range:
            i = 1 + [k for k, _ in _GEOMETRY].index("iso_qs")
            cells[i] = f"{cells[i]} (out of range)"
        cells.append(str(p.min_fillet_segment))
        cells.append(
            f"yes, {100 * p.undercut.lost_flank_fraction:.1f} % of flank" if p.undercut.present else "no"
        )
        t.rows.append(cells)
    return t


def run_status(manifest: dict) -> str:
    """The run's status as the report shows it: a report built during the run (status
    "writing report", manifest written by this process) shows the cases' outcome, final by
    then; the same status read by another process (``report DIR``) means the run died
    while writing its report."""
    status = manifest.get("status", "unknown")
    if status == "writing report":
        cases = manifest.get("cases_status", "completed")
        if manifest.get("pid") == os.getpid():
            return cases
        return f"ended while writing the report (cases {cases}; no end time recorded)"
    return status


def versions_table(run: RunData) -> Table:
    """Software versions and run bookkeeping from manifest.json."""
    man = run.manifest
    t = Table("Run record (manifest.json).", ["item", "value"], tid="tab-manifest")
    for key in ("config", "name", "start_utc", "end_utc"):
        if key in man:
            t.rows.append([key.replace("_", " "), str(man[key])])
    status = run_status(man) if man.get("status") else None  # during `run`: the cases' outcome
    if status:
        t.rows.append(["status", str(status)])
    if "wall_time_s" in man:
        t.rows.append(["wall time [s]", num(man["wall_time_s"], ".1f")])
    elif "cases_wall_time_s" in man:
        t.rows.append(["wall time of the cases [s]", num(man["cases_wall_time_s"], ".1f")])
    if "jobs" in man:
        t.rows.append(["cases run at once (--jobs)", str(man["jobs"])])
    stages = man.get("stage_times_s") or {}
    if stages:
        from pipeline.timing import solver_seconds

        work = sum(stages.values())
        solver = solver_seconds(stages)
        parts: dict[str, float] = {}
        for k, v in stages.items():
            parts[k.split(".")[0]] = parts.get(k.split(".")[0], 0.0) + v
        split = ", ".join(
            f"{k} {v:.1f}" for k, v in sorted(parts.items(), key=lambda kv: -kv[1]) if v >= 0.05
        )
        t.rows.append(["time by stage [s] (summed over cases)", split])
        t.rows.append(
            [
                "assembly + solve [s] (share of the stage times)",
                f"{solver:.1f} ({100 * solver / max(work, 1e-9):.0f} %)",
            ]
        )
    if man.get("failed_cases"):
        t.rows.append(["failed cases", ", ".join(man["failed_cases"])])
    for pkg, ver in (man.get("versions") or {}).items():
        t.rows.append([f"version: {pkg}", str(ver)])
    return t
