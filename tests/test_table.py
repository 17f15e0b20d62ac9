"""Channel files: a streamed run's record on disk, indexed like the array it stands for."""

import numpy as np
import pytest

from edtest.signals import COL_SOC, COL_TIME_S, N_CHANNELS
from edtest.table import CACHED_CHANNELS, ChannelWriter

F32 = [np.dtype(np.float64) if c == COL_TIME_S else np.dtype(np.float32) for c in range(N_CHANNELS)]


@pytest.fixture
def rows():
    rng = np.random.default_rng(7)
    data = rng.normal(size=(1000, N_CHANNELS)) * 1000.0
    data[:, COL_TIME_S] = np.arange(1000) * 0.01 + 30_000.0  # float32 would round this to 2 ms
    return data


def files_of(rows, tmp_path, dtypes=F32, blocks=(0, 300, 301, 1000)):
    w = ChannelWriter(tmp_path, dtypes)
    for a, b in zip(blocks[:-1], blocks[1:], strict=True):
        w.append_columns([rows[a:b, c] for c in range(N_CHANNELS)])
    return w.finish()


def stored(rows):
    """What the files hold: float32 but the time base."""
    out = rows.astype(np.float32).astype(np.float64)
    out[:, COL_TIME_S] = rows[:, COL_TIME_S]
    return out


def test_channel_files_index_like_the_array(rows, tmp_path):
    f, want = files_of(rows, tmp_path), stored(rows)
    assert f.shape == want.shape and len(f) == 1000 and f.ndim == 2
    for c in range(N_CHANNELS):
        assert np.array_equal(f[:, c], want[:, c])
    assert f[-1, COL_SOC] == want[-1, COL_SOC]
    assert np.array_equal(f[10:20, 3], want[10:20, 3])
    assert np.array_equal(f[250:310], want[250:310])  # a block across two appends
    idx = np.array([0, 5, 999, 5])
    assert np.array_equal(f[idx, 4], want[idx, 4])
    assert np.array_equal(f[7], want[7])
    assert np.array_equal(np.asarray(f), want)


def test_time_base_is_exact_the_rest_float32(rows, tmp_path):
    f = files_of(rows, tmp_path)
    assert np.array_equal(f[:, COL_TIME_S], rows[:, COL_TIME_S])
    assert not np.array_equal(f[:, 5], rows[:, 5])
    np.testing.assert_allclose(f[:, 5], rows[:, 5], rtol=6e-8)


def test_full_precision_is_bit_for_bit(rows, tmp_path):
    f = files_of(rows, tmp_path, dtypes=[np.dtype(np.float64)] * N_CHANNELS)
    assert np.array_equal(np.asarray(f), rows)


def test_a_channel_is_read_only_and_only_a_few_are_kept(rows, tmp_path):
    f = files_of(rows, tmp_path)
    col = f.column(2)
    with pytest.raises(ValueError):
        f[:, 2][0] = 1.0  # a reader cannot change the record
    assert f.column(2) is col  # kept for the next reader
    for c in range(3, 3 + CACHED_CHANNELS):
        f.column(c)
    assert f.column(2) is not col  # dropped: a few channels in memory, never the run


def test_truncate_and_head_drop_rows(rows, tmp_path):
    w = ChannelWriter(tmp_path, F32)
    w.append_columns([rows[:, c] for c in range(N_CHANNELS)])
    w.truncate(400)  # a resumed segment starts here
    w.append_columns([rows[:100, c] for c in range(N_CHANNELS)])
    f = w.finish()
    want = stored(np.concatenate([rows[:400], rows[:100]]))
    assert np.array_equal(np.asarray(f), want)
    assert np.array_equal(np.asarray(f.head(450)), want[:450])


def test_the_files_leave_nothing_in_the_folder(rows, tmp_path):
    f = files_of(rows, tmp_path)
    assert list(tmp_path.iterdir()) == []  # anonymous: a crash leaves no scratch behind
    assert len({b.offset for b in f._blocks}) == 3  # one file, a block per append
    f.close()


def test_a_channel_is_converted_a_block_at_a_time_to_the_same_values(rows, tmp_path, monkeypatch):
    import edtest.table as table

    want = stored(rows)
    monkeypatch.setattr(table, "CONVERT_ROWS", 7)  # blocks that cross the appends at 300, 301
    f = files_of(rows, tmp_path)
    for c in range(N_CHANNELS):
        got = f.column(c)
        assert got.dtype == np.float64 and np.array_equal(got, want[:, c])


def test_rows_by_index_are_read_a_block_at_a_time(rows, tmp_path, monkeypatch):
    import edtest.table as table

    want = stored(rows)
    monkeypatch.setattr(table, "CONVERT_ROWS", 64)
    f = files_of(rows, tmp_path)
    idx = np.array([999, 0, 5, 300, 5, -1, 64, 63, 128])  # unsorted, repeated, negative
    for c in (COL_TIME_S, 4):
        assert np.array_equal(f[idx, c], want[idx, c])
    assert np.array_equal(f[idx.reshape(3, 3), 4], want[idx.reshape(3, 3), 4])
    assert f[np.zeros(0, dtype=np.int64), 4].shape == (0,)
    with pytest.raises(IndexError):
        f[np.array([1000]), 4]
