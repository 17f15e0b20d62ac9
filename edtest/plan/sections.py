"""The sections of a test plan (and of a vehicle file), as strict pydantic models.

Every key carries its unit (``curb_mass_kg``, ``max_power_kw``, ``soc_threshold_pct``); unknown
keys are errors. Physical values have no defaults: a plan states each one (the shipped plans say
where each comes from). :mod:`edtest.plan.setup` turns these into the plain SI dataclasses of
:mod:`edtest.params`.
"""

from __future__ import annotations

import dataclasses
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, create_model, field_validator, model_validator

from edtest.constants import G_STANDARD_MPS2
from edtest.params import (
    BenchDelays,
    DynoDriveParams,
    DynoParams,
    EdsLossParams,
    SensorParams,
    ShaftParams,
)
from edtest.plan.ranges import check_plausible

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Fraction = Annotated[float, Field(gt=0, le=1)]
Percent = Annotated[float, Field(ge=0, le=100)]
Range2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$", max_length=64)]


class Section(BaseModel):
    """Base of every plan section: strict types, unknown keys are errors, every number finite
    and inside its key's plausible range (:mod:`edtest.plan.ranges`)."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _plausible(cls, value: object, info: ValidationInfo) -> object:
        return check_plausible(info.field_name or "", value)


def _increasing(values: list[float], what: str) -> None:
    if any(b <= a for a, b in zip(values, values[1:], strict=False)):
        raise ValueError(f"{what} must increase strictly, got {values}")


def _range(values: list[float], what: str) -> None:
    if not values[0] < values[1]:
        raise ValueError(f"{what} must be [low, high] with low < high, got {values}")


# --- vehicle --------------------------------------------------------------------------------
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


# --- drive system under test -------------------------------------------------------------
class ThermalModel(Section):
    """Lumped first-order thermal model of winding and inverter, cooled to the coolant."""

    winding_heat_capacity_j_per_k: Positive
    winding_thermal_resistance_k_per_w: Positive
    inverter_heat_capacity_j_per_k: Positive
    inverter_thermal_resistance_k_per_w: Positive
    inverter_loss_share: Annotated[float, Field(ge=0, le=1)] = Field(
        description="share of the map's losses dissipated in the inverter")
    coolant_temp_c: float
    initial_temp_c: float


class EdsModel(Section):
    """The electric drive system under test (motor controller + motor)."""

    name: str
    max_torque_nm: Positive
    max_power_kw: Positive
    max_speed_rpm: Positive
    max_regen_torque_nm: NonNegative
    max_regen_power_kw: NonNegative
    mass_kg: Positive = Field(description="EDS mass, for torque density (Table 3)")
    rotor_inertia_kgm2: Positive
    torque_t90_ms: Positive = Field(description="t90 of a torque step, ms (Table 3: 50-80)")
    efficiency_map_file: str = Field(
        description="efficiency map CSV, relative to this file, or package:data/... for a "
                    "map shipped with edtest")
    peak_efficiency_pct: Annotated[float, Field(gt=0, le=100)] | None = Field(
        None, description="scale the map so that its peak is this (Table 3), %")
    torque_constant_nm_per_a: Positive = Field(description="phase current I = |T| / k_T")
    winding_resistance_ohm: Positive = Field(description="winding resistance per phase, ohm")
    thermal: ThermalModel


# --- battery simulator --------------------------------------------------------------------
class OcvModel(Section):
    """Open-circuit voltage against SOC, linear between points."""

    soc_pct: Annotated[list[Percent], Field(min_length=2)]
    voltage_v: Annotated[list[Positive], Field(min_length=2)]
    source: str = ""

    @model_validator(mode="after")
    def _table(self) -> OcvModel:
        if len(self.soc_pct) != len(self.voltage_v):
            raise ValueError(f"soc_pct has {len(self.soc_pct)} points but voltage_v has "
                             f"{len(self.voltage_v)}")
        _increasing(self.soc_pct, "soc_pct")
        if any(b < a for a, b in zip(self.voltage_v, self.voltage_v[1:], strict=False)):
            raise ValueError("voltage_v must not fall as SOC rises")
        return self


class PackThermalModel(Section):
    """Lumped pack temperature: C dT/dt = I^2 R0 + RC losses - (T - T_ambient) / R."""

    heat_capacity_j_per_k: Positive
    thermal_resistance_k_per_w: Positive
    ambient_temp_c: float
    initial_temp_c: float


class TheveninModel(Section):
    """Thevenin battery: OCV(SOC, T) and R0(SOC, T) tables, 1-3 RC pairs over SOC (fit-battery)."""

    soc_pct: Annotated[list[Percent], Field(min_length=1)]
    temp_c: Annotated[list[float], Field(min_length=1)] = Field(
        description="temperature grid of ocv_v and r0_ohm, degC")
    ocv_v: list[list[Positive]] | None = Field(
        None, description="OCV[soc][temp], V (default: battery.ocv)")
    r0_ohm: list[list[NonNegative]] = Field(description="R0[soc][temp], ohm")
    r_ohm: list[Annotated[list[NonNegative], Field(min_length=1, max_length=3)]] = Field(
        description="R of each RC pair [soc][pair], ohm")
    tau_s: list[Annotated[list[Positive], Field(min_length=1, max_length=3)]] = Field(
        description="time constant of each RC pair [soc][pair], s")
    thermal: PackThermalModel | None = None

    @model_validator(mode="after")
    def _shapes(self) -> TheveninModel:
        _increasing(self.soc_pct, "soc_pct")
        _increasing(self.temp_c, "temp_c")
        n, m = len(self.soc_pct), len(self.temp_c)
        tables = {"r0_ohm": self.r0_ohm, "ocv_v": self.ocv_v}
        for name, table in tables.items():
            if table is not None and (len(table) != n or any(len(row) != m for row in table)):
                raise ValueError(f"{name} must have {n} rows (soc_pct) of {m} values (temp_c)")
        pairs = len(self.r_ohm[0]) if self.r_ohm else 0
        for name, table in {"r_ohm": self.r_ohm, "tau_s": self.tau_s}.items():
            if len(table) != n or any(len(row) != pairs for row in table):
                raise ValueError(f"{name} must have {n} rows (soc_pct) of {pairs} values (pairs)")
        return self


class BatteryModel(Section):
    """The traction battery the battery simulator emulates."""

    capacity_kwh: Positive = Field(description="E_a, kWh (Table 1: 200)")
    ocv: OcvModel
    resistance_ohm: NonNegative = Field(description="pack DC resistance, ohm")
    max_discharge_current_a: Positive
    max_charge_current_a: NonNegative
    charge_taper_start_soc_pct: Annotated[float, Field(gt=0, le=100)] = Field(
        description="the charge limit tapers linearly from here to 0 at 100 % SOC")
    initial_soc_pct: Annotated[float, Field(gt=0, le=100)]
    min_voltage_v: Positive
    max_voltage_v: Positive
    model: str = Field("rint", description="battery model the control system runs: rint, "
                       "thevenin or an installed plug-in (edtest plugins)")
    thevenin: TheveninModel | None = None
    soc_basis: Literal["terminal", "internal", "coulomb"] = Field(
        "terminal", description="what SOC counts: 'terminal' energy U*I (the paper), "
        "'internal' energy OCV*I (the pack's I^2 R loss comes off the SOC), 'coulomb' charge I "
        "(Q = E_a / mean OCV), as battery simulators and BMSs count")

    @model_validator(mode="after")
    def _model(self) -> BatteryModel:
        from edtest.plant.battery_models import MODEL_THEVENIN, battery_model

        try:
            spec = battery_model(self.model)
        except KeyError as error:
            raise ValueError(str(error).strip("'\"")) from None
        if spec.code == MODEL_THEVENIN and self.thevenin is None:
            raise ValueError(f"model {self.model} needs the thevenin tables (battery.thevenin)")
        return self

    @model_validator(mode="after")
    def _window(self) -> BatteryModel:
        if self.min_voltage_v >= self.max_voltage_v:
            raise ValueError(f"min_voltage_v ({self.min_voltage_v:g} V) must be below "
                             f"max_voltage_v ({self.max_voltage_v:g} V)")
        return self


# --- cycle, control, plant, termination, limits --------------------------------------------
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


def section_of(cls: type, name: str, **extra: Any) -> Any:  # a pydantic model class, built at runtime
    """The plan section of a parameter dataclass: one key per field declared with ``plan_key``.

    Key, type, bounds, description and whether the key may be left out all come from the field
    (:func:`edtest.params.plan_key`), so a new parameter is one field in :mod:`edtest.params`.
    ``extra`` adds keys of the section's own (pydantic ``(type, default)`` pairs).
    """
    keys: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        spec = f.metadata.get("plan")
        if spec is None:
            continue
        bounds = {k: v for k, v in spec.items() if k in ("gt", "ge", "lt", "le")}
        kind = {"float": float, "int": int}[f.type if isinstance(f.type, str) else f.type.__name__]
        info = Field(description=spec["doc"] or None, **bounds)
        default = f.default if spec["optional"] else ...
        keys[f.name] = (Annotated[kind, info], default)
    keys.update(extra)
    return create_model(name, __base__=Section, __doc__=cls.__doc__, **keys)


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


# --- reference data, report, comparison -----------------------------------------------------
class OperatingPointModel(Section):
    """A named operating region: motor speed and torque ranges (negative torque = regen)."""

    name: Name
    label: str = Field("", description="as the report prints it, e.g. 'Low Speed, High Torque'")
    speed_rpm: Range2
    torque_nm: Range2

    @model_validator(mode="after")
    def _ranges(self) -> OperatingPointModel:
        _range(self.speed_rpm, "speed_rpm")
        _range(self.torque_nm, "torque_nm")
        if self.speed_rpm[0] < 0:
            raise ValueError(f"speed_rpm must be >= 0, got {self.speed_rpm}")
        if self.torque_nm[0] < 0 < self.torque_nm[1]:
            raise ValueError(f"torque_nm must lie on one side of 0 (motoring >= 0, regen <= 0), "
                             f"got {self.torque_nm}")
        return self


class RoadTestRowModel(Section):
    """One row of the road-test table: an operating point and its road-test efficiency."""

    point: str
    efficiency_pct: Annotated[float, Field(gt=0, le=100)]


class RoadTestModel(Section):
    """Road-test reference values (paper Table 2), compared with the bench by efficiency_points."""

    source: str
    rows: Annotated[list[RoadTestRowModel], Field(min_length=1)]


class ReportModel(Section):
    """What the run folder holds."""

    name: Name | None = Field(None, description="run folder stem (default: the plan file name)")
    html: bool = True
    pdf: bool = True
    mdf4: bool = True
    parquet: bool = True
    zoom_window_s: Range2 | None = Field(None, description="[start, end] of the zoomed plot, s")

    @field_validator("html", "mdf4", "parquet", mode="after")
    @classmethod
    def _always_written(cls, value: bool) -> bool:
        if not value:  # never silently ignored: the run folder always keeps the data
            raise ValueError("expected true: the run folder always holds report.html, "
                             "signals.mf4 and signals.parquet (only pdf can be switched off)")
        return value


class SystemModel(Section):
    """One drive system of a comparison plan: the plan's ``eds`` (and ``control``) with these
    keys changed, e.g. its own peak efficiency, t90 and mass, and the latency estimate for it."""

    name: Name
    label: str = ""
    eds: EdsModel
    control: ControlModel
