"""Road-load force at the wheels, by component (docs/design.md, the paper's equation for F).

    F = m g f cos(alpha) + m g sin(alpha) + C_D A V^2 / 21.15 + delta m dv/dt

V in km/h, dv/dt in m/s^2, m = curb + payload in kg, F in N. With coastdown coefficients set,
the rolling and aerodynamic terms are replaced by ``F0 + F1 V + F2 V^2`` (V in km/h); grade and
inertia are still added. Reported split: ``rolling_n = F0 + F1 V``, ``aero_n = F2 V^2`` (a
convention: a coastdown does not separate the two physically).

One refinement of the paper's formula: a vehicle at rest (V = 0 and not accelerating, i.e.
V[k] = V[k+1] = 0) feels no rolling resistance, since rolling resistance opposes motion. The
formula would otherwise ask the motor for a holding torque r m g f / (i0 eta_T) (110 N*m for the
Table 1 bus) at 0 rpm. This changes no energy (the shaft is at rest). Grade force at rest is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from edtest.constants import AERO_KMH_CONSTANT
from edtest.errors import ModelError
from edtest.params import GradeProfile, VehicleParams


def _read_only(values: np.ndarray, dtype: type = np.float64) -> np.ndarray:
    """A copy of ``values`` (as ``dtype``) that cannot be written to."""
    array = np.array(values, dtype=dtype, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class RoadLoad:
    """Road-load force components at each sample, N (read-only arrays).

    Attributes
    ----------
    rolling_n
        m g f cos(alpha) (or F0 + F1 V with coastdown); 0 at rest.
    grade_n
        m g sin(alpha), positive uphill.
    aero_n
        C_D A V^2 / 21.15 (or F2 V^2 with coastdown).
    inertial_n
        delta m dv/dt.
    total_n
        The sum of the four, the force F the wheels must deliver (negative: braking needed).
    grade_rad
        The slope angle alpha used at each sample, rad.
    """

    rolling_n: np.ndarray
    grade_n: np.ndarray
    aero_n: np.ndarray
    inertial_n: np.ndarray
    total_n: np.ndarray
    grade_rad: np.ndarray


def grade_rad_at(distance_m: np.ndarray | None, grade: GradeProfile, n_samples: int) -> np.ndarray:
    """Slope angle at each sample, rad: constant for a one-point profile, else linear in distance.

    Beyond the profile's last (or before its first) distance the end value is held.
    """
    if len(grade.grade_rad) == 1:
        return np.full(n_samples, float(grade.grade_rad[0]))
    if distance_m is None:
        raise ModelError("a grade profile over distance needs distance_m (m travelled per sample)")
    return np.interp(np.asarray(distance_m, dtype=np.float64),
                     np.asarray(grade.distance_m, dtype=np.float64),
                     np.asarray(grade.grade_rad, dtype=np.float64))


def road_load(
    speed_kmh: np.ndarray,
    accel_mps2: np.ndarray,
    vehicle: VehicleParams,
    distance_m: np.ndarray | None = None,
) -> RoadLoad:
    """Road-load force by component at each sample (vectorised).

    Parameters
    ----------
    speed_kmh
        Vehicle speed V, km/h.
    accel_mps2
        dv/dt, m/s^2 (the forward difference, see ``forward_accel_mps2``).
    vehicle
        Masses, f, C_D, A, delta, g, grade, optional coastdown (assumed valid: see
        ``validate_vehicle``).
    distance_m
        Distance travelled at each sample, m; needed only for a grade profile over distance.

    Returns
    -------
    RoadLoad
        Components and total, N.
    """
    v = np.atleast_1d(np.asarray(speed_kmh, dtype=np.float64))
    a = np.atleast_1d(np.asarray(accel_mps2, dtype=np.float64))
    if v.shape != a.shape:
        raise ModelError(f"speed_kmh and accel_mps2 differ in shape: {v.shape} vs {a.shape}")
    alpha = grade_rad_at(distance_m, vehicle.grade, v.size)
    m = vehicle.mass_kg
    weight_n = m * vehicle.gravity_mps2
    moving = (v > 0.0) | (a != 0.0)
    coastdown = vehicle.coastdown
    if coastdown is None:
        rolling = weight_n * vehicle.rolling_resistance * np.cos(alpha)
        aero = vehicle.drag_coefficient * vehicle.frontal_area_m2 * v**2 / AERO_KMH_CONSTANT
    else:
        rolling = coastdown.f0_n + coastdown.f1_n_per_kmh * v
        aero = coastdown.f2_n_per_kmh2 * v**2
    rolling = np.where(moving, rolling, 0.0)
    grade_force = weight_n * np.sin(alpha)
    inertial = vehicle.rotating_mass_factor * m * a
    total = rolling + grade_force + aero + inertial
    return RoadLoad(
        rolling_n=_read_only(rolling),
        grade_n=_read_only(grade_force),
        aero_n=_read_only(aero),
        inertial_n=_read_only(inertial),
        total_n=_read_only(total),
        grade_rad=_read_only(alpha),
    )
