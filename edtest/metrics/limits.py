"""Peaks of the limited quantities: temperatures, DC current, DC voltage, power.

Current and power are at the battery simulator's DC terminals, positive = discharge; the charge
(regeneration) figures are magnitudes of the negative side. Mechanical power is motor shaft power
``meas_torque_nm * meas_speed`` (rad/s). An empty record gives NaN everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from edtest.constants import RPM_PER_RADPS, W_PER_KW
from edtest.metrics._arrays import BLOCK_ROWS, Columns, block_reader, column
from edtest.metrics.metric import positive_part
from edtest.record import RunRecord
from edtest.signals import (
    COL_DC_CURRENT_A,
    COL_DC_POWER_W,
    COL_DC_VOLTAGE_V,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_RPM,
    COL_MEAS_TORQUE_NM,
    COL_WINDING_TEMP_C,
)


@dataclass(frozen=True)
class Peaks:
    """Extremes over a record.

    Attributes
    ----------
    winding_temp_c, inverter_temp_c
        Highest winding and inverter temperature, degC.
    discharge_current_a, charge_current_a
        Highest discharge current and highest charge current (magnitude), A; 0 when the current
        never had that sign.
    min_dc_voltage_v, max_dc_voltage_v
        Lowest and highest DC-link voltage, V.
    discharge_power_kw, regen_power_kw
        Highest DC power out and back in (magnitude), kW.
    mech_power_kw
        Highest motor shaft power (motoring), kW.
    max_speed_rpm
        Highest measured motor speed, rpm.
    max_torque_nm, min_torque_nm
        Highest and lowest measured motor torque, N*m.
    """

    winding_temp_c: float
    inverter_temp_c: float
    discharge_current_a: float
    charge_current_a: float
    min_dc_voltage_v: float
    max_dc_voltage_v: float
    discharge_power_kw: float
    regen_power_kw: float
    mech_power_kw: float
    max_speed_rpm: float
    max_torque_nm: float
    min_torque_nm: float


def peaks(record: RunRecord, columns: Columns | None = None) -> Peaks:
    """Peak temperatures, currents, voltages and powers of a record.

    Parameters
    ----------
    record
        The run record.
    columns
        Its :class:`~edtest.metrics._arrays.Columns`, if already made.

    Returns
    -------
    Peaks
        Figures in degC, A, V, kW, rpm, N*m.
    """
    if record.n_steps == 0:
        return Peaks(*([math.nan] * 12))

    def lo_hi(col: int) -> tuple[float, float]:  # one channel in memory at a time
        values = column(record, col, columns)
        return float(values.min()), float(values.max())

    (i_lo, i_hi), (u_lo, u_hi) = lo_hi(COL_DC_CURRENT_A), lo_hi(COL_DC_VOLTAGE_V)
    p_lo, p_hi = lo_hi(COL_DC_POWER_W)
    # torque and speed a block of rows at a time, for their extremes and the shaft power
    read = block_reader(record, (COL_MEAS_TORQUE_NM, COL_MEAS_SPEED_RPM), columns)
    lows, highs, fastest, power = [], [], [], []
    for a in range(0, record.n_steps, BLOCK_ROWS):
        torque_nm, speed_rpm = read(a, min(a + BLOCK_ROWS, record.n_steps))
        lows.append(torque_nm.min())
        highs.append(torque_nm.max())
        fastest.append(speed_rpm.max())
        power.append((torque_nm * speed_rpm).max())
    # numpy's reductions, as over the whole channel: a NaN anywhere is the extreme
    t_lo, t_hi, n_hi = float(np.min(lows)), float(np.max(highs)), float(np.max(fastest))
    return Peaks(
        winding_temp_c=lo_hi(COL_WINDING_TEMP_C)[1],
        inverter_temp_c=lo_hi(COL_INVERTER_TEMP_C)[1],
        discharge_current_a=positive_part(i_hi),
        charge_current_a=positive_part(-i_lo),
        min_dc_voltage_v=u_lo,
        max_dc_voltage_v=u_hi,
        discharge_power_kw=positive_part(p_hi) / W_PER_KW,
        regen_power_kw=positive_part(-p_lo) / W_PER_KW,
        mech_power_kw=positive_part(float(np.max(power)) / RPM_PER_RADPS) / W_PER_KW,
        max_speed_rpm=n_hi,
        max_torque_nm=t_hi,
        min_torque_nm=t_lo,
    )


def within(value: float, low: float | None = None, high: float | None = None) -> bool:
    """True when ``low <= value <= high`` (a None bound is not checked; NaN never passes)."""
    if math.isnan(value):
        return False
    return (low is None or value >= low) and (high is None or value <= high)

