"""The sections that say how a plan runs: cycle, control, plant (the simulated bench), termination,
limits and the torque step.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from edtest.params import BenchDelays, DynoParams
from edtest.params_plant import DynoDriveParams, EdsLossParams, SensorParams, ShaftParams
from edtest.plan.sections import (
    NonNegative,
    Positive,
    Section,
    section_of,
)


class CycleModel(Section):
    """The driving cycle: a built-in name or a CSV file of your own."""

    name: str | None = Field(None, description="built-in cycle: CCBC, C-WTVC, NEDC, ...")
    path: str | None = Field(None, description="CSV (time_s, speed) relative to the plan")
    speed_unit: Literal["kmh", "mps"] = Field("kmh", description="speed unit of a CSV cycle")
    vehicle_class: str | None = Field(
        None, description="vehicle class for segment weighting (C-WTVC), e.g. heavy_truck")

    @model_validator(mode="after")
    def _one_source(self) -> CycleModel:
        if (self.name is None) == (self.path is None):
            raise ValueError("give exactly one of name (built-in cycle) or path (CSV file)")
        return self


class ControlModel(Section):
    """The control system's controller and its own latency estimates."""

    mode: Literal["preview", "none"]
    step_s: Annotated[float, Field(gt=0, le=1)] = Field(description="control step, s")
    latency: Literal["given", "identify"] = Field(
        "given", description="'identify': measure both latencies on the bench before the cycles "
        "(edtest.run.identify) instead of giving speed_latency_s / torque_latency_s")
    identify_s: Positive = Field(300.0, description="excitation for 'identify': the cycle's "
                                 "first seconds without preview, s")
    speed_latency_s: NonNegative | None = Field(
        None, description="estimated speed-path loop latency, s (latency: given)")
    torque_latency_s: NonNegative | None = Field(
        None, description="estimated torque-path loop latency, s (latency: given)")
    speed_feedback_gain: NonNegative
    torque_feedback_gain: NonNegative
    compare_without_preview: bool = Field(
        False, description="also drive one cycle with controller 'none' on the same bench, for "
        "the report's preview-against-no-preview figure and figures (one more cycle of bench time)")

    @model_validator(mode="after")
    def _latency_source(self) -> ControlModel:
        given = [self.speed_latency_s is not None, self.torque_latency_s is not None]
        if self.latency == "given" and not all(given):
            raise ValueError("give speed_latency_s and torque_latency_s, or latency: identify")
        if self.latency == "identify" and any(given):
            raise ValueError("latency: identify measures speed_latency_s and torque_latency_s; "
                             "leave them out (or use latency: given)")
        return self


class DynoModel(section_of(DynoParams, "DynoModel")):  # type: ignore[misc]
    """Dynamometer system: frequency converter + dynamometer + reduction gearbox (DynoParams)."""

#: The simulated plant's own (true) delays (BenchDelays) and the dynamometer; sim bench only.
#: The realistic plant's parts (plant.model: realistic; edtest.plant.realistic).
DynoDriveModel = section_of(DynoDriveParams, "DynoDriveModel")
ShaftModel = section_of(ShaftParams, "ShaftModel")
SensorsModel = section_of(SensorParams, "SensorsModel")
EdsLossesModel = section_of(EdsLossParams, "EdsLossesModel")
PlantModel = section_of(
    BenchDelays, "PlantModel", dyno=(DynoModel, ...),
    model=(Literal["ideal", "realistic"], Field(
        "realistic", description="'realistic': PI dyno loop, two-mass shaft, sensors, EDS ripple "
        "and no-load losses (edtest.plant.realistic); 'ideal': exact first-order loops")),
    substep_s=(Annotated[float, Field(gt=0, le=0.01)], Field(
        0.001, description="sub-step of the realistic plant's mechanics and sensors, s")),
    drive=(DynoDriveModel, Field(default_factory=DynoDriveModel)),
    shaft=(ShaftModel, Field(default_factory=ShaftModel)),
    sensors=(SensorsModel, Field(default_factory=SensorsModel)),
    eds_losses=(EdsLossesModel, Field(default_factory=EdsLossesModel)))


class TerminationModel(Section):
    """When the test ends, whichever comes first: SOC threshold, cycle count, time, or the
    standard break-off criteria (trace lost for a set time, a distance, a stop request)."""

    soc_threshold_pct: Annotated[float, Field(ge=0, lt=100)]
    max_cycles: Annotated[int, Field(ge=1)] | None = None
    max_time_s: Positive | None = None
    trace_tolerance_kmh: Positive = 2.0
    trace_lost_after_s: Positive | None = None
    max_distance_km: Positive | None = None
    stop_on_request: bool = True


class LimitsModel(Section):
    """The limit monitor: any violation stops the run safely."""

    max_speed_rpm: Positive
    max_torque_nm: Positive
    max_current_a: Positive
    min_voltage_v: Positive
    max_winding_temp_c: float
    max_inverter_temp_c: float
    feedback_timeout_s: Positive
    standstill_rpm: Annotated[float, Field(gt=0, le=200)] = Field(
        default=20.0, description="the safe stop ends at |measured speed| <= this, rpm")
    feedback_period_tolerance_pct: Positive = Field(
        20.0, description="CAN bench: each feedback message's mean period over 1 s within this "
                          "much of its cycle time, % (docs/can.md E5)")


class TorqueStepModel(Section):
    """A torque step run before the cycles, for the torque_response check."""

    speed_rpm: NonNegative
    from_torque_nm: float
    to_torque_nm: float
    hold_s: Positive

    @model_validator(mode="after")
    def _a_step(self) -> TorqueStepModel:
        if self.from_torque_nm == self.to_torque_nm:
            raise ValueError("from_torque_nm and to_torque_nm are equal: no step")
        return self
