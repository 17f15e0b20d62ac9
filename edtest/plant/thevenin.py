"""Thevenin battery model: OCV(SOC, T) and R0(SOC, T) tables, 1-3 RC pairs, pack temperature.

The equivalent circuit (current I in A, + = discharge)::

    U = OCV(SOC, T) - I R0(SOC, T) - sum_i v_i
    dv_i/dt = -v_i / tau_i + I / C_i,    R_i = tau_i / C_i,     R_i(SOC), tau_i(SOC)
    C_th dT/dt = I^2 R0 + sum_i v_i^2 / R_i - (T - T_amb) / R_th

Each RC pair is advanced exactly for a current held over the step (zero-order hold)::

    a_i = exp(-dt / tau_i);   v_i <- a_i v_i + R_i (1 - a_i) I

The control system runs it each step from the *measured* current and sends the battery simulator
``U_set = OCV - sum v_i`` and ``R = R0`` (the simulator adds the ohmic drop): the same two command
signals as the R_int model, so the compiled kernel and a CAN bench's battery simulator take it
alike. :mod:`edtest.fit.hppc` identifies R0, R_i and tau_i from a pulse test with the same
:func:`rc_step`.

Scalar code (:func:`numba.extending.register_jitable`): plain Python when called from Python,
compiled into the simulated bench's kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from edtest.plant.battery import interp_table
from edtest.plant.numerics import bracket, first_order_step

#: Most RC pairs a model may have.
MAX_PAIRS = 3


@register_jitable
def interp_2d(x: float, y: float, xs: np.ndarray, ys: np.ndarray, table: np.ndarray) -> float:
    """Bilinear interpolation of ``table[i_x, j_y]``, clamped at the table's edges.

    Parameters
    ----------
    x, y
        Abscissae (e.g. SOC 0..1 and temperature degC).
    xs, ys
        Increasing grids, lengths ``table.shape``.
    table
        Values on the grid.
    """
    ny = ys.shape[0]
    if ny == 1:
        return interp_table(x, xs, table[:, 0])
    if y <= ys[0]:
        return interp_table(x, xs, table[:, 0])
    if y >= ys[ny - 1]:
        return interp_table(x, xs, table[:, ny - 1])
    j = bracket(ys, y)
    w = (y - ys[j]) / (ys[j + 1] - ys[j])
    lo = interp_table(x, xs, table[:, j])
    hi = interp_table(x, xs, table[:, j + 1])
    return lo + w * (hi - lo)


@register_jitable
def rc_step(v_v: float, current_a: float, r_ohm: float, tau_s: float, dt_s: float) -> float:
    """One RC pair over ``dt_s`` at a held current: the new overpotential, V."""
    if tau_s <= 0.0:
        return r_ohm * current_a
    a = math.exp(-dt_s / tau_s)
    return a * v_v + r_ohm * (1.0 - a) * current_a


@register_jitable
def pack_temp_step(temp_c: float, heat_w: float, ambient_c: float, r_k_per_w: float,
                   c_j_per_k: float, dt_s: float) -> float:
    """Lumped pack temperature after ``dt_s`` (exact for a held heat flow), degC."""
    tau = r_k_per_w * c_j_per_k
    target = ambient_c + heat_w * r_k_per_w
    return first_order_step(temp_c, target, tau, dt_s)
