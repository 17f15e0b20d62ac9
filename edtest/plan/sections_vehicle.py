"""The vehicle sections of a plan (and of a vehicle file): the vehicle, its grade profile and
the cycle-to-demand conversion.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from edtest.constants import G_STANDARD_MPS2
from edtest.plan.sections import (
    Fraction,
    NonNegative,
    Positive,
    Section,
    _increasing,
)


class CoastdownModel(Section):
    """Road load from a coastdown test, F = F0 + F1 V + F2 V^2 (V in km/h); replaces f, C_D A."""

    f0_n: NonNegative
    f1_n_per_kmh: float
    f2_n_per_kmh2: NonNegative


class VehicleModel(Section):
    """The vehicle (paper Table 1)."""

    name: str
    curb_mass_kg: Positive = Field(description="curb mass m_a, kg")
    payload_kg: NonNegative = Field(description="payload mass m_z, kg")
    final_drive_ratio: Positive = Field(description="overall transmission ratio i0")
    wheel_radius_m: Positive = Field(description="tyre rolling radius r, m")
    drag_coefficient: NonNegative = Field(description="aerodynamic drag coefficient C_D")
    frontal_area_m2: Positive = Field(description="frontal area A, m^2")
    rolling_resistance: Annotated[float, Field(ge=0, lt=1)] = Field(
        description="rolling resistance coefficient f")
    gravity_mps2: Positive = Field(G_STANDARD_MPS2, description="gravitational acceleration g")
    coastdown: CoastdownModel | None = None
    source: str = Field("", description="where these values come from (free text)")


class GradeProfileModel(Section):
    """Road grade over distance from the cycle start, linear between points."""

    distance_m: Annotated[list[NonNegative], Field(min_length=1)]
    grade_pct: Annotated[list[Annotated[float, Field(ge=-100, le=100)]], Field(min_length=1)]

    @model_validator(mode="after")
    def _same_length(self) -> GradeProfileModel:
        if len(self.distance_m) != len(self.grade_pct):
            raise ValueError(f"distance_m has {len(self.distance_m)} points but grade_pct has "
                             f"{len(self.grade_pct)}")
        _increasing(self.distance_m, "distance_m")
        return self


class ConversionModel(Section):
    """Cycle-to-demand conversion: the regen rule and the driveline values it uses."""

    regen_rule: Literal["paper", "physical"] = Field(
        description="paper: T = -T_k whenever V falls; physical: torque follows the road load")
    regen_torque_nm: NonNegative = Field(description="T_k, the paper rule's preset regen torque")
    regen_fade_speed_kmh: NonNegative = Field(
        description="physical rule: regen fades to 0 below this vehicle speed, km/h")
    driveline_efficiency: Fraction = Field(description="eta_T, transmission efficiency (0..1]")
    rotating_mass_factor: Annotated[float, Field(ge=1)] = Field(description="delta (>= 1)")
    grade_pct: Annotated[float, Field(ge=-100, le=100)] | None = Field(
        None, description="constant road grade, % (rise/run)")
    grade_profile: GradeProfileModel | None = None

    @model_validator(mode="after")
    def _one_grade(self) -> ConversionModel:
        if (self.grade_pct is None) == (self.grade_profile is None):
            raise ValueError("give exactly one of grade_pct (constant) or grade_profile")
        return self
