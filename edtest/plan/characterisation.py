"""The ``kind: characterisation`` plan: a GB/T 18488-style steady-state sweep of the EDS.

One schema with the cycle plans: the same loader (vehicle file underneath, file paths, checks,
file:line errors), the same strict sections for the EDS, the simulated plant and the limits, and
these sections of its own (see ``testplans/bus_eds_map.yaml``)::

    kind: characterisation
    vehicle: vehicles/ccbc_bus.yaml     # brings the EDS under test (and its declared map)
    control: {step_s: 0.01}
    plant: {...}                        # the simulated bench, as in a cycle plan
    limits: {...}
    characterisation:
      instruments: {...}                # accuracies of the torque flange, speed, U and I sensors
      bsim: {...}                       # the battery simulator's current limits
      map: {...}                        # the efficiency-map sweep (grid, order, settle, window)
      thermal: {...}                    # preconditioning and cool-down pauses
      external: {...}                   # peak torque / power over speed, short duration
      continuous: {...}                 # the 30-minute continuous power (ECE R85 style)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, SerializeAsAny, model_validator

from edtest.characterise.setup import voltage_source
from edtest.checks.registry import CheckParams
from edtest.params import ControlParams, Termination, TestSetup
from edtest.plan.model import PlanBase
from edtest.plan.sections import NonNegative, Percent, Positive, Section, _increasing
from edtest.plan.sections_devices import BatteryModel, EdsModel
from edtest.plan.sections_reference import ReportModel
from edtest.plan.sections_run import LimitsModel, PlantModel
from edtest.plan.sections_vehicle import ConversionModel, VehicleModel
from edtest.plan.setup import (
    bench_plant_params,
    delay_params,
    dyno_params,
    eds_params,
    limit_params,
)

Fraction1 = Annotated[float, Field(ge=-1, le=1)]


class InstrumentsModel(Section):
    """Accuracy of the measuring chain, as its data sheets give it (bounds, not 1-sigma).

    Each bound is taken as a rectangular distribution (standard uncertainty = bound / sqrt 3).
    """

    torque_pct_of_reading: NonNegative = Field(description="torque flange, % of reading")
    torque_pct_of_full_scale: NonNegative = Field(description="torque flange, % of full scale")
    torque_full_scale_nm: Positive
    speed_rpm: NonNegative = Field(description="speed sensor, absolute bound, rpm")
    voltage_pct_of_reading: NonNegative = Field(description="DC voltage, % of reading")
    current_pct_of_reading: NonNegative = Field(description="DC current, % of reading")
    current_offset_a: NonNegative = Field(0.0, description="DC current, absolute bound, A")
    coverage_factor: Positive = Field(2.0, description="k of the expanded uncertainty (2: ~95 %)")


class BsimModel(Section):
    """The battery simulator in voltage mode: its set-point comes from the sweep, these limits."""

    max_discharge_current_a: Positive
    max_charge_current_a: Positive


class TorqueGridModel(Section):
    """Torques of the grid: absolute (N*m) or as fractions of the envelope at each speed."""

    torques_nm: list[float] | None = Field(
        None, description="absolute torques, N*m (negative: generating); points beyond the "
                          "envelope are skipped and listed")
    fractions: list[Fraction1] | None = Field(
        None, description="fractions of the envelope at each speed: +1 peak motoring torque, "
                          "-1 peak generating torque")

    @model_validator(mode="after")
    def _one(self) -> TorqueGridModel:
        if (self.torques_nm is None) == (self.fractions is None):
            raise ValueError("give exactly one of torques_nm or fractions")
        values = self.torques_nm if self.torques_nm is not None else self.fractions
        assert values is not None
        if not values:
            raise ValueError("expected at least one torque")
        _increasing(sorted(values), "torques (no duplicates)")
        return self


class SettleModel(Section):
    """A point is settled when, over the last ``window_s``, every drift is below its limit."""

    window_s: Positive
    max_speed_change_rpm: Positive = Field(description="max - min of speed over the window")
    max_torque_change_nm: Positive = Field(description="max - min of torque over the window")
    max_dc_power_change_kw: Positive = Field(description="max - min of U*I over the window")
    max_winding_temp_change_k: Positive = Field(description="|last - first| winding temperature")
    timeout_s: Positive = Field(description="a point not settled by then is reported, not used")


class MapSweepModel(Section):
    """The efficiency-map sweep: voltages x speeds x torques, by speed, serpentine in torque."""

    dc_voltages_v: Annotated[list[Positive], Field(min_length=1)] = Field(
        description="battery simulator voltage set-points; one map per voltage")
    speeds_rpm: Annotated[list[Positive], Field(min_length=2)]
    torque: TorqueGridModel
    speed_ramp_rpm_per_s: Positive
    torque_ramp_nm_per_s: Positive
    settle: SettleModel
    measure_s: Positive = Field(description="measuring window after settling, s")
    map_torques_nm: list[float] | None = Field(
        None, description="torque axis of the written map CSV (default: the grid's torques, or "
                          "the fractions times the peak torques)")

    @model_validator(mode="after")
    def _speeds(self) -> MapSweepModel:
        _increasing(self.speeds_rpm, "speeds_rpm")
        if self.map_torques_nm is not None:
            _increasing(self.map_torques_nm, "map_torques_nm")
        return self


class CharThermalModel(Section):
    """Temperature preconditioning before the sweep, cool-down pauses between points."""

    precondition_winding_c: float | None = Field(
        None, description="warm the winding to this before the first point (None: start cold)")
    precondition_speed_rpm: Positive = 1000.0
    precondition_torque_nm: Positive = 1000.0
    precondition_timeout_s: Positive = 1800.0
    cool_down_above_winding_c: float = Field(description="pause before a point above this")
    resume_below_winding_c: float = Field(description="the pause ends below this")
    cool_down_speed_rpm: NonNegative = Field(description="speed held at zero torque meanwhile")
    cool_down_timeout_s: Positive

    @model_validator(mode="after")
    def _band(self) -> CharThermalModel:
        if self.resume_below_winding_c >= self.cool_down_above_winding_c:
            raise ValueError(f"resume_below_winding_c ({self.resume_below_winding_c:g}) must be "
                             f"below cool_down_above_winding_c ({self.cool_down_above_winding_c:g})")
        return self


class ExternalModel(Section):
    """The external characteristic: peak torque at each speed for a short time."""

    dc_voltage_v: Positive | None = Field(None, description="default: the first map voltage")
    speeds_rpm: Annotated[list[Positive], Field(min_length=2)]
    command_factor: Annotated[float, Field(gt=0, le=1.5)] = Field(
        1.0, description="torque command = factor x the declared envelope (above 1: the EDS "
                         "limits itself)")
    generating: bool = Field(True, description="also the peak generating torque")
    hold_s: Positive = Field(description="time limit per point at peak torque, s")
    measure_s: Positive = Field(description="averaged over the end of the hold, s")
    rest_s: NonNegative = Field(description="zero torque between points, s")

    @model_validator(mode="after")
    def _window(self) -> ExternalModel:
        _increasing(self.speeds_rpm, "speeds_rpm")
        if self.measure_s > self.hold_s:
            raise ValueError(f"measure_s ({self.measure_s:g}) must not exceed hold_s "
                             f"({self.hold_s:g})")
        return self


class ContinuousModel(Section):
    """Continuous power (ECE R85 style): the highest power held for ``duration_s``."""

    speed_rpm: Positive
    dc_voltage_v: Positive | None = Field(None, description="default: the first map voltage")
    duration_s: Positive = Field(1800.0, description="30 min (ECE R85)")
    max_winding_temp_c: float = Field(description="an attempt fails when the winding exceeds it")
    max_inverter_temp_c: float
    start_winding_c: float = Field(description="each attempt starts at or below this")
    resolution_kw: Positive = Field(description="the search stops when the bracket is this narrow")
    torque_ramp_nm_per_s: Positive = 500.0


class CharacterisationModel(Section):
    """What the characterisation measures and how."""

    instruments: InstrumentsModel
    bsim: BsimModel
    map: MapSweepModel
    thermal: CharThermalModel
    external: ExternalModel | None = None
    continuous: ContinuousModel | None = None
    high_efficiency_threshold_pct: Percent = Field(80.0, description="zone threshold, %")
    chunk_s: Positive = Field(0.5, description="bench time per settle test, s")


class CharControlModel(Section):
    """The control system of a steady-state run: set-points, no preview."""

    step_s: Annotated[float, Field(gt=0, le=1)] = Field(description="control step, s")


class CharacterisationPlan(PlanBase):
    """A validated characterisation plan (``kind: characterisation``)."""

    kind: Literal["characterisation"]
    title: str
    lab: str = ""
    operator: str = ""
    notes: str = ""
    vehicle: VehicleModel | None = Field(None, description="a vehicle file brings its EDS")
    conversion: ConversionModel | None = None
    eds: EdsModel
    battery: BatteryModel | None = Field(None, description="not used: the battery simulator "
                                                           "holds the sweep's DC voltage")
    control: CharControlModel
    plant: PlantModel
    limits: LimitsModel
    characterisation: CharacterisationModel
    checks: list[SerializeAsAny[CheckParams]] = Field(default_factory=list)
    report: ReportModel = Field(default_factory=ReportModel)

    @property
    def systems(self) -> list[object]:
        """A characterisation has one drive system (no comparison)."""
        return []

    @property
    def system_names(self) -> list[str]:
        return []

    def to_setup(self, system: str | None = None):
        """The bench set-up: the EDS, the plant, the limits, the battery simulator's limits."""
        return characterisation_setup(self)

    def reference(self):
        """No operating regions or road-test table: the checks read the characterisation."""
        from edtest.checks.registry import Reference

        return Reference()

    def meta(self, system: str | None = None) -> dict[str, object]:
        """Identity for the characterisation record and its report."""
        meta = self.identity_meta()
        meta.update({"eds_name": self.eds.name, "kind": "characterisation"})
        return meta


def characterisation_cross_check(plan: CharacterisationPlan, marks: object,
                                 file: Path) -> list:
    """Check types that judge a cycle run are errors in a characterisation plan."""
    from edtest.checks.registry import get_check_type
    from edtest.plan.crossrefs import _duplicates, _err

    errors = _duplicates([c.name for c in plan.checks], "check name", "checks", "name", marks,
                         file)  # type: ignore[arg-type]
    for i, check in enumerate(plan.checks):
        ctype = get_check_type(check.type)
        if ctype is not None and "characterisation" not in ctype.requires:
            errors.append(_err(f"check type {check.type!r} judges a cycle run; a "
                               "characterisation plan takes the characterisation checks "
                               "(edtest.checks.validators.characterisation)", marks,
                               ("checks", i, "type"), file))  # type: ignore[arg-type]
    c = plan.characterisation
    for key, section in (("external", c.external), ("continuous", c.continuous)):
        v = getattr(section, "dc_voltage_v", None)
        if v is not None and v not in c.map.dc_voltages_v:
            errors.append(_err(f"expected one of the map's dc_voltages_v {c.map.dc_voltages_v}, "
                               f"got {v:g}", marks, ("characterisation", key, "dc_voltage_v"),
                               file))  # type: ignore[arg-type]
    return errors


def describe(plan: CharacterisationPlan) -> list[str]:
    """What ``edtest plan validate`` prints of a valid characterisation plan."""
    c = plan.characterisation
    m = c.map
    torques = (f"{len(m.torque.fractions)} fractions of the envelope" if m.torque.fractions
               else f"{len(m.torque.torques_nm or [])} torques")
    phases = ["map"] + [k for k in ("external", "continuous") if getattr(c, k) is not None]
    return [f"  EDS {plan.eds.name}; battery simulator at {', '.join(f'{v:g}' for v in m.dc_voltages_v)} V",
            f"  grid {len(m.speeds_rpm)} speeds x {torques}; settle {m.settle.window_s:g} s window, "
            f"time-out {m.settle.timeout_s:g} s; measure {m.measure_s:g} s; phases: "
            + ", ".join(phases)]


def characterisation_setup(plan: Any, voltage_v: float | None = None) -> TestSetup:
    """The bench set-up of a :class:`~edtest.plan.characterisation.CharacterisationPlan`.

    Parameters
    ----------
    voltage_v
        DC voltage of the battery simulator (default: the map's first voltage).
    """
    c = plan.characterisation
    setup = TestSetup(
        cycle="characterisation",
        eds=eds_params(plan.eds),
        dyno=dyno_params(plan.plant), delays=delay_params(plan.plant),
        bench_plant=bench_plant_params(plan.plant),  # plant.model: realistic (default) or ideal
        control=ControlParams(mode="none", dt_s=plan.control.step_s, speed_latency_s=0.0,
                              torque_latency_s=0.0, speed_feedback_gain=0.0,
                              torque_feedback_gain=0.0),
        limits=limit_params(plan.limits),
        termination=Termination(soc_threshold=-math.inf),
    )
    v = voltage_v if voltage_v is not None else c.map.dc_voltages_v[0]
    return voltage_source(setup, v, c.bsim.max_discharge_current_a, c.bsim.max_charge_current_a)
