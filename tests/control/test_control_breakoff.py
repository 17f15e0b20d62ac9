"""The standard break-off criteria beside the SOC threshold: trace lost, stop request, distance."""

from dataclasses import replace

import numpy as np
import pytest

from edtest.vectors import (
    MEAS_DC_VOLTAGE_V,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    N_MEAS,
    STATUS_STOP_REQUEST,
)
from edtest.bench.sim import SimBench
from edtest.control.monitor import stop_message
from edtest.control.preview import D_SPEED_KMH, N_DEMAND
from edtest.control.system import CP, CS, control_step, make_control
from edtest.metrics.core import compute_metrics
from edtest.params import TestSetup, Termination
from edtest.record import StopCode
from edtest.run.runner import run_test
from edtest.signals import N_CHANNELS

DT = 0.01


def drive(term: Termination, speed_kmh: float, demand_kmh: float, steps: int, status: float = 0.0):
    """Steps of the control system with a constant measured speed and demand; (code, step, c)."""
    setup = replace(TestSetup(), termination=term)
    c = make_control(setup)
    kmh_per_rpm = c.model.p[CP.KMH_PER_RPM]
    d = np.zeros((steps + 10, N_DEMAND))
    d[:, D_SPEED_KMH] = demand_kmh
    meas = np.zeros(N_MEAS)
    meas[MEAS_DC_VOLTAGE_V] = 600.0
    meas[MEAS_SPEED_RPM] = speed_kmh / kmh_per_rpm
    meas[MEAS_STATUS_BITS] = status
    row = np.zeros(N_CHANNELS)
    for k in range(steps):
        code = control_step(k, d, c.model, c.state, meas, c.cmd, row)
        if code:
            return code, k, c
    return 0, steps, c


def test_trace_lost_after_the_set_time_off_the_band():
    term = Termination(trace_tolerance_kmh=2.0, trace_lost_after_s=3.0)
    code, k, c = drive(term, 27.5, 30.0, 1000)  # 2.5 km/h below the trace
    assert code == StopCode.TRACE_LOST
    assert (k + 1) * DT == pytest.approx(3.0)
    assert StopCode.TRACE_LOST.completed
    msg = stop_message(code, c.state[CS.OFF_TRACE_S], 3.0, k * DT)
    assert msg.startswith("trace lost") and "3.00 s >= 3.00 s" in msg


def test_inside_the_band_or_without_the_criterion_the_trace_is_kept():
    assert drive(Termination(trace_lost_after_s=3.0), 28.1, 30.0, 1000)[0] == 0  # 1.9 km/h off
    assert drive(Termination(), 20.0, 30.0, 1000)[0] == 0  # criterion not set: no stop


def test_the_off_trace_time_counts_in_a_row_only():
    term = Termination(trace_lost_after_s=3.0)
    _, _, c = drive(term, 27.0, 30.0, 200)
    assert c.state[CS.OFF_TRACE_S] == pytest.approx(2.0)
    d = np.zeros((20, N_DEMAND))
    d[:, D_SPEED_KMH] = 30.0
    meas = np.zeros(N_MEAS)
    meas[MEAS_DC_VOLTAGE_V] = 600.0
    meas[MEAS_SPEED_RPM] = 30.0 / c.model.p[CP.KMH_PER_RPM]  # back on the trace
    control_step(0, d, c.model, c.state, meas, c.cmd, np.zeros(N_CHANNELS))
    assert c.state[CS.OFF_TRACE_S] == 0.0


def test_a_stop_request_of_the_battery_simulator_or_eds_ends_the_test():
    code, k, _ = drive(Termination(), 30.0, 30.0, 100, status=float(STATUS_STOP_REQUEST))
    assert code == StopCode.STOP_REQUESTED and k == 0
    assert StopCode.STOP_REQUESTED.completed
    # other status bits do not; and a plan can switch the criterion off
    assert drive(Termination(), 30.0, 30.0, 100, status=1.0 + 2.0 + 4.0 + 8.0)[0] == 0
    assert drive(Termination(stop_on_request=False), 30.0, 30.0, 100,
                 status=float(STATUS_STOP_REQUEST))[0] == 0


def test_distance_driven_ends_the_test():
    code, k, c = drive(Termination(max_distance_km=0.1), 36.0, 36.0, 100_000)  # 10 m/s
    assert code == StopCode.MAX_DISTANCE
    assert c.state[CS.DISTANCE_M] == pytest.approx(100.0, abs=0.11)
    assert (k + 1) * DT == pytest.approx(10.0, abs=0.011)


def test_a_distance_stop_on_the_simulated_bench_drives_that_distance():
    setup = replace(TestSetup(), termination=Termination(max_distance_km=2.0))
    with SimBench(setup) as bench:
        record = run_test(setup, bench)
    assert record.stop.code == StopCode.MAX_DISTANCE and not record.stop.aborted
    assert record.stop.message.startswith("distance reached: 2.000 km >= 2.000 km")
    assert compute_metrics(record)["distance_km"].value == pytest.approx(2.0, abs=0.01)
