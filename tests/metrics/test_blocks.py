"""Metrics judged a block of rows at a time (the band, the torque fluctuation) give the
whole-array result."""

from __future__ import annotations

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.metrics.band import band_following, band_in_blocks, speed_band
from edtest.metrics.dynamics import fluctuation_in_blocks, torque_fluctuation
from edtest.signals import COL_DEMAND_SPEED_KMH, COL_MEAS_SPEED_KMH, COL_TIME_S, N_CHANNELS
from edtest.table import ChannelWriter

DT = 0.01


def _trace_and_measured(n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A trace with ramps and a measured speed that leaves the band often, for long and short
    stretches (some across any block boundary), with NaN and negative noise at standstill."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    trace = np.clip(40.0 * np.sin(t / 7.0) + 10.0, 0.0, None)
    measured = trace + rng.normal(0.0, 0.3, n)
    for start in rng.integers(0, n - 400, 40):
        measured[start:start + rng.integers(1, 400)] += rng.choice([-6.0, 6.0])
    measured[rng.integers(0, n, 5)] = np.nan
    return t, measured, trace


def _same(a, b) -> None:
    assert a.share_pct == b.share_pct and a.n_samples == b.n_samples
    for name in ("start_s", "duration_s", "max_beyond_band_kmh", "max_error_kmh"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name


@pytest.mark.parametrize("block_rows", [1, 7, 100, 1_000, 4_099])
def test_blocks_of_any_size_give_the_whole_array_result(block_rows):
    t, measured, trace = _trace_and_measured(20_000)
    whole = band_in_blocks(lambda a, b: (t[a:b], measured[a:b], trace[a:b]), t.size, DT,
                           block_rows=t.size)
    blocked = band_in_blocks(lambda a, b: (t[a:b], measured[a:b], trace[a:b]), t.size, DT,
                             block_rows=block_rows)
    assert whole.count > 20 and 0.0 < whole.share_pct < 100.0  # the case is not trivial
    _same(blocked, whole)


def test_an_excursion_across_a_block_boundary_is_one_excursion():
    n = 3_000
    t, trace = np.arange(n) * DT, np.full(n, 30.0)
    measured = trace.copy()
    measured[950:1_060] = 40.0  # 110 samples out, across the boundary at 1,000
    measured[1_000] = 45.0  # the largest distance beyond the band is in the second block
    r = band_in_blocks(lambda a, b: (t[a:b], measured[a:b], trace[a:b]), n, DT, block_rows=1_000)
    assert r.count == 1
    assert r.start_s[0] == pytest.approx(9.5) and r.duration_s[0] == pytest.approx(1.1)
    assert r.max_beyond_band_kmh[0] == pytest.approx(13.0) and r.max_error_kmh[0] == 15.0


def test_the_window_reaches_across_a_block_boundary():
    """A trace step just after a block's end widens the band before it, as over the whole run."""
    n = 2_000
    t = np.arange(n) * DT
    trace = np.where(np.arange(n) >= 1_050, 50.0, 30.0)
    measured = trace.copy()
    measured[900:1_050] = 47.0  # from 950 on inside: the band's upper edge sees the 50 ahead
    r = band_in_blocks(lambda a, b: (t[a:b], measured[a:b], trace[a:b]), n, DT, block_rows=1_000)
    _same(r, band_following(t, measured, trace, DT))
    # 900..949 outside; a block that did not read on past its end would judge 950..999 outside
    assert r.count == 1
    assert r.start_s[0] == pytest.approx(9.0) and r.duration_s[0] == pytest.approx(0.5)


def test_a_streamed_record_is_judged_from_its_channel_files(tmp_path, monkeypatch):
    import edtest.metrics.band as band

    t, measured, trace = _trace_and_measured(12_345)
    rows = np.zeros((t.size, N_CHANNELS))
    rows[:, COL_TIME_S], rows[:, COL_MEAS_SPEED_KMH], rows[:, COL_DEMAND_SPEED_KMH] = \
        t, measured, trace
    writer = ChannelWriter(tmp_path, [np.dtype(np.float64)] * N_CHANNELS)
    for a in range(0, t.size, 5_000):
        writer.append_columns([rows[a:a + 5_000, c] for c in range(N_CHANNELS)])
    record = make_record(t.size, DT)
    record.data = writer.finish()
    monkeypatch.setattr(band, "BLOCK_ROWS", 1_000)
    _same(speed_band(record), band_following(t, measured, trace, DT))


def _torque_steps(n: int, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """A stepped torque command (steady stretches of 0.2-3 s) and a measured torque with ripple
    and noise."""
    rng = np.random.default_rng(seed)
    cmd = np.repeat(rng.uniform(-400.0, 600.0, n // 50), rng.integers(20, 300, n // 50))[:n]
    t = np.arange(cmd.size) * DT
    meas = cmd + 8.0 * np.sin(2 * np.pi * 7.0 * t) + rng.normal(0.0, 2.0, cmd.size)
    return cmd, meas


@pytest.mark.parametrize("block_rows", [13, 1_000, 4_099])
def test_the_torque_fluctuation_in_blocks_is_the_whole_arrays(block_rows):
    cmd, meas = _torque_steps(30_000)
    n = cmd.size
    whole = fluctuation_in_blocks(lambda a, b: (cmd[a:b], meas[a:b]), n, DT, block_rows=n)
    blocked = fluctuation_in_blocks(lambda a, b: (cmd[a:b], meas[a:b]), n, DT,
                                    block_rows=block_rows)
    assert whole.n_samples > 1_000 and whole.rms_nm > 5.0  # steady stretches were found
    assert blocked.n_samples == whole.n_samples and blocked.steady_time_s == whole.steady_time_s
    # the moving mean's running sum starts at each block: the last bits may differ
    assert blocked.rms_nm == pytest.approx(whole.rms_nm, rel=1e-12)
    assert blocked.peak_to_peak_nm == pytest.approx(whole.peak_to_peak_nm, rel=1e-12)
    assert torque_fluctuation(cmd, meas, DT).n_samples == whole.n_samples


def test_the_torque_fluctuation_keeps_the_record_ends_out():
    """The half windows at the record's two ends are never steady, whatever the blocks."""
    n = 5_000
    cmd = np.full(n, 100.0)
    meas = cmd + np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    half = 25  # window_samples(0.25 s, 0.01 s) = 51 samples; 25 either side
    for rows in (7, 100, n):
        r = fluctuation_in_blocks(lambda a, b: (cmd[a:b], meas[a:b]), n, DT, block_rows=rows)
        assert r.n_samples == n - 2 * half


def test_the_j2951_resampling_in_blocks_is_numpys_interp(monkeypatch):
    import importlib

    j2951 = importlib.import_module("edtest.metrics.j2951")  # the package exports a j2951()
    rng = np.random.default_rng(11)
    xp = np.cumsum(rng.uniform(0.001, 0.02, 50_000))  # uneven steps
    fp = rng.normal(size=xp.size)
    x = np.arange(xp[0] - 0.3, xp[-1] + 0.3, 0.1)  # beyond both ends too: clamped
    x = np.concatenate([x, xp[1_000:1_010]])  # points exactly on samples
    x.sort()
    for points in (1, 7, 1_000, x.size):
        monkeypatch.setattr(j2951, "INTERP_POINTS", points)
        got = j2951._interp_in_blocks(x, xp.size,
                                      lambda t, side: int(np.searchsorted(xp, t, side=side)),
                                      lambda lo, hi: (xp[lo:hi], fp[lo:hi]))
        assert np.array_equal(got, np.interp(x, xp, fp))


def test_j2951_of_a_streamed_record_reads_stretches_and_gives_the_arrays_result(tmp_path,
                                                                                monkeypatch):
    import importlib

    j2951 = importlib.import_module("edtest.metrics.j2951")
    t, measured, trace = _trace_and_measured(12_345)
    measured = np.nan_to_num(measured)
    rows = np.zeros((t.size, N_CHANNELS))
    rows[:, COL_TIME_S], rows[:, COL_MEAS_SPEED_KMH], rows[:, COL_DEMAND_SPEED_KMH] = \
        t + 1_000.0, measured, trace
    writer = ChannelWriter(tmp_path, [np.dtype(np.float64)] * N_CHANNELS)
    for a in range(0, t.size, 5_000):
        writer.append_columns([rows[a:a + 5_000, c] for c in range(N_CHANNELS)])
    files = writer.finish()
    for v in (1_000.0, 1_000.005, 1_050.0, 1_123.44, 999.0, 2_000.0):  # between, on, outside
        for side in ("left", "right"):
            assert files.searchsorted(COL_TIME_S, v, side) == \
                np.searchsorted(rows[:, COL_TIME_S], v, side=side)
    record = make_record(t.size, DT)
    record.data = files
    monkeypatch.setattr(j2951, "INTERP_POINTS", 1_000)
    for col, values in ((COL_MEAS_SPEED_KMH, measured), (COL_DEMAND_SPEED_KMH, trace)):
        assert np.array_equal(j2951.process_speed_of(record, col),
                              j2951.process_speed(rows[:, COL_TIME_S], values))


def _kinetic_reference(w: np.ndarray, inside: np.ndarray) -> float:
    """Sum over the region's stretches of w_last^2 - w_first^2, over the whole arrays."""
    edges = np.diff(inside.astype(np.int8), prepend=np.int8(0), append=np.int8(0))
    first, last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return float(np.sum(w[last] ** 2 - w[first] ** 2))


@pytest.mark.parametrize("block_rows", [1, 2, 7, 1_000])
def test_region_stretches_across_blocks_count_once(block_rows):
    from edtest.metrics.efficiency import _Stretches

    rng = np.random.default_rng(2)
    w = rng.uniform(50.0, 300.0, 5_003)
    inside = rng.random(w.size) < 0.7  # many stretches, some across every boundary
    inside[-3:] = True  # one still open at the end
    s = _Stretches()
    for a in range(0, w.size, block_rows):
        s.add(inside[a:a + block_rows], w[a:a + block_rows])
    assert s.w2_gain() == pytest.approx(_kinetic_reference(w, inside), rel=1e-9)


def test_region_efficiency_in_blocks_is_the_whole_arrays(monkeypatch):
    import importlib

    eff = importlib.import_module("edtest.metrics.efficiency")
    rng = np.random.default_rng(4)
    n = 20_000
    speed = rng.uniform(0.0, 3_000.0, n).cumsum() % 3_000.0
    torque = rng.uniform(-800.0, 1_200.0, n)
    dc = torque * speed / 9.549 * rng.uniform(1.02, 1.15, n)
    args = (0.01, (500.0, 2_500.0), (100.0, 1_000.0), 0.7)
    whole = eff.region_in_blocks(lambda a, b: (speed[a:b], torque[a:b], dc[a:b]), n, *args)
    monkeypatch.setattr(eff, "BLOCK_ROWS", 333)
    blocked = eff.region_in_blocks(lambda a, b: (speed[a:b], torque[a:b], dc[a:b]), n, *args)
    assert whole.n_samples > 1_000 and blocked.n_samples == whole.n_samples
    assert blocked.efficiency_pct == pytest.approx(whole.efficiency_pct, rel=1e-12)
