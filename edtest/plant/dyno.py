"""The dynamometer system: frequency converter + dynamometer + reduction gearbox, speed-controlled.

Mechanics (referred to the motor shaft; omega = motor speed, rad/s)::

    J_rotor d(omega)/dt = T_eds - T_shaft          EDS rotor, torque flange between EDS and gearbox
    J_dyno  d(omega)/dt = T_shaft + T_dm           dyno + gearbox + coupling (``inertia_kgm2``)

T_dm is the torque the dynamometer applies through the gearbox, at the motor shaft. The dyno's
own torque at its shaft (speed ratio omega_dyno / omega = ``gearbox_ratio``, efficiency eta_gb):

    T_dyno = T_dm / (ratio eta_gb)   when the dyno drives (power flows dyno -> EDS)
    T_dyno = T_dm eta_gb / ratio     when it absorbs  (power flows EDS -> dyno)

and |T_dyno| <= ``max_torque_nm`` / ratio (the rating is given at the motor shaft).

Speed loop: a proportional speed controller with shaft-torque feedforward. The converter reads
the torque flange directly (no CAN in that path) and its torque loop is much faster than the
control step, so it applies T_dm = K_p (omega_cmd - omega) - T_shaft, which gives

    J_dyno d(omega)/dt = K_p (omega_cmd - omega)

a first-order closed loop with time constant J_dyno / K_p; K_p = J_dyno 2 pi f_bw sets the
bandwidth f_bw (``speed_bandwidth_hz``). The gearbox loss is part of the converter's
feedforward (its own calibrated loss model), so it does not disturb the speed, only the dyno's
torque. Stepped exactly for a command held over the step. When T_dyno would exceed its limit it is
clipped (``STATUS_DYNO_LIMITED``) and the shaft accelerates by (T_eds + T_dm,clipped) / J_total.
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

from edtest.plant.numerics import first_order_step


@register_jitable
def speed_time_constant_s(bandwidth_hz: float) -> float:
    """Closed speed-loop time constant 1 / (2 pi f_bw), s."""
    return 1.0 / (2.0 * math.pi * bandwidth_hz)


@register_jitable
def dyno_torque_at_dyno(t_dm_nm: float, speed_radps: float, ratio: float,
                        gearbox_eff: float) -> float:
    """Dyno torque at its own shaft for a torque T_dm it applies at the motor shaft, N*m."""
    if t_dm_nm * speed_radps > 0.0:  # dyno drives the EDS
        return t_dm_nm / (ratio * gearbox_eff)
    return t_dm_nm * gearbox_eff / ratio  # dyno absorbs (or standstill)


@register_jitable
def dyno_step(speed_radps: float, speed_cmd_radps: float, eds_torque_nm: float, dt_s: float,
              j_dyno_kgm2: float, j_rotor_kgm2: float, bandwidth_hz: float, ratio: float,
              gearbox_eff: float, max_torque_nm: float) -> tuple[float, float, float, float, bool]:
    """Advance the shaft speed one step under the dyno's speed loop.

    Parameters
    ----------
    speed_radps
        Motor shaft speed at the start of the step, rad/s.
    speed_cmd_radps
        Speed command the converter holds over the step (motor shaft), rad/s.
    eds_torque_nm
        EDS (air-gap) torque over the step (its mean), N*m.
    dt_s
        Step, s.
    j_dyno_kgm2, j_rotor_kgm2
        Dyno-side inertia and EDS rotor inertia at the motor shaft, kg*m^2.
    bandwidth_hz, ratio, gearbox_eff, max_torque_nm
        Speed-loop bandwidth, gearbox speed ratio and efficiency, torque rating at the motor shaft.

    Returns
    -------
    (speed_next_radps, accel_radps2, t_dm_nm, t_dyno_nm, limited)
        Speed at the end of the step, mean acceleration, dyno torque at the motor shaft and at
        the dyno shaft, and whether the dyno's torque limit clipped it.
    """
    tau = speed_time_constant_s(bandwidth_hz)
    speed_next = first_order_step(speed_radps, speed_cmd_radps, tau, dt_s)
    accel = (speed_next - speed_radps) / dt_s
    # T_dm = J_dyno accel - T_shaft, T_shaft = T_eds - J_rotor accel
    t_dm = (j_dyno_kgm2 + j_rotor_kgm2) * accel - eds_torque_nm
    t_dyno = dyno_torque_at_dyno(t_dm, speed_radps, ratio, gearbox_eff)
    t_dyno_max = max_torque_nm / ratio
    if abs(t_dyno) <= t_dyno_max:
        return speed_next, accel, t_dm, t_dyno, False
    t_dyno = t_dyno_max if t_dyno > 0.0 else -t_dyno_max
    if t_dm * speed_radps > 0.0:
        t_dm = t_dyno * ratio * gearbox_eff
    else:
        t_dm = t_dyno * ratio / gearbox_eff
    accel = (eds_torque_nm + t_dm) / (j_dyno_kgm2 + j_rotor_kgm2)
    return speed_radps + accel * dt_s, accel, t_dm, t_dyno, True
