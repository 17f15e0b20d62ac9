"""SAE J2951 drive-quality indices of a driven speed trace against its target.

SAE J2951 (2014) rates how a driver (here: the bench with its controller) drove a cycle. Both the
driven speed V_d and the target speed V_t are processed the same way:

1. resampled to 10 Hz (linear interpolation on a common 0.1 s grid from the first sample);
2. converted to m/s and smoothed twice with a centred 5-point moving average (at the two ends
   the average runs over the points that exist);
3. speeds <= 0.03 m/s set to 0.

Then, for each trace, with dt = 0.1 s:

- a_i = (V_{i+1} - V_{i-1}) / (2 dt) (one-sided at the two ends), m/s^2;
- d_i = V_i dt, m; D = sum d_i;
- F_I = Me a, with Me = delta m (the inertia the bench simulates: rotating-mass factor times
  vehicle mass; J2951 itself uses 1.015 ETW for light vehicles), N;
- F_RL = road load without inertia at V_i, N (``edtest.vehicle.road_load`` at zero acceleration):
  rolling + aerodynamic (coastdown F0 + F1 V + F2 V^2 when set), on a level road: J2951 rates
  the speed trace with level-road coefficients, so any grade profile of the vehicle is left out;
- F_eng = max(0, F_RL + F_I), CE = sum F_eng d_i (cycle energy, J);
- ASC = sum |a_i| dt (absolute speed change, m/s); IW = sum max(0, F_I) d_i (inertial work, J).

Ratings, in percent: ER = (CE_d - CE_t)/CE_t, DR = (D_d - D_t)/D_t, EER = 1 - (1 + DR)/(1 + ER),
ASCR = (ASC_d - ASC_t)/ASC_t, IWR = (IW_d - IW_t)/IW_t; and RMSSE = sqrt(mean((V_d - V_t)^2)) of
the processed 10 Hz speeds, in km/h.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from edtest.constants import KMH_PER_MPS, PCT_PER_UNIT
from edtest.metrics._arrays import Columns, Side, block_reader, ratio, row_search
from edtest.params import GradeProfile, VehicleParams
from edtest.record import RunRecord
from edtest.signals import COL_DEMAND_SPEED_KMH, COL_MEAS_SPEED_KMH, COL_TIME_S
from edtest.vehicle import road_load

#: J2951 sample step, s (10 Hz).
J2951_DT_S = 0.1
#: Speeds at or below this are set to zero, m/s.
STANDSTILL_MPS = 0.03
#: Points of the centred moving average, applied twice.
SMOOTH_POINTS = 5


def road_load_no_inertia_n(speed_kmh: np.ndarray, vehicle: VehicleParams) -> np.ndarray:
    """Road load on a level road without the inertial term, N.

    :func:`edtest.vehicle.road_load` at zero acceleration with the vehicle's grade set to 0:
    m g f + C_D A V^2 / 21.15, or F0 + F1 V + F2 V^2 when the vehicle has coastdown
    coefficients (V in km/h); 0 rolling resistance at rest.

    Parameters
    ----------
    speed_kmh
        Vehicle speed, km/h.
    vehicle
        Vehicle parameters.

    Returns
    -------
    numpy.ndarray
        Force, N.
    """
    level = replace(vehicle, grade=GradeProfile())
    return road_load(speed_kmh, np.zeros_like(speed_kmh), level).total_n


def _smooth(v: np.ndarray) -> np.ndarray:
    """Centred moving average over SMOOTH_POINTS, over the existing points at the ends."""
    kernel = np.ones(SMOOTH_POINTS)
    counts = np.convolve(np.ones(v.size), kernel, mode="same")
    return np.convolve(v, kernel, mode="same") / counts


#: 10 Hz points interpolated at a time (numpy's interp makes a slope per source interval
#: otherwise: 5 M of them for a depletion run).
INTERP_POINTS = 1 << 16


#: read(lo, hi) -> (times s, values) of rows lo..hi; search(t, side) -> row (searchsorted).
StretchReader = Callable[[int, int], tuple[np.ndarray, np.ndarray]]
RowSearch = Callable[[float, Side], int]


def _interp_in_blocks(x: np.ndarray, n: int, search: RowSearch, read: StretchReader) -> np.ndarray:
    """``numpy.interp(x, time, values)`` of ``n`` rows for increasing ``x``, ``INTERP_POINTS``
    of x at a time, each against the stretch of rows that brackets it (the same values)."""
    out = np.empty(x.size)
    for a in range(0, x.size, INTERP_POINTS):
        xs = x[a:a + INTERP_POINTS]
        lo = max(search(float(xs[0]), "right") - 1, 0)
        hi = min(search(float(xs[-1]), "left") + 1, n)
        out[a:a + xs.size] = np.interp(xs, *read(lo, hi))
    return out


def _processed(first_s: float, last_s: float, n: int, search: RowSearch,
               read: StretchReader) -> np.ndarray:
    """The J2951 processing of ``n`` rows from ``first_s`` to ``last_s`` (see
    :func:`process_speed`), m/s."""
    if n == 0:
        return np.zeros(0)
    n10 = int(math.floor((last_s - first_s) / J2951_DT_S + 1e-9)) + 1
    grid_s = first_s + J2951_DT_S * np.arange(n10)
    v = _interp_in_blocks(grid_s, n, search, read)
    v /= KMH_PER_MPS
    if v.size >= 2:
        v = _smooth(_smooth(v))
    v[v <= STANDSTILL_MPS] = 0.0
    return v


def process_speed(time_s: np.ndarray, speed_kmh: np.ndarray) -> np.ndarray:
    """J2951 speed processing: 10 Hz, smoothed twice, standstill zeroed.

    Parameters
    ----------
    time_s
        Increasing sample times, s.
    speed_kmh
        Speed at those times, km/h.

    Returns
    -------
    numpy.ndarray
        Speed at ``time_s[0] + k * 0.1 s``, m/s.
    """
    if time_s.size == 0:
        return np.zeros(0)
    return _processed(float(time_s[0]), float(time_s[-1]), int(time_s.size),
                      lambda t, side: int(np.searchsorted(time_s, t, side=side)),
                      lambda lo, hi: (time_s[lo:hi], speed_kmh[lo:hi]))


def process_speed_of(record: RunRecord, col: int, columns: Columns | None = None) -> np.ndarray:
    """:func:`process_speed` of a record's channel ``col`` (km/h) on its time base, read a
    stretch of rows at a time (a streamed run's channels are never read whole), m/s."""
    n = record.n_steps
    if n == 0:
        return np.zeros(0)
    read = block_reader(record, (COL_TIME_S, col), columns)

    def stretch(lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        time_s, values = read(lo, hi)
        return time_s, values

    return _processed(float(record.data[0, COL_TIME_S]), float(record.data[n - 1, COL_TIME_S]),
                      n, lambda t, side: row_search(record, COL_TIME_S, t, side, columns), stretch)


@dataclass(frozen=True)
class TraceTerms:
    """J2951 sums of one processed trace.

    Attributes
    ----------
    ce_j
        Cycle energy CE = sum max(0, F_RL + F_I) d, J.
    distance_m
        D = sum V dt, m.
    asc_mps
        Absolute speed change ASC = sum |a| dt, m/s.
    iw_j
        Inertial work IW = sum max(0, F_I) d, J.
    """

    ce_j: float
    distance_m: float
    asc_mps: float
    iw_j: float


def trace_terms(v_mps: np.ndarray, vehicle: VehicleParams) -> TraceTerms:
    """CE, D, ASC and IW of one processed 10 Hz trace (m/s)."""
    if v_mps.size < 2:
        return TraceTerms(0.0, float(v_mps.sum()) * J2951_DT_S, 0.0, 0.0)
    a = np.gradient(v_mps, J2951_DT_S)
    d = v_mps * J2951_DT_S
    f_inertia = vehicle.rotating_mass_factor * vehicle.mass_kg * a
    f_road = road_load_no_inertia_n(v_mps * KMH_PER_MPS, vehicle)
    f_eng = np.maximum(0.0, f_road + f_inertia)
    return TraceTerms(
        ce_j=float(np.dot(f_eng, d)),
        distance_m=float(d.sum()),
        asc_mps=float(np.abs(a).sum()) * J2951_DT_S,
        iw_j=float(np.dot(np.maximum(0.0, f_inertia), d)),
    )


@dataclass(frozen=True)
class J2951Result:
    """SAE J2951 ratings, % (RMSSE in km/h); NaN with a reason when a target sum is zero.

    Attributes
    ----------
    er_pct, dr_pct, eer_pct, ascr_pct, iwr_pct
        Energy, distance, energy-economy, absolute-speed-change and inertial-work ratings, %.
    rmsse_kmh
        RMS speed error of the processed speeds, km/h.
    driven, target
        The sums of each trace.
    reason
        Why some rating is NaN, else "".
    """

    er_pct: float
    dr_pct: float
    eer_pct: float
    ascr_pct: float
    iwr_pct: float
    rmsse_kmh: float
    driven: TraceTerms
    target: TraceTerms
    reason: str = ""


def _rating(driven: float, target: float) -> float:
    """(driven - target) / target, NaN for a zero target."""
    return ratio(driven - target, target)


def j2951(
    time_s: np.ndarray,
    driven_kmh: np.ndarray,
    target_kmh: np.ndarray,
    vehicle: VehicleParams,
) -> J2951Result:
    """SAE J2951 drive-quality ratings of a driven trace against its target.

    Parameters
    ----------
    time_s
        Increasing sample times, s (any step; resampled to 10 Hz).
    driven_kmh
        Driven (measured) vehicle speed, km/h.
    target_kmh
        Target (cycle trace) vehicle speed, km/h.
    vehicle
        Vehicle parameters (mass, rotating-mass factor, road load).

    Returns
    -------
    J2951Result
    """
    return j2951_processed(process_speed(time_s, driven_kmh), process_speed(time_s, target_kmh),
                           vehicle)


def j2951_processed(v_d: np.ndarray, v_t: np.ndarray, vehicle: VehicleParams) -> J2951Result:
    """:func:`j2951` of the processed 10 Hz traces (:func:`process_speed`, m/s): driven ``v_d``
    and target ``v_t``."""
    drv, tgt = trace_terms(v_d, vehicle), trace_terms(v_t, vehicle)
    er = _rating(drv.ce_j, tgt.ce_j)
    dr = _rating(drv.distance_m, tgt.distance_m)
    eer = 1.0 - (1.0 + dr) / (1.0 + er) if er != -1.0 else math.nan
    rmsse = float(np.sqrt(np.mean((v_d - v_t) ** 2))) * KMH_PER_MPS if v_d.size else math.nan
    zero = [
        name
        for name, value in (("CE", tgt.ce_j), ("D", tgt.distance_m), ("ASC", tgt.asc_mps),
                            ("IW", tgt.iw_j))
        if value == 0.0
    ]
    reason = f"target {', '.join(zero)} is zero (no driving in the record)" if zero else ""
    if v_d.size == 0:
        reason = "no samples recorded"
    return J2951Result(
        er_pct=PCT_PER_UNIT * er,
        dr_pct=PCT_PER_UNIT * dr,
        eer_pct=PCT_PER_UNIT * eer,
        ascr_pct=PCT_PER_UNIT * _rating(drv.asc_mps, tgt.asc_mps),
        iwr_pct=PCT_PER_UNIT * _rating(drv.iw_j, tgt.iw_j),
        rmsse_kmh=rmsse,
        driven=drv,
        target=tgt,
        reason=reason,
    )


def j2951_of(record: RunRecord, columns: Columns | None = None) -> J2951Result:
    """:func:`j2951` of a record: ``meas_speed_kmh`` against ``demand_speed_kmh``.

    Each speed channel is brought to 10 Hz (a tenth of its rows) a stretch of rows at a time, so
    neither it nor the time base is in memory whole.
    """
    v_d = process_speed_of(record, COL_MEAS_SPEED_KMH, columns)
    v_t = process_speed_of(record, COL_DEMAND_SPEED_KMH, columns)
    return j2951_processed(v_d, v_t, record.setup.vehicle)
