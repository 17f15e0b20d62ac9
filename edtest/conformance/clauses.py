"""The conformance sequence and its judgement against the device clauses of ``docs/can.md``.

:func:`sequence` is the list of command phases the tester plays (listen, idle, battery simulator
on, speed, torque, Standby, RampDown, Off, commands lost, reset, a bad frame, reset, silence);
:func:`judge` turns the :class:`~edtest.conformance.tester.Trace` into one
:class:`ClauseResult` per clause and device, each with its measured value and limit. The limits
are the specification's (``docs/can.md``), written once here as :data:`SPEC`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from edtest.bench.profile import BenchProfile
from edtest.conformance.tester import Frame, Phase, Trace


@dataclass(frozen=True)
class Spec:
    """The numbers of the specification the conformance test judges by (docs/can.md)."""

    period_mean_tol: float = 0.05  # F2: mean period within +-5 % of the cycle time
    period_p99_factor: float = 2.0  # F2: 99 % of intervals at most 2 cycle times
    period_max_factor: float = 5.0  # F2: no interval above 5 cycle times (half the timeout)
    listen_s: float = 1.0  # F3: every feedback message within 1 s, without any command
    echo_s: float = 0.2  # D4: a mode echo follows its command within 0.2 s
    bsim_ready_s: float = 2.0  # D3: BatteryEmulation's output on within 2 s
    speed_tol_rpm: float = 10.0  # D1: speed within +-(10 rpm + 2 %) of the set-point
    speed_settle_s: float = 1.0  # D1: ... within 1 s of a 300 rpm step
    torque_tol_nm: float = 5.0  # D2: torque within +-(5 N*m + 5 %) of the set-point
    torque_settle_s: float = 0.5  # D2: ... within 0.5 s
    standby_torque_nm: float = 5.0  # D2: Standby: |torque| at most 5 N*m, within 0.2 s
    standstill_rpm: float = 10.0  # D1: standstill
    ramp_margin_s: float = 0.3  # D1: RampDown reaches standstill within |n0| / rate + 0.3 s
    bsim_off_current_a: float = 1.0  # D3: Off: |current| at most 1 A
    bsim_voltage_tol: float = 0.01  # D3: BatteryEmulation: |U - (OCV - I*R)| <= 1 % OCV + 1 V
    watchdog_s: float = 0.1  # D8: commands lost longer than 0.1 s in a non-idle mode
    watchdog_react_s: float = 0.05  # D8: ... the safe state and the fault flag within 50 ms more
    watchdog_early_s: float = 0.06  # D8: not before (a device that trips on 1-3 lost frames)
    tester_s: float = 0.1  # how early the tester's receive times may make a device look (D6)
    reset_s: float = 1.0  # D6: idle commanded in valid frames for 1 s clears a latched fault
    reset_margin_s: float = 0.2  # D6: ... reported within 0.2 s after that
    bad_frame_react_s: float = 0.1  # D7: a bad command frame sets the fault flag within 0.1 s
    host_lateness_p99_s: float = 0.002  # jitter is judged only on a host that keeps time itself


SPEC = Spec()
SEQUENCE_SPEED_RPM = 300.0  # the dynamometer speed and EDS torque of the sequence (defaults)
SEQUENCE_TORQUE_NM = 50.0
DEVICES = {"dyno": "DYNO", "eds": "EDS", "bat": "BSIM"}
_FAULT = {"dyno": "dyno_fault", "eds": "eds_fault", "bat": "bat_fault"}
_ECHO = {"dyno": "dyno_mode_fb", "eds": "eds_mode_fb", "bat": "bat_mode_fb"}
_NO_RESET = "no mode command in this DBC: its fault is reset at the bench (D6), so not judged here"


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


def sequence(
    ocv_v: float,
    resistance_ohm: float,
    current_a: float,
    *,
    speed_rpm: float,
    torque_nm: float,
    ramp_rate_rpm_per_s: float,
    dyno_command: str = "DynoCmd",
    ramp_down: bool = True,
    spec: Spec = SPEC,
) -> list[Phase]:
    """The phases the tester plays, with the command values of each (logical units).

    ``dyno_command``: the message carrying the dynamometer's set-point (its first frame of the
    bad-frame phase goes out corrupted); ``ramp_down``: the profile has a RampDown state (without
    it the ramp phase commands SpeedControl at 0 rpm and D1's RampDown clause is not judged).
    """
    base = {
        "speed_cmd_rpm": 0.0,
        "dyno_ramp_rate_rpm_per_s": ramp_rate_rpm_per_s,
        "dyno_mode": "idle",
        "torque_cmd_nm": 0.0,
        "eds_mode": "idle",
        "bat_voltage_cmd_v": ocv_v,
        "bat_resistance_cmd_ohm": resistance_ohm,
        "bat_max_discharge_cmd_a": current_a,
        "bat_max_charge_cmd_a": current_a,
        "bat_mode": "idle",
    }

    def v(**kw: Any) -> dict[str, Any]:
        return {**base, **kw}

    bat, spd = {"bat_mode": "run"}, {"dyno_mode": "run", "speed_cmd_rpm": speed_rpm}
    return [
        Phase("listen", spec.listen_s, None),
        Phase("idle", 1.0, v()),
        Phase("bsim_on", spec.bsim_ready_s + 0.5, v(**bat)),
        Phase("speed", spec.speed_settle_s + 0.5, v(**bat, **spd, eds_mode="run")),
        Phase("torque", spec.torque_settle_s + 0.5, v(**bat, **spd, eds_mode="run", torque_cmd_nm=torque_nm)),
        Phase("standby", 0.5, v(**bat, **spd, eds_mode="idle", torque_cmd_nm=torque_nm)),
        Phase(
            "ramp_down",
            abs(speed_rpm) / ramp_rate_rpm_per_s + spec.ramp_margin_s + 0.4,
            v(**bat, dyno_mode="ramp_down", speed_cmd_rpm=speed_rpm)
            if ramp_down
            else v(**bat, dyno_mode="run", speed_cmd_rpm=0.0),
        ),
        Phase("off", 0.5, v(**bat)),
        Phase("rearm", 1.0, v(**bat, **spd, eds_mode="run")),
        Phase("lost", 1.0, None),
        Phase("reset", spec.reset_s + spec.reset_margin_s + 0.3, v(), counter_start=5),
        Phase("bad_frame", 0.3, v(), corrupt=dyno_command),
        Phase("reset_again", spec.reset_s + spec.reset_margin_s + 0.3, v()),
        Phase("end", 0.5, None),
    ]


def sequence_for(
    profile: BenchProfile,
    ocv_v: float,
    resistance_ohm: float,
    current_a: float,
    *,
    speed_rpm: float,
    torque_nm: float,
    spec: Spec = SPEC,
) -> list[Phase]:
    """:func:`sequence` for a profile: its dynamometer message, ramp rate and RampDown state."""
    return sequence(
        ocv_v,
        resistance_ohm,
        current_a,
        speed_rpm=speed_rpm,
        torque_nm=torque_nm,
        ramp_rate_rpm_per_s=profile.safe_stop.dyno_ramp_rate_rpm_per_s,
        dyno_command=profile.message_for("speed_cmd_rpm").name,
        ramp_down="ramp_down" in profile.states("dyno_mode"),
        spec=spec,
    )


# --- helpers ---------------------------------------------------------------------------------
def _series(frames: list[Frame], name: str) -> list[tuple[float, Any]]:
    return [
        (f.t_s, f.decoded.values[name])
        for f in frames
        if f.decoded is not None and f.decoded.checksum_ok is not False and name in f.decoded.values
    ]


def _first_time(series: list[tuple[float, Any]], test: Callable[[Any], bool], t0: float) -> float:
    """Seconds from ``t0`` until ``test`` holds and keeps holding to the end (nan: never)."""
    since = math.nan
    for t, value in series:
        if test(value):
            if math.isnan(since):
                since = t
        else:
            since = math.nan
    return since - t0 if not math.isnan(since) else math.nan


def _ms(x: float) -> str:
    return "never" if math.isnan(x) else f"{x * 1e3:.0f} ms"


class _Judge:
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

    # --- F: frames ------------------------------------------------------------------------
    def frame_clauses(self) -> None:
        sp = self.spec
        listen = self.frames("listen")
        for codec in self.profile.feedback:
            mine = [f for f in self.trace.frames if f.codec is codec]
            heard = sum(1 for f in listen if f.codec is codec)
            self.add(
                "F3",
                "sent from power-up without any command",
                codec.name,
                heard > 0,
                f"{heard} frames in the first {sp.listen_s:g} s",
                ">= 1 frame",
            )
            wrong = [f for f in self.trace.frames if f.codec is None and f.arbitration_id == codec.frame_id]
            bad_len = [f for f in mine if f.dlc != codec.message.length]
            self.add(
                "F1",
                "identifier type and length as in the DBC",
                codec.name,
                not wrong and not bad_len,
                f"{len(wrong)} frames with the other identifier type, {len(bad_len)} of another length",
                f"{'29' if codec.is_extended_id else '11'}-bit, {codec.message.length} bytes, every frame",
            )
            stamps = np.array([f.stamp_s for f in mine if f.stamp_s > 0] or [f.t_s for f in mine])
            gaps = np.diff(stamps) if stamps.size > 2 else np.array([math.nan])
            cycle = codec.cycle_time_s
            mean, p99, mx = float(np.mean(gaps)), float(np.percentile(gaps, 99)), float(np.max(gaps))
            self.add(
                "F2",
                "period",
                codec.name,
                abs(mean - cycle) <= sp.period_mean_tol * cycle,
                f"mean {mean * 1e3:.2f} ms over {gaps.size} intervals",
                f"{cycle * 1e3:g} ms ± {sp.period_mean_tol * 100:g} %",
            )
            host = self.trace.host_lateness_p99_s()
            judged = host <= sp.host_lateness_p99_s
            self.add(
                "F2",
                "jitter",
                codec.name,
                p99 <= sp.period_p99_factor * cycle and mx <= sp.period_max_factor * cycle,
                f"p99 {p99 * 1e3:.1f} ms, max {mx * 1e3:.1f} ms"
                + ("" if judged else f" (host overloaded: the tester itself woke up {host * 1e3:.1f} ms late, p99)"),
                f"p99 <= {sp.period_p99_factor * cycle * 1e3:g} ms, max <= {sp.period_max_factor * cycle * 1e3:g} ms",
                judged,
            )
            if codec.checksum_signal is not None:
                bad = [f for f in mine if f.decoded is not None and f.decoded.checksum_ok is False]
                example = f" (first: {bad[0].data.hex(' ')})" if bad else ""
                self.add(
                    "F5",
                    f"checksum {codec.checksum_algorithm}",
                    codec.name,
                    not bad,
                    f"{len(bad)} bad of {len(mine)}{example}",
                    "0 bad",
                )
            if codec.alive_signal is not None:
                counters = [f.decoded.counter for f in mine if f.decoded is not None and f.decoded.counter is not None]
                bad_steps = sum(1 for a, b in itertools.pairwise(counters) if b != (a + 1) % codec.alive_modulo)
                self.add(
                    "F4",
                    f"alive counter +1 modulo {codec.alive_modulo}",
                    codec.name,
                    bad_steps == 0 and bool(counters),
                    f"{bad_steps} steps other than +1 in {len(counters)} frames",
                    "0",
                )

    # --- D: devices -----------------------------------------------------------------------
    def echo_latency(self, device: str, phase: str, state: str, limit_s: float, clause: str = "D4") -> float:
        echo = _ECHO[device]
        if not self.profile.has(echo):
            return math.nan
        t = _first_time(_series(self.frames(phase), echo), lambda v: v == state, self.t0(phase))
        self.add(
            clause,
            f"mode echo {state} after the command ({phase})",
            DEVICES[device],
            not math.isnan(t) and t <= limit_s,
            _ms(t),
            f"<= {limit_s * 1e3:.0f} ms",
        )
        return t

    def no_faults(self, phases: list[str]) -> None:
        for device, flag in _FAULT.items():
            if not self.profile.has(flag):
                continue
            set_in = [p for p in phases if any(v for _, v in _series(self.frames(p), flag))]
            self.add(
                "D5",
                "no fault flag in normal operation",
                DEVICES[device],
                not set_in,
                "set in " + ", ".join(set_in) if set_in else "never set",
                f"not set in {', '.join(phases)}",
            )

    def device_clauses(self) -> None:
        sp, cmd = self.spec, self.cmd
        for device, state in (("dyno", "idle"), ("eds", "idle"), ("bat", "idle")):
            self.echo_latency(device, "idle", state, sp.echo_s)
        # BSIM: Off, then BatteryEmulation with its output on (D3)
        off_i = [abs(v) for _, v in _series(self.frames("idle", 0.2), "dc_current_a")]
        off_u = [v for _, v in _series(self.frames("idle", 0.2), "dc_voltage_v")]
        self.add(
            "D3",
            "Off: no current",
            "BSIM",
            bool(off_i) and max(off_i) <= sp.bsim_off_current_a,
            f"max |I| {max(off_i, default=math.nan):.1f} A (voltage reported "
            f"{min(off_u, default=math.nan):.1f}-{max(off_u, default=math.nan):.1f} V)",
            f"<= {sp.bsim_off_current_a:g} A",
        )
        t_on = self.echo_latency("bat", "bsim_on", "run", sp.bsim_ready_s, "D3")
        after = (0.0 if math.isnan(t_on) else t_on) + 0.2
        for phase in ("bsim_on", "speed", "torque"):
            u = _series(self.frames(phase, after if phase == "bsim_on" else 0.2), "dc_voltage_v")
            i = dict(_series(self.frames(phase, after if phase == "bsim_on" else 0.2), "dc_current_a"))
            ocv, r = cmd["ocv_v"], cmd["resistance_ohm"]
            dev = [abs(val - (ocv - i.get(t, 0.0) * r)) for t, val in u]
            lim = sp.bsim_voltage_tol * ocv + 1.0
            self.add(
                "D3",
                f"BatteryEmulation: U = OCV - I*R ({phase})",
                "BSIM",
                bool(dev) and max(dev) <= lim,
                f"max |U - (OCV - I*R)| {max(dev, default=math.nan):.2f} V (OCV {ocv:g} V)",
                f"<= {lim:.1f} V",
            )
        # DYNO SpeedControl, EDS TorqueControl (D1, D2)
        self.echo_latency("dyno", "speed", "run", sp.echo_s)
        self.echo_latency("eds", "speed", "run", sp.echo_s)
        n_set = cmd["speed_rpm"]
        tol = sp.speed_tol_rpm + 0.02 * abs(n_set)
        t = _first_time(_series(self.frames("speed"), "speed_rpm"), lambda v: abs(v - n_set) <= tol, self.t0("speed"))
        self.add(
            "D1",
            "SpeedControl: speed at the set-point",
            "DYNO",
            not math.isnan(t) and t <= sp.speed_settle_s,
            _ms(t),
            f"{n_set:g} ± {tol:g} rpm within {sp.speed_settle_s * 1e3:.0f} ms",
        )
        t_set = cmd["torque_nm"]
        ttol = sp.torque_tol_nm + 0.05 * abs(t_set)
        t = _first_time(
            _series(self.frames("torque"), "torque_nm"), lambda v: abs(v - t_set) <= ttol, self.t0("torque")
        )
        self.add(
            "D2",
            "TorqueControl: torque at the set-point",
            "EDS",
            not math.isnan(t) and t <= sp.torque_settle_s,
            _ms(t),
            f"{t_set:g} ± {ttol:g} N*m within {sp.torque_settle_s * 1e3:.0f} ms",
        )
        self.echo_latency("eds", "standby", "idle", sp.echo_s)
        t = _first_time(
            _series(self.frames("standby"), "torque_nm"), lambda v: abs(v) <= sp.standby_torque_nm, self.t0("standby")
        )
        self.add(
            "D2",
            "Standby: zero torque whatever the set-point",
            "EDS",
            not math.isnan(t) and t <= sp.echo_s,
            _ms(t) + f" ({t_set:g} N*m sent)",
            f"|T| <= {sp.standby_torque_nm:g} N*m within {sp.echo_s * 1e3:.0f} ms",
        )
        # DYNO RampDown from the measured speed, set-point ignored (D1)
        if "ramp_down" in self.profile.states("dyno_mode"):
            self.echo_latency("dyno", "ramp_down", "ramp_down", sp.echo_s)
            speeds = _series(self.frames("ramp_down"), "speed_rpm")
            n0 = abs(speeds[0][1]) if speeds else math.nan
            limit = n0 / cmd["ramp_rate"] + sp.ramp_margin_s
            t = _first_time(speeds, lambda v: abs(v) <= sp.standstill_rpm, self.t0("ramp_down"))
            rose = max((abs(v) for _, v in speeds), default=math.nan) > n0 + sp.speed_tol_rpm
            self.add(
                "D1",
                f"RampDown: standstill at {cmd['ramp_rate']:g} rpm/s from the measured speed, set-point ignored",
                "DYNO",
                not math.isnan(t) and t <= limit and not rose,
                _ms(t) + f" from {n0:.0f} rpm" + (", speed rose above its start" if rose else ""),
                f"<= {limit * 1e3:.0f} ms",
            )
        self.echo_latency("dyno", "off", "idle", sp.echo_s)
        self.no_faults(["idle", "bsim_on", "speed", "torque", "standby", "ramp_down", "off", "rearm"])

    def fault_clauses(self) -> None:
        sp = self.spec
        t_lost = self.t0("lost")
        lost = self.frames("lost")
        for device, flag in _FAULT.items():
            name = DEVICES[device]
            if not self.profile.has(flag):
                continue
            t = _first_time(_series(lost, flag), bool, t_lost)
            self.add(
                "D8",
                "commands lost: fault flag set and held",
                name,
                not math.isnan(t) and sp.watchdog_early_s <= t <= sp.watchdog_s + sp.watchdog_react_s,
                _ms(t),
                f"{sp.watchdog_early_s * 1e3:.0f}-{(sp.watchdog_s + sp.watchdog_react_s) * 1e3:.0f} ms",
            )
            safe = {
                "dyno": "ramp_down" if "ramp_down" in self.profile.states("dyno_mode_fb") else "idle",
                "eds": "idle",
                "bat": "idle",
            }[device]
            if self.profile.has(_ECHO[device]):
                t = _first_time(_series(lost, _ECHO[device]), safe.__eq__, t_lost)
                self.add(
                    "D8",
                    f"commands lost: safe state ({safe})",
                    name,
                    not math.isnan(t) and t <= sp.watchdog_s + sp.watchdog_react_s,
                    _ms(t),
                    f"<= {(sp.watchdog_s + sp.watchdog_react_s) * 1e3:.0f} ms",
                )
            t = _first_time(_series(self.frames("reset"), flag), lambda v: not v, self.t0("reset"))
            self.add(
                "D6",
                "latched fault cleared by idle commands (counters restarted at 5)",
                name,
                not math.isnan(t) and sp.reset_s - sp.tester_s <= t <= sp.reset_s + sp.reset_margin_s,
                _ms(t) if self.resettable(device) else _NO_RESET,
                f"{(sp.reset_s - sp.tester_s) * 1e3:.0f}-{(sp.reset_s + sp.reset_margin_s) * 1e3:.0f} ms",
                self.resettable(device),
            )
        # the dynamometer ramps to standstill from its measured speed at the last RampRate
        speeds = _series(lost, "speed_rpm")
        n0 = abs(speeds[0][1]) if speeds else math.nan
        limit = sp.watchdog_s + sp.watchdog_react_s + n0 / self.cmd["ramp_rate"] + sp.ramp_margin_s
        t = _first_time(speeds, lambda v: abs(v) <= sp.standstill_rpm, t_lost)
        self.add(
            "D8",
            "commands lost: standstill at the last RampRate",
            "DYNO",
            not math.isnan(t) and t <= limit,
            _ms(t) + f" from {n0:.0f} rpm",
            f"<= {limit * 1e3:.0f} ms",
        )
        # zero torque: the flange also carries the torque that decelerates the rotor, so it is
        # judged once the dynamometer is at standstill (the last 0.2 s of the loss)
        end = [
            abs(v) for _, v in _series(self.frames("lost", self.trace.phases["lost"][1] - t_lost - 0.2), "torque_nm")
        ]
        self.add(
            "D8",
            "commands lost: Standby, no torque (at standstill)",
            "EDS",
            bool(end) and max(end) <= sp.standby_torque_nm,
            f"max |T| {max(end, default=math.nan):.1f} N*m",
            f"<= {sp.standby_torque_nm:g} N*m",
        )
        cur = _series(self.frames("lost", sp.watchdog_s + sp.watchdog_react_s + 0.05), "dc_current_a")
        self.add(
            "D8",
            "commands lost: output off, no current",
            "BSIM",
            bool(cur) and max(abs(v) for _, v in cur) <= sp.bsim_off_current_a,
            f"max |I| {max((abs(v) for _, v in cur), default=math.nan):.1f} A",
            f"<= {sp.bsim_off_current_a:g} A",
        )
        bad = self.frames("bad_frame")
        for device, flag in _FAULT.items():
            if not self.profile.has(flag):
                continue
            t = _first_time(_series(bad, flag), bool, self.t0("bad_frame"))
            if device == "dyno":
                self.add(
                    "D7",
                    f"a {self.profile.message_for('speed_cmd_rpm').name} frame with a bad checksum "
                    "latches the fault flag",
                    "DYNO",
                    not math.isnan(t) and t <= sp.bad_frame_react_s,
                    _ms(t),
                    f"<= {sp.bad_frame_react_s * 1e3:.0f} ms",
                )
            else:
                self.add(
                    "D7",
                    "another device's bad frame is not this device's fault",
                    DEVICES[device],
                    math.isnan(t),
                    ("fault flag set" if not math.isnan(t) else "not set") if self.resettable(device) else _NO_RESET,
                    "not set",
                    self.resettable(device),
                )
        for device, flag in _FAULT.items():
            if self.profile.has(flag):
                on = [t for t, v in _series(self.frames("end"), flag) if v]
                self.add(
                    "D9",
                    "silence after the end of a run (all idle) is no fault",
                    DEVICES[device],
                    not on,
                    ("fault flag set" if on else "not set") if self.resettable(device) else _NO_RESET,
                    "not set",
                    self.resettable(device),
                )


def clause_names(profile: BenchProfile) -> list[str]:
    """The names of the clauses :func:`judge` gives for ``profile``, in order (before any run:
    the sequence judged on an empty trace), as ``"<clause> <subject>: <title>"``."""
    cmd = {
        "ocv_v": 1.0,
        "resistance_ohm": 0.0,
        "speed_rpm": SEQUENCE_SPEED_RPM,
        "torque_nm": SEQUENCE_TORQUE_NM,
        "ramp_rate": profile.safe_stop.dyno_ramp_rate_rpm_per_s,
    }
    trace = Trace(
        phases={p.name: (0.0, 0.0) for p in sequence_for(profile, 1.0, 0.0, 0.0, speed_rpm=1.0, torque_nm=1.0)}
    )
    return [r.name for r in judge(trace, profile, cmd)]


def judge(trace: Trace, profile: BenchProfile, cmd: dict[str, float], spec: Spec = SPEC) -> list[ClauseResult]:
    """Every clause the trace can show, judged. ``cmd``: ``ocv_v``, ``resistance_ohm``,
    ``speed_rpm``, ``torque_nm``, ``ramp_rate`` of the sequence."""
    j = _Judge(trace, profile, spec, cmd)
    j.frame_clauses()
    j.device_clauses()
    j.fault_clauses()
    if trace.max_send_gap_s > spec.watchdog_early_s:  # the host paused the tester's own commands
        why = (
            f" (not judged: the tester's own commands paused {trace.max_send_gap_s * 1e3:.0f} ms on this "
            f"host, so a device's watchdog (D8) may rightly have tripped)"
        )
        for r in j.results:
            if r.clause.startswith("D"):
                r.measured, r.judged = r.measured + why, False
    return j.results
