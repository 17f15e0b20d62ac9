"""The dynamometer's speed controller as a drive has it: PI, anti-windup, torque limit, slew rate.

Each sub-step h (the drive's speed-loop period) the frequency converter computes::

    e     = omega_ref - omega_dyno                       speed error at the dyno's own encoder
    u     = T_ff + K_p e + I                             I: the integral part, N*m
    T_ref = clamp(u, -T_max, +T_max), then |T_ref - T_ref,prev| <= S h   (slew rate S, N*m/s)
    I    += K_i e h   only while u is inside the limit, or e drives it back (conditional
                      integration: the anti-windup of most industrial drives)

and its torque (current) loop follows T_ref with a first-order lag. T_ff is the feedforward from
the *measured* shaft torque: T_ff = -T_flange, taken through the converter's own delay and
filter (``feedforward_step``), so that the PI only has to accelerate the dyno's own inertia.
omega_ref is the speed command through the drive's set-point filter (first order).

Functions are plain scalar code, compiled into the simulated bench's kernel and run by the bench
emulator alike.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable


def decay(tau_s: float, h_s: float) -> float:
    """exp(-h / tau) of a first-order filter with time constant tau at step h (tau = 0: 0)."""
    return math.exp(-h_s / tau_s) if tau_s > 0.0 else 0.0


@register_jitable
def lowpass(value: float, target: float, d: float) -> float:
    """One step of a first-order filter with decay factor ``d`` = exp(-h / tau)."""
    return target + (value - target) * d


@register_jitable
def pi_speed_step(integral_nm: float, t_prev_nm: float, error_radps: float, ff_nm: float,
                  kp: float, ki: float, t_max_nm: float, slew_nm_per_s: float,
                  h_s: float) -> tuple[float, float, bool]:
    """One period of the PI speed controller.

    Parameters
    ----------
    integral_nm
        Integral part I at the start of the period, N*m.
    t_prev_nm
        Torque reference of the previous period, N*m (for the slew-rate limit).
    error_radps
        omega_ref - omega, rad/s.
    ff_nm
        Torque feedforward, N*m.
    kp, ki
        Proportional gain (N*m per rad/s) and integral gain (N*m per rad).
    t_max_nm
        Torque limit (motor shaft), N*m.
    slew_nm_per_s
        Largest change of the torque reference per second, N*m/s.
    h_s
        Period, s.

    Returns
    -------
    (t_ref_nm, integral_nm, limited)
        The torque reference, the new integral part, and whether the limit or slew clipped it.
    """
    trial = integral_nm + ki * error_radps * h_s
    u = ff_nm + kp * error_radps + trial
    limited = False
    if u > t_max_nm:
        limited = True
        if error_radps > 0.0:
            trial = integral_nm  # winding up against the limit: hold the integral
        u = t_max_nm
    elif u < -t_max_nm:
        limited = True
        if error_radps < 0.0:
            trial = integral_nm
        u = -t_max_nm
    step = slew_nm_per_s * h_s
    if u > t_prev_nm + step:
        u = t_prev_nm + step
        limited = True
    elif u < t_prev_nm - step:
        u = t_prev_nm - step
        limited = True
    return u, trial, limited


@register_jitable
def feedforward_at(ring: np.ndarray, i_write: int, i_read: int, flange_nm: float,
                   ff_filtered_nm: float, d_filter: float) -> float:
    """Push the newest flange reading into the delay ring at slot ``i_write``, filter slot ``i_read``.

    The delay line of :func:`feedforward_step` with its two slots given (the realistic plant's
    sub-step loop advances them by one per sub-step instead of dividing); returns the new filter
    state, N*m.
    """
    ring[i_write] = flange_nm
    return lowpass(ff_filtered_nm, ring[i_read], d_filter)


@register_jitable
def feedforward_step(ring: np.ndarray, pos: int, n_delay: int, flange_nm: float, ff_filtered_nm: float,
                     d_filter: float) -> float:
    """Push the newest flange reading into the delay ring and filter the delayed one.

    Parameters
    ----------
    ring
        float64 array of length >= n_delay + 1 (a scalar delay line, sub-steps).
    pos
        Sub-step counter (the ring index is ``pos % len(ring)``).
    n_delay
        Delay in sub-steps.
    flange_nm
        Flange reading of this sub-step, N*m.
    ff_filtered_nm
        The filter's state, N*m.
    d_filter
        exp(-h / tau_filter).

    Returns
    -------
    float
        The new filter state (the feedforward is its negative).
    """
    n = ring.shape[0]
    return feedforward_at(ring, pos % n, (pos - n_delay) % n, flange_nm, ff_filtered_nm, d_filter)
