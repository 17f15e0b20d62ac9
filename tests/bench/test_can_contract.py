"""edtest's own side of the CAN contract (docs/can.md E1-E7, G1-G8), each with a device that
triggers it: the second device set (``spec_devices.py``, written from the specification) or the
shipped emulator with an injected fault. Lock-step unless the clause is about wall time.
"""

from __future__ import annotations

import re
import time
from dataclasses import replace

import numpy as np
import pytest
from spec_devices import (
    SpecDevices,  # tests/bench is on the path (rootdir-relative imports)
)

from edtest.bench.base import BenchIdentity
from edtest.bench.can import CanBench
from edtest.bench.contract import contract_lines
from edtest.bench.emulator import prepared_command
from edtest.bench.emulator_io import Injection
from edtest.bench.factory import open_bus, open_virtual_bench
from edtest.bench.profile import load_profile
from edtest.bench.profile_model import ErrorWindow, Startup
from edtest.params import Termination, TestSetup, TorqueStep
from edtest.record import StopCode
from edtest.run.runner import run_test
from edtest.vectors import (
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    FAULT_CHECKSUM,
    FAULT_COMM_TIMEOUT,
    FAULT_EDS,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
)

SETUP = TestSetup()
SHORT = replace(SETUP, termination=Termination(max_time_s=1.0))


def _bench(devices_kw: dict | None = None, *, profile=None, setup: TestSetup = SETUP) -> tuple[CanBench, SpecDevices]:
    """A lock-step CanBench with the spec devices as its peer, on a fresh virtual channel."""
    channel = f"virtual:contract-{time.perf_counter_ns()}"
    devices = SpecDevices(open_bus(channel), **(devices_kw or {}))
    bench = CanBench(open_bus(channel), setup, profile or load_profile(),
                     identity=BenchIdentity("virtual", "spec devices"), realtime=False, peer=devices.step)
    bench.add_closer(devices.close)
    return bench, devices


def _drive(bench: CanBench, steps: int, speed_rpm: float = 300.0, torque_nm: float = 50.0) -> int:
    """Prepared step, then ``steps`` run steps; the step of the first fault (or -1)."""
    cmd = prepared_command(SETUP)
    bench.exchange(cmd)
    cmd[CMD_ENABLE], cmd[CMD_SPEED_RPM], cmd[CMD_TORQUE_NM] = 1.0, speed_rpm, torque_nm
    for k in range(steps):
        if int(bench.exchange(cmd)[MEAS_FAULT_BITS]):
            return k
    return -1


def test_the_spec_devices_run_a_short_test_without_a_fault() -> None:
    bench, _ = _bench(setup=SHORT)
    with bench:
        record = run_test(SHORT, bench)
    assert record.stop.code is StopCode.MAX_TIME, record.stop.message
    periods = record.extras["feedback_period_s"]
    assert set(periods) == {"DynoFb", "EdsFb", "EdsDcLink", "EdsTemp", "BsimFb"}
    assert all(p["mean_s"] == pytest.approx(0.01) for p in periods.values())  # E5, measured and reported
    assert contract_lines(record.extras)[0].startswith("  feedback period: mean DynoFb 10.00, EdsFb 10.00")


def test_a_mode_echo_that_does_not_follow_is_a_fault_after_the_echo_time() -> None:
    bench, _ = _bench({"echo_stuck": {"eds": "idle"}})
    with bench:
        k = _drive(bench, 100)
        fault = bench.fault
    assert fault is not None and fault.bit == FAULT_EDS and fault.code is StopCode.FAULT
    assert "motor controller does not follow its mode command: commanded run, reports idle" in fault.message
    assert 20 <= k <= 22  # 0.2 s (mode_echo_timeout_s) after the run command, not before


def test_a_device_that_follows_after_a_short_lag_is_no_fault() -> None:
    prof = replace(load_profile(), mode_echo_timeout_s=0.05)
    bench, _ = _bench({"echo_stuck": {"eds": "idle"}}, profile=prof)
    with bench:
        k = _drive(bench, 100)
    assert 4 <= k <= 6  # the profile's shorter echo time applies


def test_feedback_at_twice_its_cycle_time_is_a_fault_with_the_measured_period() -> None:
    bench, _ = _bench({"period_factor": 2.0})
    with bench:
        k = _drive(bench, 400)
        fault = bench.fault
        periods = bench.extras()["feedback_period_s"]
    assert fault is not None and fault.bit == FAULT_COMM_TIMEOUT
    assert re.search(r"DynoFb \(0x200\) comes every (19\.9|20\.0) ms on average, its period is 10 ms ± 20 %", fault.message)
    assert 150 <= k <= 210  # the first 1-s window (100 intervals of 20 ms)
    assert periods["DynoFb"]["mean_s"] == pytest.approx(0.02, abs=2e-4)


def test_the_plan_sets_the_period_tolerance() -> None:
    loose = replace(SETUP, limits=replace(SETUP.limits, feedback_period_tolerance_pct=150.0))
    bench, _ = _bench({"period_factor": 2.0}, setup=loose)
    with bench:
        assert _drive(bench, 300) == -1  # 20 ms is inside 10 ms ± 150 %


def test_29_bit_frames_with_the_numbers_of_11_bit_messages_are_not_taken_as_them() -> None:
    bench, devices = _bench({"extended_ids": True, "precharge_s": 0.0})
    with bench:
        bench.exchange(prepared_command(SETUP))
        meas_volts = bench.supervisor.meas[MEAS_DC_VOLTAGE_V]
        fault = bench.fault
        heard = {s.codec.name: s.frames for s in bench.supervisor.streams.values()}
        bsim_mode, device_volts = devices.dev["bsim"].mode, devices.volts
    assert bsim_mode == "emulation" and device_volts > 600.0  # the BSIM is on ...
    assert np.isnan(meas_volts) and set(heard.values()) == {0}  # ... edtest heard none of its 29-bit frames (no reading)
    assert fault.bit == FAULT_COMM_TIMEOUT and "no DynoFb (0x200) for 0.110 s" in fault.message


def test_no_off_between_the_torque_step_and_the_cycles() -> None:
    setup = replace(SHORT, torque_step=TorqueStep(speed_rpm=500.0, to_torque_nm=100.0, hold_s=0.3))
    bench, devices = _bench(setup=setup)
    with bench:
        record = run_test(setup, bench)
    assert record.stop.code is StopCode.MAX_TIME, record.stop.message
    dyno = [mode for _, dev, mode in devices.mode_log if dev == "dyno"]
    eds = [mode for _, dev, mode in devices.mode_log if dev == "eds"]
    assert dyno == ["speed", "off"]  # on once, off once (after the final ramp)
    assert eds == ["torque", "standby"]


def test_under_voltage_is_armed_only_after_the_battery_simulator_reports_output_on() -> None:
    bench, _ = _bench({"precharge_s": 0.3}, setup=SHORT)  # 0 V while pre-charging
    with bench:
        record = run_test(SHORT, bench)
    assert record.stop.code is StopCode.MAX_TIME, record.stop.message
    assert record.extras["bsim_ready_after_s"] == pytest.approx(0.3, abs=0.02)
    assert record["dc_voltage_v"][0] > SETUP.limits.min_voltage_v


def test_a_battery_simulator_that_never_turns_on_is_named() -> None:
    bench, _ = _bench({"never_on": True}, setup=SHORT)
    with bench:
        record = run_test(SHORT, bench)
    assert record.stop.code is StopCode.FAULT and record.n_steps <= 1
    assert "battery simulator did not report its output on within 2 s of BatteryEmulation" in record.stop.message


@pytest.mark.slow  # real time: the wait, then the safe stop of a silent bench escalates (10 s)
def test_the_start_up_wait_is_the_profiles() -> None:
    prof = replace(load_profile(), startup=Startup(wait_s=0.3, bsim_ready_s=2.0))
    bench = CanBench(open_bus("virtual:nobody-here-startup"), SETUP, prof, identity=BenchIdentity("virtual", "empty"))
    with bench:
        t0 = time.perf_counter()
        bench.exchange(prepared_command(SETUP))
        waited = time.perf_counter() - t0
    assert 0.3 <= waited < 0.3 + 0.5 + 2.5  # the start-up wait; the BSIM wait ends at the first fault
    assert "within 0.3 s of the start (startup.wait_s)" in bench.fault.message


def test_an_isolated_bad_checksum_stops_without_the_error_window() -> None:
    bench, _ = _bench({"bad_crc_every": 150, "precharge_s": 0.0})
    with bench:
        k = _drive(bench, 400)
        assert bench.fault.bit == FAULT_CHECKSUM and k == 148  # frame 150: the prepared step sent 1
        assert "can_error_window" not in bench.extras()


def test_the_error_window_absorbs_isolated_errors_and_reports_them() -> None:
    prof = replace(load_profile(), error_window=ErrorWindow(frames=100, max_errors=1))
    bench, _ = _bench({"bad_crc_every": 150, "precharge_s": 0.0}, profile=prof)
    with bench:
        assert _drive(bench, 400) == -1
        window = bench.extras()["can_error_window"]
    assert window["frames"] == 100 and window["max_errors"] == 1
    assert window["errors"]["DynoFb"] == {"checksum": 2, "counter": 0}  # frames 150 and 300
    assert ("  CAN error window used (1 in 100 frames): 10 isolated errors absorbed (DynoFb 2, EdsFb 2, "
            "EdsDcLink 2, EdsTemp 2, BsimFb 2)") in contract_lines(bench.extras())  # the run's summary


def test_the_error_window_stops_on_more_errors_than_it_allows() -> None:
    prof = replace(load_profile(), error_window=ErrorWindow(frames=100, max_errors=1))
    bench, _ = _bench({"bad_crc_every": 30, "precharge_s": 0.0}, profile=prof)
    with bench:
        k = _drive(bench, 400)
        fault = bench.fault
    assert fault.bit == FAULT_CHECKSUM and k == 58  # frame 60, the second error within 100 frames
    assert "2 errors in the last" in fault.message and "error window 1 in 100" in fault.message


def _times(message: str) -> list[float]:
    return [float(x) for x in re.findall(r"t = (-?\d+\.\d+) s", message)]


def test_a_stop_line_has_one_clock() -> None:
    setup = replace(SETUP, termination=Termination(max_time_s=3.0),
                    torque_step=TorqueStep(speed_rpm=500.0, to_torque_nm=100.0, hold_s=0.3))
    with open_virtual_bench(setup, injections=[Injection("device_fault", 5.0, "eds")]) as bench:
        record = run_test(setup, bench)
    assert record.stop.code is StopCode.FAULT
    times = _times(record.stop.message)
    assert len(times) == 2 and abs(times[0] - times[1]) <= 0.011, record.stop.message
    assert times[0] < 3.0  # the cycles' clock, not the bench's since the torque step (> 5 s)


def test_a_stop_in_the_torque_step_keeps_its_rows() -> None:
    setup = replace(SHORT, torque_step=TorqueStep(speed_rpm=500.0, to_torque_nm=100.0, hold_s=0.3))
    with open_virtual_bench(setup, injections=[Injection("device_fault", 1.0, "eds")]) as bench:
        record = run_test(setup, bench)
    assert record.stop.code is StopCode.FAULT and record.stop.message.startswith("torque step: FAULT")
    assert record.extras["stopped_in_phase"] == "torque_step"
    assert 95 <= record.n_steps <= 102  # the steps up to the fault at 1.0 s, all kept
    assert np.all(np.diff(record["time_s"]) > 0) and record["meas_speed_rpm"].max() > 100.0
    times = _times(record.stop.message)
    assert abs(times[0] - times[-1]) <= 0.011, record.stop.message


def test_lock_step_judges_the_period_in_whole_steps_of_the_bench() -> None:
    coarse = replace(SETUP, control=replace(SETUP.control, dt_s=0.05),
                     limits=replace(SETUP.limits, feedback_timeout_s=0.2))
    bench, _ = _bench({"dt_s": 0.05, "precharge_s": 0.0}, setup=coarse)
    with bench:
        assert _drive(bench, 60) == -1  # a frame per 50 ms step is what a stepped device can send
        period = bench.extras()["feedback_period_s"]["DynoFb"]
    assert period["cycle_s"] == pytest.approx(0.05) and period["mean_s"] == pytest.approx(0.05)
