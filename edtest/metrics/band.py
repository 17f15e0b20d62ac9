"""The speed tolerance band: the share of time inside it and the excursions out of it.

The band is the one the driving-cycle standards draw (GB/T 18386, UN GTR 15): the trace may be
followed with a time tolerance of +/- ``window_s`` and a speed tolerance of +/- ``band_kmh``. At
each instant t

    upper(t) = max(trace over [t - window_s, t + window_s]) + band_kmh
    lower(t) = max(0, min(trace over [t - window_s, t + window_s]) - band_kmh)

computed with a sliding max/min over ``2 * round(window_s / dt_s) + 1`` samples (at the ends of
the record the window holds only the recorded samples). A sample is inside when
``lower <= measured <= upper`` (a NaN sample never is). An *excursion* is a run of consecutive
samples outside the band; its duration is the number of samples times ``dt_s``.

The clip at 0 is where the band is drawn (a vehicle does not reverse on the cycle); the judgement
of a *negative* reading uses the unclipped edge ``min - band_kmh``: a bench at standstill reads
a few hundredths of a km/h either side of zero, and that sensor noise is within the +/-2 km/h
tolerance, not an excursion each time it dips below 0. For every speed >= 0 the two agree.

The judgement runs a block of rows at a time (:func:`band_in_blocks`, :data:`BLOCK_ROWS`): each
block is read with the window's half-width of trace on either side, so its edges are those of
the whole record, and an excursion that crosses a block boundary is joined. A depletion run's
channels (5.5 M rows, 44 MB each as float64) are never all in memory at once; the result is the
same, bit for bit, as over the whole arrays (maxima and counts do not depend on the order).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from edtest.constants import PCT_PER_UNIT
from edtest.metrics._arrays import (
    BLOCK_ROWS,
    Columns,
    block_reader,
    halo_blocks,
    runs,
    window_samples,
)
from edtest.record import RunRecord
from edtest.signals import COL_DEMAND_SPEED_KMH, COL_MEAS_SPEED_KMH, COL_TIME_S

#: Standard band: +/- 2 km/h ...
BAND_KMH = 2.0
#: ... and +/- 1 s.
WINDOW_S = 1.0

#: read(a, b) -> (time s, measured km/h, trace km/h) of rows a..b, float64.
BandReader = Callable[[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]]


def tolerance_band(
    trace_kmh: np.ndarray,
    dt_s: float,
    band_kmh: float = BAND_KMH,
    window_s: float = WINDOW_S,
    clip_at_zero: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper edge of the speed tolerance band around a trace.

    Parameters
    ----------
    trace_kmh
        Cycle trace sampled every ``dt_s``, km/h.
    dt_s
        Sample step, s.
    band_kmh
        Speed tolerance, km/h.
    window_s
        Time tolerance (half-width of the sliding window), s.
    clip_at_zero
        Clip the lower edge at 0 (the band as drawn); False gives ``min - band_kmh``.

    Returns
    -------
    lower_kmh, upper_kmh
        Band edges, km/h.
    """
    if trace_kmh.size == 0:
        return trace_kmh.copy(), trace_kmh.copy()
    size = window_samples(window_s, dt_s)
    upper = maximum_filter1d(trace_kmh, size=size, mode="nearest")
    upper += band_kmh  # in place: a depletion run's channel is 44 MB
    lower = minimum_filter1d(trace_kmh, size=size, mode="nearest")
    lower -= band_kmh
    if clip_at_zero:
        np.maximum(lower, 0.0, out=lower)
    return lower, upper


@dataclass(frozen=True)
class Excursion:
    """One stretch of time outside the tolerance band.

    Attributes
    ----------
    start_s
        Run time of its first sample, s.
    duration_s
        Samples outside times the step, s.
    max_beyond_band_kmh
        Largest distance of the measured speed beyond the band edge, km/h.
    max_error_kmh
        Largest |measured - trace| at the same instant during the excursion, km/h.
    """

    start_s: float
    duration_s: float
    max_beyond_band_kmh: float
    max_error_kmh: float


@dataclass(frozen=True)
class BandResult:
    """Cycle following against the tolerance band.

    Attributes
    ----------
    share_pct
        Share of samples inside the band, % (NaN for an empty record).
    band_kmh, window_s
        The band used (km/h, s).
    n_samples
        Samples examined.
    start_s, duration_s, max_beyond_band_kmh, max_error_kmh
        One entry per excursion (arrays; see :class:`Excursion`).
    """

    share_pct: float
    band_kmh: float
    window_s: float
    n_samples: int
    start_s: np.ndarray
    duration_s: np.ndarray
    max_beyond_band_kmh: np.ndarray
    max_error_kmh: np.ndarray

    @property
    def count(self) -> int:
        """Number of excursions."""
        return int(self.start_s.size)

    @property
    def longest_s(self) -> float:
        """Longest excursion, s (0.0 when there is none)."""
        return float(self.duration_s.max()) if self.count else 0.0

    @property
    def time_outside_s(self) -> float:
        """Total time outside the band, s."""
        return float(self.duration_s.sum())

    def excursions(self) -> list[Excursion]:
        """The excursions as a list of :class:`Excursion`, in time order."""
        return [
            Excursion(float(s), float(d), float(b), float(e))
            for s, d, b, e in zip(
                self.start_s, self.duration_s, self.max_beyond_band_kmh, self.max_error_kmh, strict=False
            )
        ]


def band_following(
    time_s: np.ndarray,
    measured_kmh: np.ndarray,
    trace_kmh: np.ndarray,
    dt_s: float,
    band_kmh: float = BAND_KMH,
    window_s: float = WINDOW_S,
) -> BandResult:
    """Share of time inside the tolerance band and the excursions out of it.

    Parameters
    ----------
    time_s
        Sample times, s.
    measured_kmh
        Measured vehicle speed, km/h.
    trace_kmh
        Cycle trace at the same instants, km/h.
    dt_s
        Sample step, s.
    band_kmh
        Speed tolerance, km/h (standard: 2).
    window_s
        Time tolerance, s (standard: 1).

    Returns
    -------
    BandResult
    """
    def read(a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return time_s[a:b], measured_kmh[a:b], trace_kmh[a:b]

    return band_in_blocks(read, int(measured_kmh.size), dt_s, band_kmh, window_s)


def band_in_blocks(read: BandReader, n: int, dt_s: float, band_kmh: float = BAND_KMH,
                   window_s: float = WINDOW_S, block_rows: int | None = None) -> BandResult:
    """:func:`band_following` of ``n`` rows read a block at a time by ``read(a, b)``.

    Parameters
    ----------
    read
        ``read(a, b)`` -> (time s, measured km/h, trace km/h) of rows ``a..b``.
    n
        Rows.
    dt_s, band_kmh, window_s
        As for :func:`band_following` (s, km/h, s).
    block_rows
        Rows judged per block (the trace is read the window's half-width further on either
        side); :data:`BLOCK_ROWS` by default.

    Returns
    -------
    BandResult
    """
    if n == 0:
        empty = np.zeros(0)
        return BandResult(math.nan, band_kmh, window_s, 0, empty, empty, empty, empty)
    block_rows = block_rows or BLOCK_ROWS
    half = window_samples(window_s, dt_s) // 2  # the window reaches this many rows either side
    outside_count = 0
    found: list[tuple[np.ndarray, ...]] = []  # per block: starts, stops, times, beyond, error
    for a, _, ea, eb, inner in halo_blocks(n, block_rows, half):
        t, measured, trace_ext = read(ea, eb)
        t, measured, trace = t[inner], measured[inner], trace_ext[inner]
        # unclipped lower edge: the same judgement for speeds >= 0, noise below 0 is not an
        # excursion
        lower, upper = tolerance_band(trace_ext, dt_s, band_kmh, window_s, clip_at_zero=False)
        beyond = np.subtract(measured, upper[inner])
        np.maximum(beyond, np.subtract(lower[inner], measured), out=beyond)  # > 0 outside
        del lower, upper
        beyond[~np.isfinite(beyond)] = np.inf  # NaN is never inside the band
        outside = beyond > 0.0
        outside_count += int(np.count_nonzero(outside))
        starts, stops = runs(outside)
        if not starts.size:
            continue
        err = np.abs(np.subtract(measured, trace))
        err[~outside] = -np.inf
        found.append((starts + a, stops + a, t[starts].astype(np.float64),
                      np.maximum.reduceat(beyond, starts), np.maximum.reduceat(err, starts)))
    starts, stops, start_s, beyond_max, err_max = _joined(found)
    return BandResult(
        share_pct=PCT_PER_UNIT * (n - outside_count) / n,
        band_kmh=band_kmh,
        window_s=window_s,
        n_samples=n,
        start_s=start_s,
        duration_s=(stops - starts) * dt_s,
        max_beyond_band_kmh=beyond_max,
        max_error_kmh=err_max,
    )


def _joined(found: list[tuple[np.ndarray, ...]]) -> tuple[np.ndarray, ...]:
    """The blocks' excursions in one list: a run that ends where the next block's first run
    starts is one excursion (its start time the first's, its maxima the larger)."""
    if not found:
        empty = np.zeros(0)
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), empty, empty, empty
    starts, stops, start_s, beyond, err = (np.concatenate(parts) for parts in zip(*found,
                                                                                  strict=True))
    cont = np.flatnonzero(starts[1:] == stops[:-1]) + 1  # runs that go on from the one before
    if cont.size:
        first = np.ones(starts.size, dtype=bool)
        first[cont] = False
        heads = np.flatnonzero(first)  # the first run of each excursion
        last = np.append(heads[1:], starts.size) - 1
        beyond = np.maximum.reduceat(beyond, heads)
        err = np.maximum.reduceat(err, heads)
        starts, stops, start_s = starts[heads], stops[last], start_s[heads]
    return starts, stops, start_s, beyond, err


def speed_band(
    record: RunRecord,
    band_kmh: float = BAND_KMH,
    window_s: float = WINDOW_S,
    columns: Columns | None = None,
) -> BandResult:
    """:func:`band_following` of a record's ``meas_speed_kmh`` around ``demand_speed_kmh``, its
    channels read a block of rows at a time."""
    read = block_reader(record, (COL_TIME_S, COL_MEAS_SPEED_KMH, COL_DEMAND_SPEED_KMH), columns)

    def triple(a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        time_s, measured_kmh, trace_kmh = read(a, b)
        return time_s, measured_kmh, trace_kmh

    return band_in_blocks(triple, record.n_steps, record.dt_s, band_kmh, window_s)
