"""The report's parts with hand-computed values: decimation, formatting, plan identity, rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from report_synth import synthetic_record

from edtest.checks.result import CheckResult
from edtest.constants import RPM_PER_RADPS
from edtest.metrics import Metric
from edtest.metrics.band import tolerance_band
from edtest.metrics.tracking import tracking_error
from edtest.params import EdsParams
from edtest.record import StopCode, StopReason
from edtest.report.cyclestats import cycle_stats
from edtest.report.decimate import (
    band_buckets,
    busiest_window,
    coarsen_envelope,
    envelope_indices,
    minmax_envelope,
)
from edtest.report.effmap import (
    envelope_outline,
    load_map,
    operating_grid,
    peak_map_efficiency_pct,
    peak_measured_efficiency_pct,
    torque_envelope,
)
from edtest.report.formatting import fmt_num, fmt_unit, safe_filename
from edtest.report.identity import overall_verdict, resolve_plan, sha256_of, stop_info
from edtest.report.results import metric_groups, metric_row, table2_rows
from edtest.signals import (
    COL_DC_CURRENT_A,
    COL_DC_VOLTAGE_V,
    COL_DEMAND_SPEED_KMH,
    COL_MEAS_SPEED_KMH,
    COL_SOC,
)


# --- decimation ---------------------------------------------------------------------------
def test_envelope_keeps_a_one_sample_spike() -> None:
    t = np.arange(1_000_000) * 0.01
    y = np.zeros(t.size)
    y[123_457] = 7.0
    y[654_321] = -3.0
    te, ye = minmax_envelope(t, y, n_buckets=1000)
    assert te.size <= 2 * 1000 + 2
    assert ye.max() == 7.0 and ye.min() == -3.0
    assert te[np.argmax(ye)] == pytest.approx(1234.57)
    assert np.all(np.diff(te) > 0)  # time order kept
    assert te[0] == 0.0 and te[-1] == t[-1]


def test_envelope_leaves_short_input_alone() -> None:
    t = np.arange(10.0)
    te, ye = minmax_envelope(t, t * 2, n_buckets=100)
    np.testing.assert_array_equal(te, t)
    np.testing.assert_array_equal(ye, t * 2)


def test_envelope_marks_all_nan_buckets_as_gaps() -> None:
    y = np.ones(10_000)
    y[5_000:5_100] = np.nan  # one whole bucket of 100 samples
    _, ye = minmax_envelope(np.arange(y.size), y, n_buckets=100)
    assert np.isnan(ye).sum() == 1 and np.nanmax(ye) == 1.0  # one NaN point breaks the line


def test_envelope_of_all_columns_at_once_matches_one_by_one() -> None:
    rng = np.random.default_rng(3)
    data = rng.normal(size=(100_003, 5))  # a tail bucket too
    idx = envelope_indices(data, n_buckets=300)
    for c in range(5):
        _, y1 = minmax_envelope(np.arange(data.shape[0]), data[:, c], n_buckets=300)
        col = idx[:, c]
        y_multi = data[col[np.concatenate([[True], np.diff(col) > 0])], c]
        np.testing.assert_array_equal(y_multi, y1)
        assert data[col, c].max() == data[:, c].max() and data[col, c].min() == data[:, c].min()


def _envelope_reference(data: np.ndarray, n_buckets: int) -> np.ndarray:
    """envelope_indices bucket by bucket with numpy's argmin/argmax (the definition)."""
    n, k = data.shape
    size = -(-n // n_buckets)
    parts = [np.zeros((1, k), np.int64)]
    for a in range(0, n, size):
        lo, hi = data[a:a + size].argmin(axis=0) + a, data[a:a + size].argmax(axis=0) + a
        parts.append(np.stack([np.minimum(lo, hi), np.maximum(lo, hi)]))
    return np.concatenate(parts + [np.full((1, k), n - 1)])


def test_compiled_envelope_is_numpys_argmin_argmax_per_bucket() -> None:
    rng = np.random.default_rng(1)
    data = rng.integers(0, 4, size=(100_003, 6)).astype(float)  # ties everywhere, a tail bucket
    data[500:700, 2] = np.nan  # whole buckets of NaN and a single NaN: gaps at the first NaN
    data[1234, 3] = np.nan
    data[-5:, 4] = np.inf
    data[:300, 5] = -np.inf
    for n_buckets in (7, 300, 1000):
        ref = _envelope_reference(data, n_buckets)
        np.testing.assert_array_equal(envelope_indices(data, n_buckets), ref)
        np.testing.assert_array_equal(envelope_indices(data, n_buckets, [5, 1, 3]),
                                      ref[:, [5, 1, 3]])


def test_whole_run_envelope_keeps_every_peak_of_the_record() -> None:
    """The static figures' envelope (coarsened from the interactive one) still holds each
    channel's largest and smallest sample, a one-sample spike included."""
    rec = synthetic_record(2, 0.05)
    rec.data[12_345, COL_DC_VOLTAGE_V] = 1e4  # a one-sample spike on the DC voltage
    rec.data[23_456, COL_DC_CURRENT_A] = -1e4  # and a dip on the DC current
    cols = [COL_DC_VOLTAGE_V, COL_DC_CURRENT_A, COL_SOC]
    fine = envelope_indices(rec.data, 200 * 6, cols)
    coarse = coarsen_envelope(rec.data, fine, cols, 6)
    assert coarse.shape[0] <= 2 * 200 + 4
    for k, c in enumerate(cols):
        for idx in (fine[:, k], coarse[:, k]):
            assert rec.data[idx, c].max() == rec.data[:, c].max()
            assert rec.data[idx, c].min() == rec.data[:, c].min()
            assert np.all(np.diff(idx) >= 0)  # time order kept


def test_run_speed_rms_from_the_cycle_pass_is_the_whole_run_rms() -> None:
    rec = synthetic_record(3, 0.1)
    expected = tracking_error(rec.data[:, COL_MEAS_SPEED_KMH], rec.data[:, COL_DEMAND_SPEED_KMH])
    assert cycle_stats(rec).run_speed_rms_kmh == pytest.approx(expected.rms, rel=1e-12)


def test_cycle_band_share_is_the_metrics_tolerance_band() -> None:
    """The per-cycle pass builds the band on the fly: the same samples inside as
    edtest.metrics.band.tolerance_band over the whole record gives."""
    rec = synthetic_record(3, 0.05, noise_kmh=1.5, seed=4)  # samples leave the band
    d = rec.data
    lower, upper = tolerance_band(np.ascontiguousarray(d[:, COL_DEMAND_SPEED_KMH]), rec.dt_s,
                                  2.0, 1.0)
    inside = (lower <= d[:, COL_MEAS_SPEED_KMH]) & (d[:, COL_MEAS_SPEED_KMH] <= upper)
    st = cycle_stats(rec)
    expected = [inside[a:b].mean() * 100.0 for a, b in zip(st.start, st.stop, strict=True)]
    assert 0.0 < min(expected) < 100.0
    np.testing.assert_allclose(st.band_share_pct, expected, rtol=1e-12)


def test_envelope_outline_has_the_corners_and_follows_the_hyperbolas() -> None:
    eds = EdsParams()
    n, t_max, t_min = envelope_outline(eds)
    dense_n, dense_max, dense_min = torque_envelope(eds, 20_001)
    corner = RPM_PER_RADPS * eds.max_power_w / eds.max_torque_nm
    assert n[0] == 0.0 and n[-1] == eds.max_speed_rpm and n.size < 60
    assert np.any(np.isclose(n, corner, rtol=1e-12, atol=0.0))  # the corner itself is a vertex
    assert t_max[0] == eds.max_torque_nm and t_min[0] == -eds.max_regen_torque_nm
    for drawn, exact in ((t_max, dense_max), (t_min, dense_min)):
        np.testing.assert_allclose(np.interp(dense_n, n, drawn), exact, rtol=1e-3)


def test_drawn_envelope_keeps_its_motoring_limit_at_the_maximum_speed() -> None:
    eds = EdsParams()
    n, t_max, t_min = torque_envelope(eds, 3)  # 0, 1750, 3500 rpm
    w = n / RPM_PER_RADPS
    assert n.tolist() == [0.0, 1750.0, 3500.0]
    assert t_max[0] == 2500.0 and t_min[0] == -2000.0
    np.testing.assert_array_equal(t_max[1:], 250_000.0 / w[1:])  # the figure's edge: not 0
    np.testing.assert_array_equal(t_min[1:], -200_000.0 / w[1:])


def test_band_buckets_never_narrow_the_band() -> None:
    t = np.arange(10_000) * 0.01
    lower = np.sin(t)
    upper = lower + 4.0
    tb, lo, hi = band_buckets(t, lower, upper, n_buckets=50)
    idx = np.searchsorted(tb, t, side="right") - 1
    assert np.all(lo[idx] <= lower + 1e-12) and np.all(hi[idx] >= upper - 1e-12)


def test_busiest_window_finds_the_ramp() -> None:
    t = np.arange(0.0, 300.0, 0.1)
    v = np.where((t > 200) & (t < 230), (t - 200) * 2.0, 0.0)  # 0 -> 60 km/h ramp at 200 s
    t0, t1 = busiest_window(t, v, 60.0, start_s=0.0, end_s=300.0)
    assert t1 - t0 == 60.0
    assert t0 <= 200.0 and t1 >= 230.0


# --- formatting ---------------------------------------------------------------------------
def test_numbers_and_units_for_print() -> None:
    assert [fmt_num(x) for x in (12000.0, 0.008, 94.2, -0.5, 118.2345, 3, None, math.nan)] == \
        ["12000", "0.008", "94.2", "-0.5", "118.2", "3", "–", "–"]
    assert fmt_num(0.4, signed=True) == "+0.4"
    assert fmt_unit("N*m") == "N·m" and fmt_unit("degC") == "°C" and fmt_unit("1") == "–"
    assert fmt_unit("kWh/100 km") == "kWh/100 km"
    assert safe_filename("../etc/pass wd") == "etc_pass_wd"


# --- identity -------------------------------------------------------------------------------
def test_plan_copy_prefers_the_bytes_that_match_the_run_hash(tmp_path: Path) -> None:
    run_text = "title: as run\r\n"
    path = tmp_path / "p.yaml"
    path.write_bytes(run_text.encode())
    meta = {"plan_sha256": sha256_of(run_text.encode())}
    plan = resolve_plan(meta, path, "title: as run\n")  # text lost its CR: file bytes win
    assert plan.content == run_text.encode() and plan.warning == "" and plan.name == "p.yaml"
    path.write_text("title: edited after the run\n")
    plan = resolve_plan(meta, path, run_text)  # file edited since: the run's text wins
    assert plan.content == run_text.encode() and plan.warning == ""
    plan = resolve_plan(meta, path, None)  # neither matches: say so
    assert "SHA-256 at run time" in plan.warning


def test_overall_verdict_and_stop_line() -> None:
    ok = CheckResult("a", "t", True, 1.0, "<= 2", "x", "")
    bad = CheckResult("b", "t", False, 3.0, "<= 2", "x", "")
    rec = synthetic_record(1, 1.0)
    assert overall_verdict(rec, [ok]) == "PASS"
    assert overall_verdict(rec, [ok, bad]) == "FAIL"
    assert overall_verdict(rec, []) == "NO CHECKS"
    rec.stop = StopReason(StopCode.COMM_TIMEOUT, "no feedback for 0.15 s > 0.10 s", 12.0, 0)
    assert overall_verdict(rec, [ok]) == "ABORTED"
    info = stop_info(rec)
    assert info["line"] == "feedback lost (timeout): no feedback for 0.15 s > 0.10 s"
    assert info["aborted"] and info["cycle_number"] == 1


# --- rows -----------------------------------------------------------------------------------
def test_table2_rows_from_the_efficiency_points_check() -> None:
    rows = [{"point": "lsht", "label": "Low Speed, High Torque", "mode": "motoring",
             "speed_rpm": [300.0, 900.0], "torque_nm": [1500.0, 2500.0], "bench_pct": 92.5,
             "road_test_pct": 93.0, "deviation_pct": -0.5, "time_s": 120.0, "passed": True,
             "reason": ""},
            {"point": "regen", "label": "Regenerative Braking", "bench_pct": math.nan,
             "road_test_pct": 87.9, "deviation_pct": math.nan, "passed": False,
             "reason": "operating region never visited"}]
    result = CheckResult("table2", "efficiency_points", False, math.nan, "<= 2", "%", "",
                         details={"rows": rows, "source": "paper Table 2", "tolerance_pct": 2.0})
    out = table2_rows([result])
    assert [r["point"] for r in out] == ["Low Speed, High Torque", "Regenerative Braking"]
    assert out[0]["bench_pct"] == 92.5 and out[0]["road_pct"] == 93.0
    assert out[0]["deviation_pp"] == -0.5 and out[0]["tolerance_pp"] == 2.0
    assert out[0]["speed_rpm"] == [300.0, 900.0] and out[0]["source"] == "paper Table 2"
    assert out[1]["passed"] is False and math.isnan(out[1]["bench_pct"])


def test_table2_computes_a_missing_deviation_and_reads_fractions() -> None:
    result = CheckResult("t", "efficiency_points", True, 0.0, "", "%", "",
                         details={"points": {"p": {"bench": 0.925, "road_test": 0.93}}})
    (row,) = table2_rows([result])
    assert row["bench_pct"] == pytest.approx(92.5)
    assert row["deviation_pp"] == pytest.approx(-0.5)


def test_every_metric_lands_in_exactly_one_group() -> None:
    keys = ["consumption_kwh_per_100km", "regen_share_pct", "j2951_er_pct", "speed_rms_kmh",
            "band_share_pct", "torque_t90_ms", "peak_winding_temp_c", "max_speed_rpm",
            "min_dc_voltage_v", "torque_rms_nm", "duration_s", "soc_final", "range_km"]
    groups = metric_groups({k: Metric(1.0, "1", k) for k in keys})
    placed = [r["key"] for g in groups.values() for r in g["rows"]]
    assert sorted(placed) == sorted(keys)
    where = {r["key"]: g for g, v in groups.items() for r in v["rows"]}
    assert where["max_speed_rpm"] == "thermal" and where["speed_rms_kmh"] == "tracking"
    assert where["torque_t90_ms"] == "dynamics" and where["j2951_er_pct"] == "j2951"
    assert where["duration_s"] == "other"
    assert groups["energy"]["rows"][0]["key"] == "consumption_kwh_per_100km"


def test_soc_fractions_print_in_percent() -> None:
    row = metric_row("soc_final", Metric(0.2013, "1", "SOC at the last sample"))
    assert row["value"] == pytest.approx(20.13) and row["unit"] == "%"


# --- efficiency map and operating grid -------------------------------------------------------
def test_operating_grid_and_measured_peak_by_hand() -> None:
    eds = EdsParams(max_speed_rpm=1000.0, max_torque_nm=100.0, max_regen_torque_nm=100.0)
    # two motoring cells: (150 rpm, 50 N*m) at 90 % and (650 rpm, 50 N*m) at 80 %; one regen
    speed = np.array([150.0, 150.0, 650.0, 650.0, 650.0])
    torque = np.array([50.0, 50.0, 50.0, 50.0, -50.0])
    mech = torque * speed * 2 * np.pi / 60
    dc = np.where(torque > 0, mech / np.array([0.9, 0.9, 0.8, 0.8, 1.0]), mech * 0.85)
    grid = operating_grid(speed, torque, dc, 0.5, eds, n_speed=10, n_torque=4)
    assert grid.time_s.sum() == pytest.approx(2.5)
    assert grid.time_s[1, 3] == pytest.approx(1.0) and grid.time_s[6, 3] == pytest.approx(1.0)
    assert grid.time_s[6, 1] == pytest.approx(0.5)
    assert peak_measured_efficiency_pct(grid) == pytest.approx(90.0)
    # a cell below 1 % of the motoring DC energy does not count
    assert peak_measured_efficiency_pct(grid, min_energy_share=0.5) == pytest.approx(80.0)


def test_map_is_read_with_the_eds_loader(tmp_path: Path) -> None:
    long_csv = tmp_path / "long.csv"
    long_csv.write_text("# map\nspeed_rpm,torque_nm,efficiency\n0,-10,0.8\n0,10,0.85\n"
                        "100,-10,0.9\n100,10,0.95\n")
    g, reason = load_map(EdsParams(efficiency_map_file=str(long_csv), peak_efficiency=None))
    assert reason == "" and g is not None
    np.testing.assert_array_equal(g.speed_rpm, [0, 100])
    np.testing.assert_array_equal(g.torque_nm, [-10, 10])
    np.testing.assert_array_equal(g.efficiency, [[0.8, 0.85], [0.9, 0.95]])
    op = operating_grid(np.array([50.0]), np.array([5.0]), np.array([1.0]), 1.0,
                        EdsParams(max_speed_rpm=200.0, max_torque_nm=20.0,
                                  max_regen_torque_nm=20.0), n_speed=2, n_torque=2)
    # the visited cell (0-100 rpm, 0-20 N*m) holds only the map point (0 rpm, 10 N*m) -> 85 %
    assert peak_map_efficiency_pct(g, op) == pytest.approx(85.0)
    percent = tmp_path / "percent.csv"  # the EDS loader takes fractions only: reported, not fatal
    percent.write_text("speed_rpm,torque_nm,efficiency\n0,-10,80\n0,10,85\n100,-10,90\n100,10,95\n")
    g, reason = load_map(EdsParams(efficiency_map_file=str(percent)))
    assert g is None and "efficiency" in reason


def test_default_map_loads_and_a_missing_one_is_reported() -> None:
    grid, reason = load_map(EdsParams())
    assert reason == "" and grid is not None
    assert 0.9 < float(np.nanmax(grid.efficiency)) <= 1.0
    grid, reason = load_map(EdsParams(efficiency_map_file="data/eds/no_such_map.csv"))
    assert grid is None and "no_such_map.csv" in reason
