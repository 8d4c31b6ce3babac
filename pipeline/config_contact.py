"""The ``[contact]`` config table (pipeline.contact): load sharing from contact in the whole ring."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class ContactConfig(BaseModel):
    """Whole-ring contact model (2D, rigid circular spline, rigid cam, cup springs).

    Torques are output torques [N m], positive loading the drive flanks; the solve
    always starts from the no-load state (torque 0), which is added if missing.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    enabled: bool = False
    torques_nm: tuple[float, ...] = Field((0.0, 54.0, 108.0, 216.0), min_length=1, max_length=20)
    circular_spline: Literal["rigid", "elastic"] = Field(
        "rigid", description="rigid and fixed, or elastic (P2 ring mesh) held on its outer circle"
    )
    cs_outer_radius_mm: float | None = Field(None, gt=0, le=1e4, description="elastic CS outer radius")
    cs_outer_radius_coef: float = Field(
        1.2, gt=1.0, le=3.0, description="default elastic CS outer radius / CS root radius"
    )
    cs_youngs_modulus_mpa: float | None = Field(
        None, gt=0, le=1e10, description="elastic CS; default the FS's"
    )
    cs_tooth_size_coef: float = Field(
        0.125, gt=0.01, le=1.0, description="elastic CS element size on its teeth / m"
    )
    bore: Literal["cam", "radial", "prescribed"] = Field(
        "cam",
        description="rigid cam in unilateral contact, radial-only prescribed bore, or today's full Kirchhoff bore",
    )
    cam: Literal["cosine", "elliptical"] = "cosine"
    cam_interference_mm: float = Field(0.0, ge=0.0, le=1.0, description="uniform radial oversize of the cam")
    cup_length_mm: float | None = Field(None, gt=0, le=1e4, description="default 0.8 x FS pitch diameter")
    cup_wall_mm: float | None = Field(None, gt=0, le=100, description="default the rim thickness")
    cup_stiffness_factor: float = Field(1.0, gt=0, le=1e4, description="multiplies the thin-tube stiffness")
    cup_model: Literal["uniform", "modal"] = Field(
        "uniform",
        description="uniform: one line stiffness for every tangential bore pattern (the thin tube's twist); "
        "modal: each wave number n <= cup_modes its own, from an FE model of the cup wall per wave number",
    )
    cup_modes: int = Field(24, ge=2, le=64, description="highest wave number of the modal cup")
    cup_end: Literal["free", "held", "coupled"] = Field(
        "free",
        description="modal cup: its open end free to move radially (the rim sets its shape), held round (an "
        "upper bound), or coupled (it moves radially with the bore: radial-tangential edge stiffness per wave number)",
    )
    search_distance_coef: float = Field(
        0.04,
        gt=0,
        le=2,
        description="tooth nodes nearer the CS than this x m are candidates (rows); a cost, not a result, setting",
    )
    roi_teeth: int = Field(5, ge=1, le=3000, description="fine-meshed teeth round the major axis")
    coarse_factor: float = Field(2.0, ge=1, le=8, description="element size factor of the other teeth")
    max_iterations: int = Field(40, ge=1, le=500, description="active-set iterations per linearisation")
    max_outer: int = Field(8, ge=1, le=50, description="re-linearisations (pairing re-searched) per torque")
    relax_ratio: float = Field(
        0.5,
        gt=0,
        le=1.0,
        description="re-linearise about the mean of reference and solution when the force change shrinks by less than this",
    )
    force_rtol: float = Field(
        1e-4, gt=0, le=0.1, description="converged: largest contact force change / largest force"
    )
    solver: Literal["condensed", "factorize"] = Field(
        "condensed",
        description="condensed: the ring factorised once, contact rows on its compliance; factorize: one factorisation per active-set iteration",
    )
    gap_tol_mm: float = Field(1e-9, gt=0, le=1e-3, description="penetration tolerated on an inactive node")

    @model_validator(mode="after")
    def _elastic_needs_condensed(self) -> ContactConfig:
        if self.circular_spline == "elastic" and self.solver != "condensed":
            raise ValueError(
                f"circular_spline = 'elastic' needs solver = 'condensed' (got solver = {self.solver!r}): "
                "the per-iteration factorisation handles rigid masters only"
            )
        return self

    @model_validator(mode="after")
    def _modal_cup_needs_condensed(self) -> ContactConfig:
        if self.cup_model == "modal" and (self.solver != "condensed" or self.bore == "prescribed"):
            raise ValueError(
                f"cup_model = 'modal' needs solver = 'condensed' and a cam or radial bore (got solver = "
                f"{self.solver!r}, bore = {self.bore!r}): its springs couple every bore node"
            )
        if self.cup_end == "coupled" and self.cup_model != "modal":
            raise ValueError(
                f"cup_end = 'coupled' needs cup_model = 'modal' (got {self.cup_model!r}): it is the modal cup's "
                "radial-tangential edge stiffness"
            )
        return self

    @field_validator("torques_nm")
    @classmethod
    def _torques(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        bad = [t for t in v if not -1e5 <= t <= 1e5]
        if bad:
            raise ValueError(f"torques {bad} outside [-1e5, 1e5] N m")
        if len(set(v)) != len(v):
            raise ValueError(f"torques_nm {list(v)} has repeated values")
        return v
