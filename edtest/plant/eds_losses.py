"""What the realistic EDS adds to the map: torque ripple, no-load losses, R(T), field weakening.

Torque ripple
    The air-gap torque of a PMSM pulsates at orders of the electrical frequency (6 and 12:
    slotting, the EMF's harmonics; 1 and 2: an inverter's current-sensor offset and gain
    mismatch): T(theta_e) = T (1 + a_a sin n_a theta_e + a_b sin n_b theta_e), theta_e = p phi
    (p pole pairs). Over a sub-step the mean of sin(n theta) from theta_0 to theta_0 + D is
    (cos n theta_0 - cos n(theta_0 + D)) / (n D) (``ripple_mean``): exact for the sub-step and
    free of aliasing at high speed, where the ripple's frequency passes the sub-step's. The
    ripple repeats every mechanical revolution when both orders times the pole pairs are whole
    numbers (``ripple_period_rad``: 2 pi), so the ripple is evaluated on the rotor angle taken
    modulo one revolution at the start of each control step: the cosines keep small arguments
    (a depletion run turns the rotor 2e6 rad, 48 phi = 1e8 rad, past glibc's fast argument
    reduction, where a cos costs 4 times as much), and the phase is as exact as before.

No-load (drag) torque
    With zero current a PMSM still turns against bearing friction, windage and the iron loss the
    magnets induce in the stator; the dyno supplies it, and the flange reads it:
    T_drag = sign(omega) (T_f + c_w omega^2 + P_fe0 sqrt(|omega| / omega_max) / omega_max),
    i.e. the loss powers T_f |omega|, c_w |omega|^3 and P_fe0 (|omega|/omega_max)^1.5 of the
    shipped map's loss model (``edtest/data/eds/make_map.py``), faded to 0 below 0.5 rad/s (no
    stiction jump at standstill).

Phase current, field weakening, R(T)
    I = hypot(|T| / k_t, I_d), I_d = I_fw (1 - omega_base / |omega|) above the base speed
    omega_base = P_max / T_max (the map's model). R(T) = R_ref (1 + alpha (T_w - T_ref)), alpha =
    3.93e-3 / K for copper; the map's losses hold at T_ref, so the copper loss changes by
    3 I^2 (R(T) - R_ref).

No-load DC power
    The map cannot express zero torque (eta has no meaning there): its losses are floored by the
    EDS's no-load losses, the drag power the motor's mechanics take plus what the inverter draws
    at the field-weakening current alone: P_idle + v_inv I_d + (3 R(T) + R_inv) I_d^2
    (``noload_dc_w``). So zero torque does not mean zero DC power.
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

#: Below this speed the drag torque fades linearly to 0, rad/s.
DRAG_FADE_RADPS = 0.5
#: Temperature coefficient of copper's resistance at 20 degC, 1/K (IEC 60028).
ALPHA_COPPER_PER_K = 3.93e-3


def ripple_period_rad(pole_pairs: float, order_a: float, order_b: float) -> float:
    """The rotor angle after which the torque ripple repeats, rad: 2 pi when ``pole_pairs``
    times each order is a whole number (the harmonics of a mechanical revolution), else 0 (no
    period: the ripple is evaluated on the unwrapped angle)."""
    for order in (order_a, order_b):
        k = pole_pairs * order
        if k != round(k):
            return 0.0
    return 2.0 * math.pi


@register_jitable
def revolution_angle(angle_rad: float, period_rad: float) -> float:
    """``angle_rad`` modulo ``period_rad`` in [0, period] (Python's float modulo: exact, NaN
    stays NaN), or the angle itself when the period is 0, rad."""
    if period_rad > 0.0:
        return angle_rad % period_rad
    return angle_rad


@register_jitable
def ripple_mean(theta0_e: float, dtheta_e: float, order_a: float, a_a: float, order_b: float,
                a_b: float) -> float:
    """Mean of a_a sin(n_a theta) + a_b sin(n_b theta) over [theta0, theta0 + dtheta] (fraction).

    ``order_*`` are electrical orders n (6 and 12 for a PMSM's slot and EMF harmonics; 1 and 2
    for an inverter's current-sensor offset and gain mismatch), ``a_*`` their amplitudes as a
    fraction of the torque.
    """
    out = 0.0
    if a_a != 0.0:
        out += a_a * _sin_mean(order_a, theta0_e, dtheta_e)
    if a_b != 0.0:
        out += a_b * _sin_mean(order_b, theta0_e, dtheta_e)
    return out


@register_jitable
def _sin_mean(n: float, theta0: float, dtheta: float) -> float:
    """Mean of sin(n theta) over [theta0, theta0 + dtheta]."""
    if abs(n * dtheta) < 1e-9:
        return math.sin(n * theta0)
    return (math.cos(n * theta0) - math.cos(n * (theta0 + dtheta))) / (n * dtheta)


@register_jitable
def drag_torque_nm(speed_radps: float, friction_nm: float, windage_nm_per_radps2: float,
                   iron_loss_w: float, max_speed_radps: float) -> float:
    """No-load drag torque at a speed (same sign as the speed), N*m."""
    w = abs(speed_radps)
    if w == 0.0:
        return 0.0
    t = (friction_nm + windage_nm_per_radps2 * w * w
         + iron_loss_w * math.sqrt(w / max_speed_radps) / max_speed_radps)
    if w < DRAG_FADE_RADPS:
        t *= w / DRAG_FADE_RADPS
    return t if speed_radps > 0.0 else -t


@register_jitable
def field_weakening_current_a(speed_radps: float, base_speed_radps: float,
                              fw_current_max_a: float) -> float:
    """d-axis current of field weakening above the base speed, A rms."""
    w = abs(speed_radps)
    if w <= base_speed_radps:
        return 0.0
    return fw_current_max_a * (1.0 - base_speed_radps / w)


@register_jitable
def resistance_ohm(r_ref_ohm: float, temp_c: float, ref_temp_c: float, alpha_per_k: float) -> float:
    """Winding resistance per phase at a temperature, ohm."""
    return r_ref_ohm * (1.0 + alpha_per_k * (temp_c - ref_temp_c))


@register_jitable
def noload_dc_w(i_d_a: float, r_phase_ohm: float, idle_w: float, inverter_w_per_a: float,
                inverter_r_ohm: float) -> float:
    """DC power the EDS draws at zero torque (inverter idle + field-weakening current), W."""
    return idle_w + inverter_w_per_a * i_d_a + (3.0 * r_phase_ohm + inverter_r_ohm) * i_d_a * i_d_a


@register_jitable
def floored_dc_w(map_dc_w: float, shaft_power_w: float, drag_power_w: float,
                 noload_w: float) -> float:
    """The map's DC power with its loss floored by the no-load losses, W.

    ``map_dc_w`` is the map's DC power at the shaft torque; the loss it implies, map_dc - P_shaft,
    is never less than the drag power (supplied through the shaft) plus the no-load DC power.
    """
    floor = shaft_power_w + drag_power_w + noload_w
    return map_dc_w if map_dc_w > floor else floor
