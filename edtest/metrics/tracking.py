"""Cycle following: speed and torque tracking error, and the speed tolerance band.

Speed is vehicle speed in km/h (``meas_speed_kmh`` against the cycle trace ``demand_speed_kmh``);
torque is motor shaft torque in N*m (``meas_torque_nm`` against ``demand_torque_nm``).

The tolerance band is the one the driving-cycle standards draw (GB/T 18386, UN GTR 15): the trace
may be followed with a time tolerance of +/- ``window_s`` and a speed tolerance of +/-
``band_kmh``. At each instant t

    upper(t) = max(trace over [t - window_s, t + window_s]) + band_kmh
    lower(t) = max(0, min(trace over [t - window_s, t + window_s]) - band_kmh)

computed with a sliding max/min over ``2 * round(window_s / dt_s) + 1`` samples (at the ends of
the record the window holds only the recorded samples). A sample is inside when
``lower <= measured <= upper`` (a NaN sample never is). An *excursion* is a run of consecutive samples outside the band;
its duration is the number of samples times ``dt_s``.

The clip at 0 is where the band is drawn (a vehicle does not reverse on the cycle); the judgement
of a *negative* reading uses the unclipped edge ``min - band_kmh``: a bench at standstill reads
a few hundredths of a km/h either side of zero, and that sensor noise is within the +/-2 km/h
tolerance, not an excursion each time it dips below 0. For every speed >= 0 the two agree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from edtest.constants import PCT_PER_UNIT
from edtest.metrics._arrays import Columns, column, runs, window_samples
from edtest.record import RunRecord
from edtest.signals import (
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
    COL_TIME_S,
)

#: Standard band: +/- 2 km/h ...
BAND_KMH = 2.0
#: ... and +/- 1 s.
WINDOW_S = 1.0


@dataclass(frozen=True)
class TrackingError:
    """Error of a measured signal against its target, in the signal's unit.

    Attributes
    ----------
    rms
        Root mean square of (measured - target).
    max_abs
        Largest |measured - target|.
    mean
        Mean of (measured - target) (positive = measured above target).
    n_samples
        Number of samples (0 gives NaN figures).
    """

    rms: float
    max_abs: float
    mean: float
    n_samples: int


def tracking_error(measured: np.ndarray, target: np.ndarray) -> TrackingError:
    """RMS, max and mean of ``measured - target``.

    Parameters
    ----------
    measured, target
        Same-length arrays in one unit (km/h for speed, N*m for torque).

    Returns
    -------
    TrackingError
        In the unit of the inputs; NaN figures for empty inputs.
    """
    if measured.size == 0:
        return TrackingError(math.nan, math.nan, math.nan, 0)
    err = measured - target  # the one temporary: a depletion run's channel is 44 MB
    return TrackingError(
        rms=float(np.sqrt(np.dot(err, err) / err.size)),
        max_abs=float(max(np.max(err), -np.min(err))),  # NaN propagates from both
        mean=float(np.mean(err)),
        n_samples=int(err.size),
    )


def speed_tracking(record: RunRecord, columns: Columns | None = None) -> TrackingError:
    """Vehicle speed tracking error ``meas_speed_kmh - demand_speed_kmh``, km/h."""
    return tracking_error(
        column(record, COL_MEAS_SPEED_KMH, columns), column(record, COL_DEMAND_SPEED_KMH, columns)
    )


def torque_tracking(record: RunRecord, columns: Columns | None = None) -> TrackingError:
    """Motor torque tracking error ``meas_torque_nm - demand_torque_nm``, N*m."""
    return tracking_error(
        column(record, COL_MEAS_TORQUE_NM, columns), column(record, COL_DEMAND_TORQUE_NM, columns)
    )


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
    upper = maximum_filter1d(trace_kmh, size=size, mode="nearest") + band_kmh
    lower = minimum_filter1d(trace_kmh, size=size, mode="nearest") - band_kmh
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
    n = int(measured_kmh.size)
    if n == 0:
        empty = np.zeros(0)
        return BandResult(math.nan, band_kmh, window_s, 0, empty, empty, empty, empty)
    # unclipped lower edge: the same judgement for speeds >= 0, noise below 0 is not an excursion
    lower, upper = tolerance_band(trace_kmh, dt_s, band_kmh, window_s, clip_at_zero=False)
    beyond = np.subtract(measured_kmh, upper, out=upper)  # in place: few full-length arrays
    np.maximum(beyond, np.subtract(lower, measured_kmh, out=lower), out=beyond)  # > 0 outside
    del lower
    beyond[~np.isfinite(beyond)] = np.inf  # NaN is never inside the band
    outside = beyond > 0.0
    starts, stops = runs(outside)
    if starts.size:
        beyond_max = np.maximum.reduceat(beyond, starts)  # inside samples are <= 0
        del beyond
        err = np.abs(np.subtract(measured_kmh, trace_kmh))
        err[~outside] = -np.inf
        err_max = np.maximum.reduceat(err, starts)
    else:
        beyond_max = err_max = np.zeros(0)
    return BandResult(
        share_pct=PCT_PER_UNIT * (n - int(np.count_nonzero(outside))) / n,
        band_kmh=band_kmh,
        window_s=window_s,
        n_samples=n,
        start_s=time_s[starts].astype(np.float64),
        duration_s=(stops - starts) * dt_s,
        max_beyond_band_kmh=beyond_max,
        max_error_kmh=err_max,
    )


def speed_band(
    record: RunRecord,
    band_kmh: float = BAND_KMH,
    window_s: float = WINDOW_S,
    columns: Columns | None = None,
) -> BandResult:
    """:func:`band_following` of a record's ``meas_speed_kmh`` around ``demand_speed_kmh``."""
    return band_following(
        column(record, COL_TIME_S, columns),
        column(record, COL_MEAS_SPEED_KMH, columns),
        column(record, COL_DEMAND_SPEED_KMH, columns),
        record.dt_s,
        band_kmh,
        window_s,
    )


@dataclass(frozen=True)
class ExcursionVerdict:
    """Whether the excursions are within the allowed duration and count.

    Attributes
    ----------
    passed
        True when every excursion lasts at most the allowed duration and there are at most the
        allowed number of them.
    count
        Number of excursions.
    longest_s
        Longest excursion, s.
    message
        One line saying what held or what broke the limit.
    """

    passed: bool
    count: int
    longest_s: float
    message: str


def excursions_within(
    durations_s: Sequence[float] | np.ndarray | BandResult,
    max_duration_s: float | None = None,
    max_count: int | None = None,
) -> ExcursionVerdict:
    """Judge excursions against "allowed excursion duration and count" limits.

    The standards allow brief excursions out of the band (e.g. UN GTR 15: at most 10, none
    longer than 1 s). Here an excursion list passes when each excursion lasts at most
    ``max_duration_s`` (a tolerance of 1e-9 s absorbs floating-point sums of steps) and their
    number is at most ``max_count``. A limit given as None is not checked.

    Parameters
    ----------
    durations_s
        Excursion durations, s, or a :class:`BandResult`.
    max_duration_s
        Allowed duration of any one excursion, s.
    max_count
        Allowed number of excursions.

    Returns
    -------
    ExcursionVerdict
    """
    if isinstance(durations_s, BandResult):
        durations = durations_s.duration_s
    else:
        durations = np.asarray(durations_s, dtype=np.float64)
    count = int(durations.size)
    longest = float(durations.max()) if count else 0.0
    problems = []
    if max_duration_s is not None:
        too_long = int(np.count_nonzero(durations > max_duration_s + 1e-9))
        if too_long:
            problems.append(
                f"{too_long} excursion(s) longer than {max_duration_s:g} s (longest {longest:g} s)"
            )
    if max_count is not None and count > max_count:
        problems.append(f"{count} excursions > {max_count} allowed")
    if problems:
        return ExcursionVerdict(False, count, longest, "; ".join(problems))
    return ExcursionVerdict(True, count, longest, f"{count} excursion(s), longest {longest:g} s")
