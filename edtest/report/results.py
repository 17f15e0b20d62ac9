"""Check verdicts, the road-test comparison (the paper's Table 2) and the metric groups.

Rows are plain dicts; numbers stay numbers (the templates format them and print the unit).
"""

from __future__ import annotations

import math
from typing import Any

from edtest.checks.result import CheckResult
from edtest.constants import PCT_PER_UNIT
from edtest.metrics import Metric

#: Metric keys with a fixed label in the report (the metric's own description is shown beside).
LABELS: dict[str, str] = {
    "consumption_kwh_per_100km": "Energy consumption, DC side (battery-simulator terminals)",
    "consumption_weighted_kwh_per_100km": "C-WTVC weighted energy consumption, DC side",
    "weighted_consumption_kwh_per_100km": "C-WTVC weighted energy consumption, DC side",
    "regen_share_pct": "Regenerated share of the DC energy drawn",
    "cycles_completed": "Cycles completed",
    "distance_km": "Distance driven",
    "range_km": "Range to the SOC threshold",
    "soc_final": "Final SOC",
    "soc_initial": "Initial SOC",
    "cycles_to_threshold": "Cycles to the SOC threshold",
    "dc_energy_out_kwh": "DC energy drawn from the battery",
    "dc_energy_in_kwh": "DC energy returned (regeneration)",
    "dc_energy_net_kwh": "Net DC energy",
    "brake_energy_kwh": "Friction-brake energy (vehicle model)",
    "soc_drop_per_cycle_pct": "SOC drop per cycle",
    "speed_rms_kmh": "Speed tracking error, RMS",
    "speed_max_error_kmh": "Speed tracking error, maximum",
    "torque_t90_ms": "Torque step response time t90",
    "peak_winding_temp_c": "Peak winding temperature",
    "peak_inverter_temp_c": "Peak inverter temperature",
}

#: Report sections and the metric-key prefixes they take, in order; first match wins.
GROUPS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("j2951", "Drive quality (SAE J2951)", ("j2951_",)),
    ("energy", "Energy", ("consumption", "weighted_consumption", "regen_share", "cycles_",
                          "distance", "trace_distance", "range", "soc_", "dc_energy",
                          "brake_energy", "segment_")),
    ("tracking", "Cycle following", ("speed_", "band_", "torque_rms", "torque_max_error",
                                     "torque_mean_error")),
    ("dynamics", "Torque dynamics", ("torque_t10", "torque_t90", "torque_rise",
                                     "torque_overshoot", "torque_fluctuation")),
    ("thermal", "Peaks: temperatures, current, voltage, power, speed and torque",
     ("peak_", "min_", "max_")),
)

#: Order of the energy rows (others of the group follow in the metrics' own order).
ENERGY_ORDER: tuple[str, ...] = (
    "consumption_kwh_per_100km", "weighted_consumption_kwh_per_100km",
    "consumption_weighted_kwh_per_100km", "regen_share_pct", "cycles_completed",
    "cycles_to_threshold", "distance_km", "trace_distance_km", "range_km", "soc_initial",
    "soc_final", "soc_drop_per_cycle_pct", "dc_energy_out_kwh", "dc_energy_in_kwh",
    "dc_energy_net_kwh", "brake_energy_kwh",
)


def verdict_rows(results: list[CheckResult]) -> list[dict[str, Any]]:
    """One row per check: name, type, limit, measured, unit, verdict, message."""
    return [
        {"name": r.name, "type": r.type, "limit": r.limit, "measured": r.measured,
         "unit": r.unit, "passed": bool(r.passed), "verdict": "PASS" if r.passed else "FAIL",
         "message": r.message}
        for r in results
    ]


def _first(row: dict[str, Any], *keys: str) -> Any:
    for key in keys:
        if key in row and row[key] is not None:
            return row[key]
    return None


def _pct(value: Any) -> float:
    """An efficiency as percent (fractions <= 1.5 are read as fractions of one)."""
    if value is None:
        return math.nan
    v = float(value)
    return v * 100.0 if abs(v) <= 1.5 else v


def _as_range(value: Any) -> list[Any] | None:
    """A range given as a number or a (low, high) pair, as a list (None when absent)."""
    if value is None:
        return None
    if isinstance(value, (list, tuple)):
        return list(value)
    return [value]


def _table2_source(details: dict[str, Any]) -> list[dict[str, Any]]:
    for key in ("rows", "points", "table"):
        value = details.get(key)
        if isinstance(value, list) and all(isinstance(r, dict) for r in value):
            return value
        if isinstance(value, dict) and all(isinstance(r, dict) for r in value.values()):
            return [{"point": k, **r} for k, r in value.items()]
    return []


def table2_rows(results: list[CheckResult]) -> list[dict[str, Any]]:
    """The road-test comparison rows from every result whose ``details`` carry Table 2 rows.

    A row gives the operating point, the bench (simulated test) efficiency, the road-test
    efficiency, their deviation in percentage points (bench − road) and the verdict; speed and
    torque ranges and the tolerance when the check gives them.
    """
    out: list[dict[str, Any]] = []
    for r in results:
        details = r.details or {}
        shared_tol = _first(details, "tolerance_pp", "tolerance_pct", "tolerance")
        for row in _table2_source(details):
            bench = _pct(_first(row, "bench_pct", "bench", "simulated_pct", "simulated",
                                "measured_pct", "measured", "efficiency_pct"))
            road = _pct(_first(row, "road_pct", "road_test_pct", "road", "road_test",
                               "reference_pct", "reference"))
            dev = _first(row, "deviation_pp", "deviation_pct", "deviation")
            dev = float(dev) if dev is not None else bench - road
            passed = _first(row, "passed", "pass", "ok")
            if passed is None and isinstance(row.get("verdict"), str):
                passed = row["verdict"].strip().lower() in ("pass", "passed", "ok")
            tol = _first(row, "tolerance_pp", "tolerance_pct", "tolerance")
            tol = shared_tol if tol is None else tol
            out.append({
                "check": r.name,
                "point": str(_first(row, "label", "point", "name", "operating_point") or ""),
                "speed_rpm": _as_range(_first(row, "speed_rpm", "speed_range_rpm")),
                "torque_nm": _as_range(_first(row, "torque_nm", "torque_range_nm")),
                "bench_pct": bench,
                "road_pct": road,
                "deviation_pp": dev,
                "tolerance_pp": float(tol) if tol is not None else None,
                "passed": None if passed is None else bool(passed),
                "time_s": _first(row, "time_s"),
                "source": str(details.get("source") or ""),
                "reason": str(_first(row, "reason", "note") or ""),
            })
    return out


def group_of(key: str) -> str:
    """The report section a metric key belongs to (``"other"`` when none fits)."""
    for group, _title, prefixes in GROUPS:
        if key.startswith(prefixes):
            return group
    return "other"


def metric_row(key: str, m: Metric) -> dict[str, Any]:
    """A metric as a row: key, label, description, value, unit.

    SOC fractions (unit ``1``) are shown in percent; ``summary.json`` keeps the metric as is.
    """
    text = m.description or key.replace("_", " ")
    label = LABELS.get(key) or (text[:1].upper() + text[1:])
    value, unit = m.value, m.unit
    if key.startswith("soc_") and unit in ("1", "") and value is not None:
        value, unit = float(value) * PCT_PER_UNIT, "%"
    return {"key": key, "label": label, "description": m.description, "value": value,
            "unit": unit}


def metric_groups(metrics: dict[str, Metric]) -> dict[str, dict[str, Any]]:
    """Metrics split into the report's sections; every metric appears exactly once.

    Returns ``{group: {"title": ..., "rows": [...]}}`` for groups ``energy``, ``j2951``,
    ``tracking``, ``dynamics``, ``thermal``, ``other`` (energy rows in :data:`ENERGY_ORDER`).
    """
    titles = {g: t for g, t, _ in GROUPS} | {"other": "Other measured figures"}
    groups: dict[str, dict[str, Any]] = {g: {"title": titles[g], "rows": []} for g in titles}
    for key, m in metrics.items():
        groups[group_of(key)]["rows"].append(metric_row(key, m))
    rank = {k: i for i, k in enumerate(ENERGY_ORDER)}
    groups["energy"]["rows"].sort(key=lambda r: rank.get(r["key"], len(rank)))
    return groups


def metric_value(metrics: dict[str, Metric], key: str) -> float:
    """A metric's value, NaN when absent."""
    m = metrics.get(key)
    return float(m.value) if m is not None and m.value is not None else math.nan


def cycle_rows(stats: Any) -> list[dict[str, Any]]:
    """One row per cycle of :class:`~edtest.report.cyclestats.CycleStats` for the report."""
    keys = ("number", "duration_s", "distance_km", "consumption_kwh_per_100km",
            "regen_share_pct", "soc_end_pct", "speed_rms_kmh", "band_share_pct",
            "torque_max_error_nm", "peak_winding_c", "peak_inverter_c")
    cols = {k: getattr(stats, k) for k in keys}
    return [{**{k: float(cols[k][i]) for k in keys}, "number": int(stats.number[i]),
             "complete": bool(stats.complete[i])} for i in range(len(stats))]
