"""The limit monitor: each limit, each fault kind, the stop message."""

import numpy as np
import pytest

from edtest.vectors import (
    FAULT_ALIVE_COUNTER,
    FAULT_CHECKSUM,
    FAULT_COMM_TIMEOUT,
    FAULT_EDS,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
    MEAS_FEEDBACK_AGE_S,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
    N_MEAS,
)
from edtest.control.monitor import limit_vector, monitor_step, stop_message
from edtest.params import Limits
from edtest.record import StopCode

LIM = limit_vector(Limits())


def healthy():
    m = np.zeros(N_MEAS)
    m[MEAS_SPEED_RPM], m[MEAS_TORQUE_NM] = 2000.0, 1000.0
    m[MEAS_DC_VOLTAGE_V], m[MEAS_DC_CURRENT_A] = 620.0, 300.0
    m[MEAS_WINDING_TEMP_C], m[MEAS_INVERTER_TEMP_C] = 80.0, 60.0
    m[MEAS_FEEDBACK_AGE_S] = 0.012
    return m


@pytest.mark.parametrize("col, value, code, limit", [
    (MEAS_SPEED_RPM, 3650.0, StopCode.LIMIT_SPEED, 3600.0),
    (MEAS_TORQUE_NM, -2750.0, StopCode.LIMIT_TORQUE, 2700.0),
    (MEAS_DC_CURRENT_A, 702.4, StopCode.LIMIT_CURRENT, 650.0),
    (MEAS_DC_CURRENT_A, -660.0, StopCode.LIMIT_CURRENT, 650.0),
    (MEAS_DC_VOLTAGE_V, 470.0, StopCode.LIMIT_VOLTAGE, 480.0),
    (MEAS_WINDING_TEMP_C, 161.0, StopCode.LIMIT_WINDING_TEMP, 160.0),
    (MEAS_INVERTER_TEMP_C, 106.0, StopCode.LIMIT_INVERTER_TEMP, 105.0),
    (MEAS_FEEDBACK_AGE_S, 0.15, StopCode.COMM_TIMEOUT, 0.1),
])
def test_each_limit(col, value, code, limit):
    m = healthy()
    assert monitor_step(m, LIM) == (0, 0.0, 0.0)
    m[col] = value
    assert monitor_step(m, LIM) == (int(code), value, limit)


@pytest.mark.parametrize("bits, code", [
    (FAULT_EDS, StopCode.FAULT),
    (FAULT_COMM_TIMEOUT, StopCode.COMM_TIMEOUT),
    (FAULT_ALIVE_COUNTER, StopCode.ALIVE_COUNTER),
    (FAULT_CHECKSUM | FAULT_EDS, StopCode.CHECKSUM),
])
def test_fault_bits(bits, code):
    m = healthy()
    m[MEAS_FAULT_BITS] = bits
    assert monitor_step(m, LIM)[0] == int(code)


def test_stop_messages_carry_value_and_limit():
    assert (stop_message(int(StopCode.LIMIT_CURRENT), 702.4, 650.0, 812.314)
            == "over-current limit: 702.4 A > 650.0 A at t = 812.31 s")
    assert (stop_message(int(StopCode.LIMIT_VOLTAGE), 470.0, 480.0, 1.0)
            == "DC under-voltage limit: 470.0 V < 480.0 V at t = 1.00 s")
    assert (stop_message(int(StopCode.SOC_THRESHOLD), 0.19999, 0.2, 5.0)
            == "SOC threshold reached: SOC 20.00 % <= 20.00 % at t = 5.00 s")
    assert (stop_message(int(StopCode.COMM_TIMEOUT), 0.15, 0.1, 2.0)
            == "feedback lost (timeout): 0.150 s > 0.100 s at t = 2.00 s")
    assert stop_message(int(StopCode.FAULT), 1.0, 0.0, 3.0) == "device fault: fault bits 0x01 at t = 3.00 s"


# --- a non-finite measurement is a fault (a stop), never "inside the limit" (issue 9) ----
@pytest.mark.parametrize("col,name", [
    (MEAS_SPEED_RPM, "speed"), (MEAS_TORQUE_NM, "torque"), (MEAS_DC_CURRENT_A, "DC current"),
    (MEAS_DC_VOLTAGE_V, "DC voltage"), (MEAS_WINDING_TEMP_C, "winding temperature"),
    (MEAS_INVERTER_TEMP_C, "inverter temperature"), (MEAS_FEEDBACK_AGE_S, "feedback age"),
    (MEAS_FAULT_BITS, "fault bits"),
])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_measurement_stops(col: int, name: str, bad: float) -> None:
    m = healthy()
    assert monitor_step(m, LIM)[0] == 0
    m[col] = bad
    code, value, limit = monitor_step(m, LIM)
    assert StopCode(code) is StopCode.NON_FINITE
    text = stop_message(code, value, limit, 46.0)
    assert text.startswith(f"non-finite measurement: {name} = ") and text.endswith("at t = 46.00 s")


def test_nan_limit_would_never_trip_so_plans_refuse_it() -> None:
    """Why plans refuse NaN limits: with a NaN limit every comparison is False."""
    lim = limit_vector(Limits(max_winding_temp_c=float("nan")))
    m = healthy()
    m[MEAS_WINDING_TEMP_C] = 200.0
    assert monitor_step(m, lim)[0] == 0  # the monitor cannot judge it: the plan must refuse it
