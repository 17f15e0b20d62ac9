"""Energy checks: DC-side consumption, range to the SOC threshold, C-WTVC weighted consumption."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from edtest.checks.registry import CheckContext, CheckParams, fmt, register, result
from edtest.checks.result import CheckResult
from edtest.record import STOP_TEXT, StopCode


class EnergyConsumptionParams(CheckParams):
    type: Literal["energy_consumption"]
    max_kwh_per_100km: Annotated[float, Field(gt=0)] = Field(
        description="highest DC-side energy consumption, kWh/100 km")


@register("energy_consumption", EnergyConsumptionParams)
def energy_consumption(p: EnergyConsumptionParams, ctx: CheckContext) -> CheckResult:
    """DC-side energy consumption (net DC energy / cycle-trace distance) <= max_kwh_per_100km."""
    key = "consumption_kwh_per_100km"
    value = ctx.metric(key)
    details = {k: ctx.metric(k) for k in ("dc_energy_out_kwh", "dc_energy_in_kwh",
                                          "dc_energy_net_kwh", "trace_distance_km",
                                          "regen_share_pct", "brake_energy_kwh")}
    note = ctx.why_missing(key) if math.isnan(value) else (
        f"net {fmt(details['dc_energy_net_kwh'])} kWh over {fmt(details['trace_distance_km'])} km, "
        f"regenerated {fmt(details['regen_share_pct'])} %")
    return result(p, value <= p.max_kwh_per_100km, value, f"<= {fmt(p.max_kwh_per_100km)}",
                  "kWh/100 km", "energy consumption (DC side)", details, note)


class RangeParams(CheckParams):
    type: Literal["range"]
    min_km: Annotated[float, Field(gt=0)] | None = Field(
        None, description="least distance to the SOC threshold, km")
    min_cycles: Annotated[float, Field(gt=0)] | None = Field(
        None, description="least number of cycles to the SOC threshold")
    allow_extrapolated: bool = Field(
        False, description="judge the SOC-extrapolated range when the run stopped earlier")

    @model_validator(mode="after")
    def _one_limit(self) -> "RangeParams":
        if (self.min_km is None) == (self.min_cycles is None):
            raise ValueError("give exactly one of min_km or min_cycles")
        return self


@register("range", RangeParams)
def range_check(p: RangeParams, ctx: CheckContext) -> CheckResult:
    """Range to the SOC threshold (km, or cycles) >= the limit.

    The range is measured when the run ended at the SOC threshold; when it ended earlier (cycle
    count, time) it is extrapolated linearly in SOC, and the check fails unless
    ``allow_extrapolated`` is true.
    """
    km = p.min_km is not None
    key, unit = ("range_km", "km") if km else ("cycles_to_threshold", "cycles")
    value = ctx.metric(key)
    limit_value = p.min_km if km else p.min_cycles
    reached = ctx.record.stop.code == StopCode.SOC_THRESHOLD
    details = {"range_km": ctx.metric("range_km"),
               "cycles_to_threshold": ctx.metric("cycles_to_threshold"),
               "cycles_completed": ctx.record.cycles_completed,
               "soc_final": ctx.metric("soc_final"), "measured": reached}
    passed = value >= (limit_value or math.inf)
    if reached:
        note = f"measured: the run reached the SOC threshold after {ctx.record.cycles_completed} cycles"
    else:
        stop = STOP_TEXT.get(ctx.record.stop.code, str(ctx.record.stop.code))
        note = f"extrapolated in SOC: the run ended ({stop}) before the SOC threshold"
        if not p.allow_extrapolated:
            passed = False
            note += "; not measured, so not judged (allow_extrapolated: false)"
    if math.isnan(value):
        note += f"; {ctx.why_missing(key)}"
    return result(p, passed, value, f">= {fmt(limit_value)}", unit,
                  "range to the SOC threshold" if km else "cycles to the SOC threshold", details, note)


class WeightedConsumptionParams(CheckParams):
    type: Literal["cwtvc_weighted_consumption"]
    max_kwh_per_100km: Annotated[float, Field(gt=0)] = Field(
        description="highest weighted DC-side consumption, kWh/100 km")
    vehicle_class: str | None = Field(
        None, description="segment weighting class (default: the plan's cycle.vehicle_class)")


@register("cwtvc_weighted_consumption", WeightedConsumptionParams)
def cwtvc_weighted(p: WeightedConsumptionParams, ctx: CheckContext) -> CheckResult:
    """C-WTVC segment-weighted DC consumption, sum of w_i * EC_i (GB/T 27840) <= the limit.

    Segments and weights per vehicle class come from the cycle library's data file
    (``edtest/cycles/segments.yaml``); whether those weights are confirmed against the standard
    is said in the message.
    """
    from edtest.cycles import cycle_segments, find_builtin, segment_weights, weight_classes
    from edtest.metrics.segments import weighted_consumption_of

    builtin = find_builtin(ctx.record.setup.cycle)
    vclass = p.vehicle_class or ctx.reference.vehicle_class
    segments = cycle_segments(builtin.name) if builtin else None
    if not segments or vclass is None:
        why = "the cycle has no segments" if not segments else "no vehicle class given"
        return result(p, False, math.nan, f"<= {fmt(p.max_kwh_per_100km)}", "kWh/100 km",
                      "weighted consumption (DC side)", {}, why)
    weights = segment_weights(builtin.name, vclass)
    wc = weighted_consumption_of(ctx.record, segments, weights)
    confirmed = weight_classes(builtin.name)[vclass].confirmed
    details = {"vehicle_class": vclass, "weights_confirmed": confirmed,
               "segments": [{"name": s.name, "weight": s.weight, "net_kwh": s.net_kwh,
                             "trace_distance_km": s.trace_distance_km,
                             "consumption_kwh_per_100km": s.consumption_kwh_per_100km}
                            for s in wc.segments]}
    parts = ", ".join(f"{s.name} {fmt(s.consumption_kwh_per_100km)} x {fmt(s.weight)}"
                      for s in wc.segments)
    note = f"{vclass}: {parts}"
    if not confirmed:
        note += "; weights NOT confirmed against GB/T 27840"
    if wc.reason:
        note += f"; {wc.reason}"
    return result(p, wc.value_kwh_per_100km <= p.max_kwh_per_100km, wc.value_kwh_per_100km,
                  f"<= {fmt(p.max_kwh_per_100km)}", "kWh/100 km", "weighted consumption (DC side)",
                  details, note)
