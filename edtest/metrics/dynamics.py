"""Torque dynamics: step response time (t10, t90, rise time) and torque fluctuation.

**Step response.** The command step is the largest jump of the torque command between two
samples, from ``from_nm`` (the sample before) to ``to_nm`` (the sample after), at the time of the
first sample at the new level. The response is followed until the command changes again (or the
data end). t10 and t90 are the times from the command step until the measured torque first
reaches ``from + 0.1 * (to - from)`` and ``from + 0.9 * (to - from)``, linearly interpolated
between samples; rise time = t90 - t10. The figures include every delay of the loop (command
transport, the controller's response, the measurement path), as a bench sees them.

**The EDS's own t90.** A limit such as the paper's Table 3 (50-80 ms) is for the EDS, not for the
bench's CAN and measurement delays in front of it. Taking the response as a first-order lag tau
behind a dead time D (what the bench adds): t10 = D + tau ln(10/9) and t90 = D + tau ln 10, so
tau = (t90 - t10) / ln 9, the EDS's own t90 is tau ln 10 = (t90 - t10) ln 10 / ln 9 and the dead
time D = t90 - tau ln 10. A filter in the measurement path (the flange amplifier) is not dead
time: it is counted with the EDS, so the estimate errs on the slow side.

**Torque fluctuation.** The ripple of the measured torque around its own centred moving mean over
``window_s`` (default 0.5 s; ``2 * round(window_s / (2 dt)) + 1`` samples, whole windows inside
the record only), taken only where the torque command is steady: the command is constant (within
``steady_tol_nm``) over that window widened by ``settle_s`` on each side (so the response to an
earlier change has settled), and its magnitude is at least ``min_abs_torque_nm`` (standstill at
zero torque is not a steady load). Reported as the RMS of the ripple and its peak-to-peak
(max - min) over the steady samples, N*m. A static offset between command and measurement is
tracking error, not fluctuation, and is removed by the moving mean.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d, uniform_filter1d

from edtest.constants import MS_PER_S, PCT_PER_UNIT
from edtest.metrics._arrays import BLOCK_ROWS, Columns, block_reader, halo_blocks, window_samples
from edtest.metrics.metric import positive_part
from edtest.record import RunRecord
from edtest.signals import COL_CMD_TORQUE_NM, COL_MEAS_TORQUE_NM


@dataclass(frozen=True)
class StepResponse:
    """Response of the measured torque to a torque command step.

    Attributes
    ----------
    t10_ms, t90_ms
        Time from the command step to 10 % and 90 % of the change, ms (NaN if never reached).
    step_time_s
        Time of the command step, s.
    from_nm, to_nm
        Command before and after the step, N*m.
    overshoot_pct
        Largest measured excursion beyond the final command, % of the change (0 if none).
    reason
        Why a figure is NaN, else "".
    """

    t10_ms: float
    t90_ms: float
    step_time_s: float
    from_nm: float
    to_nm: float
    overshoot_pct: float
    reason: str = ""

    @property
    def rise_ms(self) -> float:
        """Rise time t90 - t10, ms."""
        return self.t90_ms - self.t10_ms

    @property
    def eds_t90_ms(self) -> float:
        """The EDS's own t90, the bench's dead time taken out: (t90 - t10) ln 10 / ln 9, ms."""
        return self.rise_ms * math.log(10.0) / math.log(9.0)

    @property
    def dead_time_ms(self) -> float:
        """The dead time in front of the EDS's response (transport, sampling): t90 - EDS t90, ms."""
        return self.t90_ms - self.eds_t90_ms


def _crossing_s(time_s: np.ndarray, frac: np.ndarray, start: int, level: float) -> float:
    """Time the fraction first reaches ``level`` at or after sample ``start`` (interpolated)."""
    hits = np.flatnonzero(frac[start:] >= level)
    if hits.size == 0:
        return math.nan
    j = start + int(hits[0])
    if j == 0 or frac[j] == frac[j - 1]:
        return float(time_s[j])
    f0, f1 = frac[j - 1], frac[j]
    return float(time_s[j - 1] + (level - f0) / (f1 - f0) * (time_s[j] - time_s[j - 1]))


def step_response(
    time_s: np.ndarray, cmd_torque_nm: np.ndarray, meas_torque_nm: np.ndarray
) -> StepResponse:
    """t10, t90 and rise time of the measured torque after the command step.

    Parameters
    ----------
    time_s
        Sample times, s.
    cmd_torque_nm
        Torque command, N*m (one step, possibly followed by a return).
    meas_torque_nm
        Measured torque, N*m.

    Returns
    -------
    StepResponse
    """
    nan = math.nan
    if time_s.size < 2:
        return StepResponse(nan, nan, nan, nan, nan, nan, "fewer than two samples")
    jumps = np.diff(cmd_torque_nm)
    k = int(np.argmax(np.abs(jumps)))
    if jumps[k] == 0.0:
        return StepResponse(nan, nan, nan, nan, nan, nan, "the torque command has no step")
    s = k + 1
    t_step = float(time_s[s])
    lo, hi = float(cmd_torque_nm[k]), float(cmd_torque_nm[s])
    change = hi - lo
    moved = np.flatnonzero(np.abs(cmd_torque_nm[s:] - hi) > 1e-9 * abs(change))
    end = s + int(moved[0]) if moved.size else time_s.size
    frac = (meas_torque_nm[:end] - lo) / change
    t10 = max(_crossing_s(time_s, frac, s, 0.1), t_step)
    t90 = max(_crossing_s(time_s, frac, s, 0.9), t_step)
    overshoot = positive_part(float(frac[s:].max()) - 1.0) * PCT_PER_UNIT
    reason = "" if not math.isnan(t90) else (
        f"measured torque never reached 90 % of the {lo:g} -> {hi:g} N*m step"
    )
    return StepResponse(
        (t10 - t_step) * MS_PER_S, (t90 - t_step) * MS_PER_S, t_step, lo, hi, overshoot, reason
    )


def torque_step_response(record: RunRecord) -> StepResponse | None:
    """:func:`step_response` of ``record.extras["torque_step"]``; None when the run had none.

    The extra is a dict of arrays ``time_s``, ``cmd_torque_nm``, ``meas_torque_nm``.
    """
    step: dict[str, Any] | None = record.extras.get("torque_step")
    if not step:
        return None
    return step_response(
        np.asarray(step["time_s"], dtype=np.float64),
        np.asarray(step["cmd_torque_nm"], dtype=np.float64),
        np.asarray(step["meas_torque_nm"], dtype=np.float64),
    )


@dataclass(frozen=True)
class TorqueFluctuation:
    """Ripple of the measured torque where the command is steady.

    Attributes
    ----------
    rms_nm
        RMS of (measured - its centred moving mean) over the steady samples, N*m.
    peak_to_peak_nm
        Max - min of that ripple over the steady samples, N*m.
    steady_time_s
        Time counted as steady, s.
    n_samples
        Steady samples.
    reason
        Why the figures are NaN (no steady stretch), else "".
    """

    rms_nm: float
    peak_to_peak_nm: float
    steady_time_s: float
    n_samples: int
    reason: str = ""


def torque_fluctuation(
    cmd_torque_nm: np.ndarray,
    meas_torque_nm: np.ndarray,
    dt_s: float,
    window_s: float = 0.5,
    settle_s: float = 0.3,
    steady_tol_nm: float = 1.0,
    min_abs_torque_nm: float = 1.0,
) -> TorqueFluctuation:
    """Torque fluctuation (ripple RMS and peak-to-peak) where the command is steady.

    Parameters
    ----------
    cmd_torque_nm
        Torque command, N*m.
    meas_torque_nm
        Measured torque, N*m.
    dt_s
        Sample step, s.
    window_s
        Moving-mean window, s.
    settle_s
        Extra constant-command time required on each side of the window, s.
    steady_tol_nm
        Largest command change still counted as constant, N*m.
    min_abs_torque_nm
        Smallest |command| counted as a steady load, N*m.

    Returns
    -------
    TorqueFluctuation
    """
    def read(a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        return cmd_torque_nm[a:b], meas_torque_nm[a:b]

    return fluctuation_in_blocks(read, int(meas_torque_nm.size), dt_s, window_s, settle_s,
                                 steady_tol_nm, min_abs_torque_nm)


def fluctuation_in_blocks(read: Callable[[int, int], tuple[np.ndarray, np.ndarray]], n: int,
                          dt_s: float, window_s: float = 0.5, settle_s: float = 0.3,
                          steady_tol_nm: float = 1.0, min_abs_torque_nm: float = 1.0,
                          block_rows: int | None = None) -> TorqueFluctuation:
    """:func:`torque_fluctuation` of ``n`` rows read a block at a time by ``read(a, b)``
    (-> command N*m, measured N*m of rows ``a..b``).

    Each block is read with the wider window's half-width on either side, so the moving mean
    and the command's span are those of the whole record (the mean's running sum starts at the
    block: it may differ in the last bits); the ripple's sums and extremes are gathered over
    the blocks. ``block_rows``: :data:`BLOCK_ROWS` by default.
    """
    size = window_samples(window_s / 2.0, dt_s)
    if n < size:
        return TorqueFluctuation(math.nan, math.nan, 0.0, 0, "record shorter than the window")
    wide = window_samples(window_s / 2.0 + settle_s, dt_s)
    half = size // 2  # the moving mean needs its whole window inside the record
    reach = max(half, wide // 2)
    block_rows = block_rows or BLOCK_ROWS
    count, sum_sq, top, bottom = 0, 0.0, -math.inf, math.inf
    for a, _, ea, eb, inner in halo_blocks(n, block_rows, reach):
        cmd, meas = read(ea, eb)
        mean = uniform_filter1d(meas, size=size, mode="nearest")[inner]
        span = maximum_filter1d(cmd, size=wide, mode="nearest")[inner]
        span -= minimum_filter1d(cmd, size=wide, mode="nearest")[inner]
        steady = (span <= steady_tol_nm) & (np.abs(cmd[inner]) >= min_abs_torque_nm)
        steady[:max(half - a, 0)] = False  # the record's first and last half windows
        steady[max(n - half - a, 0):] = False
        if not steady.any():
            continue
        ripple = (meas[inner] - mean)[steady]
        count += int(ripple.size)
        sum_sq += float(np.dot(ripple, ripple))
        top, bottom = max(top, float(ripple.max())), min(bottom, float(ripple.min()))
    if count == 0:
        return TorqueFluctuation(
            math.nan, math.nan, 0.0, 0,
            f"no steady torque command of {window_s + 2 * settle_s:g} s or longer",
        )
    return TorqueFluctuation(
        rms_nm=math.sqrt(sum_sq / count),
        peak_to_peak_nm=top - bottom,
        steady_time_s=count * dt_s,
        n_samples=count,
    )


def torque_fluctuation_of(
    record: RunRecord, columns: Columns | None = None, *, window_s: float = 0.5,
    settle_s: float = 0.3, steady_tol_nm: float = 1.0, min_abs_torque_nm: float = 1.0,
) -> TorqueFluctuation:
    """:func:`torque_fluctuation` of a record's ``cmd_torque_nm`` and ``meas_torque_nm``, read a
    block of rows at a time (the keywords as for :func:`torque_fluctuation`)."""
    read = block_reader(record, (COL_CMD_TORQUE_NM, COL_MEAS_TORQUE_NM), columns)

    def pair(a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        cmd, meas = read(a, b)
        return cmd, meas

    return fluctuation_in_blocks(pair, record.n_steps, record.dt_s, window_s, settle_s,
                                 steady_tol_nm, min_abs_torque_nm)
