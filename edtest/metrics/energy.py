"""Energy: DC energy out and back in, consumption, regenerated share, SOC and range.

All energies are on the DC side, at the battery simulator's terminals (``dc_power_w`` = U*I,
positive = discharge), in kWh. Integrals use the rectangle rule, one control step per sample.

Consumption follows the standards (GB/T 18386, GB/T 27840): net DC energy divided by the
distance of the cycle trace over the driven time (not the measured distance, so that a bench that
lags the trace is not credited with a shorter trip), in kWh/100 km. Segment-weighted
consumption (C-WTVC) is in :mod:`edtest.metrics.segments`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from edtest.constants import J_PER_KWH, KMH_PER_MPS, M_PER_KM, PCT_PER_UNIT
from edtest.metrics._arrays import Columns, column, integrate, ratio
from edtest.record import RunRecord, StopCode
from edtest.signals import COL_DEMAND_BRAKE_POWER_W

#: The "100 km" of kWh/100 km.
CONSUMPTION_DISTANCE_KM = 100.0


@dataclass(frozen=True)
class DcEnergy:
    """DC energy balance, kWh.

    Attributes
    ----------
    out_kwh
        Energy out of the battery, integral of max(0, U*I) dt.
    in_kwh
        Energy back into the battery (regeneration), integral of max(0, -U*I) dt.
    """

    out_kwh: float
    in_kwh: float

    @property
    def net_kwh(self) -> float:
        """Net energy taken from the battery, out - in, kWh."""
        return self.out_kwh - self.in_kwh

    @property
    def regen_share_pct(self) -> float:
        """Energy back in over energy out, % (NaN when nothing went out)."""
        return PCT_PER_UNIT * ratio(self.in_kwh, self.out_kwh)


def dc_energy(dc_power_w: np.ndarray, dt_s: float) -> DcEnergy:
    """DC energy out and back in from sampled DC power.

    Parameters
    ----------
    dc_power_w
        DC power U*I, W (positive = discharge).
    dt_s
        Sample step, s.

    Returns
    -------
    DcEnergy
    """
    if math.isnan(float(np.sum(dc_power_w))):  # a NaN sample (or +inf and -inf): no figure
        return DcEnergy(math.nan, math.nan)
    # sums over the positive and the negative samples: no full-length temporaries (44 MB each
    # for a depletion run), only their masks
    out_j = float(np.sum(dc_power_w, where=dc_power_w > 0.0)) * dt_s
    in_j = (0.0 - float(np.sum(dc_power_w, where=dc_power_w < 0.0))) * dt_s  # never -0.0
    return DcEnergy(out_j / J_PER_KWH, in_j / J_PER_KWH)


def distance_km(speed_kmh: np.ndarray, dt_s: float) -> float:
    """Distance covered at a sampled vehicle speed.

    Parameters
    ----------
    speed_kmh
        Vehicle speed, km/h.
    dt_s
        Sample step, s.

    Returns
    -------
    float
        Distance, km.
    """
    return integrate(speed_kmh, dt_s) / KMH_PER_MPS / M_PER_KM


def consumption_kwh_per_100km(net_kwh: float, trace_distance_km: float) -> float:
    """DC-side consumption, kWh/100 km: net DC energy over the trace distance (NaN at 0 km)."""
    return CONSUMPTION_DISTANCE_KM * ratio(net_kwh, trace_distance_km)


def brake_energy_kwh(record: RunRecord, columns: Columns | None = None) -> float:
    """Energy the vehicle model sent to the friction brakes (``demand_brake_power_w``), kWh."""
    brake_w = column(record, COL_DEMAND_BRAKE_POWER_W, columns)
    return integrate(np.abs(brake_w), record.dt_s) / J_PER_KWH


@dataclass(frozen=True)
class SocPerCycle:
    """SOC at the cycle boundaries and what it gives for the range.

    Attributes
    ----------
    soc_start
        SOC at the first recorded sample (0..1).
    soc_final
        SOC at the last recorded sample (0..1).
    drops_pct
        SOC drop over each whole cycle, percentage points: SOC at the end of the previous cycle
        (the first sample for cycle 0) minus SOC at the last sample of the cycle.
    reason
        Why :attr:`mean_drop_pct` is NaN, else "".
    """

    soc_start: float
    soc_final: float
    drops_pct: np.ndarray
    reason: str = ""

    @property
    def mean_drop_pct(self) -> float:
        """Mean SOC drop per whole cycle, percentage points (NaN without a whole cycle)."""
        return float(self.drops_pct.mean()) if self.drops_pct.size else math.nan


def soc_per_cycle(soc: np.ndarray, cycle_index: np.ndarray, cycles_completed: int) -> SocPerCycle:
    """SOC drop over each whole cycle, from the SOC at the cycle boundaries.

    Parameters
    ----------
    soc
        Battery model SOC (0..1) per sample.
    cycle_index
        Index of the cycle being driven per sample (0-based, non-decreasing).
    cycles_completed
        Whole cycles driven to their end (the record's count); cycles 0..cycles_completed-1
        are whole.

    Returns
    -------
    SocPerCycle
    """
    if soc.size == 0:
        return SocPerCycle(math.nan, math.nan, np.zeros(0), "no samples recorded")
    # the cycle index is a whole number per sample, non-decreasing: searched against k -/+ 0.5
    # (as the nearest whole number), with no integer copy of the channel
    whole = np.arange(max(0, int(cycles_completed)), dtype=np.float64)
    # last sample of cycle k = one before the first sample of cycle k + 1
    ends = np.searchsorted(cycle_index, whole + 0.5, side="left") - 1
    present = ends >= np.searchsorted(cycle_index, whole - 0.5, side="left")  # cycle k has samples
    ends = ends[present]
    boundary = np.concatenate(([soc[0]], soc[ends]))
    drops = -np.diff(boundary) * PCT_PER_UNIT
    reason = "" if drops.size else "no whole cycle was driven"
    return SocPerCycle(float(soc[0]), float(soc[-1]), drops, reason)


@dataclass(frozen=True)
class Range:
    """Range and cycles to the SOC threshold.

    Attributes
    ----------
    range_km
        Measured distance when the run stopped at the threshold; otherwise the measured
        distance extrapolated linearly in SOC: distance * (SOC_0 - threshold) / (SOC_0 - SOC_end).
    reached
        True when the run stopped because the SOC threshold was reached.
    cycles_to_threshold
        (SOC_0 - threshold) / mean SOC drop per whole cycle (an estimate, fractional).
    reason
        Why a figure is NaN, else "".
    """

    range_km: float
    reached: bool
    cycles_to_threshold: float
    reason: str = ""


def range_to_threshold(
    distance_driven_km: float,
    soc: SocPerCycle,
    soc_threshold: float,
    stop_code: StopCode,
) -> Range:
    """Range to the SOC threshold, measured or extrapolated.

    Parameters
    ----------
    distance_driven_km
        Distance from the measured speed, km.
    soc
        The record's :class:`SocPerCycle`.
    soc_threshold
        The termination SOC (0..1).
    stop_code
        Why the run stopped.

    Returns
    -------
    Range
    """
    reached = stop_code == StopCode.SOC_THRESHOLD
    usable = soc.soc_start - soc_threshold
    cycles = ratio(usable * PCT_PER_UNIT, soc.mean_drop_pct) if usable > 0 else math.nan
    reasons = []
    if reached:
        rng = distance_driven_km
    else:
        used = soc.soc_start - soc.soc_final
        if not usable > 0:
            rng = math.nan
            reasons.append("the run started at or below the SOC threshold")
        elif not used > 0:
            rng = math.nan
            reasons.append("SOC did not fall, nothing to extrapolate from")
        else:
            rng = distance_driven_km * usable / used
    if math.isnan(cycles):
        reasons.append(soc.reason or "no SOC drop per cycle")
    return Range(rng, reached, cycles, "; ".join(reasons))
