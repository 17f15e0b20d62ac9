"""The realistic bench plant's parameters (``plant.model: realistic``), SI units, true values.

The dyno converter's speed controller, the shaft line, the sensors and the EDS's losses and
ripple of :mod:`edtest.plant.realistic`, gathered in :class:`BenchPlantParams` (the
``bench_plant`` of :class:`edtest.params.TestSetup`). Field names carry their units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from edtest.plankey import plan_key

PlantKind = Literal["ideal", "realistic"]


@dataclass(frozen=True)
class DynoDriveParams:
    """The dyno converter's speed controller as a drive has it (``edtest.plant.dyno_pi``)."""

    # PI tuned for a 4 Hz crossover on the dyno's own inertia (the flange feedforward takes the
    # EDS side off it): K_p = J_dyno 2 pi 4 Hz = 62.8 N*m/(rad/s), the bandwidth the ideal plant
    # has had since the start (DynoParams); integral corner at a quarter of the crossover,
    # K_i = K_p 2 pi 4 Hz / 4 = 395 N*m/rad (symmetric-optimum practice). Our choice.
    speed_kp_nm_per_radps: float = plan_key(62.8, optional=True, gt=0)
    speed_ki_nm_per_rad: float = plan_key(395.0, optional=True, ge=0)
    # Torque slew rate of the converter's reference: the full 4000 N*m in 10 ms (our choice; a
    # dyno's torque rise time is a few ms).
    torque_slew_nm_per_s: float = plan_key(400_000.0, optional=True, gt=0)
    # current (torque) loop, first-order (our choice)
    torque_time_constant_s: float = plan_key(0.002, optional=True, ge=0)
    # speed set-point smoothing, one 10 ms CAN cycle (our choice)
    setpoint_filter_s: float = plan_key(0.010, optional=True, ge=0)
    # Feedforward from the measured flange torque: read over the converter's analogue input with
    # a 2 ms transport delay and a 5 ms filter (the reference model of issue 10; our choice).
    feedforward_delay_s: float = plan_key(0.002, optional=True, ge=0)
    feedforward_filter_s: float = plan_key(0.005, optional=True, ge=0)


@dataclass(frozen=True)
class ShaftParams:
    """The shaft line between EDS rotor and dyno (``edtest.plant.shaft``)."""

    # Couplings + flange + intermediate shaft in series: 50 kN*m/rad puts the torsional mode at
    # 39.5 Hz with the 1.2 / 2.5 kg*m^2 inertias, in the 20-60 Hz range of geared e-drive
    # benches with elastic couplings (our choice). Damping ratio 5 % (steel/elastomer couplings
    # 2-10 %; our choice).
    stiffness_nm_per_rad: float = plan_key(50_000.0, optional=True, gt=0)
    damping_ratio: float = plan_key(0.05, optional=True, ge=0)


@dataclass(frozen=True)
class SensorParams:
    """The bench's sensors (``edtest.plant.sensors``)."""

    # flange speed module, 1024 pulses/rev (HBM T40B data sheet option)
    encoder_ppr: int = plan_key(1024, optional=True, gt=0)
    # gate time = sample time, one 10 ms feedback frame
    speed_sample_s: float = plan_key(0.010, optional=True, gt=0)
    # electrical noise on the speed value (our choice)
    speed_noise_rpm: float = plan_key(0.5, optional=True, ge=0)
    # flange amplifier low-pass, ~32 Hz (our choice)
    torque_filter_s: float = plan_key(0.005, optional=True, ge=0)
    torque_sample_s: float = plan_key(0.010, optional=True, gt=0)  # one 10 ms feedback frame
    # 5 kN*m flange, accuracy class 0.05: 2.5 N*m; noise 1 N*m rms (our choice, below the class)
    torque_noise_nm: float = plan_key(1.0, optional=True, ge=0)
    # battery simulator's DC measurement, ~0.07 % of 700 V (our choice)
    voltage_noise_v: float = plan_key(0.5, optional=True, ge=0)
    current_noise_a: float = plan_key(0.5, optional=True, ge=0)  # ~0.08 % of 600 A (our choice)
    dc_filter_s: float = plan_key(0.005, optional=True, ge=0)  # DC measurement filter (our choice)


@dataclass(frozen=True)
class EdsLossParams:
    """The simulated EDS's non-ideal behaviour (``edtest.plant.eds_losses``)."""

    pole_pairs: int = plan_key(4, optional=True, gt=0)  # 8-pole bus PMSM (our choice)
    # Two torque-ripple components (electrical order, % of the torque): 6th and 12th, traction
    # PMSMs show 1-5 % peak to peak (our choice inside that range).
    ripple_a_order: float = plan_key(6.0, optional=True, gt=0)
    ripple_a_pct: float = plan_key(1.0, optional=True, ge=0, le=100)
    ripple_b_order: float = plan_key(12.0, optional=True, gt=0)
    ripple_b_pct: float = plan_key(0.5, optional=True, ge=0, le=100)
    # No-load losses of the shipped map's loss model (edtest/data/eds/make_map.py): bearing
    # 1.1 W/(rad/s) = 1.1 N*m, windage 1e-5 W/(rad/s)^3, no-load iron loss 70 % of 4500 W at
    # 3500 rpm (the 30 % load-dependent share is absent at zero torque).
    friction_nm: float = plan_key(1.1, optional=True, ge=0)
    windage_nm_per_radps2: float = plan_key(1.0e-5, optional=True, ge=0)
    noload_iron_loss_w: float = plan_key(3_150.0, optional=True, ge=0)
    # Inverter: gate drives and control board 150 W, (2.4 + 4.2) W/A conduction + switching,
    # 4.5 mOhm (make_map.py); field-weakening current 250 A at infinite speed (make_map.py).
    inverter_idle_w: float = plan_key(150.0, optional=True, ge=0)
    inverter_w_per_a: float = plan_key(6.6, optional=True, ge=0)
    inverter_resistance_ohm: float = plan_key(0.0045, optional=True, ge=0)
    fw_current_max_a: float = plan_key(250.0, optional=True, ge=0)
    # The map's R_ph (EdsParams.winding_resistance_ohm) is its warm value, taken at 95 degC
    # (IEC 60034-2-1 reference temperature of thermal class 130; our choice).
    resistance_ref_temp_c: float = plan_key(95.0, optional=True, ge=-50)


@dataclass(frozen=True)
class BenchPlantParams:
    """Which simulated plant, and the realistic plant's parameters (true values)."""

    model: PlantKind = "ideal"  # "ideal": today's exact plant (unit tests); "realistic"
    substep_s: float = 0.001  # mechanics, dyno loop and sensors step at 1 ms (our choice)
    drive: DynoDriveParams = field(default_factory=DynoDriveParams)
    shaft: ShaftParams = field(default_factory=ShaftParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    eds: EdsLossParams = field(default_factory=EdsLossParams)
