"""Each built-in check type against a synthetic record whose figures are known by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from checks_synth import context, params, record, steady, table2_reference, with_setup

from edtest.checks.registry import Reference, run_check
from edtest.record import StopCode


# --- cycle following ---------------------------------------------------------------------------
def band_record() -> object:
    meas = np.full(10_000, 30.0)
    meas[5000:5200] = 33.0  # 2.0 s at 33 km/h: 1 km/h above the +2 km/h band
    return steady(demand_speed_kmh=30.0, meas_speed_kmh=meas)


def test_cycle_band_share_and_excursions() -> None:
    ctx = context(band_record())
    res = run_check(params("cycle_band", min_share_pct=99.0), ctx)
    assert not res.passed and res.measured == pytest.approx(98.0)  # 200 of 10 000 outside
    assert res.unit == "%" and res.limit == ">= 99"
    assert res.details["excursions"] == 1 and res.details["longest_excursion_s"] == pytest.approx(2.0)
    assert res.message.startswith("cycle_band: time inside +/-2 km/h, +/-1 s band 98 % "
                                  "(limit >= 99 %): FAIL")
    too_long = run_check(params("cycle_band", min_share_pct=97.0, max_excursion_s=1.0), ctx)
    assert not too_long.passed and "1 excursion(s) longer than 1 s" in too_long.message
    assert run_check(params("cycle_band", min_share_pct=97.0, max_excursion_s=3.0,
                            max_excursions=1), ctx).passed
    wider = run_check(params("cycle_band", min_share_pct=99.0, band_kmh=3.5), ctx)
    assert wider.passed and wider.measured == 100.0


def test_speed_rms() -> None:
    ctx = context(steady(meas_speed_kmh=36.5))  # +0.5 km/h everywhere
    res = run_check(params("speed_rms", max_kmh=0.4), ctx)
    assert not res.passed and res.measured == pytest.approx(0.5)
    assert res.message.startswith("speed_rms: RMS speed error 0.5 km/h (limit <= 0.4 km/h): FAIL")
    assert run_check(params("speed_rms", max_kmh=0.6), ctx).passed


def test_j2951_distance_rating_of_a_trace_driven_1_percent_fast() -> None:
    n = 20_000
    trace = 40.0 + 20.0 * np.sin(np.arange(n) * 0.01 * 2 * math.pi / 40.0)  # 20..60 km/h
    ctx = context(steady(n, demand_speed_kmh=trace, meas_speed_kmh=1.01 * trace))
    res = run_check(params("j2951", limit_pct=0.5, indices=["DR"]), ctx)
    assert not res.passed and res.measured == pytest.approx(1.0, abs=1e-6)  # DR = +1 %
    assert res.details["indices"]["DR"]["value_pct"] == pytest.approx(1.0, abs=1e-6)
    exact = context(steady(n, demand_speed_kmh=trace, meas_speed_kmh=trace))
    ok = run_check(params("j2951", limit_pct=0.5, limits_pct={"IWR": [-2.0, 4.0]},
                          max_rmsse_kmh=0.8), exact)
    assert ok.passed and ok.measured == pytest.approx(0.0, abs=1e-9)


def test_j2951_needs_some_limit() -> None:
    with pytest.raises(Exception, match="give limit_pct, limits_pct or max_rmsse_kmh"):
        params("j2951")


# --- energy -----------------------------------------------------------------------------------
def test_energy_consumption_dc_side() -> None:
    # 100 kW for 100 s = 2.778 kWh over 1 km of trace (36 km/h) = 277.8 kWh/100 km
    ctx = context(steady())
    res = run_check(params("energy_consumption", max_kwh_per_100km=250.0), ctx)
    assert not res.passed and res.measured == pytest.approx(100_000 * 100 / 3.6e6 * 100)
    assert res.unit == "kWh/100 km" and "DC side" in res.message
    assert run_check(params("energy_consumption", max_kwh_per_100km=300.0), ctx).passed


def test_range_measured_at_the_threshold() -> None:
    rec = steady()
    rec.stop.code = StopCode.SOC_THRESHOLD
    res = run_check(params("range", min_km=0.5), context(rec))
    assert res.passed and res.measured == pytest.approx(1.0) and "measured" in res.message


def test_range_extrapolated_is_judged_only_when_allowed() -> None:
    ctx = context(steady())  # SOC 1.0 -> 0.99 over 1 km; 80 % usable -> 80 km
    strict = run_check(params("range", min_km=50.0), ctx)
    assert not strict.passed and strict.measured == pytest.approx(80.0)
    assert "not measured, so not judged" in strict.message
    assert run_check(params("range", min_km=50.0, allow_extrapolated=True), ctx).passed


def test_cwtvc_weighted_consumption() -> None:
    dt, n = 0.5, 3601  # 0 .. 1800 s of one C-WTVC at a constant 36 km/h
    t = np.arange(n) * dt
    power = np.where(t < 900, 10_000.0, np.where(t < 1381, 20_000.0, 30_000.0))
    rec = record(n, dt, setup=with_setup(cycle="C-WTVC"), cycle_time_s=t, demand_speed_kmh=36.0,
                 meas_speed_kmh=36.0, dc_power_w=power)
    # EC_i = P / v: 27.78, 55.56, 83.33 kWh/100 km; weights 0.1 / 0.3 / 0.6 -> 69.44
    ctx = context(rec, Reference(vehicle_class="truck_gvw_over_25000kg"))
    res = run_check(params("cwtvc_weighted_consumption", max_kwh_per_100km=69.0), ctx)
    assert not res.passed and res.measured == pytest.approx(69.444, abs=0.01)
    assert "NOT confirmed" in res.message
    assert [s["name"] for s in res.details["segments"]] == ["urban", "rural", "motorway"]
    assert run_check(params("cwtvc_weighted_consumption", max_kwh_per_100km=70.0), ctx).passed


# --- efficiency at operating points -----------------------------------------------------------
def efficiency_record() -> object:
    n = 10_000
    torque = np.where(np.arange(n) < n // 2, 1000.0, -1000.0)
    mech_w = torque * 1500.0 * 2 * math.pi / 60.0  # 157.08 kW
    dc_w = np.where(torque > 0, mech_w / 0.90, mech_w * 0.85)  # motoring 90 %, regen 85 %
    return steady(n, meas_speed_rpm=1500.0, meas_torque_nm=torque, dc_power_w=dc_w)


def test_efficiency_points_against_the_road_test() -> None:
    ctx = context(efficiency_record(), table2_reference())
    res = run_check(params("efficiency_points", tolerance_pct=2.5), ctx)
    rows = {r["point"]: r for r in res.details["rows"]}
    assert rows["motoring"]["bench_pct"] == pytest.approx(90.0)
    assert rows["motoring"]["deviation_pct"] == pytest.approx(-2.0)  # bench - road test
    assert rows["regen"]["bench_pct"] == pytest.approx(85.0)
    assert rows["regen"]["deviation_pct"] == pytest.approx(-3.0)
    assert not res.passed and res.measured == pytest.approx(3.0)
    assert rows["motoring"]["passed"] and not rows["regen"]["passed"]
    assert run_check(params("efficiency_points", tolerance_pct=3.5), ctx).passed


def test_efficiency_point_never_visited_fails_with_the_reason() -> None:
    rec = steady(meas_speed_rpm=1500.0, meas_torque_nm=1000.0, dc_power_w=200_000.0)
    res = run_check(params("efficiency_points", tolerance_pct=50.0, points=["regen"]),
                    context(rec, table2_reference()))
    assert not res.passed and "never visited" in res.message


# --- dynamics -----------------------------------------------------------------------------------
def step_extras() -> dict:
    t = np.arange(100) * 0.01
    cmd = np.where(t >= 0.1 - 1e-9, 1000.0, 0.0)
    meas = np.clip((t - 0.1) / 0.1, 0.0, 1.0) * 1000.0  # linear 0 -> 1000 N*m in 100 ms
    return {"torque_step": {"time_s": t, "cmd_torque_nm": cmd, "meas_torque_nm": meas}}


def test_torque_response_t90() -> None:
    ctx = context(steady(extras=step_extras()))
    res = run_check(params("torque_response", max_t90_ms=80.0), ctx)
    assert not res.passed and res.measured == pytest.approx(90.0, abs=1e-6)  # 90 % at +90 ms
    assert res.message.startswith("torque_response: torque step t90 90 ms (limit <= 80 ms): FAIL")
    assert run_check(params("torque_response", max_t90_ms=100.0), ctx).passed


def test_torque_response_of_the_eds_takes_the_bench_dead_time_out() -> None:
    # the linear ramp starts at once: t10 10 ms, t90 90 ms; a first-order reading of it gives
    # the EDS t90 (90 - 10) ln 10 / ln 9 = 83.84 ms and a dead time of 6.16 ms
    ctx = context(steady(extras=step_extras()))
    res = run_check(params("torque_response", max_t90_ms=80.0, of="eds"), ctx)
    assert not res.passed and res.measured == pytest.approx(80.0 * math.log(10) / math.log(9))
    assert res.message.startswith("torque_response: EDS torque t90 (the bench's dead time taken "
                                  "out) 83.84 ms (limit <= 80 ms): FAIL")
    assert "bench t90 90 ms = dead time 6.164 ms + EDS t90 83.84 ms" in res.message
    assert run_check(params("torque_response", max_t90_ms=85.0, of="eds"), ctx).passed


def test_torque_response_without_a_step_fails_saying_so() -> None:
    res = run_check(params("torque_response", max_t90_ms=100.0), context(steady()))
    assert not res.passed and "no torque step" in res.message


def test_torque_fluctuation_of_a_sine_ripple() -> None:
    n = 10_000
    t = np.arange(n) * 0.01
    ripple = 500.0 + 10.0 * np.sin(2 * math.pi * 10.0 * t + 0.3)  # RMS 10/sqrt(2) = 7.07 N*m
    ctx = context(steady(cmd_torque_nm=500.0, meas_torque_nm=ripple))
    res = run_check(params("torque_fluctuation", max_rms_nm=5.0), ctx)
    assert not res.passed and res.measured == pytest.approx(10 / math.sqrt(2), rel=0.03)
    assert res.details["peak_to_peak_nm"] == pytest.approx(20.0, rel=0.03)
    assert run_check(params("torque_fluctuation", max_rms_nm=10.0, max_peak_to_peak_nm=25.0),
                     ctx).passed
    assert not run_check(params("torque_fluctuation", max_peak_to_peak_nm=15.0), ctx).passed


# --- limits -----------------------------------------------------------------------------------
def test_temperature_peaks() -> None:
    ctx = context(steady())  # winding 40 -> 70 degC, inverter 55 degC
    hot = run_check(params("temperature", name="winding", part="winding", max_c=65.0), ctx)
    assert not hot.passed and hot.measured == pytest.approx(70.0)
    assert hot.message == "winding: peak winding temperature 70 degC (limit <= 65 degC): FAIL"
    assert run_check(params("temperature", part="inverter", max_c=60.0), ctx).passed


def test_battery_current_defaults_to_the_battery_limits() -> None:
    current = np.full(10_000, 160.0)
    current[10] = -120.0
    ctx = context(steady(dc_current_a=current))
    res = run_check(params("battery_current"), ctx)  # I_max 600 A, charge 400 A (defaults)
    assert res.passed and res.measured == 160.0 and res.limit == "<= 600"
    assert res.details["peak_charge_a"] == 120.0 and res.details["max_charge_a"] == 400.0
    assert not run_check(params("battery_current", max_charge_a=100.0), ctx).passed


def test_dc_voltage_window() -> None:
    volts = np.full(10_000, 625.0)
    assert run_check(params("dc_voltage"), context(steady(dc_voltage_v=volts))).passed
    volts[500] = 480.0
    res = run_check(params("dc_voltage"), context(steady(dc_voltage_v=volts)))
    assert not res.passed and res.measured == 480.0 and res.limit == "500 .. 700"


# --- an aborted run -----------------------------------------------------------------------------
def test_aborted_run_fails_checks_that_need_a_completed_run() -> None:
    ctx = context(steady(stop=StopCode.LIMIT_CURRENT))
    res = run_check(params("energy_consumption", max_kwh_per_100km=1000.0), ctx)
    assert not res.passed and math.isnan(res.measured)
    assert res.message == ("energy_consumption: not evaluated: the run was aborted (over-current "
                           "limit: 702.4 A > 650.0 A at t = 81.2 s, at t = 100.0 s) and this check "
                           "needs a completed run: FAIL")
    # limit checks judge what was recorded, aborted or not
    assert run_check(params("temperature", part="winding", max_c=160.0), ctx).passed
