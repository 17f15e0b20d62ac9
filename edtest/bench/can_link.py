"""The CAN bench's link to its bus: its state, the command frames it sends, the feedback it reads.

:class:`CanLink` is the bottom layer of :class:`~edtest.bench.can.CanBench` (the parameters are
documented there): it builds the bench's state from the setup and the profile, turns the values
of the command signals into frames (alive counter, checksum) on their cycle times, ends a control
step (paced in real time, or lock-step with the peer or the feedback), and hands every received
frame to the :class:`~edtest.bench.supervisor.Supervisor` and the CAN log.
"""

from __future__ import annotations

import collections
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import can
import numpy as np

from edtest.bench.base import Bench, BenchIdentity
from edtest.bench.frame import Frame
from edtest.bench.pacing import Pacer
from edtest.bench.profile import BenchProfile
from edtest.bench.safestop import SafeStopSequence
from edtest.bench.supervisor import Supervisor
from edtest.errors import BenchError
from edtest.params import TestSetup
from edtest.vectors import (
    CMD_BAT_MAX_CHARGE_A,
    CMD_BAT_MAX_DISCHARGE_A,
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    new_command,
)

LAST_FRAMES = 40  # frames kept for the record when a run stops


class CanLink(Bench):
    """The bus side of :class:`~edtest.bench.can.CanBench`: its state and its frames."""

    def __init__(
        self,
        bus: can.BusABC,
        setup: TestSetup,
        profile: BenchProfile,
        *,
        identity: BenchIdentity,
        realtime: bool = True,
        log_path: Path | None = None,
        peer: Callable[[], None] | None = None,
        lockstep_wait_s: float = 1.0,
        spin_s: float = 0.0005,
    ) -> None:
        self.bus = bus
        self.setup = setup
        self.profile = profile
        self.identity = identity
        self.realtime = realtime
        self.dt_s = setup.control.dt_s
        self.peer = peer
        self.lockstep_wait_s = lockstep_wait_s
        self.pacer = Pacer(self.dt_s, spin_s)
        timeout = setup.limits.feedback_timeout_s
        if profile.feedback_timeout_s is not None:
            timeout = min(timeout, profile.feedback_timeout_s)
        for codec in profile.feedback:
            if realtime and codec.cycle_time_s * 2 > timeout:
                raise BenchError(f"feedback timeout {timeout:g} s is less than twice the cycle time of "
                                 f"{codec.name} ({codec.cycle_time_s:g} s): raise it in the plan or profile")
        self.supervisor = Supervisor(
            profile.feedback, timeout, period_tolerance=setup.limits.feedback_period_tolerance_pct / 100.0,
            mode_echo_timeout_s=profile.mode_echo_timeout_s, error_window=profile.error_window,
            clock=self.run_time_s,  # lock-step: a device answers on whole steps of the bench
            periods_s=None if realtime else {c.name: max(1, round(c.cycle_time_s / self.dt_s)) * self.dt_s
                                             for c in profile.feedback})
        self._phase_tick = 0  # the step at which the current run phase started (its t = 0)
        self._modes: dict[str, str] = {}  # the mode commands last sent (logical -> state)
        self._mode_keys = tuple(k for k in ("dyno_mode", "eds_mode", "bat_mode") if profile.has(k))
        self._bsim_ready_s: float | None = None
        self._feedback_timeout_s = timeout
        self._counter = {c.name: 0 for c in profile.commands}
        # when each command message went out last (perf_counter s, step), and its period in steps
        self._sent_s = {c.name: -math.inf for c in profile.commands}
        self._sent_tick = {c.name: -(10**9) for c in profile.commands}
        self._period = {c.name: max(1, round(c.cycle_time_s / self.dt_s)) for c in profile.commands}
        self._tick = 0
        self._clock0 = 0.0  # the bench clock's origin
        # the keeper: a stall is a gap in which a command frame would be late; the keeper wakes at
        # half that, remembers the end of the last exchange and the stalls it bridged
        self._stall_s = max([2.0 * self.dt_s] + [min(c.cycle_time_s for c in profile.commands)])
        self._keep_s = 0.5 * self._stall_s
        self._lock = threading.RLock()
        self._exchange_end = 0.0
        self._hold_since: float | None = None
        self._stalls: list[float] = []
        self._keeper: threading.Thread | None = None
        self._keeper_stop = threading.Event()
        self._last_cmd = new_command()
        self.sequence: SafeStopSequence | None = None  # the safe stop, once begun
        self._send_errors: list[str] = []  # CAN writes that failed during the safe stop
        self._stopped: str | None = None
        self._heap_frozen = False
        self._closers: list[Callable[[], None]] = []
        self.emulator: Any = None  # the in-process bench emulator of a virtual bench (tests)
        self._frames: collections.deque[tuple[float, str, can.Message]] = collections.deque(maxlen=LAST_FRAMES)
        self._n_tx = self._n_rx = 0
        self.log_path = log_path
        self._logger: can.Listener | None = None
        if log_path is not None:
            log_path.parent.mkdir(parents=True, exist_ok=True)
            self._logger = can.Logger(str(log_path))

    def now_s(self) -> float:
        """The bench clock, s since the first step (wall clock, or step count * dt in lock-step)."""
        if self.realtime:
            return time.perf_counter() - self._clock0 if self._clock0 else 0.0
        return self._tick * self.dt_s

    def run_time_s(self) -> float:
        """The current run phase's clock, s: steps since :meth:`begin_phase` times dt."""
        return (self._tick - self._phase_tick) * self.dt_s

    def last_frames(self) -> list[dict[str, Any]]:
        """The last frames sent and received, oldest first, decoded with the DBC."""
        codecs = {(c.frame_id, c.is_extended_id): c for c in self.profile.commands + self.profile.feedback}
        out = []
        for t_s, direction, msg in self._frames:
            codec = codecs.get((msg.arbitration_id, bool(msg.is_extended_id)))
            out.append({
                "t_s": round(t_s, 6), "dir": direction, "id": f"0x{msg.arbitration_id:X}",
                "name": codec.name if codec else "?", "data": bytes(msg.data).hex(" "),
                "signals": codec.decode_dbc(bytes(msg.data)) if codec else {},
            })
        return out

    def _command_values(self, cmd: np.ndarray) -> dict[str, Any]:
        """The command frames' values: drives in run with enable 1, idle with 0; the battery
        simulator on in both (its output stays on between phases; docs/can.md G2, G3)."""
        run = cmd[CMD_ENABLE] > 0.5
        return {
            "emergency_stop": "clear",
            "cmd_speed_rpm": float(cmd[CMD_SPEED_RPM]),
            "dyno_ramp_rate_rpm_per_s": self.profile.safe_stop.dyno_ramp_rate_rpm_per_s,
            "dyno_mode": "run" if run else "idle",
            "cmd_torque_nm": float(cmd[CMD_TORQUE_NM]) if run else 0.0,
            "eds_mode": "run" if run else "idle",
            "cmd_bat_voltage_v": float(cmd[CMD_BAT_VOLTAGE_V]),
            "cmd_bat_resistance_ohm": float(cmd[CMD_BAT_RESISTANCE_OHM]),
            "cmd_bat_max_discharge_a": float(cmd[CMD_BAT_MAX_DISCHARGE_A]),
            "cmd_bat_max_charge_a": float(cmd[CMD_BAT_MAX_CHARGE_A]),
            "bat_mode": "run",
        }

    def _send(self, values: dict[str, Any], *, all_messages: bool, by_step: bool = True) -> None:
        """Send the command messages that are due (all of them with ``all_messages``): by step
        count (every ``cycle / dt`` steps) or, in the keeper (``by_step=False``), by wall time."""
        now = time.perf_counter()
        modes = {k: values[k] for k in self._mode_keys}
        if modes != self._modes:
            self._modes = modes
            self.supervisor.forget_modes()  # each mode change gets its own echo time
        for codec in self.profile.commands:
            name = codec.name
            if by_step:
                due = all_messages or self._tick - self._sent_tick[name] >= self._period[name]
            else:
                due = now - self._sent_s[name] >= codec.cycle_time_s - 0.5 * self._keep_s
            if not due:
                continue
            self._sent_s[name], self._sent_tick[name] = now, self._tick
            data = codec.encode(values, self._counter[codec.name])
            self._counter[codec.name] += 1
            msg = Frame(arbitration_id=codec.frame_id, is_extended_id=codec.is_extended_id,
                        data=data, timestamp=time.time(), is_rx=False)
            try:
                self.bus.send(msg)
            except can.CanError as error:
                raise BenchError(f"{self.identity.kind}: sending {codec.name} failed: {error}") from None
            self._n_tx += 1
            self._log(msg, "tx")

    def _end_step(self) -> None:
        if self.realtime:
            self._tick += 1
            self.pacer.wait(record=self._stopped is None)
            self._drain()
            return
        if self.peer is not None:
            self.peer()
            self._tick += 1
            self._drain()
            return
        self._tick += 1
        expected = {key for key, st in self.supervisor.streams.items()  # the messages due this step
                    if (self._tick - 1) % max(1, round(st.codec.cycle_time_s / self.dt_s)) == 0}
        deadline = time.perf_counter() + self.lockstep_wait_s
        while expected:
            msg = self.bus.recv(timeout=max(0.0, deadline - time.perf_counter()))
            if msg is None:
                break
            self._on_rx(msg)
            expected.discard((msg.arbitration_id, bool(msg.is_extended_id)))
        self._drain()

    def _drain(self) -> None:
        while True:
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                return
            self._on_rx(msg)

    def _on_rx(self, msg: can.Message) -> None:
        self._n_rx += 1
        self._log(msg, "rx")
        if not msg.is_error_frame and not msg.is_remote_frame:
            self.supervisor.on_frame(msg.arbitration_id, bytes(msg.data), self._arrival_s(msg),
                                     extended=bool(msg.is_extended_id),
                                     stamp_s=msg.timestamp if self.realtime and msg.timestamp else None)

    def _arrival_s(self, msg: can.Message) -> float:
        """When the frame arrived, on the bench clock: in real time from its receive timestamp
        (the driver's or python-can's), so that a reading thread the scheduler held back does
        not make frames that did arrive look late; the timeout counts missing frames."""
        now = self.now_s()
        if not self.realtime or not msg.timestamp:
            return now
        late = time.time() - msg.timestamp
        return now - late if 0.0 <= late < 1.0 else now  # a clock from elsewhere: reading time

    def _log(self, msg: can.Message, direction: str) -> None:
        self._frames.append((self.now_s(), direction, msg))
        if self._logger is not None:
            msg.channel = None  # one bus per log: the writer's channel 1 (names like "lab7" are not ints)
            self._logger.on_message_received(msg)
