"""Data reduction for plots: min/max envelope per pixel bucket, and window selection.

A depletion run has millions of samples; a plot is about 2000 pixels wide. Plotting every sample
costs seconds and megabytes of SVG for nothing the eye can see; plotting every n-th sample hides
spikes. :func:`minmax_envelope` keeps, for each bucket of consecutive samples, the smallest and the
largest value in time order, so a one-sample spike is still drawn at its full height.
"""

from __future__ import annotations

import numpy as np

from edtest.kernels import cached_kernel
from edtest.record import RecordData

#: Buckets across a full-width plot: 17 cm / 1200 = 0.14 mm per bucket, finer than the 0.8 pt
#: (0.28 mm) line that draws it, so nothing visible is lost.
DEFAULT_BUCKETS = 1200


def minmax_envelope(
    time_s: np.ndarray, values: np.ndarray, n_buckets: int = DEFAULT_BUCKETS
) -> tuple[np.ndarray, np.ndarray]:
    """Decimate ``values(time_s)`` to at most ``2 * n_buckets + 2`` points, keeping extremes.

    Parameters
    ----------
    time_s
        Sample times, s, increasing (any unit works; it is passed through).
    values
        Samples, same length. A bucket holding a NaN is drawn as a gap (missing data shows).
    n_buckets
        Number of buckets (about the plot's width in pixels).

    Returns
    -------
    (t, y)
        The first sample, then per bucket its min and max sample in time order, then the last.
        Input shorter than ``2 * n_buckets`` is returned unchanged.
    """
    t = np.asarray(time_s)
    y = np.asarray(values, dtype=float)
    if y.shape[0] <= 2 * n_buckets or n_buckets < 1:
        return t, y
    idx = envelope_indices(y[:, None], n_buckets)[:, 0]
    idx = idx[np.concatenate([[True], np.diff(idx) > 0])]  # drop repeats, keep order
    return t[idx], y[idx]


#: Rows of a record on disk (:mod:`edtest.table`) read per block: 42 MB of float64.
BLOCK_ROWS = 1 << 18


def envelope_indices(data: RecordData, n_buckets: int = DEFAULT_BUCKETS,
                     columns: list[int] | None = None) -> np.ndarray:
    """Sample indices of the min/max envelope of every column of ``data`` at once.

    Parameters
    ----------
    data
        Samples [n, k] (a run record's row-major array: read once, row by row, in one compiled
        pass; no copy of the columns), or a streamed run's channel files (read in blocks).
    n_buckets
        Buckets per column.
    columns
        Only these columns of ``data``; the result's columns are in this order.

    Returns
    -------
    np.ndarray
        int64 [m, k]: per column the first index, per bucket the min and max index in time order
        (the first of equal values; a bucket holding a NaN gives its first NaN's index twice, a
        gap), the tail bucket's, then the last index (repeats possible). For
        ``n <= 2 * n_buckets`` every index.
    """
    n = data.shape[0]
    cols = np.arange(data.shape[1]) if columns is None else np.asarray(columns, np.int64)
    if n <= 2 * n_buckets or n_buckets < 1:
        return np.repeat(np.arange(n)[:, None], cols.size, axis=1)
    size = -(-n // n_buckets)  # ceil
    n_total = -(-n // size)  # whole buckets and the tail bucket
    out = np.empty((2 * n_total + 2, cols.size), np.int64)
    if isinstance(data, np.ndarray):
        _envelope_kernel(data, cols.astype(np.int64), size, out)
        return out
    # a streamed run's record on disk (edtest.table): the same pass over blocks of whole buckets
    step = max(1, BLOCK_ROWS // size) * size
    out[0, :] = 0
    own = np.arange(cols.size, dtype=np.int64)  # the block holds only the channels drawn
    for a in range(0, n, step):
        b = min(a + step, n)
        block = np.empty((b - a, cols.size))
        for j, c in enumerate(cols.tolist()):
            block[:, j] = data[a:b, c]
        part = np.empty((2 * (-(-block.shape[0] // size)) + 2, cols.size), np.int64)
        _envelope_kernel(block, own, size, part)
        row = 1 + 2 * (a // size)
        out[row:row + part.shape[0] - 2] = part[1:-1] + a
    out[-1, :] = n - 1
    return out


@cached_kernel(nogil=True)
def _envelope_kernel(data: np.ndarray, cols: np.ndarray, size: int,
                     out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Fill ``out`` (see :func:`envelope_indices`): per bucket of ``size`` rows and per column
    the indices of its min and max, as ``argmin``/``argmax`` give them, in time order."""
    n, k = data.shape[0], cols.size
    i_lo = np.empty(k, np.int64)
    i_hi = np.empty(k, np.int64)
    i_nan = np.empty(k, np.int64)
    v_lo = np.empty(k)
    v_hi = np.empty(k)
    out[0, :] = 0
    row = 1
    for a in range(0, n, size):
        i_lo[:] = -1
        i_nan[:] = -1
        for i in range(a, min(a + size, n)):
            for j in range(k):
                x = data[i, cols[j]]
                if x != x:
                    if i_nan[j] < 0:
                        i_nan[j] = i
                elif i_lo[j] < 0:
                    i_lo[j] = i_hi[j] = i
                    v_lo[j] = v_hi[j] = x
                elif x < v_lo[j]:
                    i_lo[j], v_lo[j] = i, x
                elif x > v_hi[j]:
                    i_hi[j], v_hi[j] = i, x
        for j in range(k):
            if i_nan[j] >= 0:
                out[row, j] = out[row + 1, j] = i_nan[j]
            else:
                out[row, j] = min(i_lo[j], i_hi[j])
                out[row + 1, j] = max(i_lo[j], i_hi[j])
        row += 2
    out[row, :] = n - 1


def band_buckets(
    time_s: np.ndarray, lower: np.ndarray, upper: np.ndarray, n_buckets: int = DEFAULT_BUCKETS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decimate a band (lower, upper edges) for a filled plot, never narrowing it.

    Per bucket the lowest lower edge and the highest upper edge, at the bucket's first time
    (the last sample closes the band). Returns ``(t, lower, upper)``; short input unchanged.
    """
    t = np.asarray(time_s)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    n = t.shape[0]
    if n <= 2 * n_buckets:
        return t, lo, hi
    size = -(-n // n_buckets)
    pad = (-n) % size
    lo_p = np.concatenate([lo, np.full(pad, lo[-1])]).reshape(-1, size).min(axis=1)
    hi_p = np.concatenate([hi, np.full(pad, hi[-1])]).reshape(-1, size).max(axis=1)
    t_p = t[::size]
    return (np.append(t_p, t[-1]), np.append(lo_p, lo_p[-1]), np.append(hi_p, hi_p[-1]))


def stride_sample(n: int, max_points: int) -> np.ndarray:
    """Evenly spaced indices ``0..n-1``, at most ``max_points`` of them (for scatter plots)."""
    if n <= max_points:
        return np.arange(n)
    return np.linspace(0, n - 1, max_points).astype(np.int64)


def busiest_window(
    time_s: np.ndarray, speed_kmh: np.ndarray, width_s: float, *, start_s: float, end_s: float
) -> tuple[float, float]:
    """The ``width_s`` window in [start_s, end_s] with the most speed change (sum of |dV|).

    Used to pick the zoomed plot window: the stretch of the first cycle that shows the tracking
    of accelerations and decelerations best. Returns ``(t0, t1)`` in s.
    """
    t = np.asarray(time_s)
    v = np.asarray(speed_kmh, dtype=float)
    sel = (t >= start_s) & (t <= end_s)
    if sel.sum() < 3 or end_s - start_s <= width_s:
        return float(start_s), float(start_s + width_s)
    ts, vs = t[sel], np.nan_to_num(v[sel])
    activity = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(vs)))])
    j = np.searchsorted(ts, ts + width_s)
    valid = j < ts.shape[0]
    if not valid.any():
        return float(ts[0]), float(ts[0] + width_s)
    gain = np.where(valid, activity[np.minimum(j, ts.shape[0] - 1)] - activity, -1.0)
    i = int(np.argmax(gain))
    return float(ts[i]), float(ts[i] + width_s)


def tolerance_band(
    time_s: np.ndarray, speed_kmh: np.ndarray, speed_tol_kmh: float = 2.0, time_tol_s: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Upper and lower limits of the ±speed, ±time tolerance band around a speed trace.

    The band at ``t`` spans the trace's min and max over ``[t - time_tol_s, t + time_tol_s]``,
    widened by ``speed_tol_kmh`` each way (the construction of the standards' cycle-following
    band). Assumes a uniform time step. Returns ``(lower_kmh, upper_kmh)``.
    """
    from scipy.ndimage import maximum_filter1d, minimum_filter1d

    t = np.asarray(time_s, dtype=float)
    v = np.asarray(speed_kmh, dtype=float)
    if t.shape[0] < 2:
        return v - speed_tol_kmh, v + speed_tol_kmh
    dt_s = float(np.median(np.diff(t)))
    half = max(0, int(round(time_tol_s / dt_s)))
    size = 2 * half + 1
    upper = maximum_filter1d(v, size=size, mode="nearest") + speed_tol_kmh
    lower = minimum_filter1d(v, size=size, mode="nearest") - speed_tol_kmh
    return lower, upper


def coarsen_envelope(data: RecordData, idx: np.ndarray, columns: list[int],
                     factor: int) -> np.ndarray:
    """The envelope of ``factor`` times fewer buckets, from a finer one (no second pass).

    ``idx`` is :func:`envelope_indices` of ``data[:, columns]``; the extremes of a coarse bucket
    are among the extremes of the fine buckets it holds, so the coarse envelope taken from them
    is exactly the one a direct pass would give with buckets ``factor`` times as long.
    """
    if factor <= 1 or idx.shape[0] <= 2 + 2 * factor:
        return idx
    inner = idx[1:-1]  # per fine bucket its (min, max) pair, in time order
    m = inner.shape[0] // (2 * factor) * (2 * factor)
    out = [idx[:1]]
    for part in (inner[:m].reshape(-1, 2 * factor, idx.shape[1]), inner[m:][None]):
        if part.shape[1] == 0:
            continue
        vals = np.stack([data[part[:, :, k], c] for k, c in enumerate(columns)], axis=-1)
        lo = np.take_along_axis(part, vals.argmin(axis=1)[:, None, :], axis=1)[:, 0]
        hi = np.take_along_axis(part, vals.argmax(axis=1)[:, None, :], axis=1)[:, 0]
        pair = np.stack([np.minimum(lo, hi), np.maximum(lo, hi)], axis=1)
        out.append(pair.reshape(-1, idx.shape[1]))
    out.append(idx[-1:])
    return np.concatenate(out)
