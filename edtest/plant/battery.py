"""Battery model and battery simulator: OCV(SOC), voltage sag, current for a power, limits, SOC.

Two users share these pure functions:

- the **control system's battery model** (``edtest.control.system``) integrates the SOC from the
  measured DC power and sets the battery simulator's state: OCV(SOC), R and current limits;
- the **battery simulator** (the DC source of the bench, ``edtest.plant.plant``) delivers the
  current the EDS draws at the voltage that state implies.

Equations (the paper's battery, docs/design.md)::

    U = OCV(SOC) - I R                          V, I in A (+ = discharge), R in ohm
    P = U I = (OCV - I R) I                     W (+ = discharge)
    I = (OCV - sqrt(OCV^2 - 4 R P)) / (2 R)     the physical (small-current) root
      = 2 P / (OCV + sqrt(OCV^2 - 4 R P))       same root, written without cancellation (R >= 0)
    SOC_k+1 = SOC_k - U I dt / E_a              E_a in J; a charge (I < 0) raises the SOC

When OCV^2 < 4 R P the source cannot deliver P at any current: it delivers its maximum-power
point I = OCV / (2 R) (P_max = OCV^2 / (4 R)) and reports ``STATUS_POWER_LIMITED``. A current beyond
the discharge or charge limit is clipped and reported with ``STATUS_CURRENT_LIMITED``. Nothing is
clipped silently: every clip sets its status bit, which the bench returns and the run records.

All functions are plain scalar code, decorated with :func:`numba.extending.register_jitable`: they
run as ordinary Python when called from Python and are compiled into the simulated bench's kernel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba.extending import register_jitable

from edtest.plant.numerics import bracket
from edtest.vectors import STATUS_CURRENT_LIMITED, STATUS_POWER_LIMITED


@register_jitable
def interp_table(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """Linear interpolation in an increasing table, clamped to its end values.

    Parameters
    ----------
    x
        Abscissa (e.g. SOC, 0..1).
    xs, ys
        Table, ``xs`` strictly increasing, same length >= 1.
    """
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    lo = bracket(xs, x)  # xs[lo] <= x < xs[hi]
    hi = lo + 1
    frac = (x - xs[lo]) / (xs[hi] - xs[lo])
    return ys[lo] + frac * (ys[hi] - ys[lo])


@register_jitable
def ocv_v(soc: float, ocv_soc: np.ndarray, ocv_table_v: np.ndarray) -> float:
    """Open-circuit voltage OCV(SOC) of the pack, V (table clamped at its ends)."""
    return interp_table(soc, ocv_soc, ocv_table_v)


@register_jitable
def current_for_power(ocv: float, r_ohm: float, power_w: float) -> tuple[float, int]:
    """Current that delivers ``power_w`` from a source OCV behind R.

    Parameters
    ----------
    ocv
        Open-circuit (set-point) voltage, V.
    r_ohm
        Internal resistance, ohm (>= 0).
    power_w
        Requested DC power at the terminals, W (+ = discharge, - = charge).

    Returns
    -------
    (current_a, status)
        Current, A (+ = discharge); ``STATUS_POWER_LIMITED`` when the request exceeds the
        maximum-power point OCV^2 / (4 R) and that point was delivered instead, else 0.
    """
    if ocv <= 0.0:
        if power_w > 0.0:
            return 0.0, STATUS_POWER_LIMITED
        return 0.0, 0
    disc = ocv * ocv - 4.0 * r_ohm * power_w
    if disc < 0.0:
        return ocv / (2.0 * r_ohm), STATUS_POWER_LIMITED
    return 2.0 * power_w / (ocv + math.sqrt(disc)), 0


@register_jitable
def battery_sim_step(
    ocv: float, r_ohm: float, max_discharge_a: float, max_charge_a: float, power_w: float
) -> tuple[float, float, int]:
    """The battery simulator's output for one step: the current and voltage for a power demand.

    Parameters
    ----------
    ocv, r_ohm
        The state the control system set: voltage set-point OCV(SOC), V; resistance, ohm.
    max_discharge_a, max_charge_a
        Current limits, A (both >= 0; charge limit as a magnitude).
    power_w
        DC power the EDS draws, W (+ = discharge).

    Returns
    -------
    (current_a, voltage_v, status)
        Delivered current (A, + = discharge), terminal voltage U = OCV - I R (V) and the status
        bits ``STATUS_POWER_LIMITED`` / ``STATUS_CURRENT_LIMITED`` for whatever was clipped.
    """
    current, status = current_for_power(ocv, r_ohm, power_w)
    if current > max_discharge_a:
        current = max_discharge_a
        status |= STATUS_CURRENT_LIMITED
    elif current < -max_charge_a:
        current = -max_charge_a
        status |= STATUS_CURRENT_LIMITED
    return current, ocv - current * r_ohm, status


@register_jitable
def source_step(
    ocv: float, r_ohm: float, max_discharge_a: float, max_charge_a: float, power_w: float
) -> tuple[float, float, int, float, float]:
    """:func:`battery_sim_step`, and what the inverter does when the source clips: it derates to
    the DC power the source delivered.

    Returns
    -------
    (current_a, voltage_v, status, scale, dc_power_w)
        As :func:`battery_sim_step`; ``scale`` (0..1) is the share of the demanded DC power the
        source delivered (1 when nothing was clipped: multiply the shaft torque and power by it),
        ``dc_power_w`` the DC power that flowed, W.
    """
    current, voltage, status = battery_sim_step(ocv, r_ohm, max_discharge_a, max_charge_a, power_w)
    scale = 1.0
    if status != 0:
        scale = voltage * current / power_w if power_w != 0.0 else 1.0
        scale = min(max(scale, 0.0), 1.0)
        power_w = voltage * current
    return current, voltage, status, scale, power_w


@register_jitable
def soc_step(soc: float, voltage_v: float, current_a: float, dt_s: float,
             capacity_j: float) -> float:
    """SOC by energy over one step: SOC - U I dt / E_a (a charge, I < 0, raises it).

    Parameters
    ----------
    soc
        State of charge before the step, 0..1.
    voltage_v, current_a
        Terminal voltage (V) and current (A, + = discharge) over the step.
    dt_s
        Step, s.
    capacity_j
        Energy capacity E_a, J.
    """
    return soc - voltage_v * current_a * dt_s / capacity_j


#: SOC bases (``battery.soc_basis``): what one unit of SOC counts.
SOC_BASIS_TERMINAL = 0  # energy at the terminals, integral of U I dt / E_a (the paper)
SOC_BASIS_INTERNAL = 1  # energy of the cells, integral of OCV I dt / E_a (the I^2 R loss counts)
SOC_BASIS_COULOMB = 2  # charge, integral of I dt / Q (as battery simulators and BMSs count)
SOC_BASES = {"terminal": SOC_BASIS_TERMINAL, "internal": SOC_BASIS_INTERNAL,
             "coulomb": SOC_BASIS_COULOMB}


@register_jitable
def soc_step_basis(soc: float, basis: float, voltage_v: float, ocv_v: float, current_a: float,
                   dt_s: float, capacity_j: float, capacity_as: float) -> float:
    """SOC over one step on the plan's basis (``SOC_BASIS_*``).

    Terminal: SOC - U I dt / E_a (:func:`soc_step`, the paper). Internal: SOC - OCV I dt / E_a:
    on discharge the cells give OCV I, of which R I^2 heats the pack, so a step costs more SOC than
    its terminal energy (the terminal basis overstates the range by that loss). Coulomb:
    SOC - I dt / Q with Q = E_a / mean OCV, A*s.

    Parameters
    ----------
    soc
        State of charge before the step, 0..1.
    basis
        ``SOC_BASIS_*`` code.
    voltage_v, ocv_v, current_a
        Terminal voltage (V), open-circuit voltage the simulator was set to (V) and current
        (A, + = discharge) over the step.
    dt_s
        Step, s.
    capacity_j, capacity_as
        Energy capacity E_a (J) and charge capacity Q (A*s).
    """
    if basis == SOC_BASIS_COULOMB:
        return soc - current_a * dt_s / capacity_as
    if basis == SOC_BASIS_INTERNAL:
        return soc - ocv_v * current_a * dt_s / capacity_j
    return soc_step(soc, voltage_v, current_a, dt_s, capacity_j)


def charge_capacity_as(capacity_j: float, ocv_soc: Sequence[float] | np.ndarray,
                       ocv_table_v: Sequence[float] | np.ndarray) -> float:
    """Q = E_a / mean OCV over SOC 0..1 (trapezoidal over the table), A*s: the charge that, drawn
    at the open-circuit voltage, gives the energy capacity."""
    soc = np.asarray(ocv_soc, dtype=np.float64)
    v = np.asarray(ocv_table_v, dtype=np.float64)
    grid = np.linspace(0.0, 1.0, 1001)
    mean_v = float(np.mean(np.interp(grid, soc, v)))
    return capacity_j / mean_v


@register_jitable
def charge_limit_a(soc: float, max_charge_a: float, taper_start_soc: float) -> float:
    """Charge-current limit the battery model allows at this SOC, A (>= 0).

    The BMS of a traction battery tapers the charge (regen) current as the pack approaches full;
    here linearly from ``max_charge_a`` at ``taper_start_soc`` to 0 at SOC = 1, so that regen on a
    full pack is refused (clipped and reported) instead of pushing the SOC above 1.
    """
    if soc >= 1.0:
        return 0.0
    if soc <= taper_start_soc or taper_start_soc >= 1.0:
        return max_charge_a
    return max_charge_a * (1.0 - soc) / (1.0 - taper_start_soc)
