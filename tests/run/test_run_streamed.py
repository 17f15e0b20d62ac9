"""A run that streams to its folder holds one chunk in memory; its record is the folder's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from edtest.bench.sim import SimBench
from edtest.params import TestSetup
from edtest.record import StopCode
from edtest.run.loop import StreamedRecording
from edtest.run.runner import run_test
from edtest.run.stream import RunStream, read_recording
from edtest.signals import COL_TIME_S, N_CHANNELS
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
    want = np.asarray(memory.data).astype(np.float32).astype(np.float64)
    want[:, COL_TIME_S] = memory.data[:, COL_TIME_S]  # the time base is stored in float64
    assert np.array_equal(np.asarray(streamed.data), want)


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
