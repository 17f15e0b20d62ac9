"""The CAN bench's safe stop on the bus: the frames of each phase of the safe-stop sequence.

:class:`CanSafeStop` begins the :class:`~edtest.bench.safestop.SafeStopSequence` (at a fault, from
the measurement of that moment) and sends the frames of its current phase: zero torque, no battery
current, the speed ramp from the measured speed, the emergency stop when a device does not follow,
then every device idle. :meth:`edtest.bench.can.CanBench.safe_stop` drives it to its end (the
safety text is :mod:`edtest.bench.can`'s).
"""

from __future__ import annotations

from typing import Any

from edtest.bench.can_link import CanLink
from edtest.bench.safestop import SafeStopSequence, StopRules
from edtest.errors import BenchError
from edtest.vectors import CMD_SPEED_RPM


class CanSafeStop(CanLink):
    """The safe-stop layer of :class:`~edtest.bench.can.CanBench`."""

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

    def _phase_values(self, seq: SafeStopSequence) -> dict[str, Any]:
        """The frames' values in the safe stop's phase: zero torque and no battery current
        throughout; the speed ramp (``ramp``); every device idle (``idle``, ``done``); the
        emergency stop set and every device idle (``estop``, and ever after)."""
        ramp = seq.phase == "ramp"
        values = self._command_values(self._last_cmd)
        values.update({
            "cmd_speed_rpm": seq.setpoint_rpm(self.now_s()) if ramp else 0.0,
            "dyno_mode": "ramp_down" if ramp else "idle",
            "cmd_torque_nm": 0.0, "eds_mode": "idle",
            "cmd_bat_max_discharge_a": 0.0, "cmd_bat_max_charge_a": 0.0,
            "bat_mode": "run" if ramp else "idle",
            "emergency_stop": "stop" if seq.estopped else "clear",
        })
        if ramp and "ramp_down" not in self.profile.states("dyno_mode"):
            values["dyno_mode"] = "run"  # no ramp-down state: the device follows our ramped set-point
        return values
