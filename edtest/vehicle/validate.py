"""Checks of the vehicle, conversion and EDS values the vehicle model uses.

The plan layer validates its YAML with file and line; these checks guard direct calls of
:func:`edtest.vehicle.compute_demand` and raise :class:`~edtest.errors.InputError` naming the
field, e.g. ``vehicle.curb_mass_kg: expected a number > 0, got -5``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from edtest.errors import InputError
from edtest.params import ConversionParams, EdsParams, VehicleParams

#: Largest slope accepted, rad (45 deg = a 100 % grade; anything steeper is not a road).
MAX_GRADE_RAD = math.pi / 4.0


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check(value: Any, field: str, ok: Callable[[float], bool], expected: str) -> None:
    if not (_is_number(value) and ok(float(value))):
        raise InputError(f"expected {expected}, got {value!r}", field=field)


def validate_vehicle(vehicle: VehicleParams) -> None:
    """Raise InputError for the first vehicle value the model cannot use."""
    p = "vehicle"
    _check(vehicle.curb_mass_kg, f"{p}.curb_mass_kg", lambda x: x > 0, "a mass > 0 kg")
    _check(vehicle.payload_kg, f"{p}.payload_kg", lambda x: x >= 0, "a mass >= 0 kg")
    _check(vehicle.final_drive_ratio, f"{p}.final_drive_ratio", lambda x: x > 0, "a ratio > 0")
    _check(vehicle.wheel_radius_m, f"{p}.wheel_radius_m", lambda x: x > 0, "a radius > 0 m")
    _check(vehicle.drag_coefficient, f"{p}.drag_coefficient", lambda x: x >= 0, "a number >= 0")
    _check(vehicle.frontal_area_m2, f"{p}.frontal_area_m2", lambda x: x >= 0, "an area >= 0 m^2")
    _check(vehicle.rolling_resistance, f"{p}.rolling_resistance", lambda x: 0 <= x < 1,
           "a coefficient in [0, 1)")
    _check(vehicle.driveline_efficiency, f"{p}.driveline_efficiency", lambda x: 0 < x <= 1,
           "an efficiency in (0, 1]")
    _check(vehicle.rotating_mass_factor, f"{p}.rotating_mass_factor", lambda x: x >= 1,
           "a factor >= 1")
    _check(vehicle.gravity_mps2, f"{p}.gravity_mps2", lambda x: x > 0, "an acceleration > 0 m/s^2")
    grade = vehicle.grade
    n = len(grade.grade_rad)
    if n < 1 or len(grade.distance_m) != n:
        raise InputError(
            f"expected as many distances as grades (at least one), got {len(grade.distance_m)} "
            f"distances and {n} grades", field=f"{p}.grade")
    for i, (d, a) in enumerate(zip(grade.distance_m, grade.grade_rad, strict=False)):
        _check(d, f"{p}.grade.distance_m[{i}]", lambda x: x >= 0, "a distance >= 0 m")
        if i and _is_number(grade.distance_m[i - 1]) and d <= grade.distance_m[i - 1]:
            raise InputError(f"expected a distance > {grade.distance_m[i - 1]!r} m (increasing), "
                             f"got {d!r}", field=f"{p}.grade.distance_m[{i}]")
        _check(a, f"{p}.grade.grade_rad[{i}]", lambda x: abs(x) <= MAX_GRADE_RAD,
               f"a slope angle within +-{MAX_GRADE_RAD:.4f} rad (100 %)")
    if vehicle.coastdown is not None:
        c = vehicle.coastdown
        _check(c.f0_n, f"{p}.coastdown.f0_n", lambda x: x >= 0, "a force >= 0 N")
        _check(c.f1_n_per_kmh, f"{p}.coastdown.f1_n_per_kmh", lambda x: True, "a finite number")
        _check(c.f2_n_per_kmh2, f"{p}.coastdown.f2_n_per_kmh2", lambda x: x >= 0, "a number >= 0")


def validate_conversion(conversion: ConversionParams) -> None:
    """Raise InputError for a regen rule or regen value the model cannot use."""
    if conversion.regen_rule not in ("paper", "physical"):
        raise InputError(f"expected 'paper' or 'physical', got {conversion.regen_rule!r}",
                         field="conversion.regen_rule")
    _check(conversion.regen_torque_nm, "conversion.regen_torque_nm", lambda x: x >= 0,
           "a torque magnitude >= 0 N*m")
    _check(conversion.regen_fade_speed_kmh, "conversion.regen_fade_speed_kmh", lambda x: x >= 0,
           "a speed >= 0 km/h")


def validate_eds(eds: EdsParams) -> None:
    """Raise InputError for an EDS envelope value the demand model uses."""
    _check(eds.max_torque_nm, "eds.max_torque_nm", lambda x: x > 0, "a torque > 0 N*m")
    _check(eds.max_power_w, "eds.max_power_w", lambda x: x > 0, "a power > 0 W")
    _check(eds.max_speed_rpm, "eds.max_speed_rpm", lambda x: x > 0, "a speed > 0 rpm")
    _check(eds.max_regen_torque_nm, "eds.max_regen_torque_nm", lambda x: x >= 0,
           "a torque magnitude >= 0 N*m")
    _check(eds.max_regen_power_w, "eds.max_regen_power_w", lambda x: x >= 0,
           "a power magnitude >= 0 W")
