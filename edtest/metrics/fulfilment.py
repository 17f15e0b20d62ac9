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
from dataclasses import dataclass

import numpy as np

from edtest.constants import PCT_PER_UNIT, RPM_PER_RADPS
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
    if flag.size == 0:
        return out
    edges = np.flatnonzero(np.diff(np.concatenate(([0], flag.astype(np.int8), [0]))))
    for a, b in zip(edges[::2], edges[1::2], strict=False):
        if b - a > min_len:
            out[a:b] = True
    return out


def fulfilment(demand_torque_nm: np.ndarray, demand_speed_rpm: np.ndarray,
               meas_torque_nm: np.ndarray, status_bits: np.ndarray, dt_s: float, *,
               tolerance_pct: float = TOLERANCE_PCT, tolerance_nm: float = TOLERANCE_NM,
               window_s: float = WINDOW_S) -> Fulfilment:
    """The demand-fulfilment figures of a record's columns (see the module docstring)."""
    n = demand_torque_nm.size
    if n == 0:
        nan = math.nan
        return Fulfilment(nan, nan, nan, nan, nan, nan, nan, "no samples recorded")
    bits = status_bits.astype(np.uint32)  # the bits are < 2^32 (edtest.vectors)
    torque_lim = (bits & STATUS_TORQUE_LIMITED) != 0
    source = (bits & (STATUS_CURRENT_LIMITED | STATUS_POWER_LIMITED)) != 0
    del bits, status_bits  # the caller's temporaries go as soon as they are read
    source_lim = source & (demand_torque_nm > 0.0)
    refused = source & (demand_torque_nm < 0.0)
    # in place where it can be: a depletion run's channel is 44 MB, its flags 5.5 MB
    tol = np.abs(demand_torque_nm) * (tolerance_pct / PCT_PER_UNIT)
    np.maximum(tol, tolerance_nm, out=tol)
    dev = np.abs(np.subtract(meas_torque_nm, demand_torque_nm))
    off = dev > tol
    del tol, dev, meas_torque_nm
    torque_lim &= off & ~refused  # a refused regen also trips the envelope bit: the source's
    source_lim &= off
    deviation = _long_runs(off & ~refused, int(round(window_s / dt_s)))
    bad = torque_lim | source_lim | deviation
    power = np.multiply(demand_torque_nm, demand_speed_rpm)
    np.abs(power, out=power)
    power /= RPM_PER_RADPS
    total = float(power.sum())
    return Fulfilment(
        unfulfilled_s=float(bad.sum()) * dt_s,
        unfulfilled_pct=float(bad.mean()) * PCT_PER_UNIT,
        energy_pct=float(power[bad].sum()) / total * PCT_PER_UNIT if total > 0 else 0.0,
        torque_limited_s=float(torque_lim.sum()) * dt_s,
        source_limited_s=float(source_lim.sum()) * dt_s,
        deviation_s=float(deviation.sum()) * dt_s,
        regen_refused_s=float(refused.sum()) * dt_s,
    )
