"""Synthetic run records, metrics and check results for the report tests (no runner needed).

The record follows the CCBC trace with a fixed 30 ms speed lag and 50 ms torque lag, road-load
torque from the paper's equation, DC power through a constant 92 % efficiency, and SOC by
energy, so every channel has a plausible shape and known values.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from edtest.checks.result import CheckResult
from edtest.constants import AERO_KMH_CONSTANT, KMH_PER_MPS, RPM_M_TO_KMH, J_PER_WH, rpm_to_radps
from edtest.metrics import Metric
from edtest.params import TestSetup, Termination
from edtest.record import RunRecord, StopCode, StopReason
from edtest.signals import (
    COL_CMD_SPEED_RPM, COL_CMD_TORQUE_NM, COL_CYCLE_INDEX, COL_CYCLE_TIME_S, COL_DC_CURRENT_A,
    COL_DC_POWER_W, COL_DC_VOLTAGE_V, COL_DEMAND_SPEED_KMH, COL_DEMAND_SPEED_RPM,
    COL_DEMAND_TORQUE_NM, COL_INVERTER_TEMP_C, COL_MEAS_SPEED_KMH, COL_MEAS_SPEED_RPM,
    COL_MEAS_TORQUE_NM, COL_OCV_V, COL_SOC, COL_STATUS_BITS, COL_TIME_S, COL_WINDING_TEMP_C,
    N_CHANNELS,
)

REPO = Path(__file__).resolve().parents[2]
CCBC_CSV = REPO / "cycles" / "CCBC.csv"
EFFICIENCY = 0.92


def ccbc_trace() -> tuple[np.ndarray, np.ndarray]:
    data = np.loadtxt(CCBC_CSV, delimiter=",", skiprows=1)
    return data[:, 0], data[:, 1]


def synthetic_record(
    n_cycles: int = 2, dt_s: float = 0.1, *, setup: TestSetup | None = None,
    stop: StopReason | None = None, meta: dict | None = None, speed_lag_steps: int = 3,
    torque_lag_steps: int = 5, noise_kmh: float = 0.05, seed: int = 0,
) -> RunRecord:
    """A record of ``n_cycles`` CCBC cycles at ``dt_s``."""
    setup = setup or TestSetup(termination=Termination(max_cycles=n_cycles))
    v, e, b = setup.vehicle, setup.eds, setup.battery
    t_cyc, v_cyc = ccbc_trace()
    tc = np.arange(0.0, t_cyc[-1] + dt_s / 2, dt_s)
    vc = np.interp(tc, t_cyc, v_cyc)
    n_per = tc.size
    n = n_per * n_cycles
    rng = np.random.default_rng(seed)
    d = np.zeros((n, N_CHANNELS))
    time_s = np.arange(n) * dt_s
    dem = np.tile(vc, n_cycles)
    d[:, COL_TIME_S] = time_s
    d[:, COL_CYCLE_INDEX] = np.repeat(np.arange(n_cycles), n_per)
    d[:, COL_CYCLE_TIME_S] = np.tile(tc, n_cycles)
    d[:, COL_DEMAND_SPEED_KMH] = dem
    accel = np.append(np.diff(dem), 0.0) / KMH_PER_MPS / dt_s
    m = v.mass_kg
    force = (m * v.gravity_mps2 * v.rolling_resistance
             + v.drag_coefficient * v.frontal_area_m2 * dem ** 2 / AERO_KMH_CONSTANT
             + v.rotating_mass_factor * m * accel)
    force = np.where(dem > 0.0, force, 0.0)
    torque = np.where(force >= 0, force * v.wheel_radius_m / (v.final_drive_ratio * v.driveline_efficiency),
                      force * v.wheel_radius_m * v.driveline_efficiency / v.final_drive_ratio)
    torque = np.clip(torque, -e.max_regen_torque_nm, e.max_torque_nm)
    rpm = dem * v.final_drive_ratio / (RPM_M_TO_KMH * v.wheel_radius_m)
    d[:, COL_DEMAND_SPEED_RPM] = rpm
    d[:, COL_DEMAND_TORQUE_NM] = torque
    d[:, COL_CMD_SPEED_RPM] = rpm
    d[:, COL_CMD_TORQUE_NM] = torque
    meas_kmh = np.maximum(0.0, np.roll(dem, speed_lag_steps) + rng.normal(0, noise_kmh, n))
    meas_kmh[:speed_lag_steps] = 0.0
    d[:, COL_MEAS_SPEED_KMH] = meas_kmh
    d[:, COL_MEAS_SPEED_RPM] = meas_kmh * v.final_drive_ratio / (RPM_M_TO_KMH * v.wheel_radius_m)
    meas_t = np.roll(torque, torque_lag_steps)
    meas_t[:torque_lag_steps] = 0.0
    d[:, COL_MEAS_TORQUE_NM] = meas_t
    mech_w = meas_t * rpm_to_radps(d[:, COL_MEAS_SPEED_RPM])
    dc_w = np.where(mech_w > 0, mech_w / EFFICIENCY, mech_w * EFFICIENCY) + 800.0
    soc = b.initial_soc - np.cumsum(dc_w) * dt_s / (b.capacity_wh * J_PER_WH)
    ocv = np.interp(soc, b.ocv_soc, b.ocv_v)
    # terminal power U*I = P_dc with U = OCV - I*R: I = (OCV - sqrt(OCV^2 - 4 R P)) / (2 R)
    r = b.resistance_ohm
    current = (ocv - np.sqrt(ocv * ocv - 4.0 * r * dc_w)) / (2.0 * r)
    volt = ocv - current * r
    d[:, COL_DC_POWER_W] = volt * current
    d[:, COL_DC_CURRENT_A] = current
    d[:, COL_DC_VOLTAGE_V] = volt
    d[:, COL_SOC] = soc
    d[:, COL_OCV_V] = ocv
    d[:, COL_WINDING_TEMP_C] = 40.0 + 30.0 * (1 - np.exp(-time_s / 1500.0))
    d[:, COL_INVERTER_TEMP_C] = 40.0 + 12.0 * (1 - np.exp(-time_s / 900.0))
    d[:, COL_STATUS_BITS] = 0.0
    stop = stop or StopReason(StopCode.MAX_CYCLES, f"cycle count reached: {n_cycles} cycles",
                              float(time_s[-1]), n_cycles - 1)
    base_meta = {
        "plan_name": "ccbc_bus", "edtest_version": "0.1.0", "bench_kind": "sim",
        "bench_description": "SimBench (numba plant model)", "cycle_name": "CCBC",
        "cycle_source": "GB/T 19754 China city bus cycle", "cycle_sha256": "ab" * 32,
        "started_utc": "2025-01-02T03:04:05+00:00", "wall_s": 1.25, "title": "CCBC bus",
        "lab": "Bench lab 3", "operator": "J. Tester", "notes": "synthetic record",
    }
    base_meta.update(meta or {})
    return RunRecord(setup=setup, data=d, dt_s=dt_s, stop=stop, cycles_completed=n_cycles,
                     meta=base_meta, extras={})


def synthetic_metrics() -> dict[str, Metric]:
    return {
        "speed_rms_kmh": Metric(0.412, "km/h", "speed tracking error, RMS"),
        "band_share_pct": Metric(99.87, "%", "share of samples inside the tolerance band"),
        "consumption_kwh_per_100km": Metric(118.23, "kWh/100 km", "net DC energy per 100 km"),
        "regen_share_pct": Metric(21.4, "%", "regenerated / drawn DC energy"),
        "cycles_completed": Metric(2, "1", "whole cycles driven"),
        "distance_km": Metric(11.79, "km", "distance driven"),
        "soc_final": Metric(0.9647, "1", "SOC at the end"),
        "soc_drop_per_cycle_pct": Metric(1.765, "%", "mean SOC drop per cycle"),
        "range_km": Metric(267.5, "km", "distance to the SOC threshold"),
        "peak_winding_temp_c": Metric(71.3, "degC", "highest winding temperature"),
        "torque_t90_ms": Metric(58.0, "ms", "torque step t90"),
        "j2951_er_pct": Metric(0.81, "%", "energy rating"),
        "j2951_rmsse_kmh": Metric(0.39, "km/h", "RMS speed error (J2951)"),
    }


def synthetic_results() -> list[CheckResult]:
    rows = [
        {"point": "low_speed_high_torque", "label": "Low Speed, High Torque", "bench_pct": 92.5,
         "road_pct": 93.0, "deviation_pp": -0.5, "tolerance_pp": 2.0, "passed": True,
         "speed_rpm": (300.0, 900.0), "torque_nm": (1500.0, 2500.0)},
        {"point": "medium_speed_medium_torque", "label": "Medium Speed, Medium Torque",
         "bench_pct": 94.2, "road_pct": 94.8, "deviation_pp": -0.6, "tolerance_pp": 2.0,
         "passed": True},
        {"point": "high_speed_low_torque", "label": "High Speed, Low Torque", "bench_pct": 91.8,
         "road_pct": 92.5, "deviation_pp": -0.7, "tolerance_pp": 2.0, "passed": True},
        {"point": "regen", "label": "Regenerative Braking", "bench_pct": 88.3, "road_pct": 87.9,
         "deviation_pp": 0.4, "tolerance_pp": 2.0, "passed": True},
    ]
    return [
        CheckResult("energy_consumption", "energy_consumption", True, 118.23, "<= 130.0",
                    "kWh/100 km", "energy_consumption: 118.2 kWh/100 km <= 130.0: pass"),
        CheckResult("speed_band", "speed_band", False, 99.87, ">= 99.9", "%",
                    "speed_band: 99.87 % >= 99.9 %: fail"),
        CheckResult("road_test_table2", "efficiency_points", True, 0.7, "|dev| <= 2.0", "pp",
                    "efficiency_points: max |deviation| 0.7 pp <= 2.0 pp: pass",
                    details={"rows": rows}),
    ]


def assert_as_stored(got: np.ndarray, ran: np.ndarray, name: str) -> None:
    """``got`` (read from a data file) is channel ``name`` of ``ran`` as a run folder stores it
    in float32: on the channel's storage grid within half a step (edtest.signals), or, without
    a grid, equal to float32's 24-bit mantissa."""
    from edtest.signals import CHANNEL_INDEX, QUANTA

    q = QUANTA[CHANNEL_INDEX[name]]
    assert got.dtype == np.float32, name
    if not q:
        np.testing.assert_allclose(got, ran, rtol=6e-8, atol=1e-30, err_msg=name)
        return
    steps = got.astype(np.float64) / q
    assert np.array_equal(steps, np.round(steps)), f"{name}: off its {q} grid"
    bound = q / 2 + 6e-8 * np.abs(ran)
    assert np.all(np.abs(got - ran) <= bound), f"{name}: more than half a step from the run"
