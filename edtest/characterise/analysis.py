"""What a characterisation record says: per-voltage field, zone, peak, curves, continuous power,
and the comparison of the measured map with the map the plan declared; the summary metrics.

Computed from the :class:`~edtest.characterise.record.CharRecord` alone (and the declared map the
plan names, read with the map loader): the checks and the report read this.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from edtest.characterise.record import CharRecord, PointResult
from edtest.characterise.sweep import continuous_power_w
from edtest.characterise.zone import (
    SpeedLines,
    ZoneShare,
    speed_lines,
    zone_share,
    zone_share_of,
)
from edtest.constants import PCT_PER_UNIT, RPM_PER_RADPS, W_PER_KW
from edtest.errors import EdtestError
from edtest.metrics import Metric
from edtest.plant.eds import map_arrays, map_efficiency


@dataclass(frozen=True)
class Peak:
    """The highest settled efficiency of a quadrant and where, with its expanded uncertainty."""

    efficiency_pct: float
    u_pct: float
    speed_rpm: float
    torque_nm: float


@dataclass
class VoltageResult:
    """Everything measured at one DC voltage."""

    voltage_v: float
    points: list[PointResult]
    lines: SpeedLines | None
    zone: ZoneShare | None
    peaks: dict[str, Peak]
    declared_diff_pts: np.ndarray  # measured - declared, points, per settled point
    declared_pts: np.ndarray
    declared_zone: ZoneShare | None = None  # the declared map's zone over the same speeds


def declared_field(declared: tuple[np.ndarray, np.ndarray, np.ndarray]
                   ) -> Callable[[str, np.ndarray, np.ndarray], np.ndarray]:
    """The declared map as a field: bilinear, clamped to its grid (as ``map_efficiency``)."""
    from scipy.interpolate import RegularGridInterpolator

    speed, torque, eta = declared
    interp = RegularGridInterpolator((speed, torque), eta, method="linear")

    def eta_of(quadrant: str, n: np.ndarray, t: np.ndarray) -> np.ndarray:
        pts = np.stack([np.clip(np.abs(n), speed[0], speed[-1]),
                        np.clip(t, torque[0], torque[-1])], axis=-1)
        return interp(pts)
    return eta_of


@dataclass
class Analysis:
    """The whole characterisation's results."""

    voltages: list[VoltageResult]
    declared_map: str
    declared_error: str
    continuous_w: float
    metrics: dict[str, Metric] = field(default_factory=dict)

    @property
    def nominal(self) -> VoltageResult | None:
        """The first voltage's results (the plan's nominal, which the summary metrics report)."""
        return self.voltages[0] if self.voltages else None


def _peak(points: list[PointResult], quadrant: str) -> Peak:
    best = [p for p in points if p.point.quadrant == quadrant]
    if not best:
        return Peak(math.nan, math.nan, math.nan, math.nan)
    p = max(best, key=lambda r: r.measured.efficiency)
    return Peak(p.measured.efficiency_pct, p.measured.u_efficiency_pct, p.point.speed_rpm,
                p.point.torque_nm)


def _declared(record: CharRecord) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray] | None, str]:
    try:
        return map_arrays(record.setup.eds), ""
    except EdtestError as error:
        return None, str(error)


def analyse(record: CharRecord) -> Analysis:
    """Field, zone, peaks and the declared-map comparison per voltage; continuous power."""
    declared, why = _declared(record)
    threshold = float(record.settings.get("threshold", 0.8))
    out = []
    for v in record.voltages_v:
        pts = record.settled_points(v)
        lines = zone = None
        if pts:
            arr = np.array([(p.measured.speed_rpm, p.measured.torque_nm, p.measured.efficiency,
                             p.point.speed_rpm) for p in pts])
            lines = speed_lines(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3])
            zone = zone_share(lines, record.setup.eds, threshold)
        diff = np.full(len(pts), np.nan)
        dec = np.full(len(pts), np.nan)
        if declared is not None:
            for k, p in enumerate(pts):
                dec[k] = map_efficiency(p.measured.speed_rpm, p.measured.torque_nm, *declared)
                diff[k] = (p.measured.efficiency - dec[k]) * PCT_PER_UNIT
        dzone = None
        if declared is not None and zone is not None:
            dzone = zone_share_of(declared_field(declared), record.setup.eds, threshold,
                                  zone.speed_range_rpm)
        out.append(VoltageResult(v, pts, lines, zone, {q: _peak(pts, q) for q in
                                                       ("motoring", "generating")}, diff,
                                 dec * PCT_PER_UNIT, dzone))
    a = Analysis(out, str(record.setup.eds.efficiency_map_file), why,
                 continuous_power_w(record.continuous))
    a.metrics = _metrics(record, a)
    return a


def _metrics(record: CharRecord, a: Analysis) -> dict[str, Metric]:
    nan = math.nan
    v = a.nominal
    zone = v.zone if v else None
    share = zone.share_pct if zone else {}
    peak = v.peaks["motoring"] if v else None
    thr = float(record.settings.get("threshold", 0.8)) * PCT_PER_UNIT
    diff = v.declared_diff_pts if v is not None else np.zeros(0)
    u = np.array([p.measured.u_efficiency_pct for p in v.points]) if v else np.zeros(0)
    finite = np.isfinite(diff)
    m = {
        "high_efficiency_zone_pct": Metric(share.get("total", nan), "%", (
            f"share of the envelope's N-T area (both quadrants) with system efficiency >= "
            f"{thr:g} %, at {v.voltage_v:g} V" if v else "no voltage measured")),
        "high_efficiency_zone_motoring_pct": Metric(share.get("motoring", nan), "%",
                                                    "the same, motoring quadrant"),
        "high_efficiency_zone_generating_pct": Metric(share.get("generating", nan), "%",
                                                      "the same, generating quadrant"),
        "peak_efficiency_pct": Metric(peak.efficiency_pct if peak else nan, "%",
                                      "highest settled motoring system efficiency"),
        "peak_efficiency_speed_rpm": Metric(peak.speed_rpm if peak else nan, "rpm",
                                            "speed of the peak efficiency point"),
        "peak_efficiency_torque_nm": Metric(peak.torque_nm if peak else nan, "N*m",
                                            "torque of the peak efficiency point"),
        "peak_generating_efficiency_pct": Metric(
            v.peaks["generating"].efficiency_pct if v else nan, "%",
            "highest settled generating system efficiency"),
        "declared_map_zone_pct": Metric(
            v.declared_zone.share_pct["total"] if v and v.declared_zone else nan, "%",
            "the same share of the declared map (eds.efficiency_map_file), same speeds and raster"),
        "continuous_power_kw": Metric(a.continuous_w / W_PER_KW, "kW", (
            "highest mechanical power held for the continuous test's duration within its "
            "temperature limits")),
        "points_measured": Metric(float(len(record.points)), "1", "map points run"),
        "points_not_settled": Metric(float(sum(not p.settled for p in record.points)), "1",
                                     "map points that did not settle before the time-out"),
        "points_skipped": Metric(float(len(record.skipped)), "1",
                                 "grid points beyond the envelope or the dyno, or at T = 0"),
        "map_vs_declared_mean_abs_pts": Metric(
            float(np.mean(np.abs(diff[finite]))) if finite.any() else nan, "%",
            "mean |measured - declared| efficiency at the settled points, percentage points"),
        "map_vs_declared_max_abs_pts": Metric(
            float(np.max(np.abs(diff[finite]))) if finite.any() else nan, "%",
            "largest |measured - declared| efficiency at the settled points, percentage points"),
        "map_vs_declared_beyond_uncertainty": Metric(
            float(np.sum(np.abs(diff[finite]) > u[finite])) if finite.any() else nan, "1",
            "settled points whose difference exceeds their expanded uncertainty"),
        "bench_time_s": Metric(float(record.meta.get("bench_time_s", nan)), "s",
                               "bench time of the whole characterisation"),
    }
    for other in a.voltages[1:]:
        if other.zone is not None:
            m[f"high_efficiency_zone_pct_{other.voltage_v:g}V"] = Metric(
                other.zone.share_pct["total"], "%", f"high-efficiency zone at {other.voltage_v:g} V")
    return m


def external_curves(record: CharRecord, quadrant: str) -> dict[str, np.ndarray]:
    """Measured peak torque (N*m) and power (kW) over speed of one quadrant, with the declared."""
    pts = [e for e in record.external if e.quadrant == quadrant]
    speed = np.array([e.speed_rpm for e in pts])
    torque = np.array([e.measured.torque_nm for e in pts])
    return {"speed_rpm": speed, "torque_nm": torque, "declared_nm": np.array(
        [e.declared_nm for e in pts]), "power_kw": torque * speed / RPM_PER_RADPS / W_PER_KW}


def at_speed(record: CharRecord, speed_rpm: float, what: str, quadrant: str = "motoring") -> float:
    """Measured peak torque (N*m) or power (kW) at ``speed_rpm``, linear between measured speeds
    (NaN outside the measured range)."""
    c = external_curves(record, quadrant)
    if len(c["speed_rpm"]) == 0 or not c["speed_rpm"][0] <= speed_rpm <= c["speed_rpm"][-1]:
        return math.nan
    return float(np.interp(speed_rpm, c["speed_rpm"], np.abs(c[what])))


def cached_analysis(ctx: Any) -> Analysis:
    """The analysis of a check context's record, computed once per run."""
    return ctx.cached("characterisation", lambda: analyse(ctx.record))


__all__ = ["Analysis", "Peak", "VoltageResult", "analyse", "at_speed", "cached_analysis",
           "external_curves"]
