"""DC energy, consumption, regenerated share, SOC per cycle, range, C-WTVC weighting."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.errors import InputError
from edtest.metrics.energy import (
    consumption_kwh_per_100km,
    dc_energy,
    distance_km,
    range_to_threshold,
    soc_per_cycle,
)
from edtest.metrics.segments import weighted_consumption, weighted_consumption_of
from edtest.record import StopCode

DT = 0.01


def test_constant_100_kw_for_36_s_is_1_kwh_out():
    e = dc_energy(np.full(3600, 100_000.0), DT)
    assert e.out_kwh == pytest.approx(1.0, rel=1e-12)
    assert e.in_kwh == 0.0
    assert e.regen_share_pct == 0.0


def test_regen_share_and_net_energy():
    # 100 kW for 36 s out, then 50 kW for 36 s back in
    power = np.concatenate((np.full(3600, 100_000.0), np.full(3600, -50_000.0)))
    e = dc_energy(power, DT)
    assert e.out_kwh == pytest.approx(1.0)
    assert e.in_kwh == pytest.approx(0.5)
    assert e.net_kwh == pytest.approx(0.5)
    assert e.regen_share_pct == pytest.approx(50.0)


def test_regen_share_is_nan_when_nothing_went_out():
    assert np.isnan(dc_energy(np.zeros(10), DT).regen_share_pct)


def test_distance_and_consumption_use_the_trace_distance():
    # 36 km/h for 100 s = 1 km; 0.5 kWh net -> 50 kWh/100 km
    assert distance_km(np.full(10_000, 36.0), DT) == pytest.approx(1.0)
    assert consumption_kwh_per_100km(0.5, 1.0) == pytest.approx(50.0)
    assert np.isnan(consumption_kwh_per_100km(0.5, 0.0))


def _three_cycle_soc() -> tuple[np.ndarray, np.ndarray]:
    soc = np.concatenate(
        (
            np.linspace(1.0, 0.95, 1000),  # cycle 0: 5 points
            np.linspace(0.95, 0.92, 1001)[1:],  # cycle 1: 3 points
            np.linspace(0.92, 0.91, 501)[1:],  # cycle 2, partial
        )
    )
    cycle_index = np.repeat([0.0, 1.0, 2.0], [1000, 1000, 500])
    return soc, cycle_index


def test_soc_drop_per_whole_cycle_from_the_cycle_boundaries():
    soc, idx = _three_cycle_soc()
    s = soc_per_cycle(soc, idx, cycles_completed=2)
    assert s.drops_pct == pytest.approx([5.0, 3.0])
    assert s.mean_drop_pct == pytest.approx(4.0)
    assert s.soc_start == 1.0 and s.soc_final == pytest.approx(0.91)


def test_soc_drop_without_a_whole_cycle_is_nan_with_a_reason():
    s = soc_per_cycle(np.linspace(1.0, 0.99, 300), np.zeros(300), cycles_completed=0)
    assert np.isnan(s.mean_drop_pct)
    assert "no whole cycle" in s.reason


def test_range_is_extrapolated_in_soc_when_the_threshold_was_not_reached():
    soc, idx = _three_cycle_soc()
    s = soc_per_cycle(soc, idx, 2)
    r = range_to_threshold(0.25, s, 0.20, StopCode.MAX_TIME)
    # 0.25 km used 9 SOC points; 80 points are usable to 20 %
    assert r.range_km == pytest.approx(0.25 * 0.80 / 0.09)
    assert not r.reached
    assert r.cycles_to_threshold == pytest.approx(80.0 / 4.0)


def test_range_is_the_driven_distance_when_the_threshold_stopped_the_run():
    soc, idx = _three_cycle_soc()
    r = range_to_threshold(123.4, soc_per_cycle(soc, idx, 2), 0.20, StopCode.SOC_THRESHOLD)
    assert r.reached and r.range_km == 123.4


def test_range_is_nan_when_soc_never_fell():
    s = soc_per_cycle(np.full(100, 0.8), np.zeros(100), 0)
    r = range_to_threshold(1.0, s, 0.2, StopCode.INTERRUPTED)
    assert np.isnan(r.range_km) and "did not fall" in r.reason


SEGMENTS = [("urban", 0.0, 10.0), ("rural", 10.0, 20.0)]
WEIGHTS = {"urban": 0.3, "rural": 0.7}


def _two_segment_arrays(n_cycles: float):
    n = int(round(n_cycles * 2000))
    t = np.arange(n) * DT
    cycle_time = np.mod(t + 1e-9, 20.0) - 1e-9
    urban = cycle_time < 10.0
    power = np.where(urban, 100_000.0, 50_000.0)
    speed = np.where(urban, 36.0, 72.0)
    return cycle_time, power, speed


def test_cwtvc_weighted_consumption_by_hand():
    # urban: 100 kW * 10 s = 0.27778 kWh over 0.1 km -> 277.78 kWh/100 km
    # rural:  50 kW * 10 s = 0.13889 kWh over 0.2 km ->  69.44 kWh/100 km
    ec_u = 100_000.0 * 10.0 / 3.6e6 / 0.1 * 100.0
    ec_r = 50_000.0 * 10.0 / 3.6e6 / 0.2 * 100.0
    for n_cycles in (1, 3):
        w = weighted_consumption(*_two_segment_arrays(n_cycles), DT, SEGMENTS, WEIGHTS)
        assert w.segments[0].consumption_kwh_per_100km == pytest.approx(ec_u)
        assert w.segments[1].consumption_kwh_per_100km == pytest.approx(ec_r)
        assert w.value_kwh_per_100km == pytest.approx(0.3 * ec_u + 0.7 * ec_r)


def test_cwtvc_on_a_record_accepts_segment_objects():
    from collections import namedtuple

    seg = namedtuple("Segment", "name start_s end_s")
    cycle_time, power, speed = _two_segment_arrays(1)
    rec = make_record(2000, cycle_time_s=cycle_time, dc_power_w=power, demand_speed_kmh=speed)
    w = weighted_consumption_of(rec, [seg(*s) for s in SEGMENTS], WEIGHTS)
    assert w.value_kwh_per_100km == pytest.approx(131.9444444, rel=1e-8)


def test_cwtvc_segment_never_driven_gives_nan_with_reason():
    w = weighted_consumption(*_two_segment_arrays(0.4), DT, SEGMENTS, WEIGHTS)
    assert np.isnan(w.value_kwh_per_100km)
    assert "rural" in w.reason


def test_cwtvc_bad_weights_are_input_errors():
    arrays = _two_segment_arrays(1)
    with pytest.raises(InputError, match="missing \\['rural'\\]"):
        weighted_consumption(*arrays, DT, SEGMENTS, {"urban": 1.0})
    with pytest.raises(InputError, match="sum to 1"):
        weighted_consumption(*arrays, DT, SEGMENTS, {"urban": 0.5, "rural": 0.6})


def test_dc_energy_without_regeneration_is_plus_zero_and_a_nan_gives_none():
    # masked sums: no negative sample must read "regen 0.0 %", never "-0.0 %"
    e = dc_energy(np.array([1000.0, 2000.0, 0.0]), 3.6)
    assert e.out_kwh == pytest.approx(3000.0 * 3.6 / 3.6e6)
    assert e.in_kwh == 0.0 and np.copysign(1.0, e.in_kwh) == 1.0
    e = dc_energy(np.array([1000.0, np.nan, -500.0]), 1.0)  # a NaN is never counted as 0
    assert np.isnan(e.out_kwh) and np.isnan(e.in_kwh)
    e = dc_energy(np.array([1000.0, -500.0, -1500.0]), 3.6)
    assert e.in_kwh == pytest.approx(2000.0 * 3.6 / 3.6e6)
