"""The limit monitor and every stop rule: one check of the newest measurement and the test's ends.

Checked in this order, the first violation wins: a device fault bit (the fault kind decides the
stop code), a non-finite measurement (NaN or infinity is a fault, never "inside the limit"),
feedback older than the timeout, over-speed, over-torque (magnitude), over-current
(magnitude, discharge or charge), DC under-voltage, winding and inverter over-temperature.
``monitor_step`` is scalar code shared by the compiled and the Python loops and returns
(code, measured value, limit); ``stop_message`` turns that into the one line the record keeps.
"""

from __future__ import annotations

import numpy as np
import math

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
from edtest.slots import Layout

#: The limit vector (``ControlConstants.limits``): the float fields of Limits, in order.
LIMITS = Layout("LimitSlots", limits=(Limits, ""))
L = LIMITS.index
N_L = len(LIMITS)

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
STOP_NON_FINITE = int(StopCode.NON_FINITE)

#: The measurements the monitor judges, in its order (index, name and unit for the message).
_JUDGED = ((MEAS_FEEDBACK_AGE_S, "feedback age", "s"), (MEAS_SPEED_RPM, "speed", "rpm"),
           (MEAS_TORQUE_NM, "torque", "N*m"), (MEAS_DC_CURRENT_A, "DC current", "A"),
           (MEAS_DC_VOLTAGE_V, "DC voltage", "V"), (MEAS_WINDING_TEMP_C, "winding temperature",
                                                   "degC"),
           (MEAS_INVERTER_TEMP_C, "inverter temperature", "degC"))
_JUDGED_INDEX = (MEAS_FEEDBACK_AGE_S, MEAS_SPEED_RPM, MEAS_TORQUE_NM, MEAS_DC_CURRENT_A,
                 MEAS_DC_VOLTAGE_V, MEAS_WINDING_TEMP_C, MEAS_INVERTER_TEMP_C)


def limit_vector(limits: Limits) -> np.ndarray:
    """``Limits`` as the float vector the monitor reads."""
    return LIMITS.pack(limits=limits)


@register_jitable
def monitor_step(meas: np.ndarray, lim: np.ndarray) -> tuple[int, float, float]:
    """Check one measurement vector; returns (stop code, measured value, limit), code 0 if fine."""
    if not math.isfinite(meas[MEAS_FAULT_BITS]):
        return STOP_NON_FINITE, float(MEAS_FAULT_BITS), meas[MEAS_FAULT_BITS]
    faults = int(meas[MEAS_FAULT_BITS])
    if faults != 0:
        if faults & FAULT_COMM_TIMEOUT:
            return STOP_TIMEOUT, meas[MEAS_FEEDBACK_AGE_S], lim[L.FEEDBACK_TIMEOUT_S]
        if faults & FAULT_ALIVE_COUNTER:
            return STOP_ALIVE, float(faults), 0.0
        if faults & FAULT_CHECKSUM:
            return STOP_CHECKSUM, float(faults), 0.0
        return STOP_FAULT, float(faults), 0.0
    for index in _JUDGED_INDEX:
        if not math.isfinite(meas[index]):
            return STOP_NON_FINITE, float(index), meas[index]
    if meas[MEAS_FEEDBACK_AGE_S] > lim[L.FEEDBACK_TIMEOUT_S]:
        return STOP_TIMEOUT, meas[MEAS_FEEDBACK_AGE_S], lim[L.FEEDBACK_TIMEOUT_S]
    if abs(meas[MEAS_SPEED_RPM]) > lim[L.MAX_SPEED_RPM]:
        return STOP_SPEED, meas[MEAS_SPEED_RPM], lim[L.MAX_SPEED_RPM]
    if abs(meas[MEAS_TORQUE_NM]) > lim[L.MAX_TORQUE_NM]:
        return STOP_TORQUE, meas[MEAS_TORQUE_NM], lim[L.MAX_TORQUE_NM]
    if abs(meas[MEAS_DC_CURRENT_A]) > lim[L.MAX_CURRENT_A]:
        return STOP_CURRENT, meas[MEAS_DC_CURRENT_A], lim[L.MAX_CURRENT_A]
    if meas[MEAS_DC_VOLTAGE_V] < lim[L.MIN_VOLTAGE_V]:
        return STOP_VOLTAGE, meas[MEAS_DC_VOLTAGE_V], lim[L.MIN_VOLTAGE_V]
    if meas[MEAS_WINDING_TEMP_C] > lim[L.MAX_WINDING_TEMP_C]:
        return STOP_WINDING, meas[MEAS_WINDING_TEMP_C], lim[L.MAX_WINDING_TEMP_C]
    if meas[MEAS_INVERTER_TEMP_C] > lim[L.MAX_INVERTER_TEMP_C]:
        return STOP_INVERTER, meas[MEAS_INVERTER_TEMP_C], lim[L.MAX_INVERTER_TEMP_C]
    return STOP_NONE, 0.0, 0.0


STOP_SOC = int(StopCode.SOC_THRESHOLD)
STOP_TIME = int(StopCode.MAX_TIME)
STOP_CYCLES = int(StopCode.MAX_CYCLES)


@register_jitable
def stop_rule(meas: np.ndarray, lim: np.ndarray, soc: float, soc_threshold: float, t_s: float,
              dt_s: float, max_time_s: float, steps_done: float,
              cycles_end_step: float) -> tuple[int, float, float]:
    """Every stop rule of a run, in order, for the step about to be recorded.

    The first rule that holds decides: a limit or fault (:func:`monitor_step`, safety first),
    the SOC threshold, the time limit, the plan's cycle count. Scalar code, shared by the
    compiled and the Python loops.

    Parameters
    ----------
    meas
        The newest measurement vector (``MEAS_*``).
    lim
        The limit vector (``L``).
    soc
        Battery model SOC after this step, 0..1.
    soc_threshold
        The plan's SOC threshold, 0..1.
    t_s, dt_s
        Time at the start of this step and the step, s.
    max_time_s
        The plan's time limit, s (inf: none).
    steps_done
        Control steps done when this one is recorded (this one included).
    cycles_end_step
        The step count at which the plan's cycle count is driven (inf: no count).

    Returns
    -------
    (code, value, limit)
        The ``StopCode`` (0: go on), the measured value and the limit it crossed.
    """
    code, value, limit = monitor_step(meas, lim)
    if code != STOP_NONE:
        return code, value, limit
    if soc <= soc_threshold:
        return STOP_SOC, soc, soc_threshold
    if steps_done * dt_s >= max_time_s * (1.0 - 1e-12):
        return STOP_TIME, t_s + dt_s, max_time_s
    if steps_done >= cycles_end_step:
        return STOP_CYCLES, steps_done, cycles_end_step
    return STOP_NONE, 0.0, 0.0


@register_jitable
def is_limit_stop(code: int) -> bool:
    """True for a stop by a limit or fault (the bench goes to its safe state at once)."""
    return code != STOP_NONE and code != STOP_SOC and code != STOP_TIME and code != STOP_CYCLES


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
        digits = 3 if unit == "s" else 1
        return f"{text}: {shown:.{digits}f} {unit} {op} {limit:.{digits}f} {unit} {where}"
    if stop is StopCode.NON_FINITE:
        names = {i: (n, u) for i, n, u in _JUDGED}
        name, unit = names.get(int(value), ("fault bits", ""))
        return f"{text}: {name} = {limit!r} {unit} {where}".replace("  ", " ")
    if stop in (StopCode.FAULT, StopCode.ALIVE_COUNTER, StopCode.CHECKSUM):
        return f"{text}: fault bits 0x{int(value):02x} {where}"
    return f"{text} {where}"
