"""``edtest conformance --bench IFACE[:CHANNEL]``: a device set tested against docs/can.md.

Before any test run, the conformance test drives the bench's devices through a fixed sequence
(:func:`edtest.conformance.sequence.sequence`: listen, idle, battery simulator on, speed, torque,
Standby, RampDown, Off, commands lost, fault reset, a bad command frame, reset, silence) in real
time, keeps every feedback frame, and judges each clause of the specification for each device
and message: periods and jitter, identifier types and lengths, checksums, alive counters, mode
echoes and transitions, Standby/RampDown/Off, the watchdog on lost commands, the fault reset, the
battery simulator's voltage and current in each mode. The report gives pass/fail per clause with
the measured value and the limit; a device that fails a clause is named with the clause.

``--bench virtual`` tests the shipped bench emulator (real time, on a fresh python-can
``virtual`` channel): what CI runs.

It moves the dynamometer (300 rpm) and loads the EDS (50 N*m) by default: run it with the
bench's own safety chain armed, as any test.
"""

from __future__ import annotations

import json
import os
import sys
import uuid
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import can

from edtest.bench.pacing import frozen_heap
from edtest.bench.profile import BenchProfile, load_profile
from edtest.conformance.clauses import judge
from edtest.conformance.judging import ClauseResult
from edtest.conformance.sequence import SPEC, Spec, sequence_for
from edtest.conformance.tester import drive
from edtest.control.system import make_control
from edtest.params import TestSetup
from edtest.vectors import CMD_BAT_RESISTANCE_OHM, CMD_BAT_VOLTAGE_V


@dataclass
class ConformanceReport:
    """The verdict of one conformance run."""

    bench: str
    profile: str
    results: list[ClauseResult]
    frames: int
    duration_s: float
    settings: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Every clause judged passed (clauses the host could not judge are listed, not failed)."""
        return bool(self.results) and not self.failures()

    def failures(self) -> list[ClauseResult]:
        return [r for r in self.results if r.verdict == "fail"]

    def not_judged(self) -> list[ClauseResult]:
        return [r for r in self.results if r.verdict == "not judged"]

    @property
    def conclusive(self) -> bool:
        """False when device clauses could not be judged (the host paused the tester itself)."""
        return not any(r.clause.startswith("D") and "the tester's own commands paused" in r.measured
                       for r in self.not_judged())

    def text(self) -> str:
        """The report for people: one line per clause and subject, then the verdict."""
        head = (f"edtest conformance: {self.bench} ({self.profile}), {self.frames} feedback frames "
                f"in {self.duration_s:.1f} s; clauses of docs/can.md")
        lines = [head]
        lines += ["  " + r.line() for r in self.results]
        failed = self.failures()
        nj = self.not_judged()
        verdict = "CONFORMS" if not failed else "DOES NOT CONFORM: " + "; ".join(
            f"{r.subject} {r.clause} ({r.title})" for r in failed)
        if not failed and not self.conclusive:
            verdict = "INCONCLUSIVE: the host paused the tester itself; run again on an unloaded machine"
        if nj:
            verdict += f" ({len(nj)} clauses not judged: the N/J lines say why)"
        lines.append(f"  {sum(r.verdict == 'pass' for r in self.results)} passed, {len(failed)} failed, "
                     f"{len(nj)} not judged: {verdict}")
        return "\n".join(lines)

    def write_json(self, path: Path) -> None:
        """Write the report as JSON (under a temporary name, renamed when complete)."""
        data = {"bench": self.bench, "profile": self.profile, "passed": self.passed,
                "frames": self.frames, "duration_s": self.duration_s, "settings": self.settings,
                "results": [{**asdict(r), "verdict": r.verdict} for r in self.results]}
        tmp = path.with_name(path.name + f".tmp-{os.getpid()}")
        tmp.write_text(json.dumps(data, indent=2), encoding="utf-8")
        tmp.replace(path)


def run_conformance(bus: can.BusABC, profile: BenchProfile | None = None, *, bench: str = "",
                    setup: TestSetup | None = None, speed_rpm: float = 300.0, torque_nm: float = 50.0,
                    spec: Spec = SPEC, devices_on_host: bool = False,
                    device_late: Callable[[], list[tuple[float, float]]] | None = None
                    ) -> ConformanceReport:
    """Drive the sequence on ``bus`` and judge it (the bus is not closed here).

    Parameters
    ----------
    bus
        An open python-can bus with the devices on it.
    profile
        The bench profile (None: the shipped one).
    setup
        Where the battery model state (OCV at the initial SOC, resistance) and current limits
        come from (None: edtest's defaults).
    speed_rpm, torque_nm
        The dynamometer speed and EDS torque the sequence commands.
    devices_on_host
        The devices run on this host (the virtual bench): a stall of the host stalls them too,
        so a frame gap during which the tester itself was stalled as long is not judged (F2).
    device_late
        For devices on this host that note their own late wake-ups: the (deadline, lateness) of
        each, perf_counter s (``BenchEmulator.late_wakeups``); a gap they explain is not judged.
    """
    import time

    profile = profile or load_profile()
    setup = setup or TestSetup()
    prepared = make_control(setup).prepared_command()
    ocv, r = float(prepared[CMD_BAT_VOLTAGE_V]), float(prepared[CMD_BAT_RESISTANCE_OHM])
    current = min(setup.battery.max_discharge_current_a, 100.0)
    ramp = profile.safe_stop.dyno_ramp_rate_rpm_per_s
    phases = sequence_for(profile, ocv, r, current, speed_rpm=speed_rpm, torque_nm=torque_nm, spec=spec)
    t0 = time.perf_counter()
    with frozen_heap(collect=False):  # no collector pass inside the timed 15 s sequence
        trace = drive(bus, profile, phases, dt_s=min(c.cycle_time_s for c in profile.commands))
    trace.devices_on_host = devices_on_host
    trace.device_late_s = list(device_late()) if device_late is not None else []
    cmd = {"ocv_v": ocv, "resistance_ohm": r, "speed_rpm": speed_rpm, "torque_nm": torque_nm, "ramp_rate": ramp}
    results = judge(trace, profile, cmd, spec)
    return ConformanceReport(bench or "bus", profile.name, results,
                             sum(1 for f in trace.frames if f.codec is not None), time.perf_counter() - t0,
                             {**cmd, "current_limit_a": current})


def conformance_of_spec(spec_text: str, profile: BenchProfile | str | Path | None = None,
                        devices: Callable[[can.BusABC, BenchProfile], Any] | None = None,
                        **kwargs: Any) -> ConformanceReport:
    """Open ``--bench`` ``spec_text`` and run the conformance test on it.

    ``virtual``: the shipped bench emulator in real time on a fresh ``virtual`` channel (or the
    device set ``devices(bus, profile)`` returns: an object with ``start()`` and ``close()``,
    for tests). Anything else: a real bus (``can0``, ``pcan:PCAN_USBBUS1``, ...).
    """
    from edtest.bench.factory import open_bus

    prof = profile if isinstance(profile, BenchProfile) else load_profile(profile)
    if spec_text.strip() != "virtual":
        bus = open_bus(spec_text, bitrate=prof.bitrate)
        try:
            return run_conformance(bus, prof, bench=spec_text, **kwargs)
        finally:
            bus.shutdown()
    channel = f"edtest-conformance-{uuid.uuid4().hex[:8]}"
    if devices is None:
        from edtest.bench.emulator import BenchEmulator

        def devices(bus: can.BusABC, p: BenchProfile) -> Any:
            return BenchEmulator(TestSetup(), bus, p)

    # The in-process devices share the interpreter with the tester: a 0.5 ms switch interval
    # (instead of 5 ms) keeps the tester's own work from showing up as the devices' jitter.
    switch = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)
    device_set = devices(open_bus(f"virtual:{channel}"), prof)
    device_set.start()
    bus = open_bus(f"virtual:{channel}")
    try:
        late = getattr(device_set, "late_wakeups", None)
        return run_conformance(bus, prof, bench=f"virtual ({type(device_set).__name__})",
                               devices_on_host=True,
                               device_late=None if late is None else (lambda: list(late)), **kwargs)
    finally:
        bus.shutdown()
        device_set.close()
        sys.setswitchinterval(switch)
