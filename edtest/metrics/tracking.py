"""Cycle following: speed and torque tracking error, and the speed tolerance band.

Speed is vehicle speed in km/h (``meas_speed_kmh`` against the cycle trace ``demand_speed_kmh``);
torque is motor shaft torque in N*m (``meas_torque_nm`` against ``demand_torque_nm``).

The tolerance band (the standards' +/- 2 km/h, +/- 1 s) is :mod:`edtest.metrics.band`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from edtest.metrics._arrays import Columns, column
from edtest.metrics.band import BandResult
from edtest.record import RunRecord
from edtest.signals import (
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
)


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
