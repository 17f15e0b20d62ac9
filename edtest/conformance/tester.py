"""The conformance tester's side of the bus: a scripted sequence of command phases, every frame kept.

:func:`drive` plays a :class:`Phase` list in real time on a python-can bus, as edtest's control
system would (each command message on its cycle time, alive counter and checksum through the
profile's codecs), and keeps every received frame with its receive time. The judging is
:mod:`edtest.conformance.clauses`; nothing here decides pass or fail.

Times: each frame keeps its receipt time (``time.perf_counter()`` when the tester dequeued it),
the interface's own timestamp (``msg.timestamp``: the kernel's or the adapter's receive time, the
sender's on python-can's virtual bus; the periods are judged on it) and ``t_s``, the timestamp
on the tester's clock (:func:`on_tester_clock`), which the reaction times are judged on. A frame
the tester dequeued late (the host did not schedule it: in a silent phase no send gap shows it)
then still counts at the time it was on the bus, not when the tester got round to reading it.
"""

from __future__ import annotations

import math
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


#: A frame whose timestamp, on the tester's clock, lies more than this before its receipt is
#: taken at its receipt instead (the interface's clock stepped, e.g. the system clock set), s.
MAX_STAMP_LAG_S = 0.5


@dataclass
class Frame:
    """One received frame."""

    t_s: float  # its time on the tester's clock (perf_counter, s): on_tester_clock
    stamp_s: float  # the interface's timestamp (0: none)
    codec: MessageCodec | None  # None: no feedback message of the profile (id or id type)
    arbitration_id: int
    extended: bool
    dlc: int
    data: bytes
    decoded: Decoded | None
    rx_s: float = math.nan  # perf_counter when the tester dequeued it (nan: t_s is that)


@dataclass
class Trace:
    """What :func:`drive` saw: every frame, and when each phase started and ended."""

    frames: list[Frame] = field(default_factory=list)
    phases: dict[str, tuple[float, float]] = field(default_factory=dict)  # name -> (start, end)
    sent: dict[str, int] = field(default_factory=dict)  # command frames per message
    lateness_s: list[float] = field(default_factory=list)  # the tester's own tick lateness
    lateness_at_s: list[float] = field(default_factory=list)  # each tick's deadline (perf_counter)
    max_send_gap_s: float = 0.0  # the longest pause of the tester's own commands (not silences)
    devices_on_host: bool = False  # the devices run on the tester's host (the virtual bench)
    device_late_s: list[tuple[float, float]] = field(default_factory=list)  # (deadline, lateness)
    # of the on-host devices' own late wake-ups (perf_counter, s), where they report them

    def host_lateness_p99_s(self) -> float:
        """How late the tester itself woke up (p99, s): the host's scheduling, which a timing
        measurement on it cannot be better than."""
        return float(np.percentile(self.lateness_s, 99)) if self.lateness_s else 0.0

    def stall_within(self, t0_s: float, t1_s: float) -> tuple[float, str]:
        """The longest a thread on this host woke up late for a tick that fell due between
        ``t0_s`` and ``t1_s`` (tester clock), s, and whose thread it was (``"the tester
        itself"`` or ``"the devices' own thread"``); ``(0.0, "")`` if none: how long the host
        stalled it then."""
        tester = [x for t, x in zip(self.lateness_at_s, self.lateness_s, strict=True)
                  if t0_s <= t < t1_s]
        devices = [x for t, x in self.device_late_s if t0_s <= t < t1_s]
        late_t, late_d = max(tester, default=0.0), max(devices, default=0.0)
        if max(late_t, late_d) <= 0.0:
            return 0.0, ""
        return (late_t, "the tester itself") if late_t >= late_d else (late_d, "the devices' own thread")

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
            rx = time.perf_counter()
            trace.frames.append(Frame(rx, float(msg.timestamp or 0.0), codec, msg.arbitration_id,
                                      bool(msg.is_extended_id), msg.dlc, data, decoded, rx))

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
            trace.lateness_at_s.append(tick)
        trace.phases[phase.name] = (start, time.perf_counter())
        silent_before = phase.values is None
    on_tester_clock(trace)
    return trace


def on_tester_clock(trace: Trace) -> None:
    """Set each frame's ``t_s`` to its interface timestamp on the tester's clock.

    The two clocks differ by an offset (the interface's is the epoch, the tester's
    ``perf_counter``): per phase, it is the least receipt-minus-timestamp of the phase's frames
    (the frames dequeued at once; over a few seconds the clocks drift by microseconds). A frame
    without a timestamp, or one that would then lie more than :data:`MAX_STAMP_LAG_S` before its
    receipt (a clock step), keeps its receipt time.
    """
    frames = [f for f in trace.frames if f.stamp_s > 0.0 and math.isfinite(f.stamp_s)]
    if not frames:
        return
    windows = sorted(trace.phases.values())
    phase_of = [next((k for k, (t0, t1) in enumerate(windows) if t0 <= f.rx_s < t1), None)
                for f in frames]  # each frame's phase (None: outside every phase)
    offsets: dict[int | None, float] = {}
    for f, k in zip(frames, phase_of, strict=True):
        offsets[k] = min(offsets.get(k, math.inf), f.rx_s - f.stamp_s)
    overall = min(offsets.values())
    for f, k in zip(frames, phase_of, strict=True):
        t = f.stamp_s + (overall if k is None else offsets[k])
        f.t_s = t if f.rx_s - t <= MAX_STAMP_LAG_S else f.rx_s
