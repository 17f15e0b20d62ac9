"""The conformance tester's side of the bus: a scripted sequence of command phases, every frame kept.

:func:`drive` plays a :class:`Phase` list in real time on a python-can bus, as edtest's control
system would (each command message on its cycle time, alive counter and checksum through the
profile's codecs), and keeps every received frame with its receive time. The judging is
:mod:`edtest.conformance.clauses`; nothing here decides pass or fail.

Times are ``time.perf_counter()`` seconds at receipt (the alignment with the phases) and the
interface's own timestamp (``msg.timestamp``, for the periods: hardware time stamps where the
interface has them).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import can
import numpy as np

from edtest.bench.codec import Decoded, MessageCodec
from edtest.bench.profile import BenchProfile


@dataclass(frozen=True)
class Phase:
    """One step of the sequence.

    ``values``: the logical command values sent during the phase (None: silence, no command
    frames at all). ``counter_start``: restart every command counter at this value (a new start
    after a gap, docs/can.md F4). ``corrupt``: the name of a command message whose first frame of
    the phase goes out with a wrong checksum.
    """

    name: str
    duration_s: float
    values: dict[str, Any] | None
    counter_start: int | None = None
    corrupt: str | None = None


@dataclass
class Frame:
    """One received frame."""

    t_s: float  # perf_counter at receipt
    stamp_s: float  # the interface's timestamp
    codec: MessageCodec | None  # None: no feedback message of the profile (id or id type)
    arbitration_id: int
    extended: bool
    dlc: int
    data: bytes
    decoded: Decoded | None


@dataclass
class Trace:
    """What :func:`drive` saw: every frame, and when each phase started and ended."""

    frames: list[Frame] = field(default_factory=list)
    phases: dict[str, tuple[float, float]] = field(default_factory=dict)  # name -> (start, end)
    sent: dict[str, int] = field(default_factory=dict)  # command frames per message
    lateness_s: list[float] = field(default_factory=list)  # the tester's own tick lateness
    max_send_gap_s: float = 0.0  # the longest pause of the tester's own commands (not silences)

    def host_lateness_p99_s(self) -> float:
        """How late the tester itself woke up (p99, s): the host's scheduling, which a timing
        measurement on it cannot be better than."""
        return float(np.percentile(self.lateness_s, 99)) if self.lateness_s else 0.0

    def in_phase(self, name: str, *, after_s: float = 0.0) -> list[Frame]:
        """The frames of a phase (from ``after_s`` into it)."""
        t0, t1 = self.phases[name]
        return [f for f in self.frames if t0 + after_s <= f.t_s < t1]


def drive(bus: can.BusABC, profile: BenchProfile, phases: list[Phase], *, dt_s: float = 0.01) -> Trace:
    """Play ``phases`` on ``bus`` in real time; return every frame received.

    Parameters
    ----------
    bus
        An open python-can bus (not closed here).
    profile
        The bench profile (its command codecs encode, its feedback codecs decode).
    phases
        The sequence.
    dt_s
        Tick of the sender, s (each command message goes out on its own cycle time).
    """
    trace = Trace()
    feedback = {(c.frame_id, c.is_extended_id): c for c in profile.feedback}
    known_ids = {c.frame_id for c in profile.feedback}
    counter = {c.name: 0 for c in profile.commands}
    last_sent = {c.name: -1e9 for c in profile.commands}
    trace.sent = {c.name: 0 for c in profile.commands}

    def receive(until: float) -> None:
        while (left := until - time.perf_counter()) > 0:
            msg = bus.recv(timeout=left)
            if msg is None:
                return
            if msg.is_error_frame or msg.is_remote_frame:
                continue
            key = (msg.arbitration_id, bool(msg.is_extended_id))
            codec = feedback.get(key)
            if codec is None and msg.arbitration_id not in known_ids:
                continue  # other traffic on the bus
            data = bytes(msg.data)
            decoded = codec.decode(data) if codec is not None and len(data) == codec.message.length else None
            trace.frames.append(Frame(time.perf_counter(), float(msg.timestamp or 0.0), codec,
                                      msg.arbitration_id, bool(msg.is_extended_id), msg.dlc, data, decoded))

    silent_before = True
    for phase in phases:
        start = time.perf_counter()
        if phase.counter_start is not None:
            counter = {name: phase.counter_start for name in counter}
        corrupt = phase.corrupt
        k = 0
        while (now := time.perf_counter()) < start + phase.duration_s:
            if phase.values is not None:
                for codec in profile.commands:
                    if now - last_sent[codec.name] < codec.cycle_time_s - 0.5 * dt_s:
                        continue
                    if last_sent[codec.name] > 0 and not silent_before:
                        trace.max_send_gap_s = max(trace.max_send_gap_s, now - last_sent[codec.name])
                    last_sent[codec.name] = now
                    data = bytearray(codec.encode(phase.values, counter[codec.name]))
                    counter[codec.name] += 1
                    if corrupt == codec.name:
                        data[0] ^= 0x01  # one bit flipped: the checksum no longer matches
                        corrupt = None
                    bus.send(can.Message(arbitration_id=codec.frame_id, is_extended_id=codec.is_extended_id,
                                         data=bytes(data)))
                    trace.sent[codec.name] += 1
            silent_before = False
            k += 1
            tick = min(start + k * dt_s, start + phase.duration_s)
            receive(tick)
            trace.lateness_s.append(time.perf_counter() - tick)
        trace.phases[phase.name] = (start, time.perf_counter())
        silent_before = phase.values is None
    return trace
