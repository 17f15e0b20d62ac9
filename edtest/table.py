"""A run's recorded channels on disk, in one file of column blocks, read a channel at a time.

A depletion run records millions of rows (the CCBC bus: 5.5 M steps x 20 channels, 0.88 GB of
float64). A run that streams to its folder does not keep them in memory: after the run the
streamed recording (:mod:`edtest.run.stream`) is unpacked, batch by batch, into one file of
column blocks (:class:`ChannelWriter`: per block, each channel's rows one after the other),
and the run record's ``data`` is a :class:`ChannelFiles` that reads a channel when asked
(44 MB of float64 for the CCBC run, about 20 ms from the page cache). Every
reader of a record (metrics, checks, figures, data files) takes channels one at a time, so the
memory a report needs is a few channels, not the run.

The file is an anonymous temporary file in the run folder (unlinked when created: nothing is
left behind by a crash, the disk space returns when the record is dropped, and a record holds
one file descriptor). Each channel is stored in the type the run folder stores it in (float32
for the sensors' channels, float64 for the time base; :func:`edtest.run.stream.stream_dtypes`)
and read back as float64, so the metrics of a run equal, bit for bit, those
``edtest report RUN_DIR`` computes from its folder.

``ChannelFiles`` indexes like the float64 [n_rows, N_CHANNELS] array it stands for:
``data[:, c]`` (a channel), ``data[rows, c]``, ``data[-1, c]``, ``data[a:b]`` (a block of rows,
every channel), ``data.shape``; ``numpy.asarray(data)`` gives the whole array (avoid it).
"""

from __future__ import annotations

import os
import tempfile
from collections import OrderedDict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from edtest.signals import N_CHANNELS

#: Channels read as float64 kept for re-use (each 44 MB for the CCBC run): the metrics read a
#: few channels several times in a row.
CACHED_CHANNELS = 1
#: Rows read in the stored type and converted to float64 at a time (4 MB of float32).
CONVERT_ROWS = 1 << 20


def _pread_into(fd: int, buf: np.ndarray, offset: int) -> None:
    """Fill ``buf`` from the file at byte ``offset`` (a short read is continued)."""
    view = buf.data.cast("B")
    done = 0
    while done < view.nbytes:
        got = os.preadv(fd, [view[done:]], offset + done)
        if got <= 0:
            raise OSError(f"channel file ends {view.nbytes - done} bytes early")
        done += got


@dataclass(frozen=True)
class _Block:
    """One appended block: at byte ``offset``, ``rows`` rows of each channel one after the
    other (channel c at offset + rows * sum of the item sizes before c); ``used`` of them
    count (fewer after a truncation)."""

    offset: int
    rows: int
    used: int


def _first_rows(blocks: list[_Block], n_rows: int) -> list[_Block]:
    """The blocks that hold the first ``n_rows`` rows, the last one cut to what counts."""
    kept, total = [], 0
    for blk in blocks:
        if total >= n_rows:
            break
        use = min(blk.used, n_rows - total)
        kept.append(_Block(blk.offset, blk.rows, use))
        total += use
    return kept


class ChannelWriter:
    """Appends rows to one anonymous file, a block of columns at a time; :meth:`finish` gives
    the reader.

    Parameters
    ----------
    directory
        Where the temporary file goes (the run folder: the same disk as the recording).
    dtypes
        Storage type of each channel (N_CHANNELS entries).
    """

    def __init__(self, directory: Path, dtypes: list[np.dtype]) -> None:
        if len(dtypes) != N_CHANNELS:
            raise ValueError(f"{len(dtypes)} storage types for {N_CHANNELS} channels")
        self.dtypes = [np.dtype(d) for d in dtypes]
        self._file: IO[bytes] = tempfile.TemporaryFile(dir=directory, prefix=".edtest-channels-")
        self._blocks: list[_Block] = []
        self._end = 0
        self.n_rows = 0

    def append_columns(self, columns: list[np.ndarray]) -> None:
        """Append one block given as a column per channel (equal lengths)."""
        n = len(columns[0]) if columns else 0
        if n == 0:
            return
        self._file.seek(self._end)
        for col, dt in zip(columns, self.dtypes, strict=True):
            self._file.write(np.ascontiguousarray(col, dtype=dt).tobytes())
        self._blocks.append(_Block(self._end, n, n))
        self._end = self._file.tell()
        self.n_rows += n

    def truncate(self, n_rows: int) -> None:
        """Keep the first ``n_rows`` rows (a resumed run drops what followed its last cycle)."""
        self._blocks = _first_rows(self._blocks, n_rows)
        self.n_rows = sum(b.used for b in self._blocks)

    def finish(self) -> ChannelFiles:
        """The reader of everything appended (the writer must not be used after)."""
        self._file.flush()
        return ChannelFiles(self._file, self.dtypes, self._blocks)


class ChannelFiles:
    """The recorded channels of a run on disk (one anonymous file), read on demand as float64.

    Build one with :class:`ChannelWriter`. See the module docstring for the indexing.
    """

    ndim = 2
    dtype = np.dtype(np.float64)

    def __init__(self, file: IO[bytes], dtypes: list[np.dtype], blocks: list[_Block]) -> None:
        self._file, self.dtypes, self._blocks = file, dtypes, blocks
        self._first = np.cumsum([0] + [b.used for b in blocks])  # first row of each block
        self.n_rows = int(self._first[-1])
        self._before = np.cumsum([0] + [d.itemsize for d in dtypes])  # bytes per row before c
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, channels), as the array it stands for."""
        return (self.n_rows, N_CHANNELS)

    def __len__(self) -> int:
        return self.n_rows

    def _read(self, col: int, start: int, stop: int) -> np.ndarray:
        dt = self.dtypes[col]
        out = np.empty(max(stop - start, 0), dtype=dt)
        if not out.size:
            return out
        fd = self._file.fileno()
        k = int(np.searchsorted(self._first, start, side="right")) - 1
        while k < len(self._blocks) and self._first[k] < stop:
            blk, first = self._blocks[k], int(self._first[k])
            a, b = max(start, first), min(stop, first + blk.used)
            channel_at = blk.offset + blk.rows * int(self._before[col])
            _pread_into(fd, out[a - start:b - start], channel_at + (a - first) * dt.itemsize)
            k += 1
        return out

    def raw(self, col: int, start: int, stop: int) -> np.ndarray:
        """Rows ``start:stop`` of channel ``col`` in its stored type (float32 for most: what the
        data files store; no float64 copy)."""
        start, stop, _ = slice(start, stop).indices(self.n_rows)
        return self._read(range(N_CHANNELS)[col], start, max(stop, start))

    def column(self, col: int) -> np.ndarray:
        """Channel ``col`` (:data:`edtest.signals.COL_*`) as float64 [n_rows] (do not modify it)."""
        col = range(N_CHANNELS)[col]
        hit = self._cache.get(col)
        if hit is not None:
            self._cache.move_to_end(col)
            return hit
        while self._cache and len(self._cache) >= CACHED_CHANNELS:  # before the read: the
            self._cache.popitem(last=False)  # channel it replaces is not held beside it
        out = self._read_float64(col)
        out.flags.writeable = False
        if CACHED_CHANNELS > 0:
            self._cache[col] = out
        return out

    def _read_float64(self, col: int) -> np.ndarray:
        """Channel ``col`` as a new float64 array, converted ``CONVERT_ROWS`` rows at a time
        (no whole-channel copy in the stored type beside it)."""
        if self.dtypes[col] == np.float64:
            return self._read(col, 0, self.n_rows)
        out = np.empty(self.n_rows, dtype=np.float64)
        for a in range(0, self.n_rows, CONVERT_ROWS):
            b = min(a + CONVERT_ROWS, self.n_rows)
            out[a:b] = self._read(col, a, b)
        return out

    def rows(self, start: int, stop: int, channels: Iterable[int] | None = None) -> np.ndarray:
        """Rows ``start:stop``, float64 [rows, N_CHANNELS] (a new array): every channel, or only
        ``channels`` read (the others NaN; a compiled pass that reads a few columns of the rows
        needs no more)."""
        start, stop, _ = slice(start, stop).indices(self.n_rows)
        shape = (max(stop - start, 0), N_CHANNELS)
        wanted = range(N_CHANNELS) if channels is None else sorted(set(channels))
        # column-major: each channel is written contiguously (a row-major block took twice as
        # long, every value a stride apart); its users index it by row and column alike
        out = np.empty(shape, order="F") if channels is None else np.full(shape, np.nan, order="F")
        for c in wanted:
            out[:, c] = self._read(c, start, max(stop, start))
        return out

    def __getitem__(self, key: Any) -> np.ndarray:
        if isinstance(key, tuple):
            rows, col = key
            if isinstance(col, (int, np.integer)):
                if isinstance(rows, (int, np.integer)):
                    i = range(self.n_rows)[rows]
                    return self._read(int(col), i, i + 1).astype(np.float64)[0]
                if isinstance(rows, slice) and rows != slice(None):
                    start, stop, step = rows.indices(self.n_rows)
                    if step == 1:
                        return self._read(range(N_CHANNELS)[col], start, max(stop, start)
                                          ).astype(np.float64)
                if isinstance(rows, np.ndarray) and rows.dtype.kind in "iu" \
                        and self._cache.get(range(N_CHANNELS)[col]) is None:
                    return self._take(range(N_CHANNELS)[col], rows)
                return self.column(int(col))[rows]
            return self[rows][:, col] if not isinstance(rows, (int, np.integer)) else \
                self[rows][col]
        if isinstance(key, slice):
            start, stop, step = key.indices(self.n_rows)
            block = self.rows(start, stop) if step == 1 else np.asarray(self)[key]
            return block
        if isinstance(key, (int, np.integer)):
            i = range(self.n_rows)[key]
            return self.rows(i, i + 1)[0]
        return np.asarray(self)[key]

    def _take(self, col: int, rows: np.ndarray) -> np.ndarray:
        """``column(col)[rows]`` for integer ``rows``, read ``CONVERT_ROWS`` rows at a time
        (only the blocks that hold a wanted row; the channel is not read whole)."""
        flat = rows.ravel().astype(np.int64)
        if flat.size and (flat.max() >= self.n_rows or flat.min() < -self.n_rows):
            raise IndexError(f"row index out of range for {self.n_rows} rows")
        flat = np.where(flat < 0, flat + self.n_rows, flat)
        order = np.argsort(flat, kind="stable")
        wanted = flat[order]
        out = np.empty(flat.size, dtype=np.float64)
        for a in np.unique(wanted // CONVERT_ROWS) * CONVERT_ROWS:
            lo, hi = np.searchsorted(wanted, [a, a + CONVERT_ROWS])
            block = self._read(col, int(a), min(int(a) + CONVERT_ROWS, self.n_rows))
            out[order[lo:hi]] = block[wanted[lo:hi] - a]
        return out.reshape(rows.shape)

    def head(self, n_rows: int) -> ChannelFiles:
        """The first ``n_rows`` rows (the same file, read no further)."""
        return ChannelFiles(self._file, self.dtypes, _first_rows(self._blocks, n_rows))

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        """The whole [n_rows, N_CHANNELS] float64 array (every channel in memory)."""
        out = np.empty((self.n_rows, N_CHANNELS), dtype=np.float64, order="F")
        for c in range(N_CHANNELS):
            out[:, c] = self._read(c, 0, self.n_rows)
        return out if dtype is None else out.astype(dtype)

    def searchsorted(self, col: int, value: float, side: str = "left") -> int:
        """``numpy.searchsorted(self.column(col), value, side)`` of an increasing channel (the
        time base): a bisection that reads one row a step, not the channel."""
        lo, hi = 0, self.n_rows
        while lo < hi:
            mid = (lo + hi) // 2
            v = float(self._read(col, mid, mid + 1)[0])
            if v < value or (side == "right" and v == value):
                lo = mid + 1
            else:
                hi = mid
        return lo

    def drop_cache(self) -> None:
        """Forget the channels kept for re-use (their memory returns once no caller holds
        them)."""
        self._cache.clear()

    def close(self) -> None:
        """Close the file (its space returns to the disk); the reader is unusable after."""
        self._file.close()
        self._cache.clear()
