"""The measured figure every metric is returned as (re-exported as :class:`edtest.metrics.Metric`)."""

from __future__ import annotations

from dataclasses import dataclass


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
