"""run_test: cycle repetition, stops (threshold, cycles, time, limits, Ctrl-C), record kept."""

import math
from dataclasses import replace

import numpy as np
import pytest

from edtest.bench.base import Bench
from edtest.bench.sim import SimBench
from edtest.metrics import torque_step_response
from edtest.params import BatteryParams, Limits, TestSetup, Termination, TorqueStep
from edtest.record import StopCode
from edtest.run.runner import main, run_test, summary

CCBC_STEPS = 131_300  # 1313 s at 10 ms


def setup_with(**kw):
    return replace(TestSetup(), **kw)


class SpyBench(SimBench):
    """SimBench that remembers safe_stop calls and can raise Ctrl-C on a chosen chunk."""

    def __init__(self, setup, interrupt_on_call=None):
        super().__init__(setup)
        self.safe_stops: list[str] = []
        self.calls = 0
        self.interrupt_on_call = interrupt_on_call

    def run_block(self, demand, n_steps, control, out):
        self.calls += 1
        if self.calls == self.interrupt_on_call:
            half = n_steps // 2
            super().run_block(demand, half, control, out)
            raise KeyboardInterrupt
        return super().run_block(demand, n_steps, control, out)

    def safe_stop(self, reason):
        self.safe_stops.append(reason)
        super().safe_stop(reason)


class PlainBench(Bench):
    """A bench with only exchange(): the run uses the generic Python run_block."""

    def __init__(self, setup, interrupt_at=None):
        self.inner = SimBench(setup)
        self.identity = self.inner.identity
        self.n = 0
        self.interrupt_at = interrupt_at

    def exchange(self, cmd):
        self.n += 1
        if self.n == self.interrupt_at:
            raise KeyboardInterrupt
        return self.inner.exchange(cmd)


def test_one_cycle_and_energy_bookkeeping():
    s = setup_with(termination=Termination(max_cycles=1))
    rec = run_test(s, SimBench(s), meta={"plan_name": "t"})
    assert rec.stop.code is StopCode.MAX_CYCLES and not rec.stop.aborted
    assert rec.n_steps == CCBC_STEPS and rec.cycles_completed == 1
    assert np.array_equal(rec["time_s"], np.arange(CCBC_STEPS) * 0.01)
    energy_j = np.sum(rec["dc_power_w"]) * rec.dt_s
    assert energy_j == pytest.approx(200_000.0 * 3600.0 * (1.0 - rec["soc"][-1]), rel=1e-9)
    assert rec.meta["plan_name"] == "t" and rec.meta["bench_kind"] == "sim"
    assert rec.meta["cycle_name"] == "CCBC" and rec.meta["cycle_duration_s"] == 1313.0
    # distance of the trace: the CCBC is 5.90 km
    assert summary(rec)["trace_km"] == pytest.approx(5.90, abs=0.02)


def test_soc_threshold_mid_cycle():
    s = setup_with(battery=BatteryParams(capacity_wh=5_000.0))
    bench = SpyBench(s)
    rec = run_test(s, bench)
    assert rec.stop.code is StopCode.SOC_THRESHOLD and bench.safe_stops == []
    assert rec["soc"][-1] <= 0.2 < rec["soc"][-2]
    assert rec.stop.message.startswith("SOC threshold reached: SOC 19.9")
    assert "% <= 20.00 % at t = " in rec.stop.message
    assert 0 < rec.n_steps < CCBC_STEPS and rec.cycles_completed == 0


def test_repeats_cycles_until_the_threshold():
    s = setup_with(battery=BatteryParams(capacity_wh=20_000.0))
    rec = run_test(s, SimBench(s))
    assert rec.stop.code is StopCode.SOC_THRESHOLD
    assert rec.cycles_completed >= 2
    idx = rec["cycle_index"]
    assert set(np.unique(idx)) == set(range(rec.cycles_completed + 1))
    assert rec["cycle_time_s"][np.argmax(idx == 1)] == 0.0


def test_time_limit():
    s = setup_with(termination=Termination(max_time_s=50.0))
    rec = run_test(s, SimBench(s))
    assert rec.stop.code is StopCode.MAX_TIME and rec.n_steps == 5000


def test_limit_stops_with_the_monitor_message_and_safe_stop():
    s = setup_with(limits=Limits(max_speed_rpm=1000.0))
    bench = SpyBench(s)
    rec = run_test(s, bench)
    assert rec.stop.code is StopCode.LIMIT_SPEED and rec.stop.aborted
    assert rec.stop.message.startswith("over-speed limit: 100")
    assert "rpm > 1000.0 rpm at t = " in rec.stop.message
    assert bench.safe_stops == [rec.stop.message]
    assert rec["meas_speed_rpm"][-1] > 1000.0 >= rec["meas_speed_rpm"][-2]
    assert rec["cmd_torque_nm"][-1] == 0.0


def test_ctrl_c_keeps_every_recorded_row():
    s = setup_with(termination=Termination(max_cycles=3))
    bench = SpyBench(s, interrupt_on_call=2)
    rec = run_test(s, bench, chunk_s=1.0)
    assert rec.stop.code is StopCode.INTERRUPTED and bench.safe_stops
    assert rec.n_steps > 100
    assert np.array_equal(rec["time_s"], np.arange(rec.n_steps) * 0.01)


def test_generic_loop_on_a_plain_bench_matches_simbench():
    s = setup_with(termination=Termination(max_time_s=20.0))
    a = run_test(s, SimBench(s))
    b = run_test(s, PlainBench(s), chunk_s=5.0)
    assert np.array_equal(a.data, b.data)


def test_ctrl_c_inside_the_python_loop():
    s = setup_with(termination=Termination(max_time_s=20.0))
    rec = run_test(s, PlainBench(s, interrupt_at=1235), chunk_s=5.0)
    assert rec.stop.code is StopCode.INTERRUPTED
    assert rec.n_steps == 1234  # the prepare exchange, then 1233 steps exchanged + the one written
    assert np.array_equal(rec["time_s"], np.arange(1234) * 0.01)


def test_progress_is_reported_between_chunks():
    calls = []
    s = setup_with(termination=Termination(max_cycles=1))
    run_test(s, SimBench(s), progress=lambda *a: calls.append(a), chunk_s=100.0)
    assert len(calls) >= 2
    cycle, soc, elapsed, eta = calls[-1]
    assert cycle == 0 and 0.9 < soc < 1.0 and elapsed > 0.0
    assert math.isnan(eta) or eta >= 0.0


def test_torque_step_recorded_in_extras():
    s = setup_with(torque_step=TorqueStep(), termination=Termination(max_time_s=1.0))
    rec = run_test(s, SimBench(s))
    step = rec.extras["torque_step"]
    assert set(step) >= {"time_s", "cmd_torque_nm", "meas_torque_nm"}
    response = torque_step_response(rec)
    assert (response.from_nm, response.to_nm) == (0.0, 1000.0)
    # command 20 ms + jitter + EDS t90 60 ms + measurement 10 ms + jitter, within a step
    assert response.t90_ms == pytest.approx(92.0, abs=10.0)
    assert rec.n_steps == 100 and rec["soc"][0] == 1.0  # the main run starts at the initial SOC


def test_command_line_run(capsys):
    assert main(["--max-cycles", "1"]) == 0
    out = capsys.readouterr().out
    assert "kWh/100 km (DC side)" in out and "cycle count reached" in out
