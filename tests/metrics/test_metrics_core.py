"""compute_metrics: the flat metric dict, on whole, early-stopped and empty records."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.metrics import Metric, compute_metrics
from edtest.record import StopCode

DT = 0.01
CYCLE_S = 20.0
# 20 s cycle: idle 2 s, 0 -> 36 km/h in 5 s, cruise 8 s, brake to 0 in 3 s, idle 2 s
CYCLE_T = [0.0, 2.0, 7.0, 15.0, 18.0, 20.0]
CYCLE_V = [0.0, 0.0, 36.0, 36.0, 0.0, 0.0]

KEYS_FROM_THE_BRIEF = {
    "speed_rms_kmh": "km/h", "speed_max_error_kmh": "km/h", "band_share_pct": "%",
    "band_excursions": "1", "torque_rms_nm": "N*m", "dc_energy_out_kwh": "kWh",
    "dc_energy_in_kwh": "kWh", "consumption_kwh_per_100km": "kWh/100 km",
    "regen_share_pct": "%", "cycles_completed": "1", "distance_km": "km", "soc_final": "1",
    "soc_drop_per_cycle_pct": "%", "range_km": "km", "peak_winding_temp_c": "degC",
    "peak_inverter_temp_c": "degC", "peak_discharge_current_a": "A",
    "peak_charge_current_a": "A", "min_dc_voltage_v": "V", "max_dc_voltage_v": "V",
    "j2951_er_pct": "%", "j2951_dr_pct": "%", "j2951_eer_pct": "%", "j2951_ascr_pct": "%",
    "j2951_iwr_pct": "%", "j2951_rmsse_kmh": "km/h",
}


def _driving_record(n_cycles: float, stop=StopCode.SOC_THRESHOLD, extras=None):
    """Cycles of CYCLE_V, measured 0.5 km/h fast while moving; 100 kW driving, -40 kW braking."""
    n = int(round(n_cycles * CYCLE_S / DT))
    t = np.arange(n) * DT
    cycle_index = np.floor(t / CYCLE_S + 1e-9)
    cycle_time = t - cycle_index * CYCLE_S
    trace = np.interp(cycle_time, CYCLE_T, CYCLE_V)
    driving = (cycle_time >= 2.0) & (cycle_time < 15.0)
    braking = (cycle_time >= 15.0) & (cycle_time < 18.0)
    power = np.where(driving, 100_000.0, np.where(braking, -40_000.0, 0.0))
    soc = 1.0 - np.cumsum(power) * DT / 3.6e6 / 200.0  # 200 kWh battery
    return make_record(
        n,
        stop=stop,
        cycles_completed=int(n_cycles),
        extras=extras,
        cycle_index=cycle_index,
        cycle_time_s=cycle_time,
        demand_speed_kmh=trace,
        meas_speed_kmh=np.where(trace > 0, trace + 0.5, 0.0),
        dc_power_w=power,
        dc_voltage_v=620.0,
        dc_current_a=power / 620.0,
        soc=soc,
        winding_temp_c=40.0 + t / 10.0,
        inverter_temp_c=35.0,
    )


def test_whole_run_metrics_by_hand():
    m = compute_metrics(_driving_record(3))
    for key, unit in KEYS_FROM_THE_BRIEF.items():
        assert isinstance(m[key], Metric) and m[key].unit == unit, key
    # per cycle: 100 kW * 13 s out, 40 kW * 3 s in; trace distance 10 m/s * (2.5 + 8 + 1.5) s
    out_kwh, in_kwh, trace_km = 3 * 1.3e6 / 3.6e6, 3 * 1.2e5 / 3.6e6, 3 * 0.120
    assert m["dc_energy_out_kwh"].value == pytest.approx(out_kwh)
    assert m["dc_energy_in_kwh"].value == pytest.approx(in_kwh)
    assert m["regen_share_pct"].value == pytest.approx(100 * 1.2 / 13.0)
    assert m["trace_distance_km"].value == pytest.approx(trace_km, rel=1e-4)
    assert m["consumption_kwh_per_100km"].value == pytest.approx(
        100 * (out_kwh - in_kwh) / trace_km, rel=1e-4)
    assert "DC side" in m["consumption_kwh_per_100km"].description
    assert m["cycles_completed"].value == 3.0
    drop_pct = 100 * (1.3e6 - 1.2e5) / 3.6e6 / 200.0
    assert m["soc_drop_per_cycle_pct"].value == pytest.approx(drop_pct)
    assert m["range_km"].value == pytest.approx(m["distance_km"].value)  # threshold reached
    assert m["cycles_to_threshold"].value == pytest.approx(80.0 / drop_pct)
    # moving 16 s of 20 (both edges of the ramps included): error 0.5 km/h while moving
    assert m["speed_max_error_kmh"].value == pytest.approx(0.5)
    assert m["band_share_pct"].value == 100.0 and m["band_excursions"].value == 0.0
    assert m["peak_winding_temp_c"].value == pytest.approx(40.0 + (3 * 2000 - 1) * DT / 10.0)
    assert m["peak_discharge_current_a"].value == pytest.approx(100_000.0 / 620.0)
    assert m["peak_charge_current_a"].value == pytest.approx(40_000.0 / 620.0)
    assert m["j2951_dr_pct"].value > 0.0  # the bench drove a little further
    assert "torque_t90_ms" not in m


def test_range_is_extrapolated_when_stopped_by_cycle_count():
    m = compute_metrics(_driving_record(2, stop=StopCode.MAX_CYCLES))
    soc_used = 2 * (1.3e6 - 1.2e5) / 3.6e6 / 200.0
    assert m["range_km"].value == pytest.approx(m["distance_km"].value * 0.8 / soc_used)
    assert "extrapolated" in m["range_km"].description


def test_torque_step_adds_response_keys():
    t = np.arange(100) * DT
    cmd = np.where(t >= 0.2 - 1e-9, 1000.0, 0.0)
    meas = np.where(t >= 0.25 - 1e-9, 1000.0, 0.0)  # a pure 50 ms delay
    step = {"time_s": t, "cmd_torque_nm": cmd, "meas_torque_nm": meas}
    m = compute_metrics(_driving_record(1, extras={"torque_step": step}))
    # the jump from 0 to 1000 N*m happens between 0.24 and 0.25 s: 90 % at 49 ms
    assert m["torque_t90_ms"].value == pytest.approx(49.0)
    assert m["torque_t90_ms"].unit == "ms"
    assert m["torque_t10_ms"].value == pytest.approx(41.0)


@pytest.mark.parametrize("n_rows", [0, 1, 3, 150])
def test_early_stopped_record_does_not_crash_or_warn(n_rows):
    rec = _driving_record(n_rows * DT / CYCLE_S, stop=StopCode.INTERRUPTED)
    assert rec.n_steps == n_rows
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = compute_metrics(rec)
    assert set(KEYS_FROM_THE_BRIEF) <= set(m)
    assert m["cycles_completed"].value == 0.0
    assert math.isnan(m["soc_drop_per_cycle_pct"].value)
    why = "no whole cycle was driven" if n_rows else "no samples recorded"
    assert f"not available: {why}" in m["soc_drop_per_cycle_pct"].description
    for metric in m.values():
        assert isinstance(metric.value, float)
        if math.isnan(metric.value):
            assert "not available" in metric.description
    if n_rows:
        assert m["duration_s"].value == pytest.approx(n_rows * DT)
        assert m["band_share_pct"].value == 100.0


def test_weighted_consumption_key_when_segments_are_given():
    segments = [("first", 0.0, 10.0), ("second", 10.0, 20.0)]
    m = compute_metrics(_driving_record(2), segments=segments,
                        segment_weights={"first": 0.25, "second": 0.75})
    # first half: 100 kW for 8 s over 25 m (ramp) + 30 m (cruise)
    # second half: 100 kW for 5 s - 40 kW for 3 s over 50 m (cruise) + 15 m (braking)
    ec_first = 100 * (100_000 * 8 / 3.6e6) / 0.055
    ec_second = 100 * ((100_000 * 5 - 40_000 * 3) / 3.6e6) / 0.065
    got = m["weighted_consumption_kwh_per_100km"]
    assert got.unit == "kWh/100 km"
    assert got.value == pytest.approx(0.25 * ec_first + 0.75 * ec_second, rel=1e-3)
    assert "weighted_consumption_kwh_per_100km" not in compute_metrics(_driving_record(1))
