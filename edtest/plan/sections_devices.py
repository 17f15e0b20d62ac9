"""The device sections of a plan: the drive system under test (EDS, its thermal model) and the
battery simulator (OCV, Thevenin tables, pack thermal model).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from edtest.plan.sections import (
    NonNegative,
    Percent,
    Positive,
    Section,
    _increasing,
)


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
