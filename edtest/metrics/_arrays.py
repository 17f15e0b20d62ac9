"""Small array helpers shared by the metric modules (private).

The run loop records column-major (``edtest.run.loop``): a channel is a contiguous view and
nothing is copied. A row-major record (read back from a run folder, built by a test) has strided
columns; :class:`Columns` then copies the channels a computation needs into contiguous arrays,
once, so that every later pass over them is a fast, cache-friendly one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Literal

import numpy as np

from edtest.kernels import cached_kernel
from edtest.record import RunRecord
from edtest.table import ChannelFiles

#: Records at least this long are gathered by the compiled kernel; shorter ones by numpy.
_COMPILED_MIN_ROWS = 100_000
#: Rows per block of the passes that read a record a block at a time (:func:`block_reader`):
#: 2 MB a channel as float64, where a depletion run's whole channel is 44 MB.
BLOCK_ROWS = 1 << 18


@cached_kernel()
def _gather_kernel(data: np.ndarray, cols: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """out[j, i] = data[i, cols[j]], one sequential pass over the rows of data."""
    for i in range(data.shape[0]):
        for j in range(cols.size):
            out[j, i] = data[i, cols[j]]


def gather(data: np.ndarray, cols: list[int]) -> dict[int, np.ndarray]:
    """Contiguous float64 copies of several columns of a 2-D array, in one pass.

    Copying a column of a row-major array one by one reads the whole array each time; the
    compiled kernel reads it once (about 6x faster for 15 columns of a 4 M-row record).

    Parameters
    ----------
    data
        Array [n_rows, n_columns].
    cols
        Column indices.

    Returns
    -------
    dict[int, numpy.ndarray]
        Column index -> contiguous copy of ``data[:, col]``.
    """
    cols = sorted(set(cols))
    columns_contiguous = data.dtype == np.float64 and data.strides[0] == data.itemsize
    if columns_contiguous or data.shape[0] < _COMPILED_MIN_ROWS or not cols:
        # a column-major record (the run loop's): every column is a view, nothing is copied
        return {c: np.ascontiguousarray(data[:, c], dtype=np.float64) for c in cols}
    out = np.empty((len(cols), data.shape[0]), dtype=np.float64)
    _gather_kernel(np.ascontiguousarray(data, dtype=np.float64), np.asarray(cols, np.int64), out)
    return {c: out[j] for j, c in enumerate(cols)}


class Columns:
    """Contiguous copies of a record's channels, each made once and kept.

    ``compute_metrics`` gathers every channel it needs in one pass and hands the same
    :class:`Columns` to each metric; a metric called on its own makes its own.

    Parameters
    ----------
    record
        The run record.
    prefetch
        Column indices (:data:`edtest.signals.COL_*`) to gather now, in one pass.
    """

    def __init__(self, record: RunRecord, prefetch: list[int] | tuple[int, ...] = ()) -> None:
        self.record = record
        data = record.data
        # a streamed run's channel files (edtest.table) read a channel when asked and keep the
        # last one: nothing is gathered or kept here, so the metrics hold a few channels at once
        self._files = data if isinstance(data, ChannelFiles) else None
        self._cache: dict[int, np.ndarray] = {} if self._files is not None else \
            gather(data, list(prefetch))  # type: ignore[arg-type]

    def __getitem__(self, col: int) -> np.ndarray:
        """Channel ``col`` as a contiguous float64 array (do not modify it)."""
        if self._files is not None:
            return self._files.column(col)
        if col not in self._cache:
            self._cache[col] = np.ascontiguousarray(self.record.data[:, col], dtype=np.float64)
        return self._cache[col]


def column(record: RunRecord, col: int, columns: Columns | None = None) -> np.ndarray:
    """One recorded channel as a contiguous float64 array.

    Parameters
    ----------
    record
        The run record.
    col
        Column index, one of :data:`edtest.signals.COL_*`.
    columns
        A :class:`Columns` of this record to take it from, if any.

    Returns
    -------
    numpy.ndarray
        ``record.data[:, col]``, contiguous (a copy unless the data are column-major already).
    """
    if columns is not None:
        return columns[col]
    return np.ascontiguousarray(record.data[:, col], dtype=np.float64)


def halo_blocks(n: int, block_rows: int, reach: int) -> Iterator[tuple[int, int, int, int, slice]]:
    """The blocks of a pass whose windows reach ``reach`` rows either side of each row:
    ``(a, b, ea, eb, inner)`` per block of rows ``a..b``, to be read as ``ea..eb`` (the block and
    ``reach`` rows around it, clipped at the record's ends, where a whole-record window is clipped
    too); ``inner`` cuts the block's own rows out of what was read."""
    for a in range(0, n, block_rows):
        b = min(a + block_rows, n)
        ea, eb = max(a - reach, 0), min(b + reach, n)
        yield a, b, ea, eb, slice(a - ea, b - ea)


def block_reader(record: RunRecord, cols: Sequence[int],
                 columns: Columns | None = None) -> Callable[[int, int], list[np.ndarray]]:
    """``read(a, b)``: rows ``a..b`` of the channels ``cols``, float64, one array each.

    A streamed run's channel files (:mod:`edtest.table`) are read for those rows only, so a pass
    over the record a block at a time holds a block, not the run; an in-memory record gives
    views (of ``columns``' contiguous copies when given).

    Parameters
    ----------
    record
        The run record.
    cols
        Column indices (:data:`edtest.signals.COL_*`).
    columns
        A :class:`Columns` of this record, if any.
    """
    data = record.data
    if isinstance(data, ChannelFiles):
        return lambda a, b: [data[a:b, c] for c in cols]
    arrays = [column(record, c, columns) for c in cols]
    return lambda a, b: [x[a:b] for x in arrays]


#: ``numpy.searchsorted``'s side.
Side = Literal["left", "right"]


def row_search(record: RunRecord, col: int, value: float, side: Side = "left",
               columns: Columns | None = None) -> int:
    """``numpy.searchsorted`` of ``value`` in an increasing channel ``col`` (the time base):
    a streamed run's channel files bisect, reading a row a step, not the channel."""
    if isinstance(record.data, ChannelFiles):
        return record.data.searchsorted(col, value, side)
    return int(np.searchsorted(column(record, col, columns), value, side=side))


def integrate(values: np.ndarray, dt_s: float) -> float:
    """Rectangle-rule integral of a sampled signal, one control step per sample.

    Each recorded sample stands for the control step it was recorded in (the bench holds a
    command for one step), so the integral is ``sum(values) * dt_s``.

    Parameters
    ----------
    values
        Samples, in any unit X.
    dt_s
        Sample step, s.

    Returns
    -------
    float
        Integral in X*s (0.0 for no samples).
    """
    return float(np.sum(values)) * dt_s


def ratio(numerator: float, denominator: float) -> float:
    """``numerator / denominator``, NaN when the denominator is zero or not finite."""
    if denominator == 0.0 or not math.isfinite(denominator) or not math.isfinite(numerator):
        return math.nan
    return numerator / denominator


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and stop indices of the runs of True in a boolean array.

    Parameters
    ----------
    mask
        Boolean array.

    Returns
    -------
    starts, stops
        int arrays; run k covers ``mask[starts[k]:stops[k]]`` (stop exclusive).
    """
    if not mask.any():
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    bounds = np.concatenate(([0], np.flatnonzero(mask[1:] != mask[:-1]) + 1, [mask.size]))
    first = bounds[:-1]
    is_run = mask[first]  # runs of True and False alternate between the bounds
    return first[is_run], bounds[1:][is_run]


def window_samples(window_s: float, dt_s: float) -> int:
    """Odd sliding-window length ``2 * round(window_s / dt_s) + 1`` for a half-width window_s."""
    return 2 * int(round(window_s / dt_s)) + 1
