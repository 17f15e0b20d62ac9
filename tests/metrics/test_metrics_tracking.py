"""Speed/torque tracking error and the +/-2 km/h, +/-1 s tolerance band."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.metrics.band import band_following, speed_band, tolerance_band
from edtest.metrics.tracking import excursions_within, speed_tracking, torque_tracking

DT = 0.01


def _ramp_trace(n: int, start_s: float, rate_kmh_per_s: float, top_kmh: float) -> np.ndarray:
    t = np.arange(n) * DT
    return np.clip((t - start_s) * rate_kmh_per_s, 0.0, top_kmh)


def test_constant_offset_of_1_kmh_gives_rms_and_max_of_exactly_1():
    t = np.arange(5000) * DT
    trace = 30.0 + 10.0 * np.sin(t / 7.0)
    rec = make_record(5000, demand_speed_kmh=trace, meas_speed_kmh=trace + 1.0)
    err = speed_tracking(rec)
    assert err.rms == pytest.approx(1.0, abs=1e-12)
    assert err.max_abs == pytest.approx(1.0, abs=1e-12)
    assert err.mean == pytest.approx(1.0, abs=1e-12)


def test_torque_tracking_of_a_known_square_wave_error():
    # error +30 N*m on half the samples, -10 on the other half: RMS = sqrt((900 + 100) / 2)
    demand = np.full(1000, 400.0)
    meas = demand + np.where(np.arange(1000) < 500, 30.0, -10.0)
    err = torque_tracking(make_record(1000, demand_torque_nm=demand, meas_torque_nm=meas))
    assert err.rms == pytest.approx(np.sqrt(500.0), rel=1e-12)
    assert err.max_abs == pytest.approx(30.0)
    assert err.mean == pytest.approx(10.0)


def test_band_edges_use_the_sliding_window_and_clip_at_zero():
    # a single 10 km/h sample at index 500: within +/-1 s (100 samples) the upper edge is 12
    trace = np.zeros(1001)
    trace[500] = 10.0
    lower, upper = tolerance_band(trace, DT, 2.0, 1.0)
    assert upper[400] == 12.0 and upper[600] == 12.0
    assert upper[399] == 2.0 and upper[601] == 2.0
    assert np.all(lower == 0.0)  # min of the window is 0, 0 - 2 clipped at 0
    lower, _ = tolerance_band(np.full(10, 50.0), DT, 2.0, 1.0)
    assert np.all(lower == 48.0)
    lower, _ = tolerance_band(trace, DT, 2.0, 1.0, clip_at_zero=False)
    assert np.all(lower == -2.0)


def test_sensor_noise_below_zero_at_standstill_is_not_an_excursion():
    n = 1000
    t = np.arange(n) * DT
    trace = np.zeros(n)
    noise = np.where(np.arange(n) % 2 == 0, 0.04, -0.04)  # +/-0.04 km/h at standstill
    assert band_following(t, noise, trace, DT).count == 0
    rolling_back = np.where((t >= 3.0 - 1e-9) & (t < 4.0 - 1e-9), -2.5, 0.0)
    band = band_following(t, rolling_back, trace, DT)
    assert band.count == 1 and band.duration_s[0] == pytest.approx(1.0)
    assert band.max_beyond_band_kmh[0] == pytest.approx(0.5)


def test_trace_delayed_by_half_a_second_stays_inside_the_band():
    # 1 m/s^2 ramp (3.6 km/h per s) to 50 km/h, hold, measured 0.5 s late: |error| <= 1.8 km/h
    n = 3000
    trace = _ramp_trace(n, 2.0, 3.6, 50.0)
    meas = np.concatenate((np.zeros(50), trace[:-50]))
    rec = make_record(n, demand_speed_kmh=trace, meas_speed_kmh=meas)
    band = speed_band(rec)
    assert band.share_pct == 100.0
    assert band.count == 0


def test_trace_delayed_by_1_5_s_on_a_steep_ramp_makes_one_long_excursion():
    # 7.2 km/h per s ramp from t = 2 s to 72 km/h at t = 12 s, measured 1.5 s late.
    # Lower edge = trace(t - 1) - 2 -> outside from t = 2 + 1 + 2/7.2 until the measured speed
    # reaches 70 km/h at t = 2 + 1.5 + 70/7.2: duration 9.7222 - 0.7778 + 1 = 9.9444 s.
    n = 2000
    trace = _ramp_trace(n, 2.0, 7.2, 72.0)
    meas = np.concatenate((np.zeros(150), trace[:-150]))
    band = speed_band(make_record(n, demand_speed_kmh=trace, meas_speed_kmh=meas))
    assert band.count == 1
    (exc,) = band.excursions()
    assert exc.start_s == pytest.approx(2.0 + 1.0 + 2.0 / 7.2, abs=DT)
    assert exc.duration_s == pytest.approx(1.5 + 70.0 / 7.2 - 1.0 - 2.0 / 7.2, abs=2 * DT)
    # at mid-ramp the measured speed is 7.2*0.5 - 2 = 1.6 km/h below the lower edge
    assert exc.max_beyond_band_kmh == pytest.approx(1.6, abs=1e-9)
    assert exc.max_error_kmh == pytest.approx(7.2 * 1.5, abs=1e-9)


def test_3_kmh_excursion_for_2_s_is_one_excursion_of_2_s():
    n = 2000  # 20 s at 50 km/h
    t = np.arange(n) * DT
    trace = np.full(n, 50.0)
    meas = trace + np.where((t >= 5.0 - 1e-9) & (t < 7.0 - 1e-9), 3.0, 0.0)
    band = band_following(t, meas, trace, DT)
    assert band.count == 1
    (exc,) = band.excursions()
    assert exc.start_s == pytest.approx(5.0)
    assert exc.duration_s == pytest.approx(2.0)
    assert exc.max_beyond_band_kmh == pytest.approx(1.0)
    assert exc.max_error_kmh == pytest.approx(3.0)
    assert band.share_pct == pytest.approx(90.0)
    assert band.longest_s == pytest.approx(2.0)


def test_narrower_band_parameter_counts_more():
    n = 1000
    t = np.arange(n) * DT
    trace = np.full(n, 40.0)
    meas = trace + np.where((t > 2.0) & (t < 3.0), 1.5, 0.0)
    assert band_following(t, meas, trace, DT, band_kmh=2.0).count == 0
    assert band_following(t, meas, trace, DT, band_kmh=1.0).count == 1


def test_excursion_limits_duration_and_count():
    durations = [0.5, 1.0, 2.0]
    assert not excursions_within(durations, max_duration_s=1.0).passed
    assert "1 excursion(s) longer than 1 s" in excursions_within(durations, 1.0).message
    assert excursions_within(durations, max_duration_s=2.0, max_count=3).passed
    verdict = excursions_within(durations, max_duration_s=2.0, max_count=2)
    assert not verdict.passed and verdict.count == 3 and verdict.longest_s == 2.0
    assert excursions_within([], max_duration_s=0.0, max_count=0).passed


def test_excursion_limits_accept_a_band_result_and_float_sums_of_steps():
    n = 1000
    t = np.arange(n) * DT
    trace = np.full(n, 40.0)
    meas = trace + np.where((t >= 2.0 - 1e-9) & (t < 2.3 - 1e-9), 5.0, 0.0)  # 30 steps
    band = band_following(t, meas, trace, DT)
    assert band.duration_s[0] == pytest.approx(0.3)
    assert excursions_within(band, max_duration_s=0.3, max_count=1).passed


def test_empty_record_gives_nan_share_and_no_excursion():
    band = speed_band(make_record(0))
    assert np.isnan(band.share_pct) and band.count == 0
