"""Demand fulfilment: where the EDS did not deliver the torque the road demanded.

A speed-controlled dyno keeps the speed on the trace whatever the EDS does (it supplies the
missing power), so speed tracking cannot see an EDS that falls short. This metric looks at the
torque. A sample is *unfulfilled* when

- the EDS reports that it clipped its torque command at its envelope (``STATUS_TORQUE_LIMITED``),
  or the source limited it while the demand was motoring (``STATUS_CURRENT_LIMITED`` or
  ``STATUS_POWER_LIMITED`` with a positive demand torque: the battery could not supply the
  traction power), and the measured torque is then short of the demand by more than the
  tolerance max(``tolerance_nm``, ``tolerance_pct`` of |demand|) (a preview command clipped by a
  few N*m at the envelope's edge is not a shortfall), or
- |measured - demanded torque| exceeded that tolerance continuously for longer than ``window_s``
  (a transient, the loop's own lag or the ripple, is not a shortfall; a lasting gap is).

A battery that refuses regeneration near full charge is not the EDS's shortfall (in the vehicle
the friction brakes take that torque): those samples are counted apart (``regen_refused_s``),
even when the EDS's envelope bit is set at the same time.

Reported: the unfulfilled time and its share of the run, and the share of the demanded
mechanical energy (|T_demand omega_demand| dt) that fell in unfulfilled samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from edtest.constants import PCT_PER_UNIT, RPM_PER_RADPS
from edtest.metrics._arrays import BLOCK_ROWS, runs
from edtest.record import RunRecord
from edtest.signals import (
    COL_DEMAND_SPEED_RPM,
    COL_DEMAND_TORQUE_NM,
    COL_MEAS_TORQUE_NM,
    COL_STATUS_BITS,
)
from edtest.vectors import (
    STATUS_CURRENT_LIMITED,
    STATUS_POWER_LIMITED,
    STATUS_TORQUE_LIMITED,
)

#: Defaults (our choice): 5 % of the demand or 25 N*m (1 % of the bus EDS's peak), 0.5 s.
TOLERANCE_PCT = 5.0
TOLERANCE_NM = 25.0
WINDOW_S = 0.5


@dataclass(frozen=True)
class Fulfilment:
    """Where the demand was not delivered.

    Attributes
    ----------
    unfulfilled_s, unfulfilled_pct
        Time with an unfulfilled demand, s, and its share of the record, %.
    energy_pct
        Share of the demanded mechanical energy in unfulfilled samples, %.
    torque_limited_s, source_limited_s, deviation_s
        Time of each cause, s (a sample may have more than one).
    regen_refused_s
        Time the source refused regeneration (not counted as unfulfilled), s.
    reason
        Why the figures are NaN, else "".
    """

    unfulfilled_s: float
    unfulfilled_pct: float
    energy_pct: float
    torque_limited_s: float
    source_limited_s: float
    deviation_s: float
    regen_refused_s: float
    reason: str = ""


def _long_runs(flag: np.ndarray, min_len: int) -> np.ndarray:
    """``flag`` kept only in runs of more than ``min_len`` consecutive True samples."""
    out = np.zeros(flag.size, dtype=bool)
    starts, stops = runs(flag)  # boolean edges: no integer copy of a whole run's flags
    long = stops - starts > min_len
    for a, b in zip(starts[long], stops[long], strict=True):
        out[a:b] = True
    return out


#: read(a, b) -> (demand torque N*m, demand speed rpm, measured torque N*m, status bits) of rows
#: a..b.
BlockReader = Callable[[int, int], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def fulfilment(demand_torque_nm: np.ndarray, demand_speed_rpm: np.ndarray,
               meas_torque_nm: np.ndarray, status_bits: np.ndarray, dt_s: float, *,
               tolerance_pct: float = TOLERANCE_PCT, tolerance_nm: float = TOLERANCE_NM,
               window_s: float = WINDOW_S) -> Fulfilment:
    """The demand-fulfilment figures of a record's columns (see the module docstring)."""
    def read(a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return demand_torque_nm[a:b], demand_speed_rpm[a:b], meas_torque_nm[a:b], status_bits[a:b]

    return fulfilment_in_blocks(read, int(demand_torque_nm.size), dt_s,
                                tolerance_pct=tolerance_pct, tolerance_nm=tolerance_nm,
                                window_s=window_s)


def fulfilment_in_blocks(read: BlockReader, n: int, dt_s: float, *,
                         tolerance_pct: float = TOLERANCE_PCT, tolerance_nm: float = TOLERANCE_NM,
                         window_s: float = WINDOW_S) -> Fulfilment:
    """:func:`fulfilment` of ``n`` rows read ``BLOCK_ROWS`` at a time by ``read(a, b)`` (the
    flags of the whole run are kept, 1 byte a sample; the channels are read a block at a
    time)."""
    if n == 0:
        nan = math.nan
        return Fulfilment(nan, nan, nan, nan, nan, nan, nan, "no samples recorded")
    torque_lim, source_lim, refused, off = (np.empty(n, dtype=bool) for _ in range(4))
    for a in range(0, n, BLOCK_ROWS):
        b = min(a + BLOCK_ROWS, n)
        demand, _, meas, status = read(a, b)
        bits = status.astype(np.uint32)  # the bits are < 2^32 (edtest.vectors)
        source = (bits & (STATUS_CURRENT_LIMITED | STATUS_POWER_LIMITED)) != 0
        tol = np.maximum(tolerance_nm, tolerance_pct / PCT_PER_UNIT * np.abs(demand))
        off[a:b] = np.abs(meas - demand) > tol
        refused[a:b] = source & (demand < 0.0)
        # a refused regen also trips the envelope bit: the source's
        torque_lim[a:b] = ((bits & STATUS_TORQUE_LIMITED) != 0) & off[a:b] & ~refused[a:b]
        source_lim[a:b] = source & (demand > 0.0) & off[a:b]
    deviation = _long_runs(off & ~refused, int(round(window_s / dt_s)))
    bad = torque_lim | source_lim | deviation
    total = unmet = 0.0
    for a in range(0, n, BLOCK_ROWS):
        b = min(a + BLOCK_ROWS, n)
        demand, speed, _, _ = read(a, b)
        power = np.abs(demand * speed) / RPM_PER_RADPS
        total += float(power.sum())
        unmet += float(power[bad[a:b]].sum())
    return Fulfilment(
        unfulfilled_s=float(bad.sum()) * dt_s,
        unfulfilled_pct=float(bad.mean()) * PCT_PER_UNIT,
        energy_pct=unmet / total * PCT_PER_UNIT if total > 0 else 0.0,
        torque_limited_s=float(torque_lim.sum()) * dt_s,
        source_limited_s=float(source_lim.sum()) * dt_s,
        deviation_s=float(deviation.sum()) * dt_s,
        regen_refused_s=float(refused.sum()) * dt_s,
    )


def fulfilment_of(record: RunRecord, *, tolerance_pct: float = TOLERANCE_PCT,
                  tolerance_nm: float = TOLERANCE_NM, window_s: float = WINDOW_S) -> Fulfilment:
    """:func:`fulfilment` of a record, its channels read a block of rows at a time."""
    d = record.data

    def read(a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return (d[a:b, COL_DEMAND_TORQUE_NM], d[a:b, COL_DEMAND_SPEED_RPM],
                d[a:b, COL_MEAS_TORQUE_NM], d[a:b, COL_STATUS_BITS])

    return fulfilment_in_blocks(read, record.n_steps, record.dt_s, tolerance_pct=tolerance_pct,
                                tolerance_nm=tolerance_nm, window_s=window_s)
