"""Plan sections -> the plain SI dataclasses of :mod:`edtest.params` (the only unit conversions).

Percent becomes a fraction, kW becomes W, kWh becomes Wh, a grade in % (rise/run) becomes an
angle in rad; everything else is already SI and is copied. File paths were made absolute by the
loader.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Protocol, TypeVar, cast

from pydantic import BaseModel

from edtest.constants import J_PER_KWH, J_PER_WH, MS_PER_S, PCT_PER_UNIT, W_PER_KW
from edtest.params import (
    BatteryParams,
    BenchDelays,
    Coastdown,
    ControlParams,
    ConversionParams,
    DynoParams,
    EdsParams,
    GradeProfile,
    Limits,
    PackThermal,
    Termination,
    TestSetup,
    TheveninParams,
    TorqueStep,
    VehicleParams,
)
from edtest.params_plant import BenchPlantParams, DynoDriveParams, EdsLossParams, SensorParams, ShaftParams
from edtest.plan.sections_devices import BatteryModel, EdsModel, TheveninModel
from edtest.plan.sections_run import (
    ControlModel,
    CycleModel,
    LimitsModel,
    PlantModel,
    TerminationModel,
    TorqueStepModel,
)
from edtest.plan.sections_vehicle import ConversionModel, VehicleModel


class PlanSections(Protocol):
    """The sections of a cycle plan that :func:`build_setup` reads (an :class:`edtest.plan.Plan`)."""

    @property
    def cycle(self) -> CycleModel: ...
    @property
    def vehicle(self) -> VehicleModel: ...
    @property
    def conversion(self) -> ConversionModel: ...
    @property
    def battery(self) -> BatteryModel: ...
    @property
    def plant(self) -> PlantModel: ...
    @property
    def termination(self) -> TerminationModel: ...
    @property
    def limits(self) -> LimitsModel: ...
    @property
    def torque_step(self) -> TorqueStepModel | None: ...

WH_PER_KWH = J_PER_KWH / J_PER_WH
R = TypeVar("R")


def record_of(cls: type[R], section: BaseModel) -> R:
    """The parameter record of a section generated from it (``sections.section_of``): same keys."""
    keys = {f.name for f in dataclasses.fields(cast(Any, cls))} & set(type(section).model_fields)
    return cls(**{k: getattr(section, k) for k in keys})


def grade_rad(grade_pct: float) -> float:
    """Road grade in % (100 * rise / run) -> slope angle alpha, rad."""
    return math.atan(grade_pct / PCT_PER_UNIT)


def vehicle_params(vehicle: VehicleModel, conversion: ConversionModel) -> VehicleParams:
    """The vehicle model's parameters (eta_T, delta and grade come from the conversion section)."""
    if conversion.grade_profile is not None:
        grade = GradeProfile(tuple(conversion.grade_profile.distance_m),
                             tuple(grade_rad(g) for g in conversion.grade_profile.grade_pct))
    else:
        grade = GradeProfile((0.0,), (grade_rad(conversion.grade_pct or 0.0),))
    coast = vehicle.coastdown
    return VehicleParams(
        name=vehicle.name,
        curb_mass_kg=vehicle.curb_mass_kg,
        payload_kg=vehicle.payload_kg,
        final_drive_ratio=vehicle.final_drive_ratio,
        wheel_radius_m=vehicle.wheel_radius_m,
        drag_coefficient=vehicle.drag_coefficient,
        frontal_area_m2=vehicle.frontal_area_m2,
        rolling_resistance=vehicle.rolling_resistance,
        driveline_efficiency=conversion.driveline_efficiency,
        rotating_mass_factor=conversion.rotating_mass_factor,
        gravity_mps2=vehicle.gravity_mps2,
        grade=grade,
        coastdown=None if coast is None else Coastdown(coast.f0_n, coast.f1_n_per_kmh,
                                                       coast.f2_n_per_kmh2),
    )


def conversion_params(conversion: ConversionModel) -> ConversionParams:
    """The cycle-to-demand rule."""
    return ConversionParams(regen_rule=conversion.regen_rule,
                            regen_torque_nm=conversion.regen_torque_nm,
                            regen_fade_speed_kmh=conversion.regen_fade_speed_kmh)


def eds_params(eds: EdsModel) -> EdsParams:
    """The drive system under test (kW -> W, % -> fraction)."""
    t = eds.thermal
    return EdsParams(
        name=eds.name,
        max_torque_nm=eds.max_torque_nm,
        max_power_w=eds.max_power_kw * W_PER_KW,
        max_speed_rpm=eds.max_speed_rpm,
        max_regen_torque_nm=eds.max_regen_torque_nm,
        max_regen_power_w=eds.max_regen_power_kw * W_PER_KW,
        mass_kg=eds.mass_kg,
        rotor_inertia_kgm2=eds.rotor_inertia_kgm2,
        torque_t90_s=eds.torque_t90_ms / MS_PER_S,
        efficiency_map_file=eds.efficiency_map_file,
        peak_efficiency=(None if eds.peak_efficiency_pct is None
                         else eds.peak_efficiency_pct / PCT_PER_UNIT),
        torque_constant_nm_per_a=eds.torque_constant_nm_per_a,
        winding_resistance_ohm=eds.winding_resistance_ohm,
        winding_heat_capacity_j_per_k=t.winding_heat_capacity_j_per_k,
        winding_thermal_resistance_k_per_w=t.winding_thermal_resistance_k_per_w,
        inverter_heat_capacity_j_per_k=t.inverter_heat_capacity_j_per_k,
        inverter_thermal_resistance_k_per_w=t.inverter_thermal_resistance_k_per_w,
        inverter_loss_share=t.inverter_loss_share,
        coolant_temp_c=t.coolant_temp_c,
        initial_temp_c=t.initial_temp_c,
    )


def battery_params(battery: BatteryModel) -> BatteryParams:
    """The battery simulator's model (kWh -> Wh, % -> fraction)."""
    return BatteryParams(
        capacity_wh=battery.capacity_kwh * WH_PER_KWH,
        ocv_soc=tuple(s / PCT_PER_UNIT for s in battery.ocv.soc_pct),
        ocv_v=tuple(battery.ocv.voltage_v),
        resistance_ohm=battery.resistance_ohm,
        max_discharge_current_a=battery.max_discharge_current_a,
        max_charge_current_a=battery.max_charge_current_a,
        charge_taper_start_soc=battery.charge_taper_start_soc_pct / PCT_PER_UNIT,
        initial_soc=battery.initial_soc_pct / PCT_PER_UNIT,
        min_voltage_v=battery.min_voltage_v,
        max_voltage_v=battery.max_voltage_v,
        model=battery.model,
        thevenin=None if battery.thevenin is None else thevenin_params(battery.thevenin),
        soc_basis=battery.soc_basis,
    )


def thevenin_params(th: TheveninModel) -> TheveninParams:
    """The Thevenin tables (% -> fraction)."""
    thermal = None if th.thermal is None else record_of(PackThermal, th.thermal)
    rows = tuple
    return TheveninParams(
        soc=tuple(s / PCT_PER_UNIT for s in th.soc_pct), temp_c=tuple(th.temp_c),
        r0_ohm=rows(tuple(r) for r in th.r0_ohm), r_ohm=rows(tuple(r) for r in th.r_ohm),
        tau_s=rows(tuple(r) for r in th.tau_s),
        ocv_v=None if th.ocv_v is None else rows(tuple(r) for r in th.ocv_v), thermal=thermal)


def dyno_params(plant: PlantModel) -> DynoParams:
    """The simulated plant's dynamometer system."""
    return record_of(DynoParams, plant.dyno)


def delay_params(plant: PlantModel) -> BenchDelays:
    """The simulated plant's own (true) delays."""
    return record_of(BenchDelays, plant)


def bench_plant_params(plant: PlantModel) -> BenchPlantParams:
    """Which simulated plant, and the realistic plant's parameters."""
    return BenchPlantParams(
        model=plant.model, substep_s=plant.substep_s,
        drive=record_of(DynoDriveParams, plant.drive), shaft=record_of(ShaftParams, plant.shaft),
        sensors=record_of(SensorParams, plant.sensors),
        eds=record_of(EdsLossParams, plant.eds_losses))


def limit_params(lim: LimitsModel) -> Limits:
    """The limit monitor's limits."""
    return record_of(Limits, lim)


def build_setup(plan: PlanSections, eds: EdsModel, control: ControlModel) -> TestSetup:
    """The whole :class:`~edtest.params.TestSetup` of a plan, for one drive system."""
    c, p = control, plan.plant
    t, lim, step = plan.termination, plan.limits, plan.torque_step
    return TestSetup(
        cycle=plan.cycle.path if plan.cycle.path is not None else str(plan.cycle.name),
        cycle_speed_unit=plan.cycle.speed_unit,
        vehicle=vehicle_params(plan.vehicle, plan.conversion),
        conversion=conversion_params(plan.conversion),
        eds=eds_params(eds),
        battery=battery_params(plan.battery),
        dyno=dyno_params(p), delays=delay_params(p),
        control=ControlParams(mode=c.mode, dt_s=c.step_s,
                              speed_latency_s=c.speed_latency_s or 0.0,
                              torque_latency_s=c.torque_latency_s or 0.0,
                              speed_feedback_gain=c.speed_feedback_gain,
                              torque_feedback_gain=c.torque_feedback_gain,
                              latency=c.latency, identify_s=c.identify_s),
        bench_plant=bench_plant_params(p),
        limits=limit_params(lim),
        termination=Termination(soc_threshold=t.soc_threshold_pct / PCT_PER_UNIT,
                                max_cycles=t.max_cycles, max_time_s=t.max_time_s,
                                trace_tolerance_kmh=t.trace_tolerance_kmh,
                                trace_lost_after_s=t.trace_lost_after_s,
                                max_distance_km=t.max_distance_km,
                                stop_on_request=t.stop_on_request),
        torque_step=None if step is None else TorqueStep(
            speed_rpm=step.speed_rpm, from_torque_nm=step.from_torque_nm,
            to_torque_nm=step.to_torque_nm, hold_s=step.hold_s),
    )
