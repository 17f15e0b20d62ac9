"""Frame-level safety supervision of the bench's feedback messages.

The supervisor sees every received feedback frame and, each control step, the time. It latches
the first fault it finds, with one line saying what, where and when:

- a feedback message missing for longer than the feedback timeout (``FAULT_COMM_TIMEOUT``),
- an alive counter that did not move (stopped) or moved by more than one (jumped)
  (``FAULT_ALIVE_COUNTER``),
- a frame whose checksum does not match, or whose length is not the DBC's (``FAULT_CHECKSUM``),
- a device fault flag (``FAULT_DYNO``, ``FAULT_EDS``, ``FAULT_BATTERY_SIM``),
- a feedback message whose mean period over about 1 s is off its cycle time by more than the
  plan's tolerance (``FAULT_COMM_TIMEOUT``; docs/can.md E5),
- a mode echo that differs from the commanded mode for longer than the profile's
  ``mode_echo_timeout_s`` (that device's fault bit; docs/can.md E4).

A message is its identifier *and* its identifier type: a 29-bit frame with the number of an
11-bit message is another message, not supervised. With an error window (docs/can.md E7, off by
default) isolated checksum and counter errors are counted instead of stopping the run: a bad frame
is dropped (its values are not used), and more than ``max_errors`` in the last ``frames`` frames of
one message is the fault.

Status flags (current/torque/power limited) are passed through as ``STATUS_*`` bits; they never
stop a run. Times are seconds on the bench's own clock (wall clock in real time, step count times
the control step in lock-step).
"""

from __future__ import annotations

import collections
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from edtest.bench.codec import MessageCodec
from edtest.bench.profile_model import ErrorWindow
from edtest.record import StopCode
from edtest.vectors import (
    FAULT_ALIVE_COUNTER,
    FAULT_BATTERY_SIM,
    FAULT_CHECKSUM,
    FAULT_COMM_TIMEOUT,
    FAULT_DYNO,
    FAULT_EDS,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
    MEAS_FEEDBACK_AGE_S,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
    STATUS_CURRENT_LIMITED,
    STATUS_DYNO_LIMITED,
    STATUS_POWER_LIMITED,
    STATUS_TORQUE_LIMITED,
    new_measurement,
)

#: Logical feedback value -> measurement vector index.
MEAS_OF = {
    "meas_speed_rpm": MEAS_SPEED_RPM,
    "meas_torque_nm": MEAS_TORQUE_NM,
    "dc_voltage_v": MEAS_DC_VOLTAGE_V,
    "dc_current_a": MEAS_DC_CURRENT_A,
    "winding_temp_c": MEAS_WINDING_TEMP_C,
    "inverter_temp_c": MEAS_INVERTER_TEMP_C,
}
#: Logical device fault flag -> (fault bit, device).
FAULT_OF = {
    "dyno_fault": (FAULT_DYNO, "dynamometer"),
    "eds_fault": (FAULT_EDS, "motor controller"),
    "bat_fault": (FAULT_BATTERY_SIM, "battery simulator"),
}
#: Logical status flag -> status bit.
STATUS_OF = {
    "dyno_limited": STATUS_DYNO_LIMITED,
    "torque_limited": STATUS_TORQUE_LIMITED,
    "current_limited": STATUS_CURRENT_LIMITED,
    "power_limited": STATUS_POWER_LIMITED,
}
#: The logical feedback values that go into the measurement vector (the others are kept only).
_JUDGED = frozenset(MEAS_OF) | frozenset(FAULT_OF) | frozenset(STATUS_OF)
#: Fault bit -> the run's stop code.
STOP_CODE_OF = {
    FAULT_COMM_TIMEOUT: StopCode.COMM_TIMEOUT,
    FAULT_ALIVE_COUNTER: StopCode.ALIVE_COUNTER,
    FAULT_CHECKSUM: StopCode.CHECKSUM,
    FAULT_DYNO: StopCode.FAULT,
    FAULT_EDS: StopCode.FAULT,
    FAULT_BATTERY_SIM: StopCode.FAULT,
}


@dataclass
class Fault:
    """The first fault the supervisor latched."""

    bit: int
    code: StopCode
    message: str
    time_s: float  # on the run phase's clock (the record's), as in the message
    bench_s: float = math.nan  # on the bench's own clock (wall clock in real time), for ages


#: Mode echo -> (mode command, fault bit, device).
ECHO_OF = {
    "dyno_mode_fb": ("dyno_mode", FAULT_DYNO, "dynamometer"),
    "eds_mode_fb": ("eds_mode", FAULT_EDS, "motor controller"),
    "bat_mode_fb": ("bat_mode", FAULT_BATTERY_SIM, "battery simulator"),
}
_INTERVALS_KEPT = 4096  # intervals per message kept for the period report (p99)


@dataclass
class _Stream:
    codec: MessageCodec
    last_rx_s: float
    counter: int | None = None
    frames: int = 0
    lost: int = 0  # frames dropped (error window) since the last good one
    errors: collections.deque = field(default_factory=collections.deque)  # 1 per bad frame, 0 good
    n_checksum: int = 0
    n_counter: int = 0
    last_stamp: float | None = None  # receive time of the last frame (frame timestamp), s
    intervals: collections.deque = field(default_factory=lambda: collections.deque(maxlen=_INTERVALS_KEPT))
    window: list[float] = field(default_factory=list)  # intervals of the current period window
    n_intervals: int = 0
    sum_intervals: float = 0.0
    worst_window_s: float = math.nan  # the window mean farthest from the cycle time


def _key(frame_id: int, extended: bool) -> tuple[int, bool]:
    return frame_id, extended


def _where(codec: MessageCodec, frame_id: int) -> str:
    return f"{codec.name} (0x{frame_id:X})"


class Supervisor:
    """Checks feedback frames and keeps the newest measurement vector.

    Parameters
    ----------
    feedback
        Codecs of the feedback messages to supervise.
    timeout_s
        Feedback timeout, s: any feedback message older than this is a fault.
    """

    def __init__(self, feedback: tuple[MessageCodec, ...], timeout_s: float, *,
                 period_tolerance: float = math.inf, mode_echo_timeout_s: float = math.inf,
                 error_window: ErrorWindow | None = None,
                 clock: Callable[[], float] | None = None,
                 periods_s: dict[str, float] | None = None) -> None:
        self.timeout_s = timeout_s
        self.period_tolerance = period_tolerance
        self.mode_echo_timeout_s = mode_echo_timeout_s
        self.error_window = error_window
        self.clock = clock  # the run's clock for the "at t = ..." of every message (None: now_s)
        # the period each feedback message should come at (default its cycle time; lock-step:
        # whole control steps, as the bench is stepped)
        self.periods_s = {c.name: c.cycle_time_s for c in feedback} | (periods_s or {})
        self.streams = {_key(c.frame_id, c.is_extended_id): _Stream(c, 0.0) for c in feedback}
        self.meas = new_measurement()
        # a measured quantity is unknown until a frame brings it: NaN, never the vector's zero
        # (a bench that never answered is not at standstill at 0 degC; the safe stop cannot
        # confirm standstill without a reading and escalates; the record holds no reading)
        for index in MEAS_OF.values():
            self.meas[index] = math.nan
        self.fault: Fault | None = None
        self.values: dict[str, object] = {}
        self._mismatch_since: dict[str, float] = {}

    def restart(self, now_s: float) -> None:
        """Forget counters and ages (the start of the run: frames queued before are not judged)."""
        for s in self.streams.values():
            s.last_rx_s, s.counter, s.last_stamp, s.window = now_s, None, None, []

    def _t(self, now_s: float) -> float:
        return self.clock() if self.clock is not None else now_s

    def latch(self, bit: int, message: str, now_s: float) -> None:
        """Record a fault (the first one is kept; later bits are added to the vector)."""
        self.meas[MEAS_FAULT_BITS] = float(int(self.meas[MEAS_FAULT_BITS]) | bit)
        if self.fault is None:
            self.fault = Fault(bit, STOP_CODE_OF[bit], message, self._t(now_s), now_s)

    def _error(self, stream: _Stream, bit: int, message: str, now_s: float) -> bool:
        """A checksum or counter error: counted in the error window, or the fault. True when
        the frame is to be dropped (its values not used)."""
        ew = self.error_window
        if bit == FAULT_CHECKSUM:
            stream.n_checksum += 1
        else:
            stream.n_counter += 1
        if ew is None:
            self.latch(bit, message, now_s)
            return True
        stream.errors.append(1)
        while len(stream.errors) > ew.frames:
            stream.errors.popleft()
        if sum(stream.errors) > ew.max_errors:
            self.latch(bit, f"{message} ({sum(stream.errors)} errors in the last {len(stream.errors)} "
                       f"frames > error window {ew.max_errors} in {ew.frames})", now_s)
        return True

    def _good(self, stream: _Stream) -> None:
        if self.error_window is not None:
            stream.errors.append(0)
            while len(stream.errors) > self.error_window.frames:
                stream.errors.popleft()

    def on_frame(self, frame_id: int, data: bytes, now_s: float, *, extended: bool = False,
                 stamp_s: float | None = None) -> bool:
        """Judge one received frame; False when it is not a supervised feedback message.

        ``extended``: the frame's identifier is 29-bit. ``stamp_s``: its receive time (the
        interface's timestamp, s) for the period measurement; None: ``now_s``.
        """
        stream = self.streams.get(_key(frame_id, extended))
        if stream is None:
            return False
        codec = stream.codec
        # the message's name (_where) and the run's time are formatted only for a fault's message
        # (the run's clock counts steps: it does not move while a frame is judged)
        self._interval(stream, now_s if stamp_s is None else stamp_s, now_s)
        if len(data) != codec.message.length:
            self.latch(FAULT_CHECKSUM, f"{_where(codec, frame_id)} has {len(data)} data bytes, the DBC says "
                       f"{codec.message.length}, at t = {self._t(now_s):.3f} s", now_s)
            return True
        decoded = codec.decode(data)
        if decoded.checksum_ok is False:
            stream.lost += 1
            self._error(stream, FAULT_CHECKSUM, f"bad checksum in {_where(codec, frame_id)}: received "
                        f"0x{decoded.checksum_rx:02X}, computed 0x{decoded.checksum_calc:02X} over "
                        f"{data.hex(' ')} at t = {self._t(now_s):.3f} s", now_s)
            return True
        stream.last_rx_s = now_s
        if decoded.counter is not None:
            last = stream.counter
            # after frames dropped by the error window, a step of 1 + (frames dropped) is no error
            # (the counter is last + 1 + k for some k in 0 .. lost, modulo the counter's range)
            ok = last is None or (decoded.counter - last - 1) % codec.alive_modulo <= stream.lost
            stream.counter, stream.lost = decoded.counter, 0
            if not ok:
                how = "stopped at" if decoded.counter == last else f"jumped {last} ->"
                self._error(stream, FAULT_ALIVE_COUNTER, f"alive counter of {_where(codec, frame_id)} {how} "
                            f"{decoded.counter} at t = {self._t(now_s):.3f} s", now_s)
                if self.error_window is None:
                    return True
            else:
                self._good(stream)
        else:
            self._good(stream)
        stream.frames += 1
        status = int(self.meas[MEAS_STATUS_BITS])
        for name, value in decoded.values.items():
            self.values[name] = value
            if name not in _JUDGED:
                continue
            if name in MEAS_OF:
                self.meas[MEAS_OF[name]] = value
            elif name in FAULT_OF and value:
                bit, device = FAULT_OF[name]
                self.latch(bit, f"{device} reports a fault ({_where(codec, frame_id)}: {name} = {value:g}) "
                           f"at t = {self._t(now_s):.3f} s", now_s)
            elif name in STATUS_OF:
                status = status | STATUS_OF[name] if value else status & ~STATUS_OF[name]
        self.meas[MEAS_STATUS_BITS] = float(status)
        return True

    def check_timeouts(self, now_s: float) -> np.ndarray:
        """Update the feedback age (oldest message), latch a timeout; return the measurement."""
        oldest, age = None, 0.0
        for s in self.streams.values():
            if now_s - s.last_rx_s > age:
                oldest, age = s, now_s - s.last_rx_s
        self.meas[MEAS_FEEDBACK_AGE_S] = age
        if oldest is not None and age > self.timeout_s:
            self.latch(FAULT_COMM_TIMEOUT, f"no {oldest.codec.name} (0x{oldest.codec.frame_id:X}) for "
                       f"{age:.3f} s > timeout {self.timeout_s:g} s at t = {self._t(now_s):.3f} s", now_s)
        return self.meas

    # --- feedback period (docs/can.md E5) ---------------------------------------------------
    def _interval(self, stream: _Stream, stamp_s: float, now_s: float) -> None:
        if stream.last_stamp is not None:
            gap = stamp_s - stream.last_stamp
            stream.intervals.append(gap)
            stream.n_intervals += 1
            stream.sum_intervals += gap
            stream.window.append(gap)
            cycle = self.periods_s[stream.codec.name]
            if len(stream.window) >= max(10, round(1.0 / cycle)):  # about 1 s of frames
                mean = sum(stream.window) / len(stream.window)
                stream.window = []
                if math.isnan(stream.worst_window_s) or abs(mean - cycle) > abs(stream.worst_window_s - cycle):
                    stream.worst_window_s = mean
                if abs(mean - cycle) > self.period_tolerance * cycle:
                    c = stream.codec
                    self.latch(FAULT_COMM_TIMEOUT, f"{c.name} (0x{c.frame_id:X}) comes every "
                               f"{mean * 1e3:.1f} ms on average, its period is {cycle * 1e3:g} ms "
                               f"± {self.period_tolerance * 100:g} %, at t = {self._t(now_s):.3f} s", now_s)
        stream.last_stamp = stamp_s

    def periods(self) -> dict[str, dict[str, float]]:
        """The measured period of every feedback message, s: mean, p99 and max interval, the
        worst 1-s window mean, the cycle time, and the intervals counted."""
        out: dict[str, dict[str, float]] = {}
        for s in self.streams.values():
            gaps = np.asarray(s.intervals, dtype=np.float64)
            out[s.codec.name] = {
                "cycle_s": self.periods_s[s.codec.name],
                "mean_s": s.sum_intervals / s.n_intervals if s.n_intervals else math.nan,
                "p99_s": float(np.percentile(gaps, 99)) if gaps.size else math.nan,
                "max_s": float(gaps.max()) if gaps.size else math.nan,
                "worst_window_mean_s": s.worst_window_s,
                "n": float(s.n_intervals),
            }
        return out

    def unmeasured(self) -> dict[str, list[str]]:
        """The measured quantities (:data:`MEAS_OF` names) that no frame brought in the whole
        run, each with the feedback messages that carry it: their values in the measurement
        vector are still the NaN they start as, never a reading."""
        carriers: dict[str, list[str]] = {}
        received: set[str] = set()
        for s in self.streams.values():
            for name in s.codec.logical_names:
                if name in MEAS_OF:
                    carriers.setdefault(name, []).append(s.codec.name)
                    if s.frames:
                        received.add(name)
        return {name: names for name, names in carriers.items() if name not in received}

    def error_counts(self) -> dict[str, dict[str, int]]:
        """Checksum and counter errors per feedback message (those the error window absorbed
        and the one that stopped the run)."""
        return {s.codec.name: {"checksum": s.n_checksum, "counter": s.n_counter}
                for s in self.streams.values()}

    # --- mode echoes (docs/can.md E4) -------------------------------------------------------
    def check_modes(self, commanded: dict[str, str], now_s: float) -> None:
        """Latch a device fault when a mode echo has differed from ``commanded`` (logical mode
        command -> state) for longer than ``mode_echo_timeout_s``."""
        for echo, (command, bit, device) in ECHO_OF.items():
            if command not in commanded or echo not in self.values:
                continue
            got = self.values[echo]
            if got == commanded[command]:
                self._mismatch_since.pop(echo, None)
                continue
            since = self._mismatch_since.setdefault(echo, now_s)
            if now_s - since > self.mode_echo_timeout_s:
                self.latch(bit, f"{device} does not follow its mode command: commanded "
                           f"{commanded[command]}, reports {got} ({echo}) for {now_s - since:.3f} s > "
                           f"{self.mode_echo_timeout_s:g} s at t = {self._t(now_s):.3f} s", now_s)

    def forget_modes(self) -> None:
        """A mode change was commanded: the echoes get ``mode_echo_timeout_s`` from now."""
        self._mismatch_since.clear()
