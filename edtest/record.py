"""The run record: everything a run measured, and why it stopped.

A :class:`RunRecord` is what the run loop hands on. Metrics, checks and the report read only this
(and the setup it carries); none of them sees the bench. It is kept, with whatever was recorded,
when a run stops early (a limit, a lost CAN message, Ctrl-C).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from edtest.params import TestSetup
from edtest.signals import CHANNEL_INDEX, CHANNEL_NAMES
from edtest.table import ChannelFiles

#: A record's rows: an array in memory, or the channel files of a run streamed to its folder
#: (:mod:`edtest.table`, indexed like the array; read a channel at a time).
RecordData = np.ndarray | ChannelFiles


class StopCode(enum.IntEnum):
    """Why a run ended. Codes are plain ints so that compiled code can return them."""

    RUNNING = 0
    SOC_THRESHOLD = 1  # battery model SOC reached the plan's threshold
    MAX_CYCLES = 2  # the plan's cycle count was driven
    MAX_TIME = 3  # the plan's time limit was reached
    TRACE_LOST = 4  # the vehicle could not follow the trace within the tolerance for the set time
    STOP_REQUESTED = 5  # the battery simulator or the EDS flagged "stop" (BMS stop, derating)
    MAX_DISTANCE = 6  # the plan's distance was driven
    LIMIT_SPEED = 10  # over-speed
    LIMIT_TORQUE = 11  # over-torque
    LIMIT_CURRENT = 12  # over-current
    LIMIT_VOLTAGE = 13  # DC under-voltage
    LIMIT_WINDING_TEMP = 14  # winding over-temperature
    LIMIT_INVERTER_TEMP = 15  # inverter over-temperature
    FAULT = 20  # a device fault bit
    COMM_TIMEOUT = 21  # feedback missing for longer than the timeout
    ALIVE_COUNTER = 22  # an alive counter stopped or jumped
    CHECKSUM = 23  # a frame with a bad checksum
    NON_FINITE = 24  # a measurement is NaN or infinite: no limit can judge it
    INTERRUPTED = 30  # Ctrl-C
    ERROR = 31  # an unexpected error in the loop
    INCOMPLETE = 32  # the run folder has no stop entry: the process was killed (or power lost)

    @property
    def completed(self) -> bool:
        """True for the normal ends of a test (threshold, cycle count, time, and the standard
        break-off criteria: trace lost, a stop request of the battery simulator/EDS, distance)."""
        return self in (StopCode.SOC_THRESHOLD, StopCode.MAX_CYCLES, StopCode.MAX_TIME,
                        StopCode.TRACE_LOST, StopCode.STOP_REQUESTED, StopCode.MAX_DISTANCE)


STOP_TEXT: dict[StopCode, str] = {
    StopCode.RUNNING: "running",
    StopCode.SOC_THRESHOLD: "SOC threshold reached",
    StopCode.MAX_CYCLES: "cycle count reached",
    StopCode.MAX_TIME: "time limit reached",
    StopCode.TRACE_LOST: "trace lost: the vehicle could not follow the cycle within the tolerance",
    StopCode.STOP_REQUESTED: "stop requested by the battery simulator or the EDS (stop/derating flag)",
    StopCode.MAX_DISTANCE: "distance reached",
    StopCode.LIMIT_SPEED: "over-speed limit",
    StopCode.LIMIT_TORQUE: "over-torque limit",
    StopCode.LIMIT_CURRENT: "over-current limit",
    StopCode.LIMIT_VOLTAGE: "DC under-voltage limit",
    StopCode.LIMIT_WINDING_TEMP: "winding over-temperature limit",
    StopCode.LIMIT_INVERTER_TEMP: "inverter over-temperature limit",
    StopCode.FAULT: "device fault",
    StopCode.COMM_TIMEOUT: "feedback lost (timeout)",
    StopCode.ALIVE_COUNTER: "alive counter stopped or jumped",
    StopCode.CHECKSUM: "bad checksum",
    StopCode.NON_FINITE: "non-finite measurement",
    StopCode.INTERRUPTED: "interrupted by the operator (Ctrl-C)",
    StopCode.ERROR: "error in the run loop",
    StopCode.INCOMPLETE: "INCOMPLETE: the run ended without a stop (process killed or power lost)",
}


@dataclass
class StopReason:
    """Why and when the run stopped.

    Attributes
    ----------
    code
        The :class:`StopCode`.
    message
        One line for people, with the measured value and the limit where there is one, e.g.
        ``"over-current limit: 702.4 A > 650.0 A at t = 812.31 s"``.
    time_s
        Run time of the stop, s.
    cycle_index
        Cycle being driven when it stopped (0-based).
    """

    code: StopCode
    message: str
    time_s: float
    cycle_index: int

    @property
    def aborted(self) -> bool:
        """True when the run did not end normally (the report says ABORTED)."""
        return not self.code.completed


@dataclass
class RunRecord:
    """A finished (or stopped) run.

    Attributes
    ----------
    setup
        The :class:`~edtest.params.TestSetup` that was run.
    data
        float array [n_steps, N_CHANNELS], columns as :data:`edtest.signals.CHANNELS`, or the
        :class:`~edtest.table.ChannelFiles` of a streamed run (index it the same way, a channel
        at a time: ``data[:, c]``, ``record[name]``).
    dt_s
        Control step, s.
    stop
        Why the run stopped.
    cycles_completed
        Whole cycles driven to their end.
    meta
        Identity for the report: ``plan_name``, ``plan_path``, ``plan_sha256``,
        ``edtest_version``, ``bench_kind``, ``bench_description``, ``cycle_name``,
        ``cycle_source``, ``cycle_sha256``, ``started_utc`` (ISO 8601), ``wall_s``, and any
        free text of the plan (``title``, ``lab``, ``operator``, ``notes``).
    extras
        Backend-specific results: ``loop_lateness_s`` (p50/p99/max) for the real-time loop,
        ``can_log`` path, ``torque_step`` (dict of arrays) when the plan ran one, ``last_frames``.
    """

    setup: TestSetup
    data: RecordData
    dt_s: float
    stop: StopReason
    cycles_completed: int
    meta: dict[str, Any] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """One channel by name, e.g. ``record["meas_speed_kmh"]`` (a view, no copy)."""
        return self.data[:, CHANNEL_INDEX[name]]

    @property
    def n_steps(self) -> int:
        """Number of recorded control steps."""
        return int(self.data.shape[0])

    @property
    def duration_s(self) -> float:
        """Recorded duration, s."""
        return self.n_steps * self.dt_s

    def channels(self) -> dict[str, np.ndarray]:
        """All channels as a name -> array mapping (views)."""
        return {name: self.data[:, i] for i, name in enumerate(CHANNEL_NAMES)}
