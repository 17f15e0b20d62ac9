"""Plan sections of the realistic simulated plant (``plant.model: realistic``).

Each key carries its unit; the defaults are the documented 12 m-bus e-drive bench of
:mod:`edtest.params` (``DynoDriveParams``, ``ShaftParams``, ``SensorParams``, ``EdsLossParams``,
each value with its source there); the shipped plans state every value.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from edtest.params import DynoDriveParams, EdsLossParams, SensorParams, ShaftParams
from edtest.plan.sections import NonNegative, Positive, Section

_DRIVE, _SHAFT, _SENS, _EDS = DynoDriveParams(), ShaftParams(), SensorParams(), EdsLossParams()
Pct = Annotated[float, Field(ge=0, le=100)]


class DynoDriveModel(Section):
    """The dyno converter's speed controller: PI with anti-windup, limits, flange feedforward."""

    speed_kp_nm_per_radps: Positive = _DRIVE.speed_kp_nm_per_radps
    speed_ki_nm_per_rad: NonNegative = _DRIVE.speed_ki_nm_per_rad
    torque_slew_nm_per_s: Positive = _DRIVE.torque_slew_nm_per_s
    torque_time_constant_s: NonNegative = _DRIVE.torque_time_constant_s
    setpoint_filter_s: NonNegative = _DRIVE.setpoint_filter_s
    feedforward_delay_s: NonNegative = _DRIVE.feedforward_delay_s
    feedforward_filter_s: NonNegative = _DRIVE.feedforward_filter_s


class ShaftModel(Section):
    """The two-mass shaft line between the EDS rotor and the dyno."""

    stiffness_nm_per_rad: Positive = _SHAFT.stiffness_nm_per_rad
    damping_ratio: NonNegative = _SHAFT.damping_ratio


class SensorsModel(Section):
    """Encoder, torque flange and DC measurements: resolution, noise, filter, sample time."""

    encoder_ppr: Annotated[int, Field(gt=0)] = _SENS.encoder_ppr
    speed_sample_s: Positive = _SENS.speed_sample_s
    speed_noise_rpm: NonNegative = _SENS.speed_noise_rpm
    torque_filter_s: NonNegative = _SENS.torque_filter_s
    torque_sample_s: Positive = _SENS.torque_sample_s
    torque_noise_nm: NonNegative = _SENS.torque_noise_nm
    voltage_noise_v: NonNegative = _SENS.voltage_noise_v
    current_noise_a: NonNegative = _SENS.current_noise_a
    dc_filter_s: NonNegative = _SENS.dc_filter_s


class EdsLossesModel(Section):
    """The simulated EDS's ripple, no-load losses and R(T) (the map covers the rest)."""

    pole_pairs: Annotated[int, Field(gt=0)] = _EDS.pole_pairs
    ripple_a_order: Positive = _EDS.ripple_a_order
    ripple_a_pct: Pct = _EDS.ripple_a_pct
    ripple_b_order: Positive = _EDS.ripple_b_order
    ripple_b_pct: Pct = _EDS.ripple_b_pct
    friction_nm: NonNegative = _EDS.friction_nm
    windage_nm_per_radps2: NonNegative = _EDS.windage_nm_per_radps2
    noload_iron_loss_w: NonNegative = _EDS.noload_iron_loss_w
    inverter_idle_w: NonNegative = _EDS.inverter_idle_w
    inverter_w_per_a: NonNegative = _EDS.inverter_w_per_a
    inverter_resistance_ohm: NonNegative = _EDS.inverter_resistance_ohm
    fw_current_max_a: NonNegative = _EDS.fw_current_max_a
    resistance_ref_temp_c: float = _EDS.resistance_ref_temp_c
