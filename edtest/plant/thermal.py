"""Lumped thermal model of the EDS: winding and inverter, each a first-order node to the coolant.

Heat (the paper's Q = I^2 R dt, with the rest of the map's losses)::

    I_ph = |T| / k_t                          phase current, A rms (k_t: torque constant)
    Q_cu = 3 I_ph^2 R_ph                      copper loss of the three phase windings, W
    P_loss = P_dc - P_mech                    total EDS loss from the efficiency map, W (>= 0)
    P_rest = max(0, P_loss - Q_cu)            iron, stray, friction and inverter losses, W
    Q_inverter = s P_rest                     s = ``inverter_loss_share``
    Q_winding  = Q_cu + (1 - s) P_rest

Each node: C dT/dt = Q - (T - T_coolant) / R_th, stepped exactly for Q held over the step::

    T_k+1 = T_ss + (T_k - T_ss) exp(-dt / (R_th C)),   T_ss = T_coolant + Q R_th

so the steady state is T_coolant + Q R_th.
"""

from __future__ import annotations

from numba.extending import register_jitable

from edtest.plant.numerics import first_order_step


@register_jitable
def heat_split_w(torque_nm: float, loss_w: float, k_t_nm_per_a: float, r_phase_ohm: float,
                 inverter_share: float) -> tuple[float, float]:
    """Heat into the winding and the inverter nodes, W.

    Parameters
    ----------
    torque_nm
        Motor torque, N*m.
    loss_w
        Total EDS loss P_dc - P_mech from the efficiency map, W.
    k_t_nm_per_a, r_phase_ohm
        Torque constant (N*m per A rms) and winding resistance per phase (ohm).
    inverter_share
        Share of the non-copper losses dissipated in the inverter, 0..1.
    """
    i_ph = abs(torque_nm) / k_t_nm_per_a
    q_cu = 3.0 * i_ph * i_ph * r_phase_ohm
    rest = loss_w - q_cu
    if rest < 0.0:
        rest = 0.0
    return q_cu + (1.0 - inverter_share) * rest, inverter_share * rest


@register_jitable
def node_step(temp_c: float, heat_w: float, r_th_k_per_w: float, c_th_j_per_k: float,
              coolant_c: float, dt_s: float) -> float:
    """One exact step of a first-order thermal node cooled to the coolant, degC."""
    t_ss = coolant_c + heat_w * r_th_k_per_w
    return first_order_step(temp_c, t_ss, r_th_k_per_w * c_th_j_per_k, dt_s)
