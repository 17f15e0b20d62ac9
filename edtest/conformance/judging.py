"""What every clause group shares: the result of one clause, and the judge that collects them.

A :class:`Judge` holds the :class:`~edtest.conformance.tester.Trace`, the bench profile, the
:class:`~edtest.conformance.sequence.Spec` and the commanded values of the sequence, and collects
one :class:`ClauseResult` per clause and device; :mod:`~edtest.conformance.frame_clauses`,
:mod:`~edtest.conformance.device_clauses` and :mod:`~edtest.conformance.fault_clauses` judge
their clauses into it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from edtest.bench.profile import BenchProfile
from edtest.conformance.sequence import Spec
from edtest.conformance.tester import Frame, Trace

DEVICES = {"dyno": "DYNO", "eds": "EDS", "bat": "BSIM"}
FAULT = {"dyno": "dyno_fault", "eds": "eds_fault", "bat": "bat_fault"}
ECHO = {"dyno": "dyno_mode_fb", "eds": "eds_mode_fb", "bat": "bat_mode_fb"}
NO_RESET = "no mode command in this DBC: its fault is reset at the bench (D6), so not judged here"


@dataclass
class ClauseResult:
    """One clause judged for one device (or one message)."""

    clause: str  # "F2", "D1", ...
    title: str
    subject: str  # a device (DYNO, EDS, BSIM) or a message name
    passed: bool
    measured: str
    limit: str
    judged: bool = True  # False: the host could not measure it (the reason is in ``measured``)

    @property
    def verdict(self) -> str:
        return "pass" if self.passed and self.judged else "fail" if self.judged else "not judged"

    @property
    def name(self) -> str:
        return f"{self.clause} {self.subject}: {self.title}"

    def line(self) -> str:
        tag = {"pass": "PASS", "fail": "FAIL", "not judged": "N/J "}[self.verdict]
        return f"{tag}  {self.clause:6s} {self.subject:10s} {self.title}: measured {self.measured}; limit {self.limit}"



def series(frames: list[Frame], name: str) -> list[tuple[float, Any]]:
    """``(t_s, value)`` of signal ``name`` in the frames that decoded with a good checksum."""
    return [
        (f.t_s, f.decoded.values[name])
        for f in frames
        if f.decoded is not None and f.decoded.checksum_ok is not False and name in f.decoded.values
    ]


def first_time(series: list[tuple[float, Any]], test: Callable[[Any], bool], t0: float) -> float:
    """Seconds from ``t0`` until ``test`` holds and keeps holding to the end (nan: never)."""
    since = math.nan
    for t, value in series:
        if test(value):
            if math.isnan(since):
                since = t
        else:
            since = math.nan
    return since - t0 if not math.isnan(since) else math.nan


def ms_text(x: float) -> str:
    """A time in s as milliseconds for the report, or ``never`` (nan)."""
    return "never" if math.isnan(x) else f"{x * 1e3:.0f} ms"


class Judge:
    """The trace, profile, spec and commanded values of one run, and the clause results so far."""

    def __init__(self, trace: Trace, profile: BenchProfile, spec: Spec, cmd: dict[str, float]) -> None:
        self.trace, self.profile, self.spec, self.cmd = trace, profile, spec, cmd
        self.results: list[ClauseResult] = []

    def add(
        self, clause: str, title: str, subject: str, passed: bool, measured: str, limit: str, judged: bool = True
    ) -> None:
        self.results.append(ClauseResult(clause, title, subject, bool(passed), measured, limit, judged))

    def resettable(self, device: str) -> bool:
        """D6 needs the device's mode command: without one in the DBC it is reset at the bench."""
        return self.profile.has({"dyno": "dyno_mode", "eds": "eds_mode", "bat": "bat_mode"}[device])

    def frames(self, phase: str, after_s: float = 0.0) -> list[Frame]:
        return self.trace.in_phase(phase, after_s=after_s)

    def t0(self, phase: str) -> float:
        return self.trace.phases[phase][0]
