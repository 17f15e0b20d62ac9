"""Segment-weighted DC consumption (C-WTVC, GB/T 27840).

The C-WTVC cycle has urban, rural and motorway segments; GB/T 27840 weights the consumption of
each by the vehicle class. Segments and weights come in as arguments (the cycles package owns
them): a list of ``(name, start_s, end_s)`` in cycle time and a name -> weight mapping.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from edtest.constants import J_PER_KWH
from edtest.errors import InputError
from edtest.metrics._arrays import Columns, column, integrate
from edtest.metrics.energy import consumption_kwh_per_100km, distance_km
from edtest.record import RunRecord
from edtest.signals import COL_CYCLE_TIME_S, COL_DC_POWER_W, COL_DEMAND_SPEED_KMH


@dataclass(frozen=True)
class SegmentConsumption:
    """One segment (e.g. C-WTVC urban) pooled over every cycle driven.

    Attributes
    ----------
    name
        Segment name.
    net_kwh
        Net DC energy in the segment, kWh.
    trace_distance_km
        Trace distance in the segment, km.
    weight
        Its weight (fraction).
    """

    name: str
    net_kwh: float
    trace_distance_km: float
    weight: float

    @property
    def consumption_kwh_per_100km(self) -> float:
        """EC_i, DC side, kWh/100 km (NaN when the segment was never driven)."""
        return consumption_kwh_per_100km(self.net_kwh, self.trace_distance_km)


@dataclass(frozen=True)
class WeightedConsumption:
    """Segment-weighted consumption (C-WTVC, GB/T 27840): sum of w_i * EC_i, kWh/100 km.

    Attributes
    ----------
    value_kwh_per_100km
        The weighted consumption (NaN when a weighted segment was never driven).
    segments
        Per-segment figures, in segment order.
    reason
        Why the value is NaN, else "".
    """

    value_kwh_per_100km: float
    segments: list[SegmentConsumption] = field(default_factory=list)
    reason: str = ""


def _segment_fields(seg: Any) -> tuple[str, float, float]:
    """(name, start_s, end_s) of a tuple or of an object with those attributes."""
    if hasattr(seg, "name") and hasattr(seg, "start_s") and hasattr(seg, "end_s"):
        return str(seg.name), float(seg.start_s), float(seg.end_s)
    name, start_s, end_s = seg
    return str(name), float(start_s), float(end_s)


def weighted_consumption(
    cycle_time_s: np.ndarray,
    dc_power_w: np.ndarray,
    trace_kmh: np.ndarray,
    dt_s: float,
    segments: Sequence[Any],
    weights: Mapping[str, float],
) -> WeightedConsumption:
    """Segment-weighted DC consumption, kWh/100 km.

    Each segment i covers ``start_s <= cycle_time_s < end_s`` (the last segment also takes
    ``cycle_time_s == end_s``), pooled over every cycle driven: EC_i = net DC energy in the
    segment / trace distance in the segment * 100; the result is sum of w_i * EC_i.

    Parameters
    ----------
    cycle_time_s
        Time within the current cycle per sample, s.
    dc_power_w
        DC power U*I per sample, W.
    trace_kmh
        Cycle trace speed per sample, km/h.
    dt_s
        Sample step, s.
    segments
        ``(name, start_s, end_s)`` tuples or objects with those attributes, s.
    weights
        Segment name -> weight (fractions summing to 1).

    Returns
    -------
    WeightedConsumption

    Raises
    ------
    InputError
        When a segment has no weight, a weight names no segment, or the weights do not sum to 1.
    """
    fields_ = [_segment_fields(s) for s in segments]
    names = [f[0] for f in fields_]
    missing = [n for n in names if n not in weights]
    unknown = [n for n in weights if n not in names]
    if missing or unknown:
        raise InputError(
            f"segment weights must name each segment {names}; missing {missing}, unknown {unknown}",
            field="weights",
        )
    total_w = float(sum(weights.values()))
    if abs(total_w - 1.0) > 1e-6:
        raise InputError(f"segment weights must sum to 1, got {total_w:g}", field="weights")
    last_end = max((f[2] for f in fields_), default=0.0)
    rows: list[SegmentConsumption] = []
    for name, start_s, end_s in fields_:
        inside = (cycle_time_s >= start_s) & (cycle_time_s < end_s)
        if end_s == last_end:
            inside |= cycle_time_s == end_s
        net_kwh = integrate(dc_power_w[inside], dt_s) / J_PER_KWH
        rows.append(
            SegmentConsumption(name, net_kwh, distance_km(trace_kmh[inside], dt_s), weights[name])
        )
    never = [r.name for r in rows if r.weight > 0 and not r.trace_distance_km > 0]
    if never:
        return WeightedConsumption(math.nan, rows, f"segment(s) {never} were never driven")
    value = float(sum(r.weight * r.consumption_kwh_per_100km for r in rows if r.weight > 0))
    return WeightedConsumption(value, rows)


def weighted_consumption_of(
    record: RunRecord,
    segments: Sequence[Any],
    weights: Mapping[str, float],
    columns: Columns | None = None,
) -> WeightedConsumption:
    """:func:`weighted_consumption` of a record (``cycle_time_s``, ``dc_power_w``, trace)."""
    return weighted_consumption(
        column(record, COL_CYCLE_TIME_S, columns),
        column(record, COL_DC_POWER_W, columns),
        column(record, COL_DEMAND_SPEED_KMH, columns),
        record.dt_s,
        segments,
        weights,
    )
