"""Efficiency at named operating points against a road-test table (the paper's Table 2)."""

from __future__ import annotations

import math
from functools import partial
from typing import Annotated, Literal

from pydantic import Field

from edtest.checks.registry import CheckContext, CheckParams, fmt, register, result
from edtest.checks.result import CheckResult
from edtest.metrics.efficiency import region_efficiency_of


class EfficiencyPointsParams(CheckParams):
    type: Literal["efficiency_points"]
    tolerance_pct: Annotated[float, Field(gt=0)] = Field(
        description="largest |bench - road test| at any point, percentage points")
    points: list[str] | None = Field(
        None, description="operating points to judge (default: every road-test row)")
    min_time_s: Annotated[float, Field(ge=0)] = Field(
        1.0, description="least time the run must spend in a region for its figure to count, s")


@register("efficiency_points", EfficiencyPointsParams, requires=("road_test",))
def efficiency_points(p: EfficiencyPointsParams, ctx: CheckContext) -> CheckResult:
    """Bench efficiency in each operating region against the road-test value, within tolerance.

    The bench efficiency is energy-weighted over the run's samples inside the region
    (mechanical / DC energy, inverted for regeneration); deviation = bench - road test, in
    percentage points (as the paper's Table 2). The measured value is the largest |deviation|;
    a region visited for less than min_time_s fails.
    """
    ref = ctx.reference
    wanted = p.points if p.points is not None else [r.point for r in ref.road_test]
    road = {r.point: r.efficiency_pct for r in ref.road_test}
    rows, problems, worst = [], [], 0.0
    for name in wanted:
        point = ref.operating_points.get(name)
        if point is None or name not in road:
            problems.append(f"{name}: no operating point or road-test row")
            rows.append({"point": name, "label": name, "bench_pct": math.nan,
                         "road_test_pct": road.get(name, math.nan), "deviation_pct": math.nan,
                         "passed": False, "reason": "not defined"})
            continue
        eff = ctx.cached(f"region:{point.speed_rpm}:{point.torque_nm}",
                         partial(region_efficiency_of, ctx.record, point.speed_rpm, point.torque_nm))
        deviation = eff.efficiency_pct - road[name]
        reason = eff.reason
        if eff.ok and eff.time_s < p.min_time_s:
            reason = f"only {fmt(eff.time_s)} s in the region (< {fmt(p.min_time_s)} s)"
        ok = not reason and abs(deviation) <= p.tolerance_pct
        if reason:
            problems.append(f"{name}: {reason}")
        elif not ok:
            problems.append(f"{name}: {fmt(eff.efficiency_pct)} vs {fmt(road[name])} %")
        worst = max(worst, abs(deviation)) if not math.isnan(deviation) else math.inf
        rows.append({"point": name, "label": point.label, "mode": eff.mode,
                     "speed_rpm": list(point.speed_rpm), "torque_nm": list(point.torque_nm),
                     "bench_pct": eff.efficiency_pct, "road_test_pct": road[name],
                     "deviation_pct": deviation, "time_s": eff.time_s,
                     "mech_energy_kwh": eff.mech_energy_kwh, "dc_energy_kwh": eff.dc_energy_kwh,
                     "passed": ok, "reason": reason})
    if not wanted:
        problems.append("no operating points to judge")
        worst = math.nan
    measured = worst if math.isfinite(worst) else math.nan
    summary = ", ".join(f"{r['point']} {fmt(r['bench_pct'])}/{fmt(r['road_test_pct'])}"
                        for r in rows)
    note = "; ".join(problems) if problems else \
        f"every point within tolerance (bench/road %: {summary})"
    details = {"rows": rows, "source": ref.road_test_source, "tolerance_pct": p.tolerance_pct}
    return result(p, not problems, measured, f"<= {fmt(p.tolerance_pct)}", "%",
                  "largest |bench - road test| efficiency deviation", details, note)
