"""The measured figure every metric is returned as (re-exported as :class:`edtest.metrics.Metric`)."""

from __future__ import annotations

import math
from dataclasses import dataclass


def positive_part(value: float) -> float:
    """``max(0, value)`` with a NaN kept: Python's ``max(0.0, nan)`` is 0.0, and a NaN turned
    into 0 would be inside every upper limit."""
    return value if math.isnan(value) else max(0.0, value)


@dataclass(frozen=True)
class Metric:
    """One measured figure with its unit, e.g. ``Metric(1.23, "kWh/100 km", "DC side ...")``.

    Parameters
    ----------
    value
        The figure, in ``unit``.
    unit
        Its unit (text, e.g. ``"kWh/100 km"``, ``"%"``).
    description
        What was measured, for the report.
    """

    value: float
    unit: str
    description: str = ""
