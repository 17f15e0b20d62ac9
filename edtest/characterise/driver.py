"""Set-points through the bench interface: ramps and holds as command schedules for ``run_block``.

A steady-state test commands set-points, not a trace: the dyno's speed and the EDS's torque
(controller ``none``: the command is the schedule's value at each step) while the battery
simulator holds its voltage. :class:`SetpointDriver` turns "ramp to (N, T)" and "hold for s
seconds" into demand blocks and runs them with :func:`edtest.run.block.run_block` (the compiled kernel
on the simulated bench, the real-time loop over CAN elsewhere), streaming every row into one
recording. A limit, a fault or Ctrl-C raises :class:`BenchStopped` with the stop reason; the rows
recorded so far are kept.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from edtest.bench.base import Bench
from edtest.control.monitor import stop_message
from edtest.control.preview import D_CYCLE_TIME_S, D_SPEED_RPM, D_TORQUE_NM, N_DEMAND
from edtest.control.system import CS, ControlSystem, make_control
from edtest.errors import BenchError
from edtest.params import TestSetup
from edtest.record import STOP_TEXT, StopCode, StopReason
from edtest.run.block import run_block
from edtest.run.loop import Recording
from edtest.signals import CHANNEL_INDEX, N_CHANNELS

#: Extra rows past a block (the controller ``none`` reads none, the block API wants them).
_PAD_ROWS = 4


class BenchStopped(Exception):
    """The bench stopped the test (a limit, a fault, lost feedback, Ctrl-C)."""

    def __init__(self, stop: StopReason) -> None:
        super().__init__(stop.message)
        self.stop = stop


class SetpointDriver:
    """Drive a bench with speed/torque set-points; every row goes into ``recording``.

    Parameters
    ----------
    bench
        An open bench, already set up for ``setup`` (battery simulator at its voltage).
    setup
        The bench set-up (controller ``none``, limits, the constant-voltage source).
    recording
        Where the rows go; rows carry the point index in ``cycle_index``.
    """

    def __init__(self, bench: Bench, setup: TestSetup, recording: Recording) -> None:
        self.bench = bench
        self.recording = recording
        self.control: ControlSystem = make_control(replace(setup, control=replace(
            setup.control, mode="none")))
        self.dt_s = setup.control.dt_s
        self.speed_rpm = 0.0
        self.torque_nm = 0.0
        self.control.meas[:] = bench.exchange(self.control.prepared_command())

    # --- what the bench shows now -----------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Bench time since the test started, s."""
        return self.control.time_s

    def latest(self, name: str) -> float:
        """The newest recorded value of channel ``name``."""
        return float(self.recording.data()[-1, CHANNEL_INDEX[name]]) if self.recording.n else \
            math.nan

    def set_label(self, index: int) -> None:
        """Tag the next rows with ``index`` (the point or phase being run)."""
        self.control.cycle_index = index

    # --- schedules ------------------------------------------------------------------------------
    def run(self, speed_rpm: np.ndarray, torque_nm: np.ndarray) -> np.ndarray:
        """Run one set-point per control step; returns the rows recorded (a view)."""
        n = len(speed_rpm)
        if n == 0:
            return self.recording.data()[self.recording.n:]
        block = np.zeros((n + _PAD_ROWS, N_DEMAND), dtype=np.float64)
        block[:n, D_SPEED_RPM] = speed_rpm
        block[:n, D_TORQUE_NM] = torque_nm
        block[n:, D_SPEED_RPM] = speed_rpm[-1]
        block[n:, D_TORQUE_NM] = torque_nm[-1]
        block[:, D_CYCLE_TIME_S] = self.time_s + np.arange(n + _PAD_ROWS) * self.dt_s
        start = self.recording.n
        out = self.recording.reserve(n)
        before = self.control.step
        message = ""
        try:
            steps, code = run_block(self.bench, block, n, self.control, out)
        except KeyboardInterrupt:
            steps, code = self.control.step - before, int(StopCode.INTERRUPTED)
        except BenchError as error:
            steps, code = self.control.step - before, int(StopCode.ERROR)
            message = f"{STOP_TEXT[StopCode.ERROR]}: {error}"
        self.recording.commit(steps)
        self.speed_rpm, self.torque_nm = float(speed_rpm[-1]), float(torque_nm[-1])
        if code != 0:
            t = max(self.control.step - 1, 0) * self.dt_s
            if not message:
                message = (stop_message(code, float(self.control.state[CS.STOP_VALUE]),
                                        float(self.control.state[CS.STOP_LIMIT]), t)
                           if code != int(StopCode.INTERRUPTED) else
                           f"{STOP_TEXT[StopCode.INTERRUPTED]} at t = {t:.2f} s")
            raise BenchStopped(StopReason(StopCode(code), message, t, self.control.cycle_index))
        return self.recording.data()[start:]

    def hold(self, seconds: float) -> np.ndarray:
        """Hold the current set-points for ``seconds``; the rows."""
        n = max(1, int(round(seconds / self.dt_s)))
        return self.run(np.full(n, self.speed_rpm), np.full(n, self.torque_nm))

    def ramp_to(self, speed_rpm: float, torque_nm: float, speed_rate_rpm_per_s: float,
                torque_rate_nm_per_s: float) -> np.ndarray:
        """Ramp both set-points linearly to the target, at most at the given rates; the rows."""
        t_ramp = max(abs(speed_rpm - self.speed_rpm) / speed_rate_rpm_per_s,
                     abs(torque_nm - self.torque_nm) / torque_rate_nm_per_s)
        n = int(math.ceil(t_ramp / self.dt_s - 1e-9))
        if n <= 0:
            self.speed_rpm, self.torque_nm = speed_rpm, torque_nm
            return self.recording.data()[self.recording.n:]
        f = np.arange(1, n + 1) / n
        return self.run(self.speed_rpm + (speed_rpm - self.speed_rpm) * f,
                        self.torque_nm + (torque_nm - self.torque_nm) * f)


def rows_since(recording: Recording, start: int) -> np.ndarray:
    """The rows recorded from row ``start`` on (a view)."""
    return recording.data()[start:]


def new_recording(expected_s: float, dt_s: float) -> Recording:
    """A recording sized for ``expected_s`` of bench time (it grows when the test runs longer)."""
    return Recording(max(1024, int(expected_s / dt_s * 1.1)))


__all__ = ["N_CHANNELS", "BenchStopped", "SetpointDriver", "new_recording", "rows_since"]
