"""Demand-fulfilment check: did the EDS deliver the torque the road demanded?"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Annotated, Literal

from pydantic import Field

from edtest.checks.registry import CheckContext, CheckParams, fmt, register, result
from edtest.checks.result import CheckResult
from edtest.metrics.fulfilment import TOLERANCE_NM, TOLERANCE_PCT, WINDOW_S, fulfilment_of


class DemandFulfilmentParams(CheckParams):
    type: Literal["demand_fulfilment"]
    max_time_pct: Annotated[float, Field(ge=0, le=100)] = Field(
        description="largest share of the run with an unfulfilled torque demand, %")
    max_energy_pct: Annotated[float, Field(ge=0, le=100)] = Field(
        description="largest share of the demanded energy in unfulfilled samples, %")
    tolerance_pct: Annotated[float, Field(gt=0, le=100)] = Field(
        TOLERANCE_PCT, description="deviation tolerance, % of the demanded torque")
    tolerance_nm: Annotated[float, Field(ge=0)] = Field(
        TOLERANCE_NM, description="deviation tolerance, N*m (the larger of the two applies)")
    window_s: Annotated[float, Field(ge=0)] = Field(
        WINDOW_S, description="a deviation counts once it lasts longer than this, s")


@register("demand_fulfilment", DemandFulfilmentParams)
def demand_fulfilment(p: DemandFulfilmentParams, ctx: CheckContext) -> CheckResult:
    """Time and energy share where the EDS did not deliver the demanded torque.

    Unfulfilled: the EDS's torque-limit status, the source's current/power limit under a
    motoring demand, or |measured - demand| beyond the tolerance for longer than ``window_s``
    (``edtest.metrics.fulfilment``). Passes when both shares are within their limits.
    """
    rec = ctx.record

    def compute():
        return fulfilment_of(rec, tolerance_pct=p.tolerance_pct, tolerance_nm=p.tolerance_nm,
                             window_s=p.window_s)

    f = ctx.cached(f"fulfilment:{p.tolerance_pct}:{p.tolerance_nm}:{p.window_s}", compute)
    passed = f.unfulfilled_pct <= p.max_time_pct and f.energy_pct <= p.max_energy_pct
    note = (f.reason if math.isnan(f.unfulfilled_pct) else
            f"{fmt(f.unfulfilled_s)} s unfulfilled ({fmt(f.energy_pct)} % of the demanded energy, "
            f"limit {fmt(p.max_energy_pct)} %): torque-limited {fmt(f.torque_limited_s)} s, "
            f"source-limited {fmt(f.source_limited_s)} s, off by more than "
            f"max({fmt(p.tolerance_pct)} %, {fmt(p.tolerance_nm)} N*m) for > {fmt(p.window_s)} s: "
            f"{fmt(f.deviation_s)} s; regen refused by the source {fmt(f.regen_refused_s)} s "
            f"(friction brakes, not counted)")
    return result(p, passed, f.unfulfilled_pct, f"<= {fmt(p.max_time_pct)}", "%",
                  "time with the torque demand not delivered", asdict(f), note)
