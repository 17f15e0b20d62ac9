"""Frame-level safety supervision of the bench's feedback messages.

The supervisor sees every received feedback frame and, each control step, the time. It latches
the first fault it finds, with one line saying what, where and when:

- a feedback message missing for longer than the feedback timeout (``FAULT_COMM_TIMEOUT``),
- an alive counter that did not move (stopped) or moved by more than one (jumped)
  (``FAULT_ALIVE_COUNTER``),
- a frame whose checksum does not match, or whose length is not the DBC's (``FAULT_CHECKSUM``),
- a device fault flag (``FAULT_DYNO``, ``FAULT_EDS``, ``FAULT_BATTERY_SIM``).

Status flags (current/torque/power limited) are passed through as ``STATUS_*`` bits; they never
stop a run. Times are seconds on the bench's own clock (wall clock in real time, step count times
the control step in lock-step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
from edtest.bench.codec import MessageCodec
from edtest.record import StopCode

#: Logical feedback value -> measurement vector index.
MEAS_OF = {
    "speed_rpm": MEAS_SPEED_RPM,
    "torque_nm": MEAS_TORQUE_NM,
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
    time_s: float


@dataclass
class _Stream:
    codec: MessageCodec
    last_rx_s: float
    counter: int | None = None
    frames: int = 0


class Supervisor:
    """Checks feedback frames and keeps the newest measurement vector.

    Parameters
    ----------
    feedback
        Codecs of the feedback messages to supervise.
    timeout_s
        Feedback timeout, s: any feedback message older than this is a fault.
    """

    def __init__(self, feedback: tuple[MessageCodec, ...], timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self.streams = {c.frame_id: _Stream(c, 0.0) for c in feedback}
        self.meas = new_measurement()
        self.fault: Fault | None = None
        self.values: dict[str, object] = {}

    def restart(self, now_s: float) -> None:
        """Forget counters and ages (the start of the run: frames queued before are not judged)."""
        for s in self.streams.values():
            s.last_rx_s, s.counter = now_s, None

    def latch(self, bit: int, message: str, now_s: float) -> None:
        """Record a fault (the first one is kept; later bits are added to the vector)."""
        self.meas[MEAS_FAULT_BITS] = float(int(self.meas[MEAS_FAULT_BITS]) | bit)
        if self.fault is None:
            self.fault = Fault(bit, STOP_CODE_OF[bit], message, now_s)

    def on_frame(self, frame_id: int, data: bytes, now_s: float) -> bool:
        """Judge one received frame; False when it is not a supervised feedback message."""
        stream = self.streams.get(frame_id)
        if stream is None:
            return False
        codec = stream.codec
        where = f"{codec.name} (0x{frame_id:X})"
        if len(data) != codec.message.length:
            self.latch(FAULT_CHECKSUM, f"{where} has {len(data)} data bytes, the DBC says "
                       f"{codec.message.length}, at t = {now_s:.3f} s", now_s)
            return True
        decoded = codec.decode(data)
        if decoded.checksum_ok is False:
            self.latch(FAULT_CHECKSUM, f"bad checksum in {where}: received 0x{decoded.checksum_rx:02X}, "
                       f"computed 0x{decoded.checksum_calc:02X} over {data.hex(' ')} at t = {now_s:.3f} s",
                       now_s)
            return True
        if decoded.counter is not None:
            last = stream.counter
            if last is not None and decoded.counter != (last + 1) % codec.alive_modulo:
                how = "stopped at" if decoded.counter == last else f"jumped {last} ->"
                self.latch(FAULT_ALIVE_COUNTER, f"alive counter of {where} {how} {decoded.counter} "
                           f"at t = {now_s:.3f} s", now_s)
            stream.counter = decoded.counter
        stream.last_rx_s = now_s
        stream.frames += 1
        status = int(self.meas[MEAS_STATUS_BITS])
        for name, value in decoded.values.items():
            self.values[name] = value
            if name in MEAS_OF:
                self.meas[MEAS_OF[name]] = value
            elif name in FAULT_OF and value:
                bit, device = FAULT_OF[name]
                self.latch(bit, f"{device} reports a fault ({where}: {name} = {value:g}) "
                           f"at t = {now_s:.3f} s", now_s)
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
                       f"{age:.3f} s > timeout {self.timeout_s:g} s at t = {now_s:.3f} s", now_s)
        return self.meas
