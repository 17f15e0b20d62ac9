"""The limit monitor: one check of the newest measurement against the plan's limits.

Checked in this order, the first violation wins: a device fault bit (the fault kind decides the
stop code), feedback older than the timeout, over-speed, over-torque (magnitude), over-current
(magnitude, discharge or charge), DC under-voltage, winding and inverter over-temperature.
``monitor_step`` is scalar code shared by the compiled and the Python loops and returns
(code, measured value, limit); ``stop_message`` turns that into the one line the record keeps.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from edtest.vectors import (
    FAULT_ALIVE_COUNTER,
    FAULT_CHECKSUM,
    FAULT_COMM_TIMEOUT,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
    MEAS_FEEDBACK_AGE_S,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
)
from edtest.constants import PCT_PER_UNIT
from edtest.params import Limits
from edtest.record import STOP_TEXT, StopCode

#: The limit vector (``ControlModel.limits``).
(L_MAX_SPEED_RPM, L_MAX_TORQUE_NM, L_MAX_CURRENT_A, L_MIN_VOLTAGE_V, L_MAX_WINDING_C,
 L_MAX_INVERTER_C, L_FEEDBACK_TIMEOUT_S, N_L) = range(8)

# Stop codes as plain ints for compiled code.
STOP_NONE = int(StopCode.RUNNING)
STOP_SPEED = int(StopCode.LIMIT_SPEED)
STOP_TORQUE = int(StopCode.LIMIT_TORQUE)
STOP_CURRENT = int(StopCode.LIMIT_CURRENT)
STOP_VOLTAGE = int(StopCode.LIMIT_VOLTAGE)
STOP_WINDING = int(StopCode.LIMIT_WINDING_TEMP)
STOP_INVERTER = int(StopCode.LIMIT_INVERTER_TEMP)
STOP_FAULT = int(StopCode.FAULT)
STOP_TIMEOUT = int(StopCode.COMM_TIMEOUT)
STOP_ALIVE = int(StopCode.ALIVE_COUNTER)
STOP_CHECKSUM = int(StopCode.CHECKSUM)


def limit_vector(limits: Limits) -> np.ndarray:
    """``Limits`` as the float vector the monitor reads."""
    v = np.zeros(N_L, dtype=np.float64)
    v[L_MAX_SPEED_RPM] = limits.max_speed_rpm
    v[L_MAX_TORQUE_NM] = limits.max_torque_nm
    v[L_MAX_CURRENT_A] = limits.max_current_a
    v[L_MIN_VOLTAGE_V] = limits.min_voltage_v
    v[L_MAX_WINDING_C] = limits.max_winding_temp_c
    v[L_MAX_INVERTER_C] = limits.max_inverter_temp_c
    v[L_FEEDBACK_TIMEOUT_S] = limits.feedback_timeout_s
    return v


@register_jitable
def monitor_step(meas: np.ndarray, lim: np.ndarray) -> tuple[int, float, float]:
    """Check one measurement vector; returns (stop code, measured value, limit), code 0 if fine."""
    faults = int(meas[MEAS_FAULT_BITS])
    if faults != 0:
        if faults & FAULT_COMM_TIMEOUT:
            return STOP_TIMEOUT, meas[MEAS_FEEDBACK_AGE_S], lim[L_FEEDBACK_TIMEOUT_S]
        if faults & FAULT_ALIVE_COUNTER:
            return STOP_ALIVE, float(faults), 0.0
        if faults & FAULT_CHECKSUM:
            return STOP_CHECKSUM, float(faults), 0.0
        return STOP_FAULT, float(faults), 0.0
    if meas[MEAS_FEEDBACK_AGE_S] > lim[L_FEEDBACK_TIMEOUT_S]:
        return STOP_TIMEOUT, meas[MEAS_FEEDBACK_AGE_S], lim[L_FEEDBACK_TIMEOUT_S]
    if abs(meas[MEAS_SPEED_RPM]) > lim[L_MAX_SPEED_RPM]:
        return STOP_SPEED, meas[MEAS_SPEED_RPM], lim[L_MAX_SPEED_RPM]
    if abs(meas[MEAS_TORQUE_NM]) > lim[L_MAX_TORQUE_NM]:
        return STOP_TORQUE, meas[MEAS_TORQUE_NM], lim[L_MAX_TORQUE_NM]
    if abs(meas[MEAS_DC_CURRENT_A]) > lim[L_MAX_CURRENT_A]:
        return STOP_CURRENT, meas[MEAS_DC_CURRENT_A], lim[L_MAX_CURRENT_A]
    if meas[MEAS_DC_VOLTAGE_V] < lim[L_MIN_VOLTAGE_V]:
        return STOP_VOLTAGE, meas[MEAS_DC_VOLTAGE_V], lim[L_MIN_VOLTAGE_V]
    if meas[MEAS_WINDING_TEMP_C] > lim[L_MAX_WINDING_C]:
        return STOP_WINDING, meas[MEAS_WINDING_TEMP_C], lim[L_MAX_WINDING_C]
    if meas[MEAS_INVERTER_TEMP_C] > lim[L_MAX_INVERTER_C]:
        return STOP_INVERTER, meas[MEAS_INVERTER_TEMP_C], lim[L_MAX_INVERTER_C]
    return STOP_NONE, 0.0, 0.0


#: (unit, comparison) of each limit code, for the message.
_LIMIT_FORMAT: dict[StopCode, tuple[str, str]] = {
    StopCode.LIMIT_SPEED: ("rpm", ">"),
    StopCode.LIMIT_TORQUE: ("N*m", ">"),
    StopCode.LIMIT_CURRENT: ("A", ">"),
    StopCode.LIMIT_VOLTAGE: ("V", "<"),
    StopCode.LIMIT_WINDING_TEMP: ("degC", ">"),
    StopCode.LIMIT_INVERTER_TEMP: ("degC", ">"),
    StopCode.COMM_TIMEOUT: ("s", ">"),
    StopCode.SOC_THRESHOLD: ("", "<="),
    StopCode.TRACE_LOST: ("s", ">="),
    StopCode.MAX_DISTANCE: ("km", ">="),
}


def stop_message(code: int, value: float, limit: float, time_s: float) -> str:
    """One line for the record, e.g. ``over-current limit: 702.4 A > 650.0 A at t = 812.31 s``."""
    stop = StopCode(code)
    text = STOP_TEXT[stop]
    where = f"at t = {time_s:.2f} s"
    if stop in _LIMIT_FORMAT:
        unit, op = _LIMIT_FORMAT[stop]
        if stop is StopCode.SOC_THRESHOLD:
            return (f"{text}: SOC {value * PCT_PER_UNIT:.2f} % {op} "
                    f"{limit * PCT_PER_UNIT:.2f} % {where}")
        if stop is StopCode.COMM_TIMEOUT and value == 0.0:
            return f"{text} {where}"
        shown = abs(value) if stop in (StopCode.LIMIT_TORQUE, StopCode.LIMIT_CURRENT,
                                       StopCode.LIMIT_SPEED) else value
        digits = 3 if unit in ("s", "km") else 1
        if stop is StopCode.TRACE_LOST:
            return f"{text}: off the band for {shown:.2f} s {op} {limit:.2f} s {where}"
        return f"{text}: {shown:.{digits}f} {unit} {op} {limit:.{digits}f} {unit} {where}"
    if stop in (StopCode.FAULT, StopCode.ALIVE_COUNTER, StopCode.CHECKSUM):
        return f"{text}: fault bits 0x{int(value):02x} {where}"
    return f"{text} {where}"
