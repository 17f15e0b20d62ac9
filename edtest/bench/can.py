"""CanBench: the bench over CAN, with python-can on any of its interfaces and cantools for the DBC.

Each control step :meth:`CanBench.exchange` turns the command vector into the profile's command
frames (alive counter + checksum), sends them, lets the step pass, reads every feedback frame that
arrived, checks it (:class:`~edtest.bench.supervisor.Supervisor`) and returns the newest
measurement vector. Two ways to let the step pass:

real time (``realtime=True``, every real bench)
    the loop is paced on a fixed grid (:class:`~edtest.bench.pacing.Pacer`: sleep, then spin the
    last 0.5 ms); the *lateness* of each tick (wake-up time minus the tick's deadline, s) is
    recorded, and :meth:`extras` gives its p50/p99/max. Each command message goes out when its
    cycle time has passed (every step at the shipped DBC's 10 ms). While the control loop is away
    between steps (a run block's end, a slow allocation) a keeper thread holds the bench: the last
    commands keep going out at their cycle times and the feedback is still judged; a stall longer
    than ``safe_stop.max_hold_s`` turns the hold into the safe state.
lock-step (``realtime=False``)
    the step ends when every feedback message has answered once. With ``peer`` (the in-process
    emulator) the peer is stepped right after the commands are sent, so a run goes as fast as the
    frames go and is deterministic. The bench clock is then ``k*dt``.

Safety: after any fault, and in :meth:`safe_stop`, the bench runs the safe-stop sequence
(:mod:`edtest.bench.safestop`) instead of the commands: zero torque (motor controller idle),
battery simulator current limits at 0 A, a dynamometer speed ramp from the *measured* speed to
standstill, checked step by step against the measured values, escalated to the emergency stop of
every device when a device does not follow; then every device idle. Signals during the sequence
never abandon it (:func:`edtest.interrupts.shielded`). A failed CAN write during the sequence is
counted and retried on the next step, never raised. Every frame sent and received goes to a
python-can logger (BLF or ASC) whose path :meth:`extras` reports.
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

from edtest import interrupts
from edtest.bench.base import Bench, BenchIdentity
from edtest.bench.pacing import Pacer, freeze_heap, unfreeze_heap
from edtest.bench.profile import BenchProfile
from edtest.bench.safestop import SafeStopSequence, StopRules
from edtest.bench.supervisor import Fault, Supervisor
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
    FAULT_BATTERY_SIM,
    FAULT_COMM_TIMEOUT,
    MEAS_DC_VOLTAGE_V,
    new_command,
)

LAST_FRAMES = 40  # frames kept for the record when a run stops


class CanBench(Bench):
    """The :class:`~edtest.bench.base.Bench` interface over a python-can bus.

    Parameters
    ----------
    bus
        An open python-can bus (see :func:`edtest.bench.factory.open_bus`); closed by :meth:`close`.
    setup
        The test setup (control step ``setup.control.dt_s``, feedback timeout in ``setup.limits``).
    profile
        The bench profile (messages, signals, cycle times, safe stop).
    identity
        What the report prints as the bench.
    realtime
        True: paced on the wall clock; False: lock-step (see the module text).
    log_path
        Where the CAN log goes (suffix ``.blf`` or ``.asc``); None: no log.
    peer
        Lock-step only: called after each set of command frames (the in-process emulator).
    lockstep_wait_s
        Lock-step without a peer: how long to wait for the feedback of one step, s.
    spin_s
        Real time: the last part of each tick is waited by spinning on ``perf_counter`` instead
        of ``time.sleep`` (whose wake-up is late by 0.1-1 ms), s; at most half a step.
    """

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

    # --- the Bench interface ----------------------------------------------------------------
    def exchange(self, cmd: np.ndarray) -> np.ndarray:
        """Send the commands of one step, let the step pass, return the newest measurements."""
        with self._lock:
            first = self._tick == 0
            if first:
                self._start()
            self._hold_since = None
            if self.supervisor.fault is not None or self._stopped is not None:
                self._send_safe(all_messages=not self.realtime)
            else:
                self._last_cmd = np.array(cmd, dtype=np.float64)
                self._send(self._command_values(cmd), all_messages=not self.realtime)
            self._end_step()
            if first:
                self._await_bsim()
            if self.supervisor.fault is None and self._stopped is None:
                self.supervisor.check_modes(self._modes, self.now_s())
            meas = self.supervisor.check_timeouts(self.now_s()).copy()
            self._exchange_end = time.perf_counter()
            return meas

    def begin_phase(self, name: str) -> None:
        """A run phase (torque step, cycles) starts with the next step: from here on every
        "at t = ..." the bench writes is on that phase's clock, the record's (steps * dt)."""
        with self._lock:
            self._phase_tick = self._tick

    def run_time_s(self) -> float:
        """The current run phase's clock, s: steps since :meth:`begin_phase` times dt."""
        return (self._tick - self._phase_tick) * self.dt_s

    def safe_stop(self, reason: str) -> None:
        """Run the safe-stop sequence to its end (:mod:`edtest.bench.safestop`): ramp from the
        measured speed to standstill, escalate to the emergency stop when a device does not
        follow, then every device idle. Signals cannot abandon it; a third Ctrl-C escalates it.
        Idempotent; never raises for a failed CAN write (it is counted in the record)."""
        with self._lock, interrupts.shielded():
            if self._stopped is not None:
                return
            self._stopped = reason
            if self._tick == 0:
                self._start()
            fresh = self.sequence is None
            seq = self._begin_sequence(reason)
            if fresh:  # judge the start at once (at standstill: straight to idle)
                seq.update(self.now_s(), self.supervisor.check_timeouts(self.now_s()))
            while not seq.done:
                if interrupts.estop_requested():
                    seq.request_estop(self.now_s(), "the operator (signal during the safe stop)")
                self._send_safe(all_messages=not self.realtime)
                self._end_step()
                seq.update(self.now_s(), self.supervisor.check_timeouts(self.now_s()))

    def _rules(self) -> StopRules:
        ss = self.profile.safe_stop
        return StopRules(
            ramp_rate_rpm_per_s=ss.dyno_ramp_rate_rpm_per_s,
            standstill_rpm=self.setup.limits.standstill_rpm,
            follow_tolerance_rpm=ss.follow_tolerance_rpm, follow_time_s=ss.follow_time_s,
            torque_tolerance_nm=ss.torque_tolerance_nm, current_tolerance_a=ss.current_tolerance_a,
            min_duration_s=ss.min_duration_s, max_duration_s=ss.max_duration_s,
            feedback_timeout_s=self._feedback_timeout_s)

    def _begin_sequence(self, reason: str) -> SafeStopSequence:
        """The safe stop in progress, begun now from the newest measurement if none is."""
        if self.sequence is None:
            self.sequence = SafeStopSequence(self._rules(), reason, self.now_s(),
                                             self.supervisor.meas.copy(),
                                             float(self._last_cmd[CMD_SPEED_RPM]))
        return self.sequence

    def _send_safe(self, *, all_messages: bool, by_step: bool = True) -> None:
        """Send the frames of the safe stop's current phase (the sequence begins on first use:
        at a fault, from the measurement of that moment). A failed write is kept, not raised."""
        fault = self.supervisor.fault
        seq = self._begin_sequence(self._stopped if self._stopped is not None
                                   else (fault.message if fault is not None else "bench fault"))
        if self._stopped is None and not seq.done:
            seq.update(self.now_s(), self.supervisor.meas)  # during a run's fault steps
        try:
            self._send(self._phase_values(seq), all_messages=all_messages, by_step=by_step)
        except BenchError as error:
            if len(self._send_errors) < 20:
                self._send_errors.append(f"t = {self.now_s():.3f} s: {error}")

    def close(self) -> None:
        """Safe stop (if not done), close the log and the bus, stop attached helpers."""
        try:
            if self._stopped is None:
                self.safe_stop("bench closed")
        finally:
            if self._heap_frozen:
                unfreeze_heap()
                self._heap_frozen = False
            self._keeper_stop.set()
            if self._keeper is not None:
                self._keeper.join(timeout=1.0)
            if self._logger is not None:
                self._logger.stop()
                self._logger = None
            for closer in self._closers:
                closer()
            self._closers.clear()
            self.bus.shutdown()

    # --- results ----------------------------------------------------------------------------
    @property
    def fault(self) -> Fault | None:
        """The first fault the supervisor latched (code, one-line message, time), or None."""
        return self.supervisor.fault

    def extras(self) -> dict[str, Any]:
        """What the run record keeps of this bench: ``loop_lateness_s``, ``can_log``,
        ``last_frames``, ``bench_fault``, frame counts."""
        out: dict[str, Any] = {
            "can_log": str(self.log_path) if self.log_path is not None else None,
            "last_frames": self.last_frames(),
            "can_frames": {"tx": self._n_tx, "rx": self._n_rx},
            "bench_mode": "real time" if self.realtime else "lock-step",
        }
        stats = self.pacer.stats() if self.realtime else None
        if stats is not None:
            out["loop_lateness_s"] = stats
            out["loop_stalls"] = {"n": len(self._stalls), "max_s": max(self._stalls, default=0.0)}
        out["feedback_period_s"] = self.supervisor.periods()
        out["feedback_period_tolerance_pct"] = self.setup.limits.feedback_period_tolerance_pct
        if self._bsim_ready_s is not None:
            out["bsim_ready_after_s"] = self._bsim_ready_s
        ew = self.profile.error_window
        if ew is not None:  # reported whenever it is used (docs/can.md E7)
            out["can_error_window"] = {"frames": ew.frames, "max_errors": ew.max_errors,
                                       "errors": self.supervisor.error_counts()}
        if self.fault is not None:
            out["bench_fault"] = {"code": self.fault.code.name, "message": self.fault.message,
                                  "time_s": self.fault.time_s}
        if self.sequence is not None:
            out["safe_stop"] = self.sequence.record()
            out["safe_stop"]["send_errors"] = list(self._send_errors)
            out["safe_stop"]["estop_signal"] = self.profile.has("emergency_stop")
        return out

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

    def add_closer(self, closer: Callable[[], None]) -> None:
        """Run ``closer`` when the bench closes (e.g. stop an emulator thread)."""
        self._closers.append(closer)

    def now_s(self) -> float:
        """The bench clock, s since the first step (wall clock, or step count * dt in lock-step)."""
        if self.realtime:
            return time.perf_counter() - self._clock0 if self._clock0 else 0.0
        return self._tick * self.dt_s

    # --- internals --------------------------------------------------------------------------
    def _start(self) -> None:
        """The first step: feedback queued so far is read (and logged); in real time the bench
        waits until every feedback message has been heard once, so that the first measurement is
        a measurement; then the clock starts and counters and ages are judged from here on."""
        self._drain()
        wait_s = self.profile.startup.wait_s
        missing = {key for key, s in self.supervisor.streams.items() if not s.frames}
        deadline = time.perf_counter() + wait_s
        while self.realtime and missing and (left := deadline - time.perf_counter()) > 0:
            msg = self.bus.recv(timeout=left)
            if msg is not None:
                self._on_rx(msg)
                missing.discard((msg.arbitration_id, bool(msg.is_extended_id)))
        if self.realtime:  # no 200 ms collector pass between two control steps (pacing.py)
            freeze_heap()
            self._heap_frozen = True
        self.pacer.start()
        self._clock0 = self.pacer.t0
        self.supervisor.restart(0.0)
        if self.realtime and missing:
            names = ", ".join(self.supervisor.streams[key].codec.name for key in sorted(missing))
            self.supervisor.latch(FAULT_COMM_TIMEOUT, f"no {names} within {wait_s:g} s of the "
                                  "start (startup.wait_s): is the bench powered and on this bus?", 0.0)
        if self.realtime:
            self._keeper = threading.Thread(target=self._keep, name="edtest-can-keeper", daemon=True)
            self._keeper.start()

    def _await_bsim(self) -> None:
        """The first step's commands (battery simulator on, drives idle) go on until the battery
        simulator reports its output on (docs/can.md G2, E3): its mode echo BatteryEmulation, or, in
        a profile without that echo, a voltage at the plan's minimum; ``startup.bsim_ready_s``
        at most, then a battery-simulator fault. Only then is there a first measurement, so the
        under-voltage limit is armed only after the output is on."""
        limit_s = self.profile.startup.bsim_ready_s
        echo = self.profile.has("bat_mode_fb")
        t0 = self.now_s()

        def ready() -> bool:
            if echo:
                return self.supervisor.values.get("bat_mode_fb") == "run"
            return float(self.supervisor.meas[MEAS_DC_VOLTAGE_V]) >= self.setup.limits.min_voltage_v

        while self.supervisor.fault is None and not ready():
            if self.now_s() - t0 > limit_s:
                shown = self.supervisor.values.get("bat_mode_fb", "-")
                self.supervisor.latch(
                    FAULT_BATTERY_SIM, f"battery simulator did not report its output on within "
                    f"{limit_s:g} s of BatteryEmulation (startup.bsim_ready_s): mode echo {shown}, "
                    f"{self.supervisor.meas[MEAS_DC_VOLTAGE_V]:.1f} V", self.now_s())
                return
            self._send(self._command_values(self._last_cmd), all_messages=not self.realtime)
            self._end_step()
            self.supervisor.check_timeouts(self.now_s())  # a silent bus is a timeout, named as such
        self._bsim_ready_s = self.now_s() - t0

    def _keep(self) -> None:
        """The keeper thread: hold the bench while the control loop is away (see the module text)."""
        max_hold = self.profile.safe_stop.max_hold_s
        while not self._keeper_stop.wait(self._keep_s):
            with self._lock:
                if self._stopped is not None:
                    return
                now = time.perf_counter()
                if now - self._exchange_end < self._stall_s:
                    continue
                if self._hold_since is None:
                    self._hold_since = self._exchange_end
                    self._stalls.append(0.0)
                held = now - self._hold_since
                self._stalls[-1] = held
                if held > max_hold and self.supervisor.fault is None:
                    self.supervisor.latch(FAULT_COMM_TIMEOUT, f"control loop stalled for {held:.3f} s "
                                          f"> {max_hold:g} s at t = {self.now_s():.3f} s", self.now_s())
                if self.supervisor.fault is not None:
                    self._send_safe(all_messages=False, by_step=False)
                else:
                    self._send(self._command_values(self._last_cmd), all_messages=False, by_step=False)
                self._drain()
                self.supervisor.check_timeouts(self.now_s())

    def _command_values(self, cmd: np.ndarray) -> dict[str, Any]:
        """The command frames' values: drives in run with enable 1, idle with 0; the battery
        simulator on in both (its output stays on between phases; docs/can.md G2, G3)."""
        run = cmd[CMD_ENABLE] > 0.5
        return {
            "emergency_stop": "clear",
            "speed_cmd_rpm": float(cmd[CMD_SPEED_RPM]),
            "dyno_ramp_rate_rpm_per_s": self.profile.safe_stop.dyno_ramp_rate_rpm_per_s,
            "dyno_mode": "run" if run else "idle",
            "torque_cmd_nm": float(cmd[CMD_TORQUE_NM]) if run else 0.0,
            "eds_mode": "run" if run else "idle",
            "bat_voltage_cmd_v": float(cmd[CMD_BAT_VOLTAGE_V]),
            "bat_resistance_cmd_ohm": float(cmd[CMD_BAT_RESISTANCE_OHM]),
            "bat_max_discharge_cmd_a": float(cmd[CMD_BAT_MAX_DISCHARGE_A]),
            "bat_max_charge_cmd_a": float(cmd[CMD_BAT_MAX_CHARGE_A]),
            "bat_mode": "run",
        }

    def _phase_values(self, seq: SafeStopSequence) -> dict[str, Any]:
        """The frames' values in the safe stop's phase: zero torque and no battery current
        throughout; the speed ramp (``ramp``); every device idle (``idle``, ``done``); the
        emergency stop set and every device idle (``estop``, and ever after)."""
        ramp = seq.phase == "ramp"
        values = self._command_values(self._last_cmd)
        values.update({
            "speed_cmd_rpm": seq.setpoint_rpm(self.now_s()) if ramp else 0.0,
            "dyno_mode": "ramp_down" if ramp else "idle",
            "torque_cmd_nm": 0.0, "eds_mode": "idle",
            "bat_max_discharge_cmd_a": 0.0, "bat_max_charge_cmd_a": 0.0,
            "bat_mode": "run" if ramp else "idle",
            "emergency_stop": "stop" if seq.estopped else "clear",
        })
        if ramp and "ramp_down" not in self.profile.states("dyno_mode"):
            values["dyno_mode"] = "run"  # no ramp-down state: the device follows our ramped set-point
        return values

    def _send(self, values: dict[str, Any], *, all_messages: bool, by_step: bool = True) -> None:
        """Send the command messages that are due (all of them with ``all_messages``): by step
        count (every ``cycle / dt`` steps) or, in the keeper (``by_step=False``), by wall time."""
        now = time.perf_counter()
        modes = {k: values[k] for k in ("dyno_mode", "eds_mode", "bat_mode") if self.profile.has(k)}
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
            msg = can.Message(arbitration_id=codec.frame_id, is_extended_id=codec.is_extended_id,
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

