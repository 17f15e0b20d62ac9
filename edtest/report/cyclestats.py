"""Per-cycle figures of a run and the stretches where the bench limited itself.

A depletion test is read cycle by cycle: does consumption rise as the battery empties, does the
tracking degrade, do the temperatures settle? :func:`cycle_stats` reduces the full-rate record to
one row per cycle in one pass per channel (``np.add.reduceat`` over the cycle boundaries);
:func:`limited_spans` finds the stretches in which a status bit says a device clipped its output
(the battery simulator at its charge-current limit, the EDS at its envelope ...), which the
figures shade and name.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from edtest.constants import J_PER_KWH, KMH_PER_MPS, PCT_PER_UNIT
from edtest.kernels import cached_kernel
from edtest.record import RunRecord
from edtest.signals import (
    COL_CYCLE_INDEX,
    COL_DC_POWER_W,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
    COL_SOC,
    COL_STATUS_BITS,
    COL_WINDING_TEMP_C,
)
from edtest.table import ChannelFiles
from edtest.vectors import (
    STATUS_CURRENT_LIMITED,
    STATUS_DYNO_LIMITED,
    STATUS_POWER_LIMITED,
    STATUS_TORQUE_LIMITED,
)

#: Status bits the figures shade: (bit, short name, colour).
LIMIT_KINDS: tuple[tuple[int, str, str], ...] = (
    (STATUS_CURRENT_LIMITED, "battery simulator at its current limit", "#E69F00"),
    (STATUS_POWER_LIMITED, "battery at its power limit", "#CC79A7"),
    (STATUS_TORQUE_LIMITED, "EDS torque clipped at its envelope", "#56B4E9"),
    (STATUS_DYNO_LIMITED, "dynamometer at its torque limit", "#999999"),
)

#: Tolerance band of the per-cycle band share (the standards' ±2 km/h, ±1 s).
BAND_KMH, BAND_S = 2.0, 1.0


@dataclass(frozen=True)
class CycleStats:
    """One value per cycle driven (the last one may be partial), arrays of equal length.

    Attributes
    ----------
    number
        Cycle number, 1-based.
    start, stop
        Sample index range [start, stop) of each cycle.
    complete
        The cycle was driven to its end.
    duration_s, distance_km
        Time and measured distance per cycle, s and km.
    consumption_kwh_per_100km
        Net DC energy per 100 km of the cycle's measured distance (NaN below 10 m).
    regen_share_pct
        DC energy returned / DC energy drawn, %.
    soc_end_pct
        SOC at the cycle's last sample, %.
    speed_rms_kmh, band_share_pct
        Speed error RMS (measured − demand) and share of samples inside the tolerance band.
    torque_max_error_nm, torque_max_error_free_nm
        Largest |measured − demand| torque, over all samples and over the samples in which no
        status bit reports a limit.
    peak_winding_c, peak_inverter_c
        Highest temperatures, °C.
    torque_note
        Where the run's largest torque error comes from (:func:`_torque_note`).
    run_speed_rms_kmh
        Speed error RMS over every sample of the run, km/h (NaN without samples).
    """

    number: np.ndarray
    start: np.ndarray
    stop: np.ndarray
    complete: np.ndarray
    duration_s: np.ndarray
    distance_km: np.ndarray
    consumption_kwh_per_100km: np.ndarray
    regen_share_pct: np.ndarray
    soc_end_pct: np.ndarray
    speed_rms_kmh: np.ndarray
    band_share_pct: np.ndarray
    torque_max_error_nm: np.ndarray
    torque_max_error_free_nm: np.ndarray
    peak_winding_c: np.ndarray
    peak_inverter_c: np.ndarray
    torque_note: dict[str, float]
    run_speed_rms_kmh: float = float("nan")

    def __len__(self) -> int:
        return int(self.number.size)

    def index_of(self, number: int) -> int:
        """Position of cycle ``number`` (1-based) in the arrays."""
        return int(np.searchsorted(self.number, number))


def cycle_bounds(cycle_index: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cycle index, start, stop) of each run of equal values of the cycle-index channel."""
    n = cycle_index.shape[0]
    if n == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty
    starts = np.flatnonzero(np.concatenate([[True], cycle_index[1:] != cycle_index[:-1]]))
    stops = np.append(starts[1:], n)
    return cycle_index[starts].astype(np.int64), starts, stops


#: Columns of the per-cycle pass's result (one row per cycle).
_SUMS = ("count", "out_j", "in_j", "dist_m", "err2", "inside", "terr_max", "terr_free_max",
         "wind_max", "inv_max")


def cycle_stats(record: RunRecord) -> CycleStats:
    """The per-cycle figures of ``record``: one compiled pass over the full-rate rows."""
    d, dt = record.data, record.dt_s
    index, starts, stops = cycle_bounds(  # channel files: the stored values, not kept
        d.raw(COL_CYCLE_INDEX, 0, d.shape[0]) if isinstance(d, ChannelFiles) else d[:, COL_CYCLE_INDEX])
    half = int(round(BAND_S / dt))  # the band's window: 2 * half + 1 samples (window_samples)
    k = max(1, int(round(STEP_WINDOW_S / dt)))
    acc = np.zeros((starts.size, len(_SUMS)))
    run = np.full(6, np.nan)  # max error, its index, limited max, limited samples, steady max
    if starts.size and isinstance(d, np.ndarray):
        _row_pass(d, starts, stops, half, BAND_KMH, dt, k, STEP_NM, acc, run)
    elif starts.size and isinstance(d, ChannelFiles):
        _row_pass_in_blocks(d, starts, stops, half, dt, k, acc, run)
    a = {name: acc[:, j] for j, name in enumerate(_SUMS)}
    count = np.maximum(a["count"], 1.0)
    dist_km = a["dist_m"] / 1000.0
    with np.errstate(invalid="ignore", divide="ignore"):
        consumption = np.where(dist_km > 0.01, (a["out_j"] - a["in_j"]) / J_PER_KWH
                               / (dist_km / 100.0), np.nan)
        regen = np.where(a["out_j"] > 0, a["in_j"] / a["out_j"] * PCT_PER_UNIT, np.nan)
    return CycleStats(
        number=index + 1, start=starts, stop=stops,
        complete=index < record.cycles_completed,
        duration_s=a["count"] * dt, distance_km=dist_km, consumption_kwh_per_100km=consumption,
        regen_share_pct=regen,
        soc_end_pct=d[stops - 1, COL_SOC] * PCT_PER_UNIT if starts.size else np.zeros(0),
        speed_rms_kmh=np.sqrt(a["err2"] / count),
        band_share_pct=a["inside"] / count * PCT_PER_UNIT,
        torque_max_error_nm=a["terr_max"], torque_max_error_free_nm=a["terr_free_max"],
        peak_winding_c=a["wind_max"], peak_inverter_c=a["inv_max"],
        torque_note=_torque_note(record, run, k),
        run_speed_rms_kmh=(float(np.sqrt(a["err2"].sum() / a["count"].sum()))
                           if starts.size else float("nan")),
    )


#: The channels :func:`_row_pass` reads (the others of a block read from disk stay NaN).
_ROW_PASS_CHANNELS = (COL_DC_POWER_W, COL_MEAS_SPEED_KMH, COL_DEMAND_SPEED_KMH, COL_MEAS_TORQUE_NM,
                      COL_DEMAND_TORQUE_NM, COL_STATUS_BITS, COL_WINDING_TEMP_C,
                      COL_INVERTER_TEMP_C)

#: Rows of a streamed run's record (:mod:`edtest.table`) read per block of whole cycles (at
#: least one cycle: a CCBC cycle is 131,400 rows, 21 MB as the block's 20 float64 channels).
BLOCK_ROWS = 1 << 17


def _row_pass_in_blocks(d: ChannelFiles, starts: np.ndarray, stops: np.ndarray, half: int,
                        dt: float, k: int, acc: np.ndarray, run: np.ndarray) -> None:
    """:func:`_row_pass` over blocks of whole cycles of a record on disk, with the same result.

    Each block carries ``max(half, 3 k) + 1`` rows of context on both sides (clipped at the
    record's ends, as the one pass clips its windows): the band's window and the torque-step
    flags of every row in the block's cycles see exactly the rows they see in one pass. The
    run's figures are combined in order (the first largest error wins, as in one pass).
    """
    ctx = max(half, 3 * k) + 1
    n = d.shape[0]
    best, best_i, lim_max, lim_n, steady_max = -1.0, -1.0, -np.inf, 0.0, -np.inf
    c0 = 0
    while c0 < starts.size:
        c1 = c0 + 1
        while c1 < starts.size and stops[c1] - starts[c0] <= BLOCK_ROWS:
            c1 += 1
        a, b = max(int(starts[c0]) - ctx, 0), min(int(stops[c1 - 1]) + ctx, n)
        part = np.full(6, np.nan)
        _row_pass(d.rows(a, b, _ROW_PASS_CHANNELS), starts[c0:c1] - a, stops[c0:c1] - a, half, BAND_KMH, dt, k,
                  STEP_NM, acc[c0:c1], part)
        if np.isfinite(part[1]) and part[0] > best:
            best, best_i = float(part[0]), float(part[1]) + a
        lim_max = np.fmax(lim_max, part[2])
        lim_n += part[3]
        steady_max = np.fmax(steady_max, part[4])
        c0 = c1
    if best_i >= 0:
        run[0], run[1] = best, best_i
    run[2] = lim_max if np.isfinite(lim_max) else np.nan
    run[3] = lim_n
    run[4] = steady_max if np.isfinite(steady_max) else np.nan


#: A demand change larger than this within :data:`STEP_WINDOW_S` counts as a torque step, N·m.
STEP_NM = 300.0
#: Time around a demand step in which the response lag explains the error, s.
STEP_WINDOW_S = 0.5


def _torque_note(record: RunRecord, run: np.ndarray, k: int) -> dict[str, float]:
    """Where the largest torque error |measured − demand| of the run comes from.

    The overall largest error with its time, cycle and the largest demand change within about
    :data:`STEP_WINDOW_S` of it; the largest error inside limited stretches (a status bit set)
    and their total time; and the largest error elsewhere, away from demand steps of more than
    :data:`STEP_NM` (the bench following the demand in steady driving).
    """
    nan = float("nan")
    if not np.isfinite(run[1]):
        return {"max_nm": nan, "time_s": nan, "cycle": nan, "step_nm": nan,
                "limited_max_nm": nan, "limited_s": 0.0, "steady_max_nm": nan}
    d = record.data
    i = int(run[1])
    dem = d[max(0, i - 2 * k):i + k + 1, COL_DEMAND_TORQUE_NM]
    step = float(np.abs(dem[k:] - dem[:-k]).max()) if dem.size > k else 0.0
    return {"max_nm": float(run[0]), "time_s": float(d[i, 0]),
            "cycle": float(d[i, COL_CYCLE_INDEX] + 1), "step_nm": step,
            "limited_max_nm": float(run[2]), "limited_s": float(run[3] * record.dt_s),
            "steady_max_nm": float(run[4])}


@cached_kernel()
def _row_pass(d: np.ndarray, starts: np.ndarray, stops: np.ndarray, half: int, band_kmh: float,
              dt: float, k: int, step_nm: float, acc: np.ndarray,
              run: np.ndarray) -> None:  # pragma: no cover - compiled
    """Per-cycle sums and maxima (``acc``, columns :data:`_SUMS`) and the run's torque-error
    figures (``run``) in one pass over the rows of ``d``.

    The tolerance band of the demand speed is built on the way, as
    :func:`edtest.metrics.band.tolerance_band` builds it (the demand's min and max over
    ``[i - half, i + half]`` -/+ ``band_kmh``, the lower edge clipped at 0), from two monotonic
    queues of row indices (ring buffers of the window's length): no band arrays.
    """
    n = d.shape[0]
    cap = 2 * half + 3
    q_hi = np.empty(cap, np.int64)  # rows whose demand may still be the window's max / min
    q_lo = np.empty(cap, np.int64)
    h_hi = n_hi = h_lo = n_lo = 0  # head position and length of each queue
    pushed = 0  # rows [0, pushed) have entered the queues
    # near[i]: a demand-torque step > step_nm within k samples before or after i
    flag = np.zeros(n + 1, np.int64)
    for i in range(k, n):
        step = abs(d[i, COL_DEMAND_TORQUE_NM] - d[i - k, COL_DEMAND_TORQUE_NM])
        flag[i + 1] = flag[i] + (1 if step > step_nm else 0)
    for i in range(min(k, n)):
        flag[i + 1] = flag[i]
    best, best_i, lim_max, lim_n, steady_max = -1.0, -1, -1.0, 0, -1.0
    for c in range(starts.size):
        s_out = s_in = dist = e2 = ins = 0.0
        tmax = tfree = wmax = imax = -np.inf
        for i in range(starts[c], stops[c]):
            p = d[i, COL_DC_POWER_W]
            if p == p:
                if p > 0.0:
                    s_out += p
                else:
                    s_in -= p
            v = d[i, COL_MEAS_SPEED_KMH]
            if v == v:
                dist += v
            e = v - d[i, COL_DEMAND_SPEED_KMH]
            e2 += e * e
            while pushed <= min(i + half, n - 1):  # the window's new rows enter at the back
                x = d[pushed, COL_DEMAND_SPEED_KMH]
                while n_hi > 0 and d[q_hi[(h_hi + n_hi - 1) % cap], COL_DEMAND_SPEED_KMH] <= x:
                    n_hi -= 1
                q_hi[(h_hi + n_hi) % cap] = pushed
                n_hi += 1
                while n_lo > 0 and d[q_lo[(h_lo + n_lo - 1) % cap], COL_DEMAND_SPEED_KMH] >= x:
                    n_lo -= 1
                q_lo[(h_lo + n_lo) % cap] = pushed
                n_lo += 1
                pushed += 1
            while q_hi[h_hi] < i - half:  # rows that left the window leave at the front
                h_hi, n_hi = (h_hi + 1) % cap, n_hi - 1
            while q_lo[h_lo] < i - half:
                h_lo, n_lo = (h_lo + 1) % cap, n_lo - 1
            upper = d[q_hi[h_hi], COL_DEMAND_SPEED_KMH] + band_kmh
            lower = max(d[q_lo[h_lo], COL_DEMAND_SPEED_KMH] - band_kmh, 0.0)
            if lower <= v <= upper:
                ins += 1.0
            te = abs(d[i, COL_MEAS_TORQUE_NM] - d[i, COL_DEMAND_TORQUE_NM])
            st = d[i, COL_STATUS_BITS]
            limited = st == st and st != 0.0
            if te == te:
                if te > tmax:
                    tmax = te
                if te > best:
                    best, best_i = te, i
                if limited:
                    if te > lim_max:
                        lim_max = te
                else:
                    if te > tfree:
                        tfree = te
                    near = flag[min(i + k, n - 1) + 1] - flag[max(i - 2 * k, 0)] > 0
                    if not near and te > steady_max:
                        steady_max = te
            if limited:
                lim_n += 1
            w = d[i, COL_WINDING_TEMP_C]
            if w > wmax:
                wmax = w
            w = d[i, COL_INVERTER_TEMP_C]
            if w > imax:
                imax = w
        acc[c, 0] = stops[c] - starts[c]
        acc[c, 1] = s_out * dt
        acc[c, 2] = s_in * dt
        acc[c, 3] = dist * dt / KMH_PER_MPS
        acc[c, 4] = e2
        acc[c, 5] = ins
        acc[c, 6] = tmax
        acc[c, 7] = tfree
        acc[c, 8] = wmax
        acc[c, 9] = imax
    if best_i >= 0:
        run[0], run[1] = best, best_i
    run[2] = lim_max if lim_max >= 0.0 else np.nan
    run[3] = lim_n
    run[4] = steady_max if steady_max >= 0.0 else np.nan


def _status(record: RunRecord, sl: slice = slice(None)) -> np.ndarray:
    """The status-bit channel as integers (NaN as 0)."""
    return np.nan_to_num(record.data[sl, COL_STATUS_BITS]).astype(np.int64)


@dataclass(frozen=True)
class Span:
    """A stretch [t0_s, t1_s] in which status bit ``bit`` was set."""

    bit: int
    name: str
    color: str
    t0_s: float
    t1_s: float

    @property
    def duration_s(self) -> float:
        return self.t1_s - self.t0_s


def limited_spans(record: RunRecord, sl: slice, time_s: np.ndarray,
                  merge_s: float = 0.5) -> list[Span]:
    """The limited stretches of samples ``sl`` of the record, per status bit, in time order.

    Stretches closer than ``merge_s`` are joined, so a limit that chatters reads as one stretch.
    ``time_s`` gives the time axis of the slice (run or cycle time, s).
    """
    bits = _status(record, sl)
    spans: list[Span] = []
    if bits.size == 0:
        return spans
    dt = record.dt_s
    for bit, name, color in LIMIT_KINDS:
        on = (bits & bit) != 0
        if not on.any():
            continue
        edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
        i0, i1 = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        t0, t1 = time_s[i0], time_s[i1 - 1] + dt
        keep = np.concatenate([[True], t0[1:] - t1[:-1] > merge_s])
        groups = np.cumsum(keep) - 1
        for g in range(int(groups[-1]) + 1):
            sel = groups == g
            spans.append(Span(bit, name, color, float(t0[sel][0]), float(t1[sel][-1])))
    return sorted(spans, key=lambda s: s.t0_s)


def spans_text(spans: list[Span]) -> str:
    """The shaded stretches for a caption: per kind, how many and for how long in total."""
    if not spans:
        return "no status bit reports a limited or clipped stretch here"
    parts = []
    for _bit, name, _color in LIMIT_KINDS:
        mine = [s for s in spans if s.name == name]
        if mine:
            longest = max(mine, key=lambda s: s.duration_s)
            parts.append(f"{name}: {len(mine)} stretch{'es' if len(mine) > 1 else ''}, "
                         f"{sum(s.duration_s for s in mine):.1f} s in all, the longest "
                         f"{longest.duration_s:.1f} s from {longest.t0_s:.1f} s")
    return "shaded: " + "; ".join(parts)
