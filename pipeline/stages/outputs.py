"""Which files a case's folder holds, from its typed result: each writer below computes a
file's content and :mod:`pipeline.artifacts` writes it (names from there too).

Runs in the case's worker with the solutions still in memory: the place to render
per-case pictures (the 3D stage's are, through ``write_outputs_3d``).
"""

from __future__ import annotations

import time
from pathlib import Path

from pipeline import artifacts
from pipeline.artifacts import (
    CONTACT_DIR,
    CONTACT_JSON,
    CONTACT_TEETH_CSV,
    CONTACT_WINDUP_CSV,
    MESH_MSH,
    RING_ROOT_STRESS_CSV,
    ROOT_STRESS_CSV,
    SOLUTION_VTU,
    STRESS_IMAGES_NPZ,
)


def write_case(
    folder: Path, result, *, pictures_3d: bool = True, fields: str = "finest", compression: str = "none"
) -> dict[str, float]:
    """Every file of one case but metrics.json (``result``: a
    :class:`pipeline.stages.case.CaseResult`); returns the seconds per output stage.
    ``fields`` / ``compression``: the ``[output]`` table (:mod:`pipeline.config_output`):
    ``"none"`` leaves out solution.vtu and mesh.msh.
    """
    from pipeline import export
    from pipeline.fe import outputs as fe_outputs
    from pipeline.fe.stress_images import write_stress_images
    from pipeline.kinematics import write_engagement_outputs

    folder = Path(folder)
    seconds: dict[str, float] = {}

    def timed(name: str, fn, *args, **kw) -> None:
        t0 = time.perf_counter()
        fn(*args, **kw)
        seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - t0

    timed("geometry.outputs", export.write_geometry_outputs, folder, result.geometry, whole_gear=False)
    timed("engagement.outputs", write_engagement_outputs, result.engagement.result, folder)
    res = result.segment.fe2d
    if res is not None:
        fine = res.levels[-1]

        def segment_files() -> None:
            if fields != "none":
                comp = None if compression == "none" else compression
                fe_outputs.write_solution_vtu(folder / SOLUTION_VTU, fine.solution, compression=comp)
                fe_outputs.write_mesh_msh(folder / MESH_MSH, fine.mesh)
            fe_outputs.write_samples_csv(folder / ROOT_STRESS_CSV, fine.samples)
            write_stress_images(
                folder / STRESS_IMAGES_NPZ, fine.solution, res.summary, fine.samples, result.geometry.numbers
            )

        timed("outputs.segment", segment_files)
    if result.ring is not None:
        timed(
            "outputs.ring", fe_outputs.write_samples_csv, folder / RING_ROOT_STRESS_CSV, result.ring.samples
        )
    if result.contact is not None:
        timed("outputs.contact", write_contact, folder / CONTACT_DIR, result.contact)
    if result.fe3d is not None and result.fe3d.result is not None:
        from pipeline.fe3d.outputs import write_outputs_3d

        timed("outputs.fe3d", write_outputs_3d, folder, result.fe3d.result, pictures=pictures_3d)
    return seconds


def write_contact(folder: Path, stage) -> None:
    """A case's ``contact/`` folder (``stage``: a :class:`pipeline.stages.contact.ContactStage`):

    - ``contact_teeth.csv``: one row per torque and flexspline tooth: angle from the major
      axis (ccw, deg), contact force of the tooth (resultant), its drive-flank, coast-flank
      and tip parts [N, whole face width], and its largest root stress [MPa];
    - ``contact_windup.csv``: torque [N m] against output rotation [rad] with and without
      the cup stand-in's twist;
    - ``contact.json``: ``stage.summary()`` (:func:`pipeline.stages.contact.contact_summary`,
      also in metrics.json).
    A failed solve writes only ``contact.json`` with its error.
    """
    folder = artifacts.make_folder(folder)
    if stage.result is not None:
        r = stage.result
        artifacts.write_csv(
            folder / CONTACT_TEETH_CSV,
            ["torque_nm", "tooth", "phi_deg", "force_n", "drive_n", "coast_n", "tip_n", "root_stress_mpa"],
            (
                [
                    f"{s.torque_nm:.10g}",
                    j,
                    f"{r.phi_deg[j]:.10g}",
                    f"{s.tooth_force_n[j]:.10g}",
                    f"{s.drive_force_n[j]:.10g}",
                    f"{s.coast_force_n[j]:.10g}",
                    f"{s.tip_force_n[j]:.10g}",
                    "" if s.root_stress_mpa is None else f"{s.root_stress_mpa[j]:.10g}",
                ]
                for s in r.steps
                for j in range(len(r.phi_deg))
            ),
        )
        wu = r.windup
        artifacts.write_csv(
            folder / CONTACT_WINDUP_CSV,
            ["torque_nm", "rotation_rad", "rotation_mesh_rim_rad"],
            (
                [f"{t:.10g}", f"{a:.10g}", f"{b:.10g}"]
                for t, a, b in zip(wu["torque_nm"], wu["rotation_rad"], wu["rotation_mesh_rad"], strict=True)
            ),
        )
    artifacts.write_json(folder / CONTACT_JSON, stage.summary())
