"""Torque dynamics checks: step response time (t90) and torque fluctuation."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from edtest.checks.registry import CheckContext, CheckParams, fmt, register, result
from edtest.checks.result import CheckResult


class TorqueResponseParams(CheckParams):
    type: Literal["torque_response"]
    max_t90_ms: Annotated[float, Field(gt=0)] = Field(
        description="longest time from the command step to 90 % of the change, ms")
    of: Literal["bench", "eds"] = Field(
        "bench", description="'bench': t90 as the bench measures it, every delay included; "
        "'eds': the EDS's own t90, the bench's dead time taken out (Table 3's limits are the EDS's)")


@register("torque_response", TorqueResponseParams, needs_completed_run=False,
          requires=("torque_step",))
def torque_response(p: TorqueResponseParams, ctx: CheckContext) -> CheckResult:
    """t90 of the plan's torque step (run before the cycles) <= max_t90_ms.

    t90 counts from the command step to the measured torque reaching 90 % of the change, so it
    includes every delay of the loop, as the bench sees it; ``of: eds`` judges the EDS's own t90
    instead (:mod:`edtest.metrics.dynamics`: the dead time in front of it taken out).
    """
    key, what = (("eds_torque_t90_ms", "EDS torque t90 (the bench's dead time taken out)")
                 if p.of == "eds" else ("torque_t90_ms", "torque step t90"))
    if key not in ctx.metrics:
        return result(p, False, math.nan, f"<= {fmt(p.max_t90_ms)}", "ms", what, {},
                      "the run recorded no torque step (record.extras['torque_step'])")
    value = ctx.metric(key)
    details: dict[str, Any] = {k: ctx.metric(k) for k in ("torque_t10_ms", "torque_t90_ms", "torque_rise_ms",
                                          "eds_torque_t90_ms", "torque_dead_time_ms",
                                          "torque_overshoot_pct") if k in ctx.metrics}
    note = ctx.why_missing(key) if math.isnan(value) else (
        f"bench t90 {fmt(details['torque_t90_ms'])} ms = dead time "
        f"{fmt(details['torque_dead_time_ms'])} ms + EDS t90 {fmt(details['eds_torque_t90_ms'])} ms; "
        f"t10 {fmt(details['torque_t10_ms'])} ms, overshoot {fmt(details['torque_overshoot_pct'])} %")
    return result(p, value <= p.max_t90_ms, value, f"<= {fmt(p.max_t90_ms)}", "ms", what,
                  details, note)


class TorqueFluctuationParams(CheckParams):
    type: Literal["torque_fluctuation"]
    max_rms_nm: Annotated[float, Field(gt=0)] | None = Field(
        None, description="largest RMS torque ripple where the command is steady, N*m")
    max_peak_to_peak_nm: Annotated[float, Field(gt=0)] | None = Field(
        None, description="largest peak-to-peak torque ripple where the command is steady, N*m")

    @model_validator(mode="after")
    def _a_limit(self) -> TorqueFluctuationParams:
        if self.max_rms_nm is None and self.max_peak_to_peak_nm is None:
            raise ValueError("give max_rms_nm, max_peak_to_peak_nm or both")
        return self


@register("torque_fluctuation", TorqueFluctuationParams)
def torque_fluctuation(p: TorqueFluctuationParams, ctx: CheckContext) -> CheckResult:
    """Torque ripple around its 0.5 s moving mean, where the torque command is steady.

    Judged as RMS <= max_rms_nm and/or peak-to-peak <= max_peak_to_peak_nm; the measured value
    is the RMS when its limit is given, else the peak-to-peak.
    """
    rms, pp = ctx.metric("torque_fluctuation_rms_nm"), ctx.metric("torque_fluctuation_pp_nm")
    ok_rms = p.max_rms_nm is None or rms <= p.max_rms_nm
    ok_pp = p.max_peak_to_peak_nm is None or pp <= p.max_peak_to_peak_nm
    if p.max_rms_nm is not None:
        measured, limit, what = rms, f"<= {fmt(p.max_rms_nm)}", "torque ripple RMS"
        note = f"peak-to-peak {fmt(pp)} N*m" + (
            f" (limit {fmt(p.max_peak_to_peak_nm)} N*m)" if p.max_peak_to_peak_nm else "")
    else:
        measured, limit, what = pp, f"<= {fmt(p.max_peak_to_peak_nm)}", "torque ripple peak-to-peak"
        note = f"RMS {fmt(rms)} N*m"
    if math.isnan(measured):
        note = ctx.why_missing("torque_fluctuation_rms_nm")
    return result(p, ok_rms and ok_pp, measured, limit, "N*m", what,
                  {"rms_nm": rms, "peak_to_peak_nm": pp}, note)
