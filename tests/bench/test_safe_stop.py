"""The safe stop of a CAN bench: from the measured speed, checked, escalated to the e-stop.

Issue 9, item 1: a dynamometer that stops following its set-point (a runaway) must not be
switched Off at speed; the bench escalates to the emergency stop of every device, the stop
line says so, and the record keeps the whole sequence.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import can
import numpy as np
import pytest

from edtest.vectors import CMD_ENABLE, CMD_SPEED_RPM, CMD_TORQUE_NM, MEAS_SPEED_RPM
from edtest.bench.factory import open_virtual_bench
from edtest.bench.profile import load_profile
from edtest.bench.safestop import SafeStopSequence, StopRules
from edtest.bench.emulator import prepared_command
from edtest.bench.emulator_io import Injection
from edtest.params import TestSetup
from edtest.record import StopCode
from edtest.run.runner import run_test

SETUP = TestSetup()
PROFILE = load_profile()
RULES = StopRules(ramp_rate_rpm_per_s=1000.0, standstill_rpm=20.0, follow_tolerance_rpm=150.0,
                  follow_time_s=0.3, torque_tolerance_nm=100.0, current_tolerance_a=30.0,
                  min_duration_s=0.1, max_duration_s=10.0, feedback_timeout_s=0.1)


def _meas(speed: float, torque: float = 0.0, current: float = 0.0, age: float = 0.0) -> np.ndarray:
    m = np.zeros(9)
    m[0], m[1], m[3], m[8] = speed, torque, current, age
    return m


def _drive(bench, rpm: float, steps: int) -> np.ndarray:
    cmd = prepared_command(SETUP)
    cmd[CMD_ENABLE] = 1.0
    meas = None
    for k in range(steps):
        cmd[CMD_SPEED_RPM] = min(10.0 * k, rpm)  # 1000 rpm/s at 10 ms
        cmd[CMD_TORQUE_NM] = 150.0
        meas = bench.exchange(cmd)
    return meas


def _last_command_frames(log: Path) -> dict[str, dict]:
    """The last frame of each command message the devices received, decoded with the DBC."""
    by_id = {c.frame_id: c for c in PROFILE.commands}
    last: dict[str, dict] = {}
    for msg in can.LogReader(log):
        codec = by_id.get(msg.arbitration_id)
        if codec is not None and not msg.is_rx:
            last[codec.name] = codec.decode_dbc(bytes(msg.data))
    return last


def assert_safe_state(last: dict[str, dict]) -> None:
    """The frames the devices saw last are the safe state: every device idle, no torque, 0 A."""
    assert last["DynoCmd"]["DynoCmd_Mode"] in ("Off", 0)
    assert last["EdsCmd"]["EdsCmd_Mode"] in ("Standby", 0)
    assert last["EdsCmd"]["EdsCmd_TorqueSetpoint"] == 0.0
    assert last["BsimCmd"]["BsimCmd_Mode"] in ("Off", 0)
    assert last["BsimLimits"]["BsimLimits_MaxDischargeCurrent"] == 0.0
    assert last["BsimLimits"]["BsimLimits_MaxChargeCurrent"] == 0.0


# --- the sequence on its own ----------------------------------------------------------------
def test_the_ramp_starts_from_the_measured_speed_not_the_last_command() -> None:
    seq = SafeStopSequence(RULES, "test", 1.0, _meas(2000.0), last_cmd_speed_rpm=0.0)
    assert seq.from_rpm == 2000.0 and seq.phase == "ramp"
    assert seq.setpoint_rpm(1.5) == pytest.approx(1500.0)
    t = 1.0
    while not seq.done:  # a device that follows the ramp exactly
        t += 0.01
        seq.update(t, _meas(max(seq.setpoint_rpm(t), 0.0)))
    assert seq.outcome == "standstill" and not seq.estopped
    # 2000 rpm at 1000 rpm/s down to 20 rpm, then 0.1 s idle
    assert seq.record()["duration_s"] == pytest.approx(1.98 + 0.1, abs=0.025)  # +- 1-2 steps


def test_a_device_that_does_not_follow_escalates() -> None:
    seq = SafeStopSequence(RULES, "over-speed", 0.0, _meas(3610.0), last_cmd_speed_rpm=0.0)
    t, speed = 0.0, 3610.0
    while seq.phase == "ramp":
        t += 0.01
        speed += 20.0  # a runaway: 2000 rpm/s up while the set-point ramps down
        seq.update(t, _meas(speed))
    assert seq.phase == "estop"
    assert seq.escalation.startswith("dynamometer did not follow the safe-stop ramp: ")
    assert 0.3 <= t <= 0.3 + 0.1  # lag beyond 150 rpm from ~0.05 s, then 0.3 s
    assert seq.stop_line().endswith("; emergency stop")


@pytest.mark.parametrize("meas,why", [
    (_meas(float("nan")), "measurement lost"),
    (_meas(500.0, age=0.5), "measurement lost"),
    (_meas(500.0, current=120.0), "battery simulator did not follow its 0 A limits"),
])
def test_lost_or_non_finite_or_unfollowed_values_escalate(meas: np.ndarray, why: str) -> None:
    seq = SafeStopSequence(RULES, "x", 0.0, _meas(500.0), last_cmd_speed_rpm=0.0)
    t = 0.0
    for _ in range(60):
        t += 0.01
        seq.update(t, meas)
    assert seq.phase == "estop" and why in seq.escalation


def test_a_late_measurement_is_tolerated_for_the_follow_time_only() -> None:
    seq = SafeStopSequence(RULES, "x", 0.0, _meas(500.0, age=0.15), last_cmd_speed_rpm=0.0)
    assert seq.from_rpm == 500.0 and seq.phase == "ramp"  # the newest value, though late
    seq.update(0.01, _meas(495.0, age=0.16))
    seq.update(0.02, _meas(480.0))  # fresh again: the ramp goes on
    assert seq.phase == "ramp"
    for k in range(3, 40):
        seq.update(k * 0.01, _meas(480.0, age=0.2 + k * 0.01))
    assert seq.phase == "estop" and "measurement lost" in seq.escalation


def test_a_non_finite_start_ramps_from_the_last_command_and_escalates() -> None:
    seq = SafeStopSequence(RULES, "x", 0.0, _meas(float("inf")), last_cmd_speed_rpm=1800.0)
    assert seq.from_rpm == 1800.0 and seq.estopped
    assert "standstill cannot be confirmed" in seq.escalation


def test_the_operator_may_escalate_but_never_cancel() -> None:
    seq = SafeStopSequence(RULES, "x", 0.0, _meas(1000.0), last_cmd_speed_rpm=0.0)
    seq.request_estop(0.2, "the operator")
    assert seq.phase == "estop" and seq.record()["estop_requested_by"] == "the operator"


# --- on the emulated bench --------------------------------------------------------------------
def test_safe_stop_from_speed_ramps_from_the_measured_speed(tmp_path: Path) -> None:
    bench = open_virtual_bench(SETUP, log_dir=tmp_path)
    with bench:
        meas = _drive(bench, 2000.0, 260)
        assert meas[MEAS_SPEED_RPM] == pytest.approx(2000.0, abs=30.0)
        bench.safe_stop("end of test")
        record = bench.extras()["safe_stop"]
        end_speed = bench.emulator.meas[MEAS_SPEED_RPM]
        log = Path(bench.extras()["can_log"])
    assert record["ramp_from"] == "measured speed"
    assert record["ramp_from_rpm"] == pytest.approx(meas[MEAS_SPEED_RPM], abs=0.1)
    assert record["outcome"] == "standstill" and record["escalation"] is None
    assert abs(end_speed) <= SETUP.limits.standstill_rpm
    assert [p["phase"] for p in record["phases"]] == ["ramp", "idle", "done"]
    # 2000 rpm at 1000 rpm/s, the dyno's lag, then the 0.1 s idle hold: about 2.1-2.3 s
    assert 2.0 <= record["duration_s"] <= 2.5
    speeds = [row[3] for row in record["samples"]]
    assert speeds[0] > 1900.0 and abs(speeds[-1]) <= 20.0
    assert_safe_state(_last_command_frames(log))


@pytest.fixture(scope="module")
def runaway(tmp_path_factory: pytest.TempPathFactory):
    """A run whose dynamometer runs away at t = 20 s (2000 rpm/s, deaf to its commands)."""
    setup = replace(SETUP, termination=replace(SETUP.termination, max_cycles=1))
    bench = open_virtual_bench(setup, log_dir=tmp_path_factory.mktemp("runaway"),
                               injections=[Injection("runaway", 20.0, "dyno", value=2000.0)])
    with bench:
        record = run_test(setup, bench)
    return setup, record, bench.emulator


@pytest.mark.slow
def test_runaway_dynamometer_is_emergency_stopped(runaway) -> None:
    """The issue's case: over-speed trips, the dyno keeps accelerating; edtest must escalate and
    must leave the shaft at standstill (before: switched Off at 3,653 rpm, 2,974 rpm at close)."""
    setup, record, emulator = runaway
    assert record.stop.code is StopCode.LIMIT_SPEED
    assert "over-speed limit" in record.stop.message
    assert "dynamometer did not follow the safe-stop ramp: " in record.stop.message
    assert record.stop.message.endswith("; emergency stop")
    ss = record.extras["safe_stop"]
    assert ss["ramp_from"] == "measured speed" and ss["ramp_from_rpm"] > 3600.0
    assert ss["outcome"] == "emergency stop"
    assert [p["phase"] for p in ss["phases"]] == ["ramp", "estop", "done"]
    assert emulator.estopped_at_s is not None
    assert abs(emulator.meas[MEAS_SPEED_RPM]) <= setup.limits.standstill_rpm
    last = _last_command_frames(Path(record.extras["can_log"]))
    assert last["EStop"]["EStop_Request"] in ("EmergencyStop", 1)
    assert_safe_state(last)


@pytest.mark.slow
def test_report_and_summary_keep_the_safe_stop(tmp_path: Path, runaway) -> None:
    """summary.json and the report carry the sequence, the last frames (docs/can.md)."""
    import json

    from edtest.metrics.core import compute_metrics
    from edtest.report import write_run_folder

    record = runaway[1]
    folder = write_run_folder(record, compute_metrics(record), [], plan_path=None,
                              out_root=tmp_path / "reports", name="run", pdf=False)
    doc = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    ss = doc["safety"]["safe_stop"]
    assert ss["outcome"] == "emergency stop" and ss["ramp_from_rpm"] > 3600.0
    assert ss["columns"][3] == "meas_speed_rpm" and len(ss["samples"]) > 10
    assert len(doc["safety"]["last_frames"]) == 40
    assert doc["safety"]["last_frames"][-1]["signals"]
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "Safe stop" in html and "dynamometer did not follow the safe-stop ramp" in html

