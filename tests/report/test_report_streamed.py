"""The report's compiled passes read a streamed run's record (channel files) in blocks and give
exactly what one pass over the same rows in memory gives."""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest
from report_synth import synthetic_record

from edtest.report import cyclestats, decimate
from edtest.signals import (
    COL_DC_POWER_W,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
    COL_STATUS_BITS,
    N_CHANNELS,
)
from edtest.table import ChannelWriter


@pytest.fixture
def pair(tmp_path):
    """A 5-cycle record in memory (13 140 rows a cycle), and the same rows as channel files
    (float64, bit for bit)."""
    memory = synthetic_record(n_cycles=5, dt_s=0.1)
    data = np.array(memory.data)
    data[2000:2300, COL_STATUS_BITS] = 1.0  # a limited stretch, for the run's figures
    data[40000, COL_MEAS_TORQUE_NM] += 5000.0  # the run's largest torque error, in cycle 4
    data[4000, COL_DC_POWER_W] = np.nan  # a gap
    memory = replace(memory, data=data)
    w = ChannelWriter(tmp_path, [np.dtype(np.float64)] * N_CHANNELS)
    for a in range(0, data.shape[0], 3001):
        w.append_columns([data[a:a + 3001, c] for c in range(N_CHANNELS)])
    return memory, replace(memory, data=w.finish())


@pytest.mark.parametrize("block_rows", [2500, 30000])  # a cycle a block; two cycles a block
def test_per_cycle_figures_in_blocks_are_the_one_pass(pair, monkeypatch, block_rows):
    memory, streamed = pair
    monkeypatch.setattr(cyclestats, "BLOCK_ROWS", block_rows)
    one, blocks = cyclestats.cycle_stats(memory), cyclestats.cycle_stats(streamed)
    assert len(one) == 5
    for f in fields(one):
        a, b = getattr(one, f.name), getattr(blocks, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
        else:
            assert a == pytest.approx(b, nan_ok=True), f.name
    assert one.torque_note["limited_s"] == pytest.approx(30.0)
    assert one.torque_note["cycle"] == 4.0 and one.torque_note["max_nm"] > 5000.0


def test_envelope_in_blocks_is_the_one_pass(pair, monkeypatch):
    memory, streamed = pair
    monkeypatch.setattr(decimate, "BLOCK_ROWS", 700)  # blocks of whole buckets, a tail bucket
    cols = [COL_MEAS_SPEED_KMH, COL_MEAS_TORQUE_NM, COL_DC_POWER_W]
    for buckets in (97, 500):
        one = decimate.envelope_indices(memory.data, buckets, cols)
        np.testing.assert_array_equal(decimate.envelope_indices(streamed.data, buckets, cols),
                                      one)


def test_operating_grid_in_blocks_is_the_one_pass(pair, monkeypatch):
    from edtest.report import effmap
    from edtest.signals import COL_MEAS_SPEED_RPM

    memory, streamed = pair
    d = np.asarray(memory.data)
    one = effmap.operating_grid(d[:, COL_MEAS_SPEED_RPM], d[:, COL_MEAS_TORQUE_NM],
                                d[:, COL_DC_POWER_W], memory.dt_s, memory.setup.eds)
    monkeypatch.setattr(effmap, "BLOCK_ROWS", 4096)
    for rec in (memory, streamed):
        grid = effmap.operating_grid_of(rec)
        for name in ("time_s", "mech_j", "dc_j", "speed_edges_rpm", "torque_edges_nm"):
            np.testing.assert_array_equal(getattr(grid, name), getattr(one, name), err_msg=name)
