"""A run that streams to its folder holds one chunk in memory; its record is the folder's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from stream_reader import read_recording

from edtest.bench.sim import SimBench
from edtest.params import TestSetup
from edtest.record import StopCode
from edtest.run.loop import StreamedRecording
from edtest.run.runner import run_test
from edtest.run.stream import RunStream, stored
from edtest.signals import CHANNEL_INDEX, CHANNELS, COL_TIME_S, N_CHANNELS, QUANTA, quanta_of
from edtest.table import ChannelFiles


def _setup(cycles: int = 1) -> TestSetup:
    base = TestSetup()
    return replace(base, termination=replace(base.termination, max_cycles=cycles))


def test_streamed_recording_keeps_one_chunk() -> None:
    rec = StreamedRecording(chunk_rows=10, n_before=100)
    out = rec.reserve(10)
    out[:] = 1.0
    rec.commit(10)
    assert rec.n == 110 and not rec.kept
    out = rec.reserve(4)  # the same buffer again: the last chunk went to the sink
    out[:] = np.arange(4 * N_CHANNELS).reshape(4, N_CHANNELS)
    rec.commit(3)  # an interrupted chunk: 3 of its 4 rows recorded
    assert rec.n == 113 and np.array_equal(rec.last(3), out[:3])
    rec.reserve(25)  # a longer chunk than the buffer: it grows to that, no more
    assert rec.capacity == 113 + 25


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    """One cycle of the default setup in memory, and the same run streamed to a folder."""
    setup = _setup()
    with SimBench(setup) as bench:
        memory = run_test(setup, bench)
    folder = tmp_path_factory.mktemp("streamed")
    stream = RunStream(folder, setup.control.dt_s)
    with SimBench(setup) as bench:
        streamed = run_test(setup, bench, stream=stream)
    return memory, streamed, folder


def test_the_streamed_record_is_the_folders_bit_for_bit(both) -> None:
    _, streamed, folder = both
    assert isinstance(streamed.data, ChannelFiles)
    rows, whole = read_recording(folder)
    assert whole and np.array_equal(np.asarray(streamed.data), rows)


def test_the_streamed_record_is_the_run_in_its_storage_types(both) -> None:
    memory, streamed, _ = both
    assert streamed.stop.code == memory.stop.code == StopCode.MAX_CYCLES
    assert streamed.n_steps == memory.n_steps > 100_000
    ran, kept = np.asarray(memory.data), np.asarray(streamed.data)
    assert np.array_equal(kept[:, COL_TIME_S], ran[:, COL_TIME_S])  # the time base in float64
    quanta = quanta_of(streamed.meta)
    assert quanta == QUANTA  # the simulated bench reports as the shipped DBC does
    for i, (ch, q) in enumerate(zip(CHANNELS, quanta, strict=True)):
        if i == COL_TIME_S:
            continue
        if not q:  # float32 as it is
            assert np.array_equal(kept[:, i], ran[:, i].astype(np.float32)), ch.name
            continue
        # On the channel's grid, within half a step of what ran (plus float32's rounding).
        steps = kept[:, i] / q
        assert np.array_equal(steps, np.round(steps)), ch.name
        err = np.abs(kept[:, i] - ran[:, i])
        assert err.max() <= q / 2 + 6e-8 * np.abs(ran[:, i]).max(), ch.name


def test_the_storage_grid_keeps_nan_and_full_precision_keeps_every_bit() -> None:
    col = CHANNEL_INDEX["meas_torque_nm"]
    x = np.array([100.3, -0.03125, 0.0312, np.nan, np.inf, 1234.56789])
    q = QUANTA[col]
    assert q == 2.0**-4
    got = stored(x, col, np.dtype(np.float32))
    assert got.dtype == np.float32
    assert got[0] == np.float32(100.3125) and got[1] == 0.0 and got[2] == 0.0
    assert np.isnan(got[3]) and got[4] == np.inf
    assert abs(float(got[5]) - 1234.56789) <= q / 2
    assert np.array_equal(stored(x, col, np.dtype(np.float64)), x, equal_nan=True)
    soc = CHANNEL_INDEX["soc"]  # no grid: float32 as it is
    assert stored(np.array([0.123456789]), soc, np.dtype(np.float32))[0] == np.float32(0.123456789)


def test_a_failing_disk_stops_the_run_safely(tmp_path) -> None:
    setup = _setup(cycles=3)
    stream = RunStream(tmp_path, setup.control.dt_s)
    stream.error = OSError(28, "No space left on device")  # the writer's first failure
    with SimBench(setup) as bench:
        record = run_test(setup, bench, stream=stream)
    assert record.stop.code == StopCode.ERROR
    assert "the recording to disk failed (OSError: [Errno 28] No space left on device)" in \
        record.stop.message
    assert record.stop.time_s < 60.0  # at the first chunk, not after three cycles
    assert "No space left on device" in record.extras["stream_error"]
