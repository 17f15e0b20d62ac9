"""Cycle-following checks: tolerance band, RMS speed error, SAE J2951 indices."""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Annotated, Literal

from pydantic import Field, model_validator

from edtest.checks.registry import CheckContext, CheckParams, fmt, register, result
from edtest.checks.result import CheckResult
from edtest.metrics.band import BAND_KMH, WINDOW_S, speed_band
from edtest.metrics.j2951 import j2951_of
from edtest.metrics.tracking import excursions_within

Index = Literal["ER", "DR", "EER", "ASCR", "IWR"]
_INDEX_KEYS = {"ER": "er_pct", "DR": "dr_pct", "EER": "eer_pct", "ASCR": "ascr_pct", "IWR": "iwr_pct"}


class CycleBandParams(CheckParams):
    type: Literal["cycle_band"]
    min_share_pct: Annotated[float, Field(gt=0, le=100)] = Field(
        description="least share of time inside the band, %")
    band_kmh: Annotated[float, Field(gt=0)] = Field(BAND_KMH, description="speed tolerance, km/h")
    window_s: Annotated[float, Field(ge=0)] = Field(WINDOW_S, description="time tolerance, s")
    max_excursion_s: Annotated[float, Field(gt=0)] | None = Field(
        None, description="longest allowed excursion out of the band, s")
    max_excursions: Annotated[int, Field(ge=0)] | None = Field(
        None, description="number of excursions allowed")


@register("cycle_band", CycleBandParams)
def cycle_band(p: CycleBandParams, ctx: CheckContext) -> CheckResult:
    """Share of time the measured speed stays inside the tolerance band around the cycle trace.

    The band is the standards' (+/- band_kmh around the trace's extremes within +/- window_s);
    passes when the share is >= min_share_pct and the excursions respect max_excursion_s and
    max_excursions (each when given).
    """
    band = ctx.cached(f"band:{p.band_kmh}:{p.window_s}",
                      lambda: speed_band(ctx.record, p.band_kmh, p.window_s))
    verdict = excursions_within(band, p.max_excursion_s, p.max_excursions)
    share_ok = band.share_pct >= p.min_share_pct
    limit = f">= {fmt(p.min_share_pct)}"
    extra = []
    if p.max_excursion_s is not None:
        extra.append(f"each excursion <= {fmt(p.max_excursion_s)} s")
    if p.max_excursions is not None:
        extra.append(f"<= {p.max_excursions} excursions")
    details = {
        "band_kmh": p.band_kmh, "window_s": p.window_s, "excursions": band.count,
        "longest_excursion_s": band.longest_s, "time_outside_s": band.time_outside_s,
        "first_excursions": [asdict(e) for e in band.excursions()[:20]],
        "limits": extra,
    }
    note = verdict.message if extra else f"{band.count} excursion(s), longest {fmt(band.longest_s)} s"
    return result(p, share_ok and verdict.passed, band.share_pct, limit, "%",
                  f"time inside +/-{fmt(p.band_kmh)} km/h, +/-{fmt(p.window_s)} s band", details,
                  note + (f"; limits: {', '.join(extra)}" if extra else ""))


class SpeedRmsParams(CheckParams):
    type: Literal["speed_rms"]
    max_kmh: Annotated[float, Field(gt=0)] = Field(description="largest RMS speed error, km/h")


@register("speed_rms", SpeedRmsParams)
def speed_rms(p: SpeedRmsParams, ctx: CheckContext) -> CheckResult:
    """RMS of measured minus cycle-trace vehicle speed over the whole run <= max_kmh."""
    value = ctx.metric("speed_rms_kmh")
    details = {"speed_max_error_kmh": ctx.metric("speed_max_error_kmh"),
               "speed_mean_error_kmh": ctx.metric("speed_mean_error_kmh")}
    note = ctx.why_missing("speed_rms_kmh") if math.isnan(value) else \
        f"max |error| {fmt(details['speed_max_error_kmh'])} km/h"
    return result(p, value <= p.max_kmh, value, f"<= {fmt(p.max_kmh)}", "km/h",
                  "RMS speed error", details, note)


class J2951Params(CheckParams):
    type: Literal["j2951"]
    limit_pct: Annotated[float, Field(gt=0)] | None = Field(
        None, description="each index in `indices` within +/- this, %")
    indices: list[Index] = Field(default_factory=lambda: ["ER", "DR", "EER", "ASCR", "IWR"],
                                 description="indices that limit_pct applies to")
    limits_pct: dict[Index, Annotated[list[float], Field(min_length=2, max_length=2)]] = Field(
        default_factory=dict, description="per-index [low, high] window, %, e.g. IWR: [-2, 4]")
    max_rmsse_kmh: Annotated[float, Field(gt=0)] | None = Field(
        None, description="largest J2951 RMSSE, km/h")

    @model_validator(mode="after")
    def _some_limit(self) -> J2951Params:
        if self.limit_pct is None and not self.limits_pct and self.max_rmsse_kmh is None:
            raise ValueError("give limit_pct, limits_pct or max_rmsse_kmh")
        for name, (lo, hi) in self.limits_pct.items():
            if not lo < hi:
                raise ValueError(f"limits_pct.{name} must be [low, high] with low < high")
        return self


@register("j2951", J2951Params)
def j2951(p: J2951Params, ctx: CheckContext) -> CheckResult:
    """SAE J2951 drive-quality indices of the measured speed against the cycle trace.

    Each index named in ``indices`` must lie within +/- limit_pct, each index in ``limits_pct``
    within its [low, high], and RMSSE <= max_rmsse_kmh. The measured value is the index that
    uses the largest share of its allowed window.
    """
    jr = ctx.cached("j2951", lambda: j2951_of(ctx.record))
    windows: dict[str, tuple[float, float]] = {}
    if p.limit_pct is not None:
        windows.update({i: (-p.limit_pct, p.limit_pct) for i in p.indices})
    windows.update({i: (w[0], w[1]) for i, w in p.limits_pct.items()})
    rows, worst_name, worst_use, failed = {}, "", -1.0, []
    for name, (lo, hi) in windows.items():
        value = float(getattr(jr, _INDEX_KEYS[name]))
        ok = lo <= value <= hi
        bound = hi if value >= 0 else lo
        use = math.inf if math.isnan(value) or bound == 0 else abs(value / bound)
        rows[name] = {"value_pct": value, "low_pct": lo, "high_pct": hi, "passed": ok}
        if not ok:
            failed.append(f"{name} {fmt(value)} % outside [{fmt(lo)}, {fmt(hi)}]")
        if use > worst_use:
            worst_name, worst_use = name, use
    if p.max_rmsse_kmh is not None:
        ok = jr.rmsse_kmh <= p.max_rmsse_kmh
        rows["RMSSE"] = {"value_kmh": jr.rmsse_kmh, "max_kmh": p.max_rmsse_kmh, "passed": ok}
        if not ok:
            failed.append(f"RMSSE {fmt(jr.rmsse_kmh)} km/h > {fmt(p.max_rmsse_kmh)}")
    if worst_name:
        measured = rows[worst_name]["value_pct"]
        lo, hi = windows[worst_name]
        limit = f"{fmt(lo)} .. {fmt(hi)}"
        what, unit = f"J2951 {worst_name} (worst index)", "%"
    else:
        measured, limit, what, unit = jr.rmsse_kmh, f"<= {fmt(p.max_rmsse_kmh)}", "J2951 RMSSE", "km/h"
    note = "; ".join(failed) if failed else "all indices within limits"
    if jr.reason:
        note += f"; {jr.reason}"
    return result(p, not failed, measured, limit, unit, what, {"indices": rows}, note)
