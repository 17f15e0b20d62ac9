"""Plausible physical ranges of the numbers in a plan and a vehicle file (docs/safety.md).

Every number of a plan is finite (NaN and infinity are refused by the models'
``allow_inf_nan=False``) and inside the range its key has here, whichever section it is in;
a key without an entry is bounded by its model's own constraints only. The ranges are wide —
from a small car's to a heavy truck's, from a lab motor's to a bus e-drive's — and bounded by
what the bench's DBC can carry (speed +-20,000 rpm, torque +-10,000 N*m, DC 1,500 V / 3,000 A,
temperatures -50 to 250 degC): a value outside is a typo or a unit mistake, not a vehicle.

``PLAUSIBLE[key] = (low, high, unit)``, both ends included.
"""

from __future__ import annotations

import math
from typing import Any

PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    # vehicle
    "curb_mass_kg": (100.0, 100_000.0, "kg"),
    "payload_kg": (0.0, 100_000.0, "kg"),
    "final_drive_ratio": (0.5, 50.0, ""),
    "wheel_radius_m": (0.1, 2.0, "m"),
    "drag_coefficient": (0.0, 3.0, ""),
    "frontal_area_m2": (0.3, 20.0, "m^2"),
    "gravity_mps2": (9.7, 9.9, "m/s^2"),
    "f0_n": (0.0, 50_000.0, "N"),
    "f1_n_per_kmh": (-500.0, 500.0, "N/(km/h)"),
    "f2_n_per_kmh2": (0.0, 50.0, "N/(km/h)^2"),
    # conversion
    "regen_torque_nm": (0.0, 10_000.0, "N*m"),
    "regen_fade_speed_kmh": (0.0, 100.0, "km/h"),
    "rotating_mass_factor": (1.0, 3.0, ""),
    # thermal
    "winding_heat_capacity_j_per_k": (1.0, 1e7, "J/K"),
    "inverter_heat_capacity_j_per_k": (1.0, 1e7, "J/K"),
    "winding_thermal_resistance_k_per_w": (1e-6, 10.0, "K/W"),
    "inverter_thermal_resistance_k_per_w": (1e-6, 10.0, "K/W"),
    "coolant_temp_c": (-40.0, 120.0, "degC"),
    "initial_temp_c": (-40.0, 150.0, "degC"),
    # EDS, dynamometer, limits (the same key in several sections: the DBC's range bounds all)
    "max_torque_nm": (1.0, 10_000.0, "N*m"),
    "max_power_kw": (0.1, 2_000.0, "kW"),
    "max_speed_rpm": (10.0, 20_000.0, "rpm"),
    "max_regen_torque_nm": (0.0, 10_000.0, "N*m"),
    "max_regen_power_kw": (0.0, 2_000.0, "kW"),
    "mass_kg": (1.0, 5_000.0, "kg"),
    "rotor_inertia_kgm2": (1e-5, 100.0, "kg*m^2"),
    "torque_t90_ms": (0.1, 10_000.0, "ms"),
    "torque_constant_nm_per_a": (0.01, 100.0, "N*m/A"),
    "winding_resistance_ohm": (1e-6, 10.0, "ohm"),
    "gearbox_ratio": (0.05, 20.0, ""),
    "inertia_kgm2": (1e-4, 1_000.0, "kg*m^2"),
    "speed_bandwidth_hz": (0.01, 1_000.0, "Hz"),
    # battery
    "capacity_kwh": (0.1, 10_000.0, "kWh"),
    "resistance_ohm": (0.0, 10.0, "ohm"),
    "max_discharge_current_a": (0.1, 3_000.0, "A"),
    "max_charge_current_a": (0.0, 3_000.0, "A"),
    "max_current_a": (0.1, 3_000.0, "A"),
    "min_voltage_v": (1.0, 1_500.0, "V"),
    "max_voltage_v": (1.0, 1_500.0, "V"),
    "voltage_v": (1.0, 1_500.0, "V"),
    # control and plant timing
    "step_s": (1e-4, 0.1, "s"),
    "speed_latency_s": (0.0, 1.0, "s"),
    "torque_latency_s": (0.0, 1.0, "s"),
    "speed_feedback_gain": (0.0, 100.0, ""),
    "torque_feedback_gain": (0.0, 100.0, ""),
    "command_delay_s": (0.0, 1.0, "s"),
    "measurement_delay_s": (0.0, 1.0, "s"),
    "jitter_s": (0.0, 1.0, "s"),
    # termination, limits, torque step
    "max_time_s": (1.0, 1e6, "s"),
    "max_winding_temp_c": (-50.0, 250.0, "degC"),
    "max_inverter_temp_c": (-50.0, 250.0, "degC"),
    "feedback_timeout_s": (0.001, 10.0, "s"),
    "speed_rpm": (-20_000.0, 20_000.0, "rpm"),
    "from_torque_nm": (-10_000.0, 10_000.0, "N*m"),
    "to_torque_nm": (-10_000.0, 10_000.0, "N*m"),
    "torque_nm": (-10_000.0, 10_000.0, "N*m"),
    "hold_s": (0.01, 3_600.0, "s"),
}


def _fmt(x: float) -> str:
    """``100 000`` for whole numbers (thin groups), ``0.0001`` otherwise."""
    return f"{int(x):,}".replace(",", " ") if float(x).is_integer() else f"{x:g}"


def check_plausible(key: str, value: Any) -> Any:
    """``value`` if it is finite and inside ``PLAUSIBLE[key]``; else ``ValueError`` saying the
    range. Lists are checked item by item; booleans, text and unknown keys pass unchanged."""
    items = value if isinstance(value, list) else [value]
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            continue
        if not math.isfinite(item):
            raise ValueError(f"expected a finite number, got {item!r}")
        if key in PLAUSIBLE:
            lo, hi, unit = PLAUSIBLE[key]
            if not lo <= item <= hi:
                u = f" {unit}" if unit else ""
                raise ValueError(f"expected a number from {_fmt(lo)} to {_fmt(hi)}{u} (plausible "
                                 f"range, docs/safety.md), got {item:g}")
    return value
