"""The characterisation's test sequence on a bench: preconditioning, the map sweep, the external
characteristic and the continuous-power search.

Every phase goes through :class:`~edtest.characterise.driver.SetpointDriver` (so through the
Bench interface only): the dyno holds the speed set-point, the EDS the torque set-point, the
battery simulator the DC voltage. Decisions (settled yet? too hot? attempt failed?) are taken
between blocks of ``chunk_s`` of bench time from the recorded measurements, as a test engineer
at a real bench would take them.

Map sweep, per point (in the grid's order)
    cool-down pause first if the winding is above ``cool_down_above_winding_c`` (zero torque at
    ``cool_down_speed_rpm`` until below ``resume_below_winding_c`` or the pause's time-out);
    ramp to the point; hold until the last ``window_s`` meets the settle criterion or
    ``timeout_s`` passes; then the measuring window.

External characteristic, per speed
    ramp the speed at zero torque, the torque to ``command_factor`` x the declared envelope,
    hold ``hold_s`` (the time limit), average the last ``measure_s``, back to zero torque and
    rest; the same for generating.

Continuous power (ECE R85 style), at ``speed_rpm``
    bisection on the power between 0 and the declared peak power at that speed: each attempt
    starts at or below ``start_winding_c`` (cool-down), holds T = P / omega for ``duration_s``
    and fails as soon as a temperature passes its limit or the EDS does not deliver the power
    (its mean below 98 % of the target); the result is the highest power held, within
    ``resolution_kw``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from edtest.characterise.driver import BenchStopped, SetpointDriver
from edtest.characterise.grid import GridPoint, envelope_nm
from edtest.characterise.measure import (
    Instruments,
    SettleLimits,
    measure_window,
    window_drift,
)
from edtest.characterise.record import ContinuousAttempt, ExternalPoint, Pause, PointResult
from edtest.characterise.setup import voltage_source
from edtest.constants import RPM_PER_RADPS, W_PER_KW
from edtest.control.system import make_control
from edtest.params import TestSetup
from edtest.signals import CHANNEL_INDEX
from edtest.vectors import MEAS_WINDING_TEMP_C

_TW = CHANNEL_INDEX["winding_temp_c"]
_TI = CHANNEL_INDEX["inverter_temp_c"]
_N = CHANNEL_INDEX["meas_speed_rpm"]
_T = CHANNEL_INDEX["meas_torque_nm"]
#: An attempt whose mean mechanical power is below this share of its target was not delivered.
DELIVERED_SHARE = 0.98

#: ``progress(phase, done, total)`` between points.
Progress = Callable[[str, int, int], None]


class Sequencer:
    """Runs the phases of a characterisation plan on one driver; collects what they measured."""

    def __init__(self, driver: SetpointDriver, setup: TestSetup, plan_c: Any,
                 instruments: Any = None) -> None:
        self.d = driver
        self.setup = setup
        self.c = plan_c
        self.inst = Instruments.from_model(instruments or plan_c.instruments)
        self.settle = SettleLimits.from_model(plan_c.map.settle)
        self.chunk_s = plan_c.chunk_s
        self.voltage_v = setup.battery.ocv_v[0]
        self.pauses: list[Pause] = []

    # --- the battery simulator's voltage -----------------------------------------------------
    def set_voltage(self, voltage_v: float) -> None:
        """Hold the battery simulator at ``voltage_v`` from the next step on."""
        if voltage_v == self.voltage_v:
            return
        b = self.setup.battery
        model = make_control(voltage_source(self.setup, voltage_v, b.max_discharge_current_a,
                                            b.max_charge_current_a)).model
        ctl = self.d.control
        self.d.control = replace(ctl, model=model)
        self.voltage_v = voltage_v

    # --- thermal ---------------------------------------------------------------------------------
    def _hold_until(self, done: Callable[[np.ndarray], bool], timeout_s: float) -> bool:
        t0 = self.d.time_s
        while self.d.time_s - t0 < timeout_s - 1e-9:
            rows = self.d.hold(min(self.chunk_s, timeout_s - (self.d.time_s - t0)))
            if done(rows):
                return True
        return False

    def cool_down_if_hot(self, before_point: int) -> None:
        """A cool-down pause when the winding is above the plan's value."""
        th = self.c.thermal
        start_c = self.d.latest("winding_temp_c")
        if not start_c > th.cool_down_above_winding_c:
            return
        self.cool_to(th.resume_below_winding_c, th.cool_down_timeout_s, before_point, "cool-down")

    def cool_to(self, target_c: float, timeout_s: float, before_point: int, kind: str) -> None:
        """Zero torque at the cool-down speed until the winding is below ``target_c``."""
        th, m = self.c.thermal, self.c.map
        t0, start_c = self.d.time_s, self.d.latest("winding_temp_c")
        if start_c <= target_c:
            return
        self.d.ramp_to(th.cool_down_speed_rpm, 0.0, m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
        ok = self._hold_until(lambda rows: rows[-1, _TW] <= target_c, timeout_s)
        self.pauses.append(Pause(kind, before_point, t0, self.d.time_s - t0, start_c,
                                 self.d.latest("winding_temp_c"), ok))

    def precondition(self) -> None:
        """Warm the winding to the plan's temperature before the first point."""
        th, m = self.c.thermal, self.c.map
        if th.precondition_winding_c is None:
            return
        t0 = self.d.time_s
        start_c = float(self.d.control.meas[MEAS_WINDING_TEMP_C])
        if start_c >= th.precondition_winding_c:
            return
        self.d.ramp_to(th.precondition_speed_rpm, th.precondition_torque_nm,
                       m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
        ok = self._hold_until(lambda rows: rows[-1, _TW] >= th.precondition_winding_c,
                              th.precondition_timeout_s)
        self.d.ramp_to(th.precondition_speed_rpm, 0.0, m.speed_ramp_rpm_per_s,
                       m.torque_ramp_nm_per_s)
        self.pauses.append(Pause("precondition", 0, t0, self.d.time_s - t0, start_c,
                                 self.d.latest("winding_temp_c"), ok))

    # --- the map sweep -----------------------------------------------------------------------
    def measure_point(self, point: GridPoint) -> PointResult:
        """Cool-down if needed, ramp, settle (or time out), measure."""
        m = self.c.map
        self.set_voltage(point.dc_voltage_v)
        self.cool_down_if_hot(point.index)
        self.d.set_label(point.index)
        start = self.d.time_s
        self.d.ramp_to(point.speed_rpm, point.torque_nm, m.speed_ramp_rpm_per_s,
                       m.torque_ramp_nm_per_s)
        t_settle0 = self.d.time_s
        lim = self.settle
        window_rows = max(2, int(round(lim.window_s / self.d.dt_s)))
        drift = None
        settled = False
        while True:
            self.d.hold(self.chunk_s)
            held = self.d.time_s - t_settle0
            if held + 1e-9 >= lim.window_s:
                drift = window_drift(self.d.recording.data()[-window_rows:], lim)
                if not drift.unsettled:
                    settled = True
                    break
            if held + 1e-9 >= lim.timeout_s:
                break
        assert drift is not None
        settle_s = self.d.time_s - t_settle0
        rows = self.d.hold(m.measure_s)
        return PointResult(point, settled, settle_s, drift, measure_window(rows, self.inst), start)

    # --- external characteristic --------------------------------------------------------------
    def external(self, progress: Progress | None = None) -> list[ExternalPoint]:
        """Peak motoring (and generating) torque at each speed, each for the plan's time limit."""
        e, m = self.c.external, self.c.map
        if e is None:
            return []
        self.set_voltage(e.dc_voltage_v or m.dc_voltages_v[0])
        out: list[ExternalPoint] = []
        for k, speed in enumerate(e.speeds_rpm):
            t_max, t_min = envelope_nm(speed, self.setup.eds)
            for declared in ([t_max, t_min] if e.generating else [t_max]):
                if declared == 0.0:
                    continue
                self.cool_down_if_hot(-1)
                self.d.set_label(-1)
                self.d.ramp_to(speed, 0.0, m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
                command = e.command_factor * declared
                self.d.ramp_to(speed, command, m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
                self.d.hold(e.hold_s - e.measure_s)
                rows = self.d.hold(e.measure_s)
                out.append(ExternalPoint(speed, command, declared, measure_window(rows, self.inst)))
                self.d.ramp_to(speed, 0.0, m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
                if e.rest_s > 0:
                    self.d.hold(e.rest_s)
            if progress is not None:
                progress("external characteristic", k + 1, len(e.speeds_rpm))
        return out

    # --- continuous power ------------------------------------------------------------------------
    def _attempt(self, power_w: float) -> ContinuousAttempt:
        cp, m = self.c.continuous, self.c.map
        omega = cp.speed_rpm / RPM_PER_RADPS
        t_max, _ = envelope_nm(cp.speed_rpm, self.setup.eds)
        torque = min(power_w / omega, t_max)
        self.d.ramp_to(cp.speed_rpm, 0.0, m.speed_ramp_rpm_per_s, m.torque_ramp_nm_per_s)
        self.cool_to(cp.start_winding_c, self.c.thermal.cool_down_timeout_s, -1, "cool-down")
        self.d.ramp_to(cp.speed_rpm, torque, m.speed_ramp_rpm_per_s, cp.torque_ramp_nm_per_s)
        t0 = self.d.time_s
        means: list[np.ndarray] = []
        reason = ""
        per_s = max(1, int(round(1.0 / self.d.dt_s)))
        rec = self.d.recording
        keep = rec.n  # the attempt's rows are reduced to 1 s means as it goes, not kept
        while self.d.time_s - t0 < cp.duration_s - 1e-9:
            rows = self.d.hold(min(10.0, cp.duration_s - (self.d.time_s - t0)))
            rec.n = keep
            usable = len(rows) // per_s * per_s
            if usable:
                blocks = rows[:usable].reshape(-1, per_s, rows.shape[1]).mean(axis=1)
                means.append(blocks)
            if rows[:, _TW].max() > cp.max_winding_temp_c:
                reason = (f"winding {rows[:, _TW].max():.1f} degC > {cp.max_winding_temp_c:g} "
                          f"degC after {self.d.time_s - t0:.0f} s")
                break
            if rows[:, _TI].max() > cp.max_inverter_temp_c:
                reason = (f"inverter {rows[:, _TI].max():.1f} degC > "
                          f"{cp.max_inverter_temp_c:g} degC after {self.d.time_s - t0:.0f} s")
                break
        held_s = self.d.time_s - t0
        trace = np.concatenate(means) if means else np.zeros((0, len(CHANNEL_INDEX)))
        mech = trace[:, _T] * trace[:, _N] / RPM_PER_RADPS
        mean_power = float(np.mean(mech)) if len(mech) else math.nan
        if not reason and not mean_power >= DELIVERED_SHARE * power_w:
            reason = (f"delivered {mean_power / W_PER_KW:.1f} kW of {power_w / W_PER_KW:.1f} kW "
                      "(the EDS limited its torque)")
        self.d.ramp_to(cp.speed_rpm, 0.0, m.speed_ramp_rpm_per_s, cp.torque_ramp_nm_per_s)
        return ContinuousAttempt(
            power_w, torque, not reason, held_s, reason,
            float(trace[:, _TW].max()) if len(trace) else math.nan,
            float(trace[:, _TI].max()) if len(trace) else math.nan, mean_power,
            np.arange(len(trace), dtype=float) + 0.5, trace[:, _TW].copy(), trace[:, _TI].copy(),
            mech)

    def continuous(self, progress: Progress | None = None) -> list[ContinuousAttempt]:
        """The bisection on power; every attempt, in the order run."""
        cp = self.c.continuous
        if cp is None:
            return []
        self.set_voltage(cp.dc_voltage_v or self.c.map.dc_voltages_v[0])
        self.d.set_label(-2)
        t_max, _ = envelope_nm(cp.speed_rpm, self.setup.eds)
        hi = t_max * cp.speed_rpm / RPM_PER_RADPS
        lo = 0.0
        attempts: list[ContinuousAttempt] = []
        first = self._attempt(hi)
        attempts.append(first)
        if first.held:
            return attempts
        while hi - lo > cp.resolution_kw * W_PER_KW:
            mid = 0.5 * (lo + hi)
            a = self._attempt(mid)
            attempts.append(a)
            lo, hi = (mid, hi) if a.held else (lo, mid)
            if progress is not None:
                progress("continuous power", len(attempts), 0)
        return attempts


def continuous_power_w(attempts: list[ContinuousAttempt]) -> float:
    """The highest power held of a continuous-power search (0 when none held; NaN: not run)."""
    if not attempts:
        return math.nan
    held = [a.power_w for a in attempts if a.held]
    return max(held) if held else 0.0


__all__ = ["BenchStopped", "Sequencer", "continuous_power_w"]
