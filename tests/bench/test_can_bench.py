"""CanBench over python-can's virtual interface: exchange, safety supervision, logs, clear errors.

Every frame goes through python-can's ``virtual`` interface (in-process), to the bench emulator.
"""

from __future__ import annotations

import math

from dataclasses import replace
import time
from pathlib import Path

import can
import numpy as np
import pytest

from edtest.bench.base import BenchIdentity
from edtest.vectors import (
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    FAULT_ALIVE_COUNTER,
    FAULT_CHECKSUM,
    FAULT_COMM_TIMEOUT,
    FAULT_EDS,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
)
from edtest.bench.can import CanBench
from edtest.bench.factory import open_bench, open_bus, open_virtual_bench, parse_bench_spec
from edtest.bench.profile import load_profile
from edtest.bench.sim import SimBench
from edtest.bench.emulator import prepared_command
from edtest.bench.emulator_io import Injection
from edtest.errors import BenchConnectionError
from edtest.params import TestSetup
from edtest.record import StopCode

SETUP = TestSetup()
LAB_PROFILE = Path(__file__).parent / "data" / "lab_profile.yaml"


def _command(k: int) -> np.ndarray:
    """Step k of a test drive: speed ramp to 1200 rpm, torque 600 N*m after 0.3 s."""
    cmd = prepared_command(SETUP)
    cmd[CMD_ENABLE] = 1.0
    cmd[CMD_SPEED_RPM] = min(8.0 * k, 1200.0)
    cmd[CMD_TORQUE_NM] = 600.0 if k >= 30 else 0.0
    return cmd


def _drive_until_fault(bench, steps: int) -> int:
    for k in range(steps):
        meas = bench.exchange(_command(k))
        if meas[MEAS_FAULT_BITS]:
            return k
    return -1


# --- the exchange -----------------------------------------------------------------------------
@pytest.mark.slow
def test_lockstep_exchange_equals_simbench_to_the_dbc_resolution(tmp_path: Path) -> None:
    """The emulator steps the same plant as SimBench (same delays, same jitter draws)."""
    sim, can_bench = SimBench(SETUP), open_virtual_bench(SETUP, log_dir=tmp_path)
    with sim, can_bench:
        sim.exchange(prepared_command(SETUP))
        can_bench.exchange(prepared_command(SETUP))
        a = np.array([sim.exchange(_command(k)) for k in range(300)])
        b = np.array([can_bench.exchange(_command(k)) for k in range(300)])
    assert a[-1, MEAS_SPEED_RPM] == pytest.approx(1200.0, abs=5.0)
    assert a[-1, MEAS_TORQUE_NM] == pytest.approx(600.0, abs=5.0)
    # commands and feedback are quantised to 0.1 rpm, 0.1 N*m, 0.1 V, 0.1 A, 0.1 degC
    assert np.abs(a[:, MEAS_SPEED_RPM] - b[:, MEAS_SPEED_RPM]).max() <= 0.06
    assert np.abs(a[:, MEAS_TORQUE_NM] - b[:, MEAS_TORQUE_NM]).max() <= 0.1
    assert np.abs(a[:, MEAS_DC_VOLTAGE_V] - b[:, MEAS_DC_VOLTAGE_V]).max() <= 0.06
    assert np.abs(a[:, MEAS_DC_CURRENT_A] - b[:, MEAS_DC_CURRENT_A]).max() <= 0.12
    for col in (MEAS_WINDING_TEMP_C, MEAS_INVERTER_TEMP_C):
        assert np.abs(a[:, col] - b[:, col]).max() <= 0.051
    assert (a[:, MEAS_STATUS_BITS] == b[:, MEAS_STATUS_BITS]).all()
    assert not b[:, MEAS_FAULT_BITS].any()


# --- safety: each fault stops, and the bench sends the safe state ------------------------------
@pytest.mark.slow
def test_frozen_alive_counter_stops_and_the_safe_state_is_sent(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, injections=[Injection("freeze_counter", 0.5, "DynoFb")])
    with bench:
        k = _drive_until_fault(bench, 200)
        assert bench.fault.code is StopCode.ALIVE_COUNTER
        assert bench.fault.message == "alive counter of DynoFb (0x200) stopped at 1 at t = 0.510 s"
        assert k == 50 and int(bench.supervisor.meas[MEAS_FAULT_BITS]) == FAULT_ALIVE_COUNTER
        # frame 49 (t = 0.50 s) carries counter 49 % 16 = 1, and so does frame 50
        bench.exchange(_command(k + 1))  # after a fault the commands are replaced by the safe state
        emu = bench.emulator.values
        assert emu["cmd_torque_nm"] == 0.0 and emu["eds_mode"] == "idle"
        assert emu["dyno_mode"] == "ramp_down" and emu["cmd_bat_max_discharge_a"] == 0.0
        speed_at_stop = bench.emulator.meas[MEAS_SPEED_RPM]
        bench.safe_stop("test")
        frames = bench.last_frames()
    assert speed_at_stop > 350.0
    # ramped down at 1000 rpm/s until the measured speed is at the standstill threshold
    assert abs(bench.emulator.meas[MEAS_SPEED_RPM]) <= SETUP.limits.standstill_rpm
    # DynoFb's frames with the frozen counter are not used (docs/can.md F4, no error window), so
    # the bench cannot confirm the standstill from its own measurement: it escalates
    safe = bench.extras()["safe_stop"]
    assert safe["outcome"] == "emergency stop, standstill not confirmed"
    assert safe["escalation"].startswith("dynamometer did not follow the safe-stop ramp")
    last = {f["name"]: f["signals"] for f in frames if f["dir"] == "tx"}
    assert last["EdsCmd"]["EdsCmd_TorqueSetpoint"] == 0.0 and last["EdsCmd"]["EdsCmd_Mode"] == "Standby"
    assert last["EStop"]["EStop_Request"] == "EmergencyStop"
    assert last["DynoCmd"]["DynoCmd_Mode"] == "Off" and last["BsimCmd"]["BsimCmd_Mode"] == "Off"
    assert last["BsimLimits"]["BsimLimits_MaxDischargeCurrent"] == 0.0


def test_jumped_alive_counter_stops(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, injections=[Injection("jump_counter", 0.2, "BsimFb")])
    with bench:
        # frame 19 (t = 0.20 s) carries counter 19 % 16 = 3, the next one 5 instead of 4
        assert _drive_until_fault(bench, 100) == 20
    assert bench.fault.code is StopCode.ALIVE_COUNTER
    assert bench.fault.message == "alive counter of BsimFb (0x220) jumped 3 -> 5 at t = 0.210 s"


@pytest.mark.slow
def test_bad_checksum_stops(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, injections=[Injection("bad_checksum", 0.3, "EdsTemp")])
    with bench:
        assert _drive_until_fault(bench, 100) == 29  # the frame of step 29 (t = 0.30 s)
    assert bench.fault.code is StopCode.CHECKSUM
    assert bench.fault.bit == FAULT_CHECKSUM  # the first fault (a timeout of EdsTemp follows)
    assert bench.fault.message.startswith("bad checksum in EdsTemp (0x212): received 0x")


def test_device_fault_flag_stops(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, injections=[Injection("device_fault", 0.25, "eds")])
    with bench:
        assert _drive_until_fault(bench, 100) == 24
    assert bench.fault.code is StopCode.FAULT
    assert int(bench.supervisor.meas[MEAS_FAULT_BITS]) & FAULT_EDS
    assert bench.fault.message == ("motor controller reports a fault (EdsFb (0x210): eds_fault = 1) "
                                   "at t = 0.250 s")


@pytest.mark.slow
def test_feedback_stopping_gives_a_timeout_after_the_timeout_lockstep(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, injections=[Injection("stop_feedback", 0.5)])
    with bench:
        _drive_until_fault(bench, 200)
    # last feedback at t = 0.49 s; the first step whose age exceeds 0.1 s ends at 0.60 s
    assert bench.fault.code is StopCode.COMM_TIMEOUT
    assert bench.fault.message == "no DynoFb (0x200) for 0.110 s > timeout 0.1 s at t = 0.600 s"


@pytest.mark.slow
def test_feedback_stopping_mid_run_real_time_stops_within_the_timeout(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, realtime=True, injections=[Injection("stop_feedback", 0.4)])
    with bench:
        k = _drive_until_fault(bench, 300)
        last_rx_s = min(s.last_rx_s for s in bench.supervisor.streams.values())  # the one timed out
        fault = bench.fault
        extras = bench.extras()
        lateness = extras["loop_lateness_s"]
    assert fault.code is StopCode.COMM_TIMEOUT and k > 0
    # detected on the first tick after the age passed the timeout (plus that tick's lateness)
    age_at_detection = fault.bench_s - last_rx_s  # both on the bench clock
    assert 0.1 < age_at_detection <= 0.1 + SETUP.control.dt_s + lateness["max"] + 0.002
    # every paced tick is timed: the k + 1 exchanges, and the ticks the first exchange waited for
    # the battery simulator's output-on echo (one on an idle host, more on a loaded one)
    wait_ticks = math.ceil(extras.get("bsim_ready_after_s", 0.0) / SETUP.control.dt_s) + 1
    assert k + 1 <= lateness["n"] <= k + 1 + wait_ticks, (lateness, extras.get("bsim_ready_after_s"))
    assert 0.0 <= lateness["p50"] <= lateness["p99"] <= lateness["max"]


# --- logs --------------------------------------------------------------------------------------
@pytest.mark.parametrize("profile,suffix,ids", [
    (None, ".blf", {0x080, 0x100, 0x110, 0x120, 0x121, 0x200, 0x210, 0x211, 0x212, 0x220}),
    (LAB_PROFILE, ".asc", {0x18FF0010, 0x18FF0011, 0x18FF0012, 0x18FF0110, 0x18FF0111, 0x18FF0112}),
])
def test_every_frame_goes_to_the_can_log(tmp_path: Path, profile, suffix: str, ids: set[int]) -> None:
    bench = open_bench("virtual", SETUP, log_dir=tmp_path, profile=profile)
    cmd = prepared_command(SETUP)
    cmd[CMD_ENABLE] = 1.0  # at standstill: the safe stop has no ramp, only its hold
    with bench:
        for k in range(20):
            bench.exchange(cmd)
        bench.safe_stop("end of test")
        counts = bench.extras()["can_frames"]
        log = Path(bench.extras()["can_log"])
    assert log.parent == tmp_path and log.suffix == suffix
    frames = list(can.LogReader(log))
    assert len(frames) == counts["tx"] + counts["rx"]
    assert {f.arbitration_id for f in frames} == ids
    prof = load_profile(profile)
    hold_steps = round(prof.safe_stop.min_duration_s / SETUP.control.dt_s)  # 10 (shipped), 5 (lab)
    assert counts["tx"] == len(prof.commands) * (20 + hold_steps)
    steps = 20 + hold_steps  # lock-step: each feedback message on its own cycle (lab: 20 ms), from step 1
    assert counts["rx"] == sum(-(-steps // round(c.cycle_time_s / SETUP.control.dt_s)) for c in prof.feedback)
    assert sum(not f.is_rx for f in frames) == counts["tx"]


# --- clear errors -------------------------------------------------------------------------------
def test_can0_on_this_machine_is_one_clear_line() -> None:
    with pytest.raises(BenchConnectionError) as info:
        open_bench("can0", SETUP)
    message = str(info.value)
    assert message.startswith("bench can0: SocketCAN channel 'can0' not found — ")
    assert "(ip link show can0" in message and "\n" not in message


@pytest.mark.parametrize("spec,start", [
    ("pcan:PCAN_USBBUS1", "bench pcan:PCAN_USBBUS1: python-can interface 'pcan' channel 'PCAN_USBBUS1' "
                          "cannot be opened ("),
    ("kvaser:0", "bench kvaser:0: python-can interface 'kvaser' channel '0' cannot be opened ("),
    ("warp:0", "bench warp:0: python-can has no interface 'warp' (known: canalystii, cantact, "),
    ("virtual:", "bench virtual:: no channel after 'virtual:'"),
])
def test_missing_driver_or_interface_is_one_clear_line(spec: str, start: str) -> None:
    with pytest.raises(BenchConnectionError) as info:
        open_bus(spec)
    assert str(info.value).startswith(start) and "\n" not in str(info.value)


def test_bench_specs() -> None:
    assert parse_bench_spec("can0") == ("socketcan", "can0")
    assert parse_bench_spec("vcan0") == ("socketcan", "vcan0")
    assert parse_bench_spec("pcan:PCAN_USBBUS1") == ("pcan", "PCAN_USBBUS1")
    assert parse_bench_spec("slcan:/dev/ttyACM0") == ("slcan", "/dev/ttyACM0")
    assert parse_bench_spec("socketcand:10.0.0.5:29536") == ("socketcand", "10.0.0.5:29536")


def test_a_profile_timeout_shorter_than_the_plan_applies(tmp_path: Path) -> None:
    setup = replace(SETUP, limits=replace(SETUP.limits, feedback_timeout_s=0.5))
    bench = open_virtual_bench(setup, log_dir=tmp_path)
    with bench:
        assert bench.supervisor.timeout_s == 0.1  # the default profile's 0.1 s, the stricter


# --- the keeper: a stalled control loop ---------------------------------------------------------
@pytest.mark.slow
def test_a_short_stall_of_the_control_loop_is_bridged_real_time(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, realtime=True)
    with bench:
        for k in range(10):
            bench.exchange(_command(k))
        time.sleep(0.3)  # the caller is away (a slow allocation): commands are held
        meas = bench.exchange(_command(10))
        extras = bench.extras()
        device_faults = dict(bench.emulator.faults)
    assert not meas[MEAS_FAULT_BITS] and bench.fault is None
    assert device_faults == {}  # the devices saw their commands all along (no watchdog)
    # the 0.3 s away is seen as a stall; a loaded machine may add short ones of its own
    assert extras["loop_stalls"]["n"] >= 1 and extras["loop_stalls"]["max_s"] > 0.28
    assert extras["loop_lateness_s"]["overruns"] >= 29  # the 0.3 s show as one very late tick


@pytest.mark.slow
def test_a_long_stall_turns_into_the_safe_state_real_time(tmp_path: Path) -> None:
    profile = load_profile()
    profile = replace(profile, safe_stop=replace(profile.safe_stop, max_hold_s=0.2))
    bench = open_virtual_bench(SETUP, log_dir=tmp_path, profile=profile, realtime=True)
    with bench:
        for k in range(40):
            bench.exchange(_command(k))
        time.sleep(0.5)
        meas = bench.exchange(_command(40))
        emu = dict(bench.emulator.values)
    assert int(meas[MEAS_FAULT_BITS]) & FAULT_COMM_TIMEOUT
    assert bench.fault.code is StopCode.COMM_TIMEOUT
    assert bench.fault.message.startswith("control loop stalled for 0.2")
    assert emu["cmd_torque_nm"] == 0.0 and emu["dyno_mode"] == "ramp_down"


@pytest.mark.slow
def test_a_bench_that_never_answers_is_named_at_the_start_real_time() -> None:
    bus = open_bus("virtual:nobody-here-x")  # no emulator on this channel
    bench = CanBench(bus, SETUP, load_profile(), identity=BenchIdentity("virtual", "empty bus"))
    with bench:
        t0 = time.perf_counter()
        meas = bench.exchange(prepared_command(SETUP))
        waited = time.perf_counter() - t0
    assert 1.0 <= waited < 1.5
    assert int(meas[MEAS_FAULT_BITS]) == FAULT_COMM_TIMEOUT
    assert bench.fault.message == ("no DynoFb, EdsFb, EdsDcLink, EdsTemp, BsimFb within 1 s of the start (startup.wait_s): "
                                   "is the bench powered and on this bus?")
    # nothing was measured: every measured quantity is unknown (NaN), not the vector's zero
    assert all(math.isnan(meas[i]) for i in (MEAS_SPEED_RPM, MEAS_TORQUE_NM, MEAS_DC_VOLTAGE_V,
                                             MEAS_DC_CURRENT_A, MEAS_WINDING_TEMP_C,
                                             MEAS_INVERTER_TEMP_C))
    extras = bench.extras()
    # so the safe stop cannot confirm standstill (it did from the zeros: "standstill, 0.0 rpm
    # measured"), and escalates
    assert extras["safe_stop"]["outcome"] == "emergency stop, standstill not confirmed"
    assert extras["safe_stop"]["start"]["speed_rpm"] is None
    # the record names what was never measured; the battery simulator never came on
    assert extras["unmeasured"] == {"meas_speed_rpm": ["DynoFb"], "meas_torque_nm": ["DynoFb"],
                                    "winding_temp_c": ["EdsTemp"], "inverter_temp_c": ["EdsTemp"],
                                    "dc_voltage_v": ["BsimFb"], "dc_current_a": ["BsimFb"]}
    assert "bsim_ready_after_s" not in extras


@pytest.mark.slow
def test_a_run_on_a_bench_that_never_answers_passes_no_check(tmp_path: Path) -> None:
    """Its record holds the zeros the measurement vector starts with, not readings: the limit
    checks (evaluated for aborted runs too) must not find 0 degC and 0 A inside their limits."""
    from edtest.plan import load_plan
    from edtest.session import BenchOptions, execute_plan

    plan = load_plan(Path(__file__).resolve().parents[2] / "testplans" / "ccbc_bus_quick.yaml")
    run = execute_plan(plan, None, bench=BenchOptions("virtual:nobody-here-y"),
                       report_root=tmp_path, pdf=False)
    assert run.record is not None and run.record.stop.aborted
    assert run.record.n_steps >= 1 and math.isnan(run.record["winding_temp_c"][0])
    assert [r.name for r in run.results if r.passed] == []
    by = {r.name: r for r in run.results}
    assert "the bench never sent winding_temp_c (no EdsTemp frame received)" in by["winding_temperature"].message
    assert "peak discharge current n/a A" in by["battery_current"].message
