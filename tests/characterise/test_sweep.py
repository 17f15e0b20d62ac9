"""The sequence on the simulated bench: settling and its time-out, pauses, the continuous-power
search, a limit stop, and the measured values against the EDS the bench simulates."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from char_synth import run_plan, write_plan

from edtest.characterise.measure import SettleLimits, window_drift
from edtest.signals import CHANNEL_INDEX, N_CHANNELS


def test_every_point_settles_and_matches_the_simulated_eds(tmp_path: Path) -> None:
    plan, rec, a = run_plan(write_plan(tmp_path))
    assert not rec.stop.aborted, rec.stop.message
    assert len(rec.points) == 3 * 4 + 2  # 3500 rpm: only the two generating fractions are left
    assert all(p.settled for p in rec.points)
    assert {s.speed_rpm for s in rec.skipped} == {3500.0}
    m = a.metrics
    assert m["points_not_settled"].value == 0
    # the simulated plant is noise-free: in steady state it shows its own map exactly
    assert m["map_vs_declared_max_abs_pts"].value < 1e-9
    peak = a.nominal.peaks["motoring"]
    assert 90.0 < peak.efficiency_pct < 96.0
    assert 0.0 < peak.u_pct < 1.0  # the instruments' share, k = 2
    # set-points reached: measured speed and torque at the grid point
    for p in rec.points:
        assert p.measured.speed_rpm == pytest.approx(p.point.speed_rpm, abs=0.01)
        assert p.measured.torque_nm == pytest.approx(p.point.torque_nm, abs=0.05)
        assert p.measured.dc_voltage_v == pytest.approx(614.0, abs=1e-6)


def test_a_point_that_does_not_settle_is_timed_out_and_reported_not_used(tmp_path: Path) -> None:
    # a winding drift limit no loaded point can meet: the machine heats at every torque
    plan, rec, a = run_plan(write_plan(
        tmp_path, **{"characterisation.map.settle.max_winding_temp_change_k": 0.001,
                     "characterisation.map.settle.timeout_s": 6.0}))
    unsettled = [p for p in rec.points if not p.settled]
    assert unsettled, "expected time-outs"
    for p in unsettled:
        assert p.settle_s == pytest.approx(6.0, abs=plan.characterisation.chunk_s)
        assert "winding temperature" in p.drift.unsettled
        assert math.isfinite(p.measured.efficiency)  # measured and reported ...
    assert a.metrics["points_not_settled"].value == len(unsettled)
    used = {id(p) for v in a.voltages for p in v.points}
    assert not any(id(p) in used for p in unsettled)  # ... but not in the map or the zone


def test_window_drift_names_what_moves_and_never_settles_on_nan() -> None:
    lim = SettleLimits(2.0, 5.0, 10.0, 2000.0, 2.0, 20.0)
    rows = np.zeros((200, N_CHANNELS))
    rows[:, CHANNEL_INDEX["meas_torque_nm"]] = np.linspace(1000, 1020, 200)
    assert window_drift(rows, lim).unsettled == "torque"
    rows[:, CHANNEL_INDEX["meas_torque_nm"]] = 1000.0
    assert window_drift(rows, lim).unsettled == ""
    rows[5, CHANNEL_INDEX["meas_speed_rpm"]] = np.nan
    assert window_drift(rows, lim).unsettled == "speed"


def test_cool_down_pauses_keep_the_winding_below_the_plan_value(tmp_path: Path) -> None:
    plan, rec, a = run_plan(write_plan(
        tmp_path, **{"characterisation.thermal.cool_down_above_winding_c": 46.0,
                     "characterisation.thermal.resume_below_winding_c": 43.0,
                     "characterisation.continuous": None}))
    pauses = [p for p in rec.pauses if p.kind == "cool-down"]
    assert pauses and all(p.completed and p.from_c > 46.0 and p.to_c <= 43.0 for p in pauses)
    starts = {p.point.index: p.start_s for p in rec.points}
    for pause in pauses:
        if pause.before_point >= 0:
            assert starts[pause.before_point] == pytest.approx(pause.start_s + pause.duration_s,
                                                               abs=1.0)


def test_continuous_power_is_the_highest_power_held_within_the_temperature_limit(
        tmp_path: Path) -> None:
    plan, rec, a = run_plan(write_plan(
        tmp_path, **{"characterisation.continuous.max_winding_temp_c": 85.0,
                     "characterisation.continuous.duration_s": 300,
                     "characterisation.continuous.resolution_kw": 10.0}))
    attempts = rec.continuous
    assert not attempts[0].held  # the peak power heats the winding past 85 degC in 300 s
    held = [x for x in attempts if x.held]
    failed = [x for x in attempts if not x.held]
    best = max(x.power_w for x in held)
    assert a.continuous_w == best
    assert all(x.max_winding_c <= 85.0 and x.held_s == pytest.approx(300.0) for x in held)
    assert all("winding" in x.reason and x.max_winding_c > 85.0 for x in failed)
    assert min(x.power_w for x in failed if x.power_w > best) - best <= 10_000.0
    assert a.metrics["continuous_power_kw"].value == pytest.approx(best / 1000.0)


def test_a_limit_stops_the_sequence_keeps_what_was_measured_and_says_why(tmp_path: Path) -> None:
    plan, rec, a = run_plan(write_plan(tmp_path, **{"limits.max_winding_temp_c": 45.0}))
    assert rec.stop.aborted
    assert rec.stop.message.startswith("map sweep: winding over-temperature limit")
    assert 0 < len(rec.points) < 14
    assert rec.n_steps > 0


def test_one_map_per_voltage_the_battery_simulator_holds_each(tmp_path: Path) -> None:
    plan, rec, a = run_plan(write_plan(
        tmp_path, **{"characterisation.map.dc_voltages_v": [540.0, 672.0],
                     "characterisation.map.speeds_rpm": [1000, 2000],
                     "characterisation.external": None, "characterisation.continuous": None}))
    assert [v.voltage_v for v in a.voltages] == [540.0, 672.0]
    for p in rec.points:
        assert p.measured.dc_voltage_v == pytest.approx(p.point.dc_voltage_v, abs=1e-6)
    assert len(a.voltages[0].points) == len(a.voltages[1].points) == 8
    assert "high_efficiency_zone_pct_672V" in a.metrics


def test_ctrl_c_stops_safely_and_keeps_the_points_measured(tmp_path: Path) -> None:
    from edtest.bench.sim import SimBench
    from edtest.characterise.run import run_characterisation
    from edtest.plan import load_plan

    class Interrupted(SimBench):
        calls = 0
        stopped = ""

        def run_block(self, *args):  # noqa: ANN002, ANN201
            Interrupted.calls += 1
            if Interrupted.calls == 60:
                raise KeyboardInterrupt
            return super().run_block(*args)

        def safe_stop(self, reason: str) -> None:
            Interrupted.stopped = reason
            super().safe_stop(reason)

    plan = load_plan(write_plan(tmp_path))
    with Interrupted(plan.to_setup()) as bench:
        rec = run_characterisation(plan, bench, meta=plan.meta())
    assert rec.stop.code.name == "INTERRUPTED" and rec.stop.aborted
    assert rec.stop.message.startswith("map sweep: interrupted by the operator (Ctrl-C)")
    assert Interrupted.stopped == rec.stop.message
    assert 0 < len(rec.points) < 14 and rec.n_steps > 0
