"""The realistic bench plant (``plant.model: realistic``): one control tick in sub-steps.

Each tick of the plant (the control step dt) is split into n = dt / h sub-steps (h =
``substep_s``, 1 ms by default). In each sub-step, with the (delayed) commands held:

    EDS       torque command clipped to the envelope (at the tick's start), first-order lag
              (t90), ripple of two electrical orders (6th and 12th), no-load drag
              (edtest.plant.eds_losses)
    dyno      set-point filter, PI speed loop with anti-windup, torque limit and slew rate on
              the dyno's own speed, feedforward of the measured flange torque through its
              delay and filter, first-order torque loop (edtest.plant.dyno_pi)
    shaft     two masses and the coupling, stepped exactly (edtest.plant.shaft); the flange
              reads the coupling torque
    sensors   flange low-pass, encoder counts (edtest.plant.sensors), sampled every
              ``*_sample_s``, seeded noise added at each sample

Once per tick, from the tick's means: the shaft power and the map's DC power at the shaft torque,
floored by the no-load losses (inverter idle, field-weakening current), the copper loss's change
with the winding temperature R(T), the battery simulator (with the inverter's derating when the
source limits), the thermal nodes (copper loss from the same phase current, field weakening
included), and the DC measurements (noise, filter).

The parameters are the float vector ``q`` (``Q_*``) built by ``realistic_params``; the state is
``z`` (``Z_*``) plus the feedforward delay ring. Both travel in the plant's ``PlantModel`` /
``PlantState``, so the compiled kernel, the Python path and the bench emulator run this code.

Speed: the sub-step loop is most of the simulated bench's time. It is bound by its loop-carried
chain, rotor angle -> ripple (4 libm cos of the angle within a revolution, a division) -> EDS
torque -> shaft step -> speed -> angle, and by the drag's division and square root on the
speed: about 50 ns a sub-step on a 2.6 GHz core, 10 a tick. Every operation there is the
model's, in its order (the compiled and the Python paths must give the same bits), so it is not
reordered; what is not on that chain is kept out of the loop (parameters read once a tick, no
integer division per sub-step).
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from edtest.constants import RPM_PER_RADPS
from edtest.params import BenchPlantParams, DynoParams, EdsParams
from edtest.plant.battery import source_step
from edtest.plant.dyno import dyno_torque_at_dyno
from edtest.plant.dyno_pi import decay, feedforward_at, lowpass, pi_speed_step
from edtest.plant.eds import (
    clip_torque,
    dc_power_w,
    map_efficiency,
    torque_envelope,
    torque_time_constant_s,
)
from edtest.plant.eds_losses import (
    ALPHA_COPPER_PER_K,
    drag_torque_nm,
    field_weakening_current_a,
    floored_dc_w,
    noload_dc_w,
    resistance_ohm,
    revolution_angle,
    ripple_mean,
    ripple_period_rad,
)
from edtest.plant.sensors import encoder_counts, encoder_speed_rpm, normal, seed_state
from edtest.plant.shaft import N_SHAFT_ZOH, damping_nm_s_per_rad, shaft_step, shaft_zoh
from edtest.plant.thermal import heat_split_w, node_step
from edtest.vectors import (
    CMD_BAT_MAX_CHARGE_A,
    CMD_BAT_MAX_DISCHARGE_A,
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_SPEED_RPM,
    MEAS_TORQUE_NM,
    STATUS_DYNO_LIMITED,
    STATUS_TORQUE_LIMITED,
)

#: Parameters of the realistic plant (``PlantModel.q``); Q_MODEL 0 = ideal plant.
(Q_MODEL, Q_NSUB, Q_H_S, Q_D_EDS, Q_G_EDS, Q_POLE_PAIRS, Q_RIPPLE_NA, Q_RIPPLE_A, Q_RIPPLE_NB,
 Q_RIPPLE_B, Q_FRICTION_NM,
 Q_WINDAGE, Q_IRON_W, Q_IDLE_W, Q_INV_W_PER_A, Q_INV_R_OHM, Q_FW_A, Q_BASE_RADPS, Q_R_REF_C,
 Q_KP, Q_KI, Q_SLEW, Q_D_CONV, Q_D_SP, Q_FF_DELAY_N, Q_D_FF, Q_STIFF, Q_DAMP, Q_CPR,
 Q_SPEED_GATE_N, Q_SPEED_NOISE_RPM, Q_D_TQ, Q_TQ_SAMPLE_N, Q_TQ_NOISE_NM, Q_V_NOISE, Q_I_NOISE,
 Q_D_DC, Q_EDS_TMAX, Q_EDS_PMAX, Q_EDS_WMAX, Q_EDS_TREGEN, Q_EDS_PREGEN, Q_DYNO_WMAX,
 Q_DYNO_TMAX, Q_KT, Q_R_REF, Q_INV_SHARE, Q_WIND_R, Q_WIND_C, Q_INV_R, Q_INV_C, Q_COOLANT_C,
 Q_GB_RATIO, Q_GB_EFF, Q_RIPPLE_PERIOD, Q_ZOH) = range(56)
N_Q = Q_ZOH + N_SHAFT_ZOH

#: State of the realistic plant (``PlantState.z``).
(Z_W2, Z_THETA, Z_PHI, Z_INTEG, Z_TREF, Z_TDM, Z_WREF, Z_FF, Z_SUB, Z_COUNTS, Z_SPEED_RPM,
 Z_TQ_FILT, Z_TQ_NM, Z_V_V, Z_I_A, Z_RNG, N_Z) = range(17)


def _ticks(value_s: float, h_s: float) -> int:
    return max(1, int(round(value_s / h_s)))


def realistic_params(bp: BenchPlantParams, eds: EdsParams, dyno: DynoParams,
                     dt_s: float) -> np.ndarray:
    """The vector ``q`` for a plant ticking at ``dt_s`` (zeros with Q_MODEL = 0 when ideal)."""
    q = np.zeros(N_Q, dtype=np.float64)
    if bp.model != "realistic":
        return q
    n = max(1, int(round(dt_s / bp.substep_s)))
    h = dt_s / n
    tau = torque_time_constant_s(eds.torque_t90_s)
    d = decay(tau, h)
    q[Q_MODEL] = 1.0
    q[Q_NSUB] = n
    q[Q_H_S] = h
    q[Q_D_EDS] = d
    q[Q_G_EDS] = (1.0 - d) * tau / h if tau > 0.0 else 0.0  # mean of the lag over the sub-step
    le = bp.eds
    q[Q_POLE_PAIRS] = le.pole_pairs
    q[Q_RIPPLE_NA] = le.ripple_a_order
    q[Q_RIPPLE_A] = le.ripple_a_pct / 100.0
    q[Q_RIPPLE_NB] = le.ripple_b_order
    q[Q_RIPPLE_B] = le.ripple_b_pct / 100.0
    q[Q_RIPPLE_PERIOD] = ripple_period_rad(le.pole_pairs, le.ripple_a_order, le.ripple_b_order)
    q[Q_FRICTION_NM] = le.friction_nm
    q[Q_WINDAGE] = le.windage_nm_per_radps2
    q[Q_IRON_W] = le.noload_iron_loss_w
    q[Q_IDLE_W] = le.inverter_idle_w
    q[Q_INV_W_PER_A] = le.inverter_w_per_a
    q[Q_INV_R_OHM] = le.inverter_resistance_ohm
    q[Q_FW_A] = le.fw_current_max_a
    q[Q_BASE_RADPS] = eds.max_power_w / eds.max_torque_nm
    q[Q_R_REF_C] = le.resistance_ref_temp_c
    dr = bp.drive
    q[Q_KP] = dr.speed_kp_nm_per_radps
    q[Q_KI] = dr.speed_ki_nm_per_rad
    q[Q_SLEW] = dr.torque_slew_nm_per_s
    q[Q_D_CONV] = decay(dr.torque_time_constant_s, h)
    q[Q_D_SP] = decay(dr.setpoint_filter_s, h)
    q[Q_FF_DELAY_N] = int(round(dr.feedforward_delay_s / h))
    q[Q_D_FF] = decay(dr.feedforward_filter_s, h)
    sh = bp.shaft
    q[Q_STIFF] = sh.stiffness_nm_per_rad
    damping = damping_nm_s_per_rad(sh.stiffness_nm_per_rad, sh.damping_ratio,
                                   eds.rotor_inertia_kgm2, dyno.inertia_kgm2)
    q[Q_DAMP] = damping
    se = bp.sensors
    q[Q_CPR] = 4.0 * se.encoder_ppr
    q[Q_SPEED_GATE_N] = _ticks(se.speed_sample_s, h)
    q[Q_SPEED_NOISE_RPM] = se.speed_noise_rpm
    q[Q_D_TQ] = decay(se.torque_filter_s, h)
    q[Q_TQ_SAMPLE_N] = _ticks(se.torque_sample_s, h)
    q[Q_TQ_NOISE_NM] = se.torque_noise_nm
    q[Q_V_NOISE] = se.voltage_noise_v
    q[Q_I_NOISE] = se.current_noise_a
    q[Q_D_DC] = decay(se.dc_filter_s, dt_s)
    # the EDS's and the dyno's own values this module reads (from the same records as ``p``)
    q[Q_EDS_TMAX] = eds.max_torque_nm
    q[Q_EDS_PMAX] = eds.max_power_w
    q[Q_EDS_WMAX] = eds.max_speed_rpm / RPM_PER_RADPS
    q[Q_EDS_TREGEN] = eds.max_regen_torque_nm
    q[Q_EDS_PREGEN] = eds.max_regen_power_w
    q[Q_DYNO_WMAX] = dyno.max_speed_rpm / RPM_PER_RADPS
    q[Q_DYNO_TMAX] = dyno.max_torque_nm
    q[Q_KT] = eds.torque_constant_nm_per_a
    q[Q_R_REF] = eds.winding_resistance_ohm
    q[Q_INV_SHARE] = eds.inverter_loss_share
    q[Q_WIND_R] = eds.winding_thermal_resistance_k_per_w
    q[Q_WIND_C] = eds.winding_heat_capacity_j_per_k
    q[Q_INV_R] = eds.inverter_thermal_resistance_k_per_w
    q[Q_INV_C] = eds.inverter_heat_capacity_j_per_k
    q[Q_COOLANT_C] = eds.coolant_temp_c
    q[Q_GB_RATIO] = dyno.gearbox_ratio
    q[Q_GB_EFF] = dyno.gearbox_efficiency
    q[Q_ZOH:] = shaft_zoh(eds.rotor_inertia_kgm2, dyno.inertia_kgm2, sh.stiffness_nm_per_rad,
                          damping, h)
    return q


def realistic_state(q: np.ndarray, voltage_v: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Initial state ``z`` (at rest, DC voltage filter at ``voltage_v``) and the feedforward ring."""
    z = np.zeros(N_Z, dtype=np.float64)
    z[Z_V_V] = voltage_v
    z[Z_RNG] = seed_state(seed, 2)
    ring = np.zeros(int(q[Q_FF_DELAY_N]) + 1, dtype=np.float64)
    return z, ring


@register_jitable
def realistic_outputs(z: np.ndarray, out: np.ndarray) -> None:
    """Overwrite the measured quantities of ``out`` with the sensors' values."""
    out[MEAS_SPEED_RPM] = z[Z_SPEED_RPM]
    out[MEAS_TORQUE_NM] = z[Z_TQ_NM]
    out[MEAS_DC_VOLTAGE_V] = z[Z_V_V]
    out[MEAS_DC_CURRENT_A] = z[Z_I_A]


@register_jitable
def realistic_tick(q: np.ndarray, map_n: np.ndarray, map_t: np.ndarray, map_eta: np.ndarray,
                   w1: float, te: float, winding_c: float, inverter_c: float, z: np.ndarray,
                   ring: np.ndarray, c: np.ndarray, enabled: bool, dt_s: float) -> tuple:
    """One plant tick of the realistic plant.

    Parameters
    ----------
    q
        ``realistic_params``.
    map_n, map_t, map_eta
        The efficiency map (shaft torque axis).
    w1, te, winding_c, inverter_c
        Rotor speed (rad/s), EDS torque state (N*m), winding and inverter temperatures (degC)
        at the tick's start.
    z, ring
        The realistic plant's state and feedforward ring, updated in place.
    c
        The command in force over the tick (after the command delay line).
    enabled
        Drives enabled.
    dt_s
        Tick, s.

    Returns
    -------
    tuple
        (speed_radps, eds_torque_nm, coupling_torque_nm, dyno_torque_nm, voltage_v, current_a,
        shaft_power_w, status, winding_c, inverter_c) at the tick's end.
    """
    status = 0
    n_sub = int(q[Q_NSUB])
    h = q[Q_H_S]
    t_max, t_min = torque_envelope(w1, q[Q_EDS_TMAX], q[Q_EDS_PMAX], q[Q_EDS_WMAX],
                                   q[Q_EDS_TREGEN], q[Q_EDS_PREGEN])
    target = 0.0
    if enabled:
        target, clipped = clip_torque(c[CMD_TORQUE_NM], t_max, t_min)
        if clipped:
            status |= STATUS_TORQUE_LIMITED
    w_lim = q[Q_DYNO_WMAX]
    w_cmd = c[CMD_SPEED_RPM] / RPM_PER_RADPS if enabled else 0.0
    w_cmd = min(max(w_cmd, -w_lim), w_lim)
    t_dyno_max = q[Q_DYNO_TMAX]
    w2 = z[Z_W2]
    th = z[Z_THETA]
    phi = z[Z_PHI]
    integ = z[Z_INTEG]
    tref = z[Z_TREF]
    tdm = z[Z_TDM]
    wref = z[Z_WREF]
    ff = z[Z_FF]
    tq_f = z[Z_TQ_FILT]
    rng = z[Z_RNG]
    sub = int(z[Z_SUB])
    k_s = q[Q_STIFF]
    c_s = q[Q_DAMP]
    pp = q[Q_POLE_PAIRS]
    w_max = q[Q_EDS_WMAX]
    n_ff = int(q[Q_FF_DELAY_N])
    n_tq = int(q[Q_TQ_SAMPLE_N])
    n_sp = int(q[Q_SPEED_GATE_N])
    cpr = q[Q_CPR]
    # the parameters of the sub-step loop, held in locals (the same values, read once a tick)
    g_eds, d_eds = q[Q_G_EDS], q[Q_D_EDS]
    friction, windage, iron = q[Q_FRICTION_NM], q[Q_WINDAGE], q[Q_IRON_W]
    n_a, a_a, n_b, a_b = q[Q_RIPPLE_NA], q[Q_RIPPLE_A], q[Q_RIPPLE_NB], q[Q_RIPPLE_B]
    d_sp, d_ff, d_conv, d_tq = q[Q_D_SP], q[Q_D_FF], q[Q_D_CONV], q[Q_D_TQ]
    kp, ki, slew = q[Q_KP], q[Q_KI], q[Q_SLEW]
    half_h = 0.5 * h
    # the sub-step counter's residues, advanced by one per sub-step (no division in the loop):
    # ring slots sub % len and (sub - n_ff) % len, sample phases sub % n_tq and sub % n_sp
    n_ring = ring.shape[0]
    i_write = sub % n_ring
    i_read = (sub - n_ff) % n_ring
    k_tq = sub % n_tq
    k_sp = sub % n_sp
    sum_te = 0.0
    sum_drag = 0.0
    sum_pe = 0.0
    sum_pdrag = 0.0
    dyno_limited = False
    tc = k_s * th + c_s * (w1 - w2)
    # the ripple's angle: the rotor angle modulo its period (small cos arguments), advanced as phi
    phi_r = revolution_angle(phi, q[Q_RIPPLE_PERIOD])
    for _ in range(n_sub):
        te_mean = target + (te - target) * g_eds
        te = target + (te - target) * d_eds
        drag = drag_torque_nm(w1, friction, windage, iron, w_max)
        rip = ripple_mean(pp * phi_r, pp * w1 * h, n_a, a_a, n_b, a_b)
        t_out = te_mean * (1.0 + rip) - drag
        wref = lowpass(wref, w_cmd, d_sp)
        ff = feedforward_at(ring, i_write, i_read, tc, ff, d_ff)
        i_write = i_write + 1 if i_write + 1 < n_ring else 0
        i_read = i_read + 1 if i_read + 1 < n_ring else 0
        tref, integ, lim = pi_speed_step(integ, tref, wref - w2, -ff, kp, ki, t_dyno_max, slew,
                                         h)
        if lim:
            dyno_limited = True
        tdm = lowpass(tdm, tref, d_conv)
        w1n, w2, th = shaft_step(q, Q_ZOH, w1, w2, th, t_out, tdm)
        w_sum = w1 + w1n
        phi += half_h * w_sum
        phi_r += half_h * w_sum
        sum_te += te_mean
        sum_drag += drag
        sum_pe += te_mean * 0.5 * w_sum
        sum_pdrag += drag * 0.5 * w_sum
        w1 = w1n
        tc = k_s * th + c_s * (w1 - w2)
        tq_f = lowpass(tq_f, tc, d_tq)
        k_tq = k_tq + 1 if k_tq + 1 < n_tq else 0
        if k_tq == 0:  # (sub + 1) % n_tq == 0
            g, rng = normal(rng)
            z[Z_TQ_NM] = tq_f + q[Q_TQ_NOISE_NM] * g
        k_sp = k_sp + 1 if k_sp + 1 < n_sp else 0
        if k_sp == 0:  # (sub + 1) % n_sp == 0
            counts = encoder_counts(phi, cpr)
            g, rng = normal(rng)
            z[Z_SPEED_RPM] = (encoder_speed_rpm(counts, z[Z_COUNTS], cpr, n_sp * h)
                              + q[Q_SPEED_NOISE_RPM] * g)
            z[Z_COUNTS] = counts
    sub += n_sub
    if dyno_limited and (abs(tref) >= t_dyno_max * (1.0 - 1e-9)):
        status |= STATUS_DYNO_LIMITED

    # electrical side, from the tick's means
    te_avg = sum_te / n_sub
    t_shaft = te_avg - sum_drag / n_sub
    p_shaft = (sum_pe - sum_pdrag) / n_sub
    p_drag = sum_pdrag / n_sub
    w_rpm = w1 * RPM_PER_RADPS
    eta = map_efficiency(w_rpm, t_shaft, map_n, map_t, map_eta)
    map_dc = dc_power_w(p_shaft, eta)
    i_d = field_weakening_current_a(w1, q[Q_BASE_RADPS], q[Q_FW_A])
    k_t = q[Q_KT]
    r_ref = q[Q_R_REF]
    i_q = abs(te_avg) / k_t
    i_ph = math.sqrt(i_q * i_q + i_d * i_d)
    r_now = resistance_ohm(r_ref, winding_c, q[Q_R_REF_C], ALPHA_COPPER_PER_K)
    noload = noload_dc_w(i_d, r_now, q[Q_IDLE_W], q[Q_INV_W_PER_A], q[Q_INV_R_OHM])
    p_dc = floored_dc_w(map_dc, p_shaft, p_drag, noload)
    if p_dc == map_dc:
        p_dc += 3.0 * i_ph * i_ph * (r_now - r_ref)
    current, voltage, bat_status, scale, p_dc = source_step(
        c[CMD_BAT_VOLTAGE_V], c[CMD_BAT_RESISTANCE_OHM], c[CMD_BAT_MAX_DISCHARGE_A],
        c[CMD_BAT_MAX_CHARGE_A], p_dc)
    if bat_status != 0:
        status |= bat_status
        te *= scale  # the inverter derates to the DC power the source delivered
        p_shaft *= scale

    q_w, q_i = heat_split_w(k_t * i_ph, p_dc - p_shaft, k_t, r_now, q[Q_INV_SHARE])
    wind = node_step(winding_c, q_w, q[Q_WIND_R], q[Q_WIND_C], q[Q_COOLANT_C], dt_s)
    inv = node_step(inverter_c, q_i, q[Q_INV_R], q[Q_INV_C], q[Q_COOLANT_C], dt_s)

    g, rng = normal(rng)
    z[Z_V_V] = lowpass(z[Z_V_V], voltage + q[Q_V_NOISE] * g, q[Q_D_DC])
    g, rng = normal(rng)
    z[Z_I_A] = lowpass(z[Z_I_A], current + q[Q_I_NOISE] * g, q[Q_D_DC])

    z[Z_W2] = w2
    z[Z_THETA] = th
    z[Z_PHI] = phi
    z[Z_INTEG] = integ
    z[Z_TREF] = tref
    z[Z_TDM] = tdm
    z[Z_WREF] = wref
    z[Z_FF] = ff
    z[Z_TQ_FILT] = tq_f
    z[Z_RNG] = rng
    z[Z_SUB] = sub
    t_dyno = dyno_torque_at_dyno(tdm, w2, q[Q_GB_RATIO], q[Q_GB_EFF])
    return w1, te, tc, t_dyno, voltage, current, p_shaft, status, wind, inv
