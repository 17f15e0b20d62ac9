"""Checks of a characterisation (``kind: characterisation`` plans): zone, peak, curves, continuous.

=================================  ==========================================================
type                               judges
=================================  ==========================================================
min_high_efficiency_zone_pct       share of the envelope with system efficiency >= threshold
min_peak_efficiency_pct            highest settled system efficiency of a quadrant
min_torque_at_speed                measured peak torque at a speed (external characteristic)
min_power_at_speed                 measured peak power at a speed (external characteristic)
min_continuous_power_kw            highest power held for the continuous test's duration
=================================  ==========================================================

Each needs a completed characterisation; each reads the record's analysis
(:func:`edtest.characterise.analysis.cached_analysis`) and prints its limit and measured value.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field

from edtest.checks.registry import CheckContext, CheckParams, fmt, register, result
from edtest.checks.result import CheckResult

_NEEDS = ("characterisation",)
Quadrant = Literal["total", "motoring", "generating"]


def _analysis(ctx: CheckContext):
    from edtest.characterise.analysis import cached_analysis

    return cached_analysis(ctx)


def _voltage(ctx: CheckContext, voltage_v: float | None):
    a = _analysis(ctx)
    if voltage_v is None:
        return a.nominal
    return next((v for v in a.voltages if v.voltage_v == voltage_v), None)


class ZoneParams(CheckParams):
    type: Literal["min_high_efficiency_zone_pct"]
    min_pct: Annotated[float, Field(ge=0, le=100)] = Field(description="least share, %")
    quadrant: Quadrant = Field("total", description="total, motoring or generating")
    dc_voltage_v: float | None = Field(None, description="default: the first map voltage")


@register("min_high_efficiency_zone_pct", ZoneParams, requires=_NEEDS)
def min_high_efficiency_zone_pct(p: ZoneParams, ctx: CheckContext) -> CheckResult:
    """Share of the envelope's N-T area where system efficiency >= the plan's threshold."""
    v = _voltage(ctx, p.dc_voltage_v)
    share = v.zone.share_pct[p.quadrant] if v is not None and v.zone is not None else math.nan
    note = "" if v is not None and v.zone else "no settled points at this voltage"
    thr = f"{v.zone.threshold * 100:g} %" if v is not None and v.zone else "?"
    return result(p, share >= p.min_pct, share, f">= {fmt(p.min_pct)}", "%",
                  f"high-efficiency zone (eta >= {thr}, {p.quadrant})", note=note)


class PeakParams(CheckParams):
    type: Literal["min_peak_efficiency_pct"]
    min_pct: Annotated[float, Field(gt=0, le=100)]
    quadrant: Literal["motoring", "generating"] = "motoring"
    dc_voltage_v: float | None = None


@register("min_peak_efficiency_pct", PeakParams, requires=_NEEDS)
def min_peak_efficiency_pct(p: PeakParams, ctx: CheckContext) -> CheckResult:
    """Highest settled system efficiency of a quadrant, with where it was measured."""
    v = _voltage(ctx, p.dc_voltage_v)
    peak = v.peaks[p.quadrant] if v is not None else None
    value = peak.efficiency_pct if peak else math.nan
    note = (f"at {fmt(peak.speed_rpm)} rpm, {fmt(peak.torque_nm)} N*m, U95 +/- "
            f"{fmt(peak.u_pct, 2)} points" if peak and math.isfinite(value) else
            "no settled point in this quadrant")
    return result(p, value >= p.min_pct, value, f">= {fmt(p.min_pct)}", "%",
                  f"peak {p.quadrant} system efficiency", note=note)


class TorqueAtSpeedParams(CheckParams):
    type: Literal["min_torque_at_speed"]
    speed_rpm: Annotated[float, Field(gt=0)]
    min_torque_nm: Annotated[float, Field(gt=0)] = Field(description="least |peak torque|")
    quadrant: Literal["motoring", "generating"] = "motoring"


@register("min_torque_at_speed", TorqueAtSpeedParams, requires=_NEEDS)
def min_torque_at_speed(p: TorqueAtSpeedParams, ctx: CheckContext) -> CheckResult:
    """Measured peak torque at a speed (linear between the external sweep's speeds)."""
    return _at_speed(p, ctx, "torque_nm", p.min_torque_nm, "N*m", "torque")


def _at_speed(p: TorqueAtSpeedParams | PowerAtSpeedParams, ctx: CheckContext, what: str,
              limit: float, unit: str, label: str) -> CheckResult:
    from edtest.characterise.analysis import at_speed

    value = at_speed(ctx.record, p.speed_rpm, what, p.quadrant)
    note = "" if math.isfinite(value) else "speed outside the measured external characteristic"
    return result(p, value >= limit, value, f">= {fmt(limit)}", unit,
                  f"peak {p.quadrant} {label} at {fmt(p.speed_rpm)} rpm", note=note)


class PowerAtSpeedParams(CheckParams):
    type: Literal["min_power_at_speed"]
    speed_rpm: Annotated[float, Field(gt=0)]
    min_power_kw: Annotated[float, Field(gt=0)]
    quadrant: Literal["motoring", "generating"] = "motoring"


@register("min_power_at_speed", PowerAtSpeedParams, requires=_NEEDS)
def min_power_at_speed(p: PowerAtSpeedParams, ctx: CheckContext) -> CheckResult:
    """Measured peak mechanical power at a speed (linear between the external sweep's speeds)."""
    return _at_speed(p, ctx, "power_kw", p.min_power_kw, "kW", "power")


class ContinuousParams(CheckParams):
    type: Literal["min_continuous_power_kw"]
    min_kw: Annotated[float, Field(gt=0)]


@register("min_continuous_power_kw", ContinuousParams, requires=_NEEDS)
def min_continuous_power_kw(p: ContinuousParams, ctx: CheckContext) -> CheckResult:
    """Highest power held for the continuous test's duration within its temperature limits."""
    a = _analysis(ctx)
    value = a.continuous_w / 1000.0
    attempts = ctx.record.continuous
    note = (f"{len(attempts)} attempt(s): " + ", ".join(
        f"{fmt(x.power_w / 1000.0)} kW {'held' if x.held else 'not held (' + x.reason + ')'}"
        for x in attempts)) if attempts else "no continuous test in the plan"
    return result(p, value >= p.min_kw, value, f">= {fmt(p.min_kw)}", "kW",
                  "continuous power", note=note)
