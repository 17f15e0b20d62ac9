"""Speed relations of the driveline, and the cycle's own acceleration and distance.

V in km/h, N in rpm, r in m (docs/design.md): ``V = 0.377 * N * r / i0`` and ``N = V * i0 / (0.377 r)``,
with the exact factor ``RPM_M_TO_KMH = 2*pi*60/1000`` for 0.377.
"""

from __future__ import annotations

import numpy as np

from edtest.constants import KMH_PER_MPS, RPM_M_TO_KMH
from edtest.cycles.cycle import cumulative_distance_m
from edtest.params import VehicleParams

ArrayLike = float | np.ndarray


def _same_kind(result: np.ndarray, like: ArrayLike) -> ArrayLike:
    return float(result) if np.ndim(like) == 0 else result


def motor_speed_rpm(speed_kmh: ArrayLike, vehicle: VehicleParams) -> ArrayLike:
    """Motor speed N = V * i0 / (0.377 r), rpm, from vehicle speed V in km/h."""
    v = np.asarray(speed_kmh, dtype=np.float64)
    n = v * vehicle.final_drive_ratio / (RPM_M_TO_KMH * vehicle.wheel_radius_m)
    return _same_kind(n, speed_kmh)


def vehicle_speed_kmh(motor_speed_rpm: ArrayLike, vehicle: VehicleParams) -> ArrayLike:
    """Vehicle speed V = 0.377 * N * r / i0, km/h, from motor speed N in rpm."""
    n = np.asarray(motor_speed_rpm, dtype=np.float64)
    v = RPM_M_TO_KMH * n * vehicle.wheel_radius_m / vehicle.final_drive_ratio
    return _same_kind(v, motor_speed_rpm)


def forward_accel_mps2(time_s: np.ndarray, speed_kmh: np.ndarray) -> np.ndarray:
    """dv/dt at each sample by the forward difference, m/s^2.

    ``a[k] = (V[k+1] - V[k]) / (3.6 * (t[k+1] - t[k]))`` with V in km/h; the last sample has no
    successor and gets ``a = 0`` (docs/design.md).
    """
    t = np.asarray(time_s, dtype=np.float64)
    v = np.asarray(speed_kmh, dtype=np.float64)
    accel = np.zeros_like(v)
    accel[:-1] = np.diff(v) / (KMH_PER_MPS * np.diff(t))
    return accel


def travelled_distance_m(time_s: np.ndarray, speed_kmh: np.ndarray) -> np.ndarray:
    """Distance from the start at each sample, m (cumulative trapezoid of the speed)."""
    return cumulative_distance_m(time_s, speed_kmh)
