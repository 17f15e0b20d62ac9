"""The bench emulator as the devices see the bus: device-side checks, watchdog, command line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import can
import pytest

from edtest.bench.factory import open_bus
from edtest.bench.profile import load_profile
from edtest.bench.emulator import BenchEmulator
from edtest.emulate import main
from edtest.params import TestSetup

PROFILE = load_profile()
SETUP = TestSetup()
COMMANDS = {
    "DynoCmd": {"cmd_speed_rpm": 500.0, "dyno_ramp_rate_rpm_per_s": 1000.0, "dyno_mode": "run"},
    "EStop": {"emergency_stop": "clear"},
    "EdsCmd": {"cmd_torque_nm": 200.0, "eds_mode": "run"},
    "BsimCmd": {"cmd_bat_voltage_v": 672.0, "cmd_bat_resistance_ohm": 0.06, "bat_mode": "run"},
    "BsimLimits": {"cmd_bat_max_discharge_a": 600.0, "cmd_bat_max_charge_a": 400.0},
}


class Controller:
    """A hand-driven control system on the bus: sends the command set, reads the answers."""

    def __init__(self) -> None:
        channel = f"emu-{uuid.uuid4().hex[:8]}x"
        self.bus = open_bus(f"virtual:{channel}")
        self.emulator = BenchEmulator(SETUP, open_bus(f"virtual:{channel}"), PROFILE)
        self.counter = 0

    def send_set(self, corrupt: str | None = None, skip_counter: bool = False) -> None:
        for codec in PROFILE.commands:
            data = bytearray(codec.encode(COMMANDS[codec.name], self.counter))
            if codec.name == corrupt:
                data[1] ^= 0x40
            self.bus.send(can.Message(arbitration_id=codec.frame_id, data=data, is_extended_id=False))
        self.counter += 2 if skip_counter else 1

    def feedback(self) -> dict[str, dict]:
        out = {}
        while (msg := self.bus.recv(timeout=0.0)) is not None:
            codec = next(c for c in PROFILE.feedback if c.frame_id == msg.arbitration_id)
            decoded = codec.decode(bytes(msg.data))
            assert decoded.checksum_ok
            out[codec.name] = decoded.values
        return out

    def close(self) -> None:
        self.emulator.close()
        self.bus.shutdown()


def test_one_tick_per_complete_command_set() -> None:
    ctl = Controller()
    try:
        ctl.emulator.step_lockstep()
        assert ctl.emulator.tick == 0 and ctl.feedback() == {}  # nothing sent yet
        for _ in range(50):
            ctl.send_set()
            ctl.emulator.step_lockstep()
        fb = ctl.feedback()
        assert ctl.emulator.tick == 50
        assert sorted(fb) == ["BsimFb", "DynoFb", "EdsDcLink", "EdsFb", "EdsTemp"]
        assert fb["DynoFb"]["dyno_mode_fb"] == "run" and fb["EdsFb"]["eds_mode_fb"] == "run"
        assert fb["BsimFb"]["dc_voltage_v"] < 672.0  # drawing current: U = OCV - I R
        assert fb["EdsFb"]["eds_fault"] == 0.0
    finally:
        ctl.close()


@pytest.mark.parametrize("corrupt,skip,faults", [
    ("EdsCmd", False, {"eds": "EdsCmd: bad checksum"}),
    (None, True, {"dyno": "DynoCmd: alive counter 0 -> 2", "eds": "EdsCmd: alive counter 0 -> 2",
                  "bat": "BsimCmd: alive counter 0 -> 2",
                  "estop": "EStop: alive counter 0 -> 2"}),  # a bad e-stop frame trips the chain
])
def test_the_devices_check_the_command_frames(corrupt, skip, faults) -> None:
    ctl = Controller()
    try:
        ctl.send_set(skip_counter=skip)
        ctl.emulator.step_lockstep()
        ctl.send_set(corrupt=corrupt)
        ctl.emulator.step_lockstep()
        if corrupt:  # the corrupted frame was dropped: the set completes with the next one
            ctl.send_set()
            ctl.emulator.step_lockstep()
        assert ctl.emulator.faults == faults
        fb = ctl.feedback()
        assert fb["EdsFb"]["eds_fault"] == 1.0
        assert fb["DynoFb"]["dyno_fault"] == float("dyno" in faults)
    finally:
        ctl.close()


def test_commands_lost_put_the_devices_in_their_safe_state_real_time() -> None:
    ctl = Controller()
    ctl.emulator.start()
    try:
        for _ in range(20):
            ctl.send_set()
            time.sleep(SETUP.control.dt_s)
        time.sleep(0.25)  # no commands for longer than the 0.1 s timeout
        assert ctl.emulator.faults == {"dyno": "command timeout", "eds": "command timeout",
                                       "bat": "command timeout"}
        fb = ctl.feedback()
        assert fb["DynoFb"]["dyno_fault"] == 1.0 and fb["BsimFb"]["bat_fault"] == 1.0
        assert fb["EdsFb"]["eds_mode_fb"] == "idle"
    finally:
        ctl.close()


def test_command_line_bad_bench_is_one_line_and_exit_4(capsys: pytest.CaptureFixture) -> None:
    assert main(["--bench", "warp:0"]) == 4
    err = capsys.readouterr().err
    assert err.startswith("edtest.emulate: bench warp:0: python-can has no interface 'warp'")
    assert err.count("\n") == 1


@pytest.mark.parametrize("dt", ["-1", "nan", "0", "1"])
def test_command_line_bad_tick_is_one_line_and_exit_4(dt: str, capsys: pytest.CaptureFixture) -> None:
    # -1 ticked at -1000 ms, nan was a traceback, 0 was taken as "the plan's"
    assert main(["--bench", "virtual:edtest-bad-dt", "--dt", dt]) == 4
    err = capsys.readouterr().err
    assert err == f"edtest.emulate: --dt: expected a plant tick 0.0001 .. 0.1 s, got {float(dt):g}\n"


#: How long the emulator may take to stop after Ctrl-C, s (generous: the machine may be loaded).
STOP_TIMEOUT_S = 120.0


@pytest.mark.slow
def test_command_line_runs_until_ctrl_c() -> None:
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen([sys.executable, "-m", "edtest.emulate", "--bench", "virtual:cli-test"],
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stderr.readline()  # printed once the bus is open and the loop starts
        assert "on virtual:cli-test (real time, tick 10 ms); Ctrl-C to stop" in line
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        # The check is a clean stop, not a fast one: under CPU load the first ticks (the plant
        # kernel loaded from numba's cache) hold the interpreter for seconds before Ctrl-C is
        # seen, so the wait is generous rather than tuned to an idle machine.
        rest = proc.communicate(timeout=STOP_TIMEOUT_S)[1]
    finally:
        proc.kill()
    assert proc.returncode == 0
    assert "Traceback" not in rest
    assert rest.startswith("edtest.emulate: stopped after ")


@pytest.mark.slow
def test_a_starved_emulator_keeps_plant_time_on_the_wall_clock(monkeypatch) -> None:
    """Every wake-up 40 ms late (a loaded machine): the plant still runs one tick per 10 ms of
    wall clock (it catches up), so an emulated shaft does not slow down with its thread."""
    import time as _time

    import edtest.bench.emulator as emu_module

    real_sleep = _time.sleep
    monkeypatch.setattr(emu_module.time, "sleep", lambda s: real_sleep(s + 0.04))
    ctl = Controller()
    try:
        t0 = _time.perf_counter()
        ctl.emulator.start()
        real_sleep(1.0)
        ctl.emulator._stop.set()
        ctl.emulator._thread.join(timeout=2.0)
        elapsed = _time.perf_counter() - t0
    finally:
        ctl.close()
    ticks_due = elapsed / SETUP.control.dt_s
    assert ctl.emulator.tick >= 0.85 * ticks_due  # skipping instead would give ~ 1/5 of them
