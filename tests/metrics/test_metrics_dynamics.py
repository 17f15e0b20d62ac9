"""Torque step response (t10, t90) and torque fluctuation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.metrics.dynamics import (
    step_response,
    torque_fluctuation,
    torque_fluctuation_of,
    torque_step_response,
)

DT = 0.01
TAU = 0.026  # s: first-order lag whose t90 = tau ln 10 = 59.9 ms
RIPPLE_HZ = 10.0 / 0.501  # 10 periods in the 0.5 s (501-sample) window at 1 kHz


def _first_order_step(delay_s: float = 0.0, back_at_s: float | None = None):
    t = np.arange(200) * DT
    cmd = np.where(t >= 0.5 - 1e-9, 1000.0, 0.0)
    if back_at_s is not None:
        cmd[t >= back_at_s - 1e-9] = 0.0
    since = np.maximum(t - 0.5 - delay_s, 0.0)
    meas = 1000.0 * (1.0 - np.exp(-since / TAU))
    return t, cmd, meas


def test_first_order_response_t90_is_tau_ln_10_within_one_sample():
    r = step_response(*_first_order_step())
    assert r.step_time_s == pytest.approx(0.5)
    assert (r.from_nm, r.to_nm) == (0.0, 1000.0)
    assert r.t90_ms == pytest.approx(TAU * math.log(10.0) * 1000.0, abs=DT * 1000.0)
    assert r.t10_ms == pytest.approx(TAU * math.log(10.0 / 9.0) * 1000.0, abs=DT * 1000.0)
    assert r.rise_ms == pytest.approx(TAU * math.log(9.0) * 1000.0, abs=DT * 1000.0)
    assert r.overshoot_pct == 0.0


def test_a_nan_in_the_measured_step_is_no_overshoot_of_zero():
    t, cmd, meas = _first_order_step()
    meas[150] = math.nan  # a sample the bench did not deliver
    assert math.isnan(step_response(t, cmd, meas).overshoot_pct)  # max(0, nan) was 0.0


def test_a_loop_delay_adds_to_t90_and_a_step_back_is_ignored():
    plain = step_response(*_first_order_step())
    delayed = step_response(*_first_order_step(delay_s=0.02, back_at_s=1.5))
    assert delayed.t90_ms == pytest.approx(plain.t90_ms + 20.0, abs=1e-6)


def test_the_eds_t90_takes_the_dead_time_out():
    # a first-order EDS (t90 = tau ln 10 = 59.9 ms) behind 30 ms of bench dead time
    r = step_response(*_first_order_step(delay_s=0.03))
    assert r.t90_ms == pytest.approx(TAU * math.log(10.0) * 1000.0 + 30.0, abs=DT * 1000.0)
    assert r.eds_t90_ms == pytest.approx(TAU * math.log(10.0) * 1000.0, abs=DT * 1000.0)
    assert r.dead_time_ms == pytest.approx(30.0, abs=DT * 1000.0)
    # the dead time moves t90 and leaves the EDS's own t90 alone
    assert step_response(*_first_order_step()).eds_t90_ms == pytest.approx(r.eds_t90_ms, abs=1e-6)


def test_downward_step_and_overshoot():
    t = np.arange(100) * DT
    cmd = np.where(t >= 0.2 - 1e-9, -500.0, 500.0)
    meas = np.where(t >= 0.3 - 1e-9, -600.0, 500.0)  # jumps at 0.3 s, 10 % beyond
    r = step_response(t, cmd, meas)
    # 90 % is crossed between 0.29 s (0 %) and 0.30 s (110 %): 90 ms + 10 ms * 0.9 / 1.1
    assert r.t90_ms == pytest.approx(90.0 + 10.0 * 0.9 / 1.1, abs=1e-6)
    assert r.overshoot_pct == pytest.approx(10.0)


def test_no_step_or_no_response_gives_nan_with_reason():
    t = np.arange(10) * DT
    r = step_response(t, np.full(10, 5.0), np.full(10, 5.0))
    assert math.isnan(r.t90_ms) and "no step" in r.reason
    r = step_response(t, np.where(t > 0.02, 100.0, 0.0), np.zeros(10))
    assert math.isnan(r.t90_ms) and "never reached 90 %" in r.reason


def test_record_extras_torque_step():
    t, cmd, meas = _first_order_step()
    rec = make_record(10, extras={"torque_step": {"time_s": t, "cmd_torque_nm": cmd,
                                                  "meas_torque_nm": meas}})
    assert torque_step_response(rec).t90_ms == pytest.approx(59.9, abs=10.0)
    assert torque_step_response(make_record(10)) is None


def test_fluctuation_of_a_sine_ripple_on_a_steady_command():
    # ripple of amplitude 10 N*m, 10 periods per 501-sample window (so the moving mean is
    # exactly the offset), plus a static offset of 5 N*m (tracking error, not fluctuation)
    dt = 0.001
    t = np.arange(5000) * dt
    cmd = np.full(t.size, 1000.0)
    meas = cmd + 5.0 + 10.0 * np.sin(2 * np.pi * RIPPLE_HZ * t)
    f = torque_fluctuation(cmd, meas, dt)
    assert f.rms_nm == pytest.approx(10.0 / math.sqrt(2.0), rel=1e-3)
    assert f.peak_to_peak_nm == pytest.approx(20.0, rel=1e-3)
    assert f.steady_time_s == pytest.approx((5000 - 500) * dt)  # whole 0.5 s windows only


def test_fluctuation_leaves_out_the_response_to_a_command_change():
    dt = 0.001
    t = np.arange(6000) * dt
    cmd = np.where(t < 3.0, 500.0, 1000.0)
    meas = cmd - 500.0 * np.where(t >= 3.0, np.exp(-np.maximum(t - 3.0, 0) / TAU), 0.0)
    meas = meas + 10.0 * np.sin(2 * np.pi * RIPPLE_HZ * t)
    f = torque_fluctuation(cmd, meas, dt)
    assert f.rms_nm == pytest.approx(10.0 / math.sqrt(2.0), rel=1e-3)
    # excluded: 0.25 s at each end, 0.25 + 0.3 s on each side of the change
    assert f.steady_time_s == pytest.approx(6.0 - 0.5 - 1.1, abs=0.003)


def test_fluctuation_without_a_steady_stretch_is_nan():
    n = 1000
    ramp = np.linspace(0.0, 1000.0, n)
    f = torque_fluctuation_of(make_record(n, cmd_torque_nm=ramp, meas_torque_nm=ramp))
    assert math.isnan(f.rms_nm) and "no steady" in f.reason
    f = torque_fluctuation_of(make_record(n))  # standstill at 0 N*m is not a steady load
    assert math.isnan(f.rms_nm)
    assert "shorter" in torque_fluctuation_of(make_record(5)).reason
