"""The safe-stop sequence of a CAN bench: ramp from the *measured* values to standstill, check
that the devices follow, escalate to an emergency stop when they do not.

Phases (``SafeStopSequence.phase``)

``ramp``
    the motor controller at zero torque (Standby), the battery simulator's current limits at
    0 A (output still on, so the DC link holds while the shaft slows), the dynamometer's speed
    set-point ramped from the speed *measured* when the stop began down to 0 at
    ``dyno_ramp_rate_rpm_per_s``. Each step the measured values are checked:

    - speed: ``|measured| - |set-point|`` above ``follow_tolerance_rpm`` for longer than
      ``follow_time_s``: the dynamometer does not follow (a runaway, a stuck converter);
    - torque: ``|measured torque|`` above ``torque_tolerance_nm`` at standstill (during the
      ramp the flange also carries the rotor's inertia torque, so it is judged once the shaft
      stands; a motor that keeps driving shows earlier as a dynamometer that does not follow);
    - current: ``|measured DC current|`` above ``current_tolerance_a`` ``follow_time_s`` after
      the start: the battery simulator does not follow its 0 A limits;
    - a non-finite speed, or a measurement older than the feedback timeout (or non-finite)
      for ``follow_time_s``: standstill cannot be confirmed;
    - the ramp lasting longer than ``max_duration_s``: time-out.

    Any of these escalates to ``estop``. Standstill is ``|measured speed| <= standstill_rpm``
    once the set-point has reached 0: then ``idle``.
``idle``
    every device idle (dynamometer Off, motor controller Standby, battery simulator output off)
    for ``min_duration_s``; then ``done``.
``estop``
    the emergency stop of every device: the profile's ``emergency_stop`` command (the DBC's
    ``EStop`` message) set, and every device idle, for at least ``min_duration_s`` and until
    standstill is measured, at most ``max_duration_s`` more; then ``done``. Once set, the
    emergency stop is never released by edtest.

Every step is kept (time, phase, set-point, measured speed, torque, DC current);
:meth:`SafeStopSequence.record` gives the whole sequence for the run record and the report
(``extras["safe_stop"]``), decimated to at most :data:`MAX_SAMPLES` rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from edtest.vectors import MEAS_DC_CURRENT_A, MEAS_FEEDBACK_AGE_S, MEAS_SPEED_RPM, MEAS_TORQUE_NM

Phase = Literal["ramp", "idle", "estop", "done"]

#: Rows of the stop sequence kept in the record (phase changes always kept).
MAX_SAMPLES = 400
_EPS_S = 1e-9  # bench times are k * dt: 0.3 - 0.2 < 0.1 in floating point


@dataclass(frozen=True)
class StopRules:
    """The thresholds of a safe stop (bench profile ``safe_stop`` and plan ``limits``).

    Attributes
    ----------
    ramp_rate_rpm_per_s
        Speed ramp rate towards standstill, rpm/s.
    standstill_rpm
        Standstill: ``|measured speed|`` at most this, rpm.
    follow_tolerance_rpm
        How far the measured speed may lag the ramp before it counts as not following, rpm.
    follow_time_s
        How long a device may not follow before the escalation, s.
    torque_tolerance_nm, current_tolerance_a
        Residual torque (N*m) and DC current (A) accepted ``follow_time_s`` after the start.
    min_duration_s
        Shortest idle (or e-stop) hold, s.
    max_duration_s
        Time-out of the ramp, and of the e-stop hold, s.
    feedback_timeout_s
        Feedback older than this cannot confirm anything, s.
    """

    ramp_rate_rpm_per_s: float
    standstill_rpm: float
    follow_tolerance_rpm: float
    follow_time_s: float
    torque_tolerance_nm: float
    current_tolerance_a: float
    min_duration_s: float
    max_duration_s: float
    feedback_timeout_s: float


class SafeStopSequence:
    """One safe stop, stepped by the bench (see the module text).

    Parameters
    ----------
    rules
        Thresholds and durations.
    reason
        Why the stop began (the run's stop line or the bench fault).
    t_s
        Bench time of the start, s.
    meas
        The newest measurement vector (``MEAS_*``) at the start.
    last_cmd_speed_rpm
        The last speed command: the ramp's start when the measured speed is not finite.
    """

    def __init__(self, rules: StopRules, reason: str, t_s: float, meas: np.ndarray,
                 last_cmd_speed_rpm: float) -> None:
        self.rules = rules
        self.reason = reason
        self.t0_s = t_s
        speed = float(meas[MEAS_SPEED_RPM])
        self.from_measured = math.isfinite(speed)  # the newest measured value, even if late
        start = speed if self.from_measured else last_cmd_speed_rpm
        if not math.isfinite(start):
            start = 0.0
        self.from_rpm = start
        self.start = _snapshot(meas)
        self.phase: Phase = "ramp"
        self.phase_since_s = t_s
        self.escalation = ""  # why the emergency stop, "" if none
        self.estop_requested_by = ""
        self._lag_since: float | None = None
        self._invalid_since: float | None = None
        self._samples: list[tuple[float, str, float, float, float, float]] = []
        self.end_s: float | None = None
        self.standstill = False
        if not self.from_measured:
            self._escalate(t_s, "no valid speed measurement at the start of the safe stop "
                           f"(speed {speed:g} rpm): standstill cannot be confirmed")

    # --- what to send -----------------------------------------------------------------------
    def setpoint_rpm(self, t_s: float) -> float:
        """The dynamometer's speed set-point at bench time ``t_s``, rpm (0 outside the ramp)."""
        if self.phase != "ramp":
            return 0.0
        left = abs(self.from_rpm) - self.rules.ramp_rate_rpm_per_s * (t_s - self.t0_s)
        return math.copysign(max(left, 0.0), self.from_rpm)

    @property
    def done(self) -> bool:
        return self.phase == "done"

    @property
    def estopped(self) -> bool:
        """True once the emergency stop was commanded (it stays commanded)."""
        return bool(self.escalation)

    def request_estop(self, t_s: float, who: str) -> None:
        """Escalate now (e.g. the operator's third Ctrl-C)."""
        if not self.estopped and not self.done:
            self.estop_requested_by = who
            self._escalate(t_s, f"emergency stop requested by {who}")

    # --- each step ----------------------------------------------------------------------------
    def update(self, t_s: float, meas: np.ndarray) -> None:
        """Judge the newest measurement at bench time ``t_s`` and move on to the next phase."""
        r = self.rules
        sp = self.setpoint_rpm(t_s)
        speed, torque, current = (float(meas[i]) for i in (MEAS_SPEED_RPM, MEAS_TORQUE_NM,
                                                           MEAS_DC_CURRENT_A))
        self._samples.append((t_s, self.phase, sp, speed, torque, current))
        valid = all(math.isfinite(v) for v in (speed, torque, current)) and _fresh(meas, r)
        elapsed = t_s - self.t0_s
        if self.phase == "ramp":
            if not valid:  # late or non-finite: tolerated for follow_time_s (scheduler noise)
                self._invalid_since = t_s if self._invalid_since is None else self._invalid_since
                if t_s - self._invalid_since >= r.follow_time_s or not math.isfinite(speed):
                    self._escalate(t_s, f"measurement lost during the safe stop (speed {speed:g} "
                                   f"rpm, feedback age {float(meas[MEAS_FEEDBACK_AGE_S]):.3f} s "
                                   f"at t = {t_s:.2f} s): standstill cannot be confirmed")
                return
            self._invalid_since = None
            lag = abs(speed) - abs(sp)
            if lag > r.follow_tolerance_rpm:
                self._lag_since = t_s if self._lag_since is None else self._lag_since
                if t_s - self._lag_since >= r.follow_time_s:
                    self._escalate(t_s, f"dynamometer did not follow the safe-stop ramp: "
                                   f"{abs(speed):.0f} rpm at {t_s:.2f} s (set-point {abs(sp):.0f} "
                                   f"rpm, tolerance {r.follow_tolerance_rpm:g} rpm for "
                                   f"{r.follow_time_s:g} s)")
                    return
            else:
                self._lag_since = None
            if elapsed >= r.follow_time_s and abs(current) > r.current_tolerance_a:
                self._escalate(t_s, f"battery simulator did not follow its 0 A limits: "
                               f"{current:.1f} A at {t_s:.2f} s (tolerance "
                               f"{r.current_tolerance_a:g} A)")
                return
            if abs(sp) <= r.standstill_rpm and abs(speed) <= r.standstill_rpm:
                # at standstill the flange torque is the motor's own (no inertia torque)
                if elapsed >= r.follow_time_s and abs(torque) > r.torque_tolerance_nm:
                    self._escalate(t_s, f"motor controller did not follow zero torque: "
                                   f"{torque:.1f} N*m at standstill at {t_s:.2f} s (tolerance "
                                   f"{r.torque_tolerance_nm:g} N*m)")
                    return
                self.standstill = True
                self._enter("idle", t_s)
            elif elapsed > r.max_duration_s:
                self._escalate(t_s, f"safe stop timed out: {abs(speed):.0f} rpm after "
                               f"{elapsed:.2f} s > {r.max_duration_s:g} s")
        elif self.phase == "idle":
            if t_s - self.phase_since_s >= r.min_duration_s - _EPS_S:
                self._finish(t_s)
        elif self.phase == "estop":
            held = t_s - self.phase_since_s
            still = valid and abs(speed) <= r.standstill_rpm
            self.standstill = still
            if held >= r.min_duration_s - _EPS_S and (still or held >= r.max_duration_s):
                self._finish(t_s)

    def _escalate(self, t_s: float, why: str) -> None:
        self.escalation = why
        self._enter("estop", t_s)

    def _enter(self, phase: Phase, t_s: float) -> None:
        self.phase = phase
        self.phase_since_s = t_s

    def _finish(self, t_s: float) -> None:
        self._enter("done", t_s)
        self.end_s = t_s

    # --- the record ---------------------------------------------------------------------------
    @property
    def outcome(self) -> str:
        """``standstill``, ``emergency stop`` or ``emergency stop, standstill not confirmed``."""
        if not self.estopped:
            return "standstill" if self.standstill else "stopped, standstill not confirmed"
        return "emergency stop" + ("" if self.standstill else ", standstill not confirmed")

    def stop_line(self) -> str:
        """What the run's stop line gets appended when the stop escalated ("" otherwise)."""
        return f"{self.escalation}; emergency stop" if self.estopped else ""

    def record(self) -> dict[str, Any]:
        """The whole sequence for ``extras["safe_stop"]`` (JSON-able, finite numbers or None)."""
        rows = self._samples
        if len(rows) > MAX_SAMPLES:
            keep = {0, len(rows) - 1} | {i for i in range(1, len(rows)) if rows[i][1] != rows[i - 1][1]}
            step = math.ceil(len(rows) / MAX_SAMPLES)
            keep |= set(range(0, len(rows), step))
            rows = [rows[i] for i in sorted(keep)]
        phases: list[dict[str, Any]] = []
        for t, phase, *_ in self._samples:
            if not phases or phases[-1]["phase"] != phase:
                phases.append({"phase": phase, "start_s": round(t, 6)})
        if self.end_s is not None:
            phases.append({"phase": "done", "start_s": round(self.end_s, 6)})
        last = self._samples[-1] if self._samples else None
        return {
            "reason": self.reason,
            "start_s": round(self.t0_s, 6),
            "end_s": None if self.end_s is None else round(self.end_s, 6),
            "duration_s": None if self.end_s is None else round(self.end_s - self.t0_s, 6),
            "outcome": self.outcome,
            "escalation": self.escalation or None,
            "estop_requested_by": self.estop_requested_by or None,
            "ramp_from_rpm": _num(self.from_rpm),
            "ramp_from": "measured speed" if self.from_measured else "last speed command",
            "start": self.start,
            "end": None if last is None else {"speed_rpm": _num(last[3]), "torque_nm": _num(last[4]),
                                              "dc_current_a": _num(last[5])},
            "rules": dict(vars(self.rules)),
            "phases": phases,
            "columns": ["t_s", "phase", "cmd_speed_rpm", "meas_speed_rpm", "meas_torque_nm",
                        "meas_dc_current_a"],
            "samples": [[round(t, 6), ph, _num(sp), _num(n), _num(m), _num(i)]
                        for t, ph, sp, n, m, i in rows],
        }


def _fresh(meas: np.ndarray, rules: StopRules) -> bool:
    age = float(meas[MEAS_FEEDBACK_AGE_S])
    return math.isfinite(age) and age <= rules.feedback_timeout_s


def _num(value: float) -> float | None:
    return round(float(value), 3) if math.isfinite(value) else None


def _snapshot(meas: np.ndarray) -> dict[str, float | None]:
    return {"speed_rpm": _num(float(meas[MEAS_SPEED_RPM])),
            "torque_nm": _num(float(meas[MEAS_TORQUE_NM])),
            "dc_current_a": _num(float(meas[MEAS_DC_CURRENT_A])),
            "feedback_age_s": _num(float(meas[MEAS_FEEDBACK_AGE_S]))}
