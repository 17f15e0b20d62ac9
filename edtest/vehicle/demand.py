"""Cycle -> motor demand: the paper's "joint cycle conversion" (docs/design.md, equations).

At each sample t of the cycle (its own samples; resample the cycle first for a control step):

    N_t = V_t i0 / (0.377 r)                                    rpm, V in km/h
    F_t = road load with dv/dt = (V_t+1 - V_t) / (3.6 dt)        N (last sample: dv = 0)

and the torque by one of two regeneration rules (``ConversionParams.regen_rule``):

``paper``
    T_t = r F_t / (i0 eta_T) for V_t+1 >= V_t, and T_t = -T_k for V_t+1 < V_t, literally. (Two
    consequences of the literal rule are kept, not corrected: a gentle deceleration that still
    needs traction gets -T_k, and a negative F while not decelerating, e.g. downhill, gets
    r F / (i0 eta_T), with eta_T on the traction side.)

``physical``
    The torque follows the sign of F. Traction, F >= 0: T = r F / (i0 eta_T). Braking, F < 0:
    the wheel power F v is negative; the driveline passes |F v| eta_T to the shaft, so the shaft
    torque that would recover all of it is T_want = F v eta_T / omega = r F eta_T / i0 (omega =
    v i0 / r). The motor's regen envelope limits it:

        |T| <= min(T_regen_max, P_regen_max / omega) * min(1, V / V_fade)

    (V_fade = ``conversion.regen_fade_speed_kmh``: the limit fades linearly to 0 at standstill,
    where a negative torque would drive the vehicle backwards instead of regenerating). The
    limited torque T_lim absorbs |T_lim| omega at the shaft, which is |T_lim| omega / eta_T at
    the wheel; the friction brakes take the rest of the braking power:

        brake_power = |F| v - |T_lim| omega / eta_T  >= 0        W, v in m/s, omega in rad/s

Under ``paper`` the same balance is reported where it applies: on a decelerating sample with
F < 0, brake_power = max(0, |F| v - T_k omega / eta_T); elsewhere 0.

Positive (drive) torque is never clipped here: the EDS/bench clips and reports it. Samples beyond
the EDS envelope (N > max speed; T > max torque or T omega > max power; a negative T beyond the
regen torque or power) are flagged in ``Demand.over_envelope``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from edtest.constants import KMH_PER_MPS, RPM_PER_RADPS
from edtest.cycles import Cycle
from edtest.params import ConversionParams, EdsParams, VehicleParams
from edtest.plant.eds import torque_envelope_nm
from edtest.vehicle.kinematics import forward_accel_mps2, motor_speed_rpm, travelled_distance_m
from edtest.vehicle.road_load import _read_only, road_load
from edtest.vehicle.validate import validate_conversion, validate_eds, validate_vehicle

#: Relative slack when flagging the envelope, so a torque set exactly on a limit is not "over".
_ENVELOPE_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Demand:
    """Motor demand at each sample of a cycle (read-only arrays, one value per sample).

    Attributes
    ----------
    time_s, speed_kmh
        The cycle's samples: s, km/h.
    accel_mps2
        Forward-difference acceleration, m/s^2 (0 at the last sample).
    motor_speed_rpm
        N_t, rpm.
    motor_torque_nm
        T_t at the motor shaft, N*m (negative: regenerating).
    force_n
        Road-load force F at the wheels, N; and its parts ``rolling_n``, ``grade_n``, ``aero_n``,
        ``inertial_n``, N.
    brake_power_w
        Friction-brake power at the wheels, W (>= 0).
    over_envelope
        True where the demand lies outside the EDS envelope (see module docstring).
    regen_rule
        ``"paper"`` or ``"physical"``.
    cycle_name
        Name of the cycle it was computed from.
    """

    time_s: np.ndarray
    speed_kmh: np.ndarray
    accel_mps2: np.ndarray
    motor_speed_rpm: np.ndarray
    motor_torque_nm: np.ndarray
    force_n: np.ndarray
    rolling_n: np.ndarray
    grade_n: np.ndarray
    aero_n: np.ndarray
    inertial_n: np.ndarray
    brake_power_w: np.ndarray
    over_envelope: np.ndarray
    regen_rule: str
    cycle_name: str = ""

    @property
    def motor_speed_radps(self) -> np.ndarray:
        """Motor speed, rad/s (a new array)."""
        return self.motor_speed_rpm / RPM_PER_RADPS


def regen_torque_limit_nm(speed_kmh: np.ndarray, omega_radps: np.ndarray, eds: EdsParams,
                          fade_speed_kmh: float) -> np.ndarray:
    """Largest regen torque magnitude the EDS may apply at each sample, N*m (>= 0).

    ``min(T_regen_max, P_regen_max / omega) * min(1, V / V_fade)``; at omega = 0 only the torque
    limit applies before the fade (which is 0 there); a negative omega counts as 0.
    """
    _, t_min = torque_envelope_nm(np.maximum(omega_radps, 0.0), eds.max_torque_nm,
                                  eds.max_power_w, math.inf, eds.max_regen_torque_nm,
                                  eds.max_regen_power_w)
    limit_nm = -t_min
    if fade_speed_kmh > 0.0:
        fade = np.clip(speed_kmh / fade_speed_kmh, 0.0, 1.0)
    else:
        fade = (speed_kmh > 0.0).astype(np.float64)
    return limit_nm * fade


def envelope_flags(torque_nm: np.ndarray, speed_rpm: np.ndarray, eds: EdsParams) -> np.ndarray:
    """True where (N, T) lies outside the EDS drive or regen envelope.

    The envelope (:func:`edtest.plant.eds.torque_envelope_nm`) with every limit widened by the
    relative slack ``_ENVELOPE_SLACK`` (a point computed exactly on a limit is inside); a speed
    above the widened maximum speed is outside at any torque, a negative speed counts as 0.
    """
    slack = 1.0 + _ENVELOPE_SLACK
    t_max, t_min = torque_envelope_nm(np.maximum(speed_rpm / RPM_PER_RADPS, 0.0),
                                      eds.max_torque_nm * slack, eds.max_power_w * slack,
                                      math.inf, eds.max_regen_torque_nm * slack,
                                      eds.max_regen_power_w * slack)
    over = speed_rpm > eds.max_speed_rpm * slack
    over |= (torque_nm > 0.0) & (torque_nm > t_max)
    over |= (torque_nm < 0.0) & (torque_nm < t_min)
    return np.asarray(over, dtype=bool)


def compute_demand(cycle: Cycle, vehicle: VehicleParams, conversion: ConversionParams,
                   eds: EdsParams) -> Demand:
    """Motor speed and torque demand of ``cycle`` for ``vehicle`` (vectorised numpy).

    Parameters
    ----------
    cycle
        The driving cycle (its own samples are used; resample it first for a control step).
    vehicle
        Vehicle parameters (Table 1 + eta_T, delta, g, grade, optional coastdown).
    conversion
        Regen rule and its values (T_k for ``paper``, the fade speed for ``physical``).
    eds
        EDS envelope: the regen limits (``physical``) and the flagged drive limits.

    Raises
    ------
    InputError
        A vehicle, conversion or EDS value the model cannot use (see ``validate_vehicle``).
    """
    validate_vehicle(vehicle)
    validate_conversion(conversion)
    validate_eds(eds)
    t = cycle.time_s
    v_kmh = cycle.speed_kmh
    accel = forward_accel_mps2(t, v_kmh)
    multi_point_grade = len(vehicle.grade.grade_rad) > 1
    distance = travelled_distance_m(t, v_kmh) if multi_point_grade else None
    load = road_load(v_kmh, accel, vehicle, distance)
    force = load.total_n
    speed_rpm = motor_speed_rpm(v_kmh, vehicle)
    omega = speed_rpm / RPM_PER_RADPS
    v_mps = v_kmh / KMH_PER_MPS
    r, i0, eta = vehicle.wheel_radius_m, vehicle.final_drive_ratio, vehicle.driveline_efficiency
    traction_nm = r * force / (i0 * eta)
    braking_power_w = np.maximum(-force, 0.0) * v_mps  # |F| v where F < 0

    if conversion.regen_rule == "paper":
        decelerating = np.zeros(t.size, dtype=bool)
        decelerating[:-1] = v_kmh[1:] < v_kmh[:-1]
        torque = np.where(decelerating, -conversion.regen_torque_nm, traction_nm)
        absorbed_w = conversion.regen_torque_nm * omega / eta
        brake = np.where(decelerating & (force < 0.0),
                         np.maximum(braking_power_w - absorbed_w, 0.0), 0.0)
    else:
        wanted_nm = r * force * eta / i0
        limit_nm = regen_torque_limit_nm(v_kmh, omega, eds, conversion.regen_fade_speed_kmh)
        braking = force < 0.0
        limited = braking & (-wanted_nm > limit_nm)
        # (+ 0.0 turns the -0.0 of a zero limit into 0.0)
        torque = np.where(braking, np.where(limited, -limit_nm, wanted_nm), traction_nm) + 0.0
        # Where the limit binds the brakes take |F| v - |T_lim| omega / eta_T; elsewhere regen
        # recovers all of it and the brake power is exactly 0.
        brake = np.where(limited, np.maximum(braking_power_w - limit_nm * omega / eta, 0.0), 0.0)

    return Demand(
        time_s=_read_only(t),
        speed_kmh=_read_only(v_kmh),
        accel_mps2=_read_only(accel),
        motor_speed_rpm=_read_only(speed_rpm),
        motor_torque_nm=_read_only(torque),
        force_n=_read_only(force),
        rolling_n=load.rolling_n,
        grade_n=load.grade_n,
        aero_n=load.aero_n,
        inertial_n=load.inertial_n,
        brake_power_w=_read_only(brake),
        over_envelope=_read_only(envelope_flags(torque, speed_rpm, eds), dtype=bool),
        regen_rule=conversion.regen_rule,
        cycle_name=cycle.name,
    )
