"""Everything the run template shows, gathered into one dict (also the source of summary.json)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from edtest.checks.result import CheckResult
from edtest.constants import MS_PER_S, S_PER_H
from edtest.metrics import Metric
from edtest.report import identity as idn
from edtest.report import setup_tables as st
from edtest.report.plotstyle import FigureSpec
from edtest.report.formatting import fmt_num
from edtest.report.results import metric_groups, metric_row, table2_rows, verdict_rows
from edtest.report.safety import safe_stop_rows
from edtest.record import RunRecord

#: Metrics shown again on page one, when present.
KEY_METRICS: tuple[str, ...] = (
    "consumption_kwh_per_100km", "weighted_consumption_kwh_per_100km",
    "consumption_weighted_kwh_per_100km", "regen_share_pct", "cycles_completed",
    "cycles_to_threshold", "distance_km", "range_km", "soc_final", "speed_rms_kmh",
    "band_share_pct", "torque_t90_ms", "peak_winding_temp_c",
)


def loop_timing(extras: dict[str, Any]) -> dict[str, Any] | None:
    """Loop lateness p50/p99/max in ms from ``extras["loop_lateness_s"]``.

    Accepts a mapping with ``p50``/``p99``/``max`` (optionally suffixed ``_s``) in seconds, or
    the per-step lateness samples themselves (s).
    """
    value = extras.get("loop_lateness_s")
    if value is None:
        return None
    if isinstance(value, dict):
        def pick(*keys: str) -> float:
            for k in keys:
                if value.get(k) is not None:
                    return float(value[k])
            return math.nan
        p50 = pick("p50", "p50_s", "median")
        p99 = pick("p99", "p99_s")
        mx = pick("max", "max_s")
        n = value.get("n", value.get("steps"))
    else:
        samples = np.asarray(value, dtype=float)
        if samples.size == 0:
            return None
        p50, p99 = (float(x) for x in np.percentile(samples, [50, 99]))
        mx = float(samples.max())
        n = int(samples.size)
    return {"p50_ms": p50 * MS_PER_S, "p99_ms": p99 * MS_PER_S, "max_ms": mx * MS_PER_S,
            "n": None if n is None else int(n)}


def identity_rows(ident: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Page one's identity table: (label, value, css class)."""
    def val(key: str) -> str:
        v = ident.get(key)
        return "not recorded" if v in (None, "") else str(v)

    bench = val("bench_kind")
    if ident.get("bench_description"):
        bench = f"{bench} — {ident['bench_description']}"
    wall = ident.get("wall_s")
    hours = f" = {fmt_num(ident['duration_s'] / S_PER_H, 3)} h" if ident["duration_s"] >= S_PER_H else ""
    duration = (f"{fmt_num(ident['duration_s'])} s{hours} of run time ({ident['n_steps']} steps of "
                f"{fmt_num(ident['dt_s'] * MS_PER_S)} ms)"
                + (f"; {fmt_num(float(wall), 3)} s wall time" if wall is not None else ""))
    plan = val("plan_name") + (f" (file {ident['plan_file']})" if ident.get("plan_file") else "")
    version = val("edtest_version")
    if ident.get("report_edtest_version") and ident["report_edtest_version"] != version:
        version += f" (report written by {ident['report_edtest_version']})"
    return [
        ("Plan", plan, ""),
        ("Plan SHA-256", val("plan_sha256"), "mono"),
        ("edtest version", version, ""),
        ("Driving cycle", val("cycle_name"), ""),
        ("Cycle source", val("cycle_source"), ""),
        ("Cycle file SHA-256", val("cycle_sha256"), "mono"),
        ("Bench", bench, ""),
        ("EDS under test", val("eds_name"), ""),
        ("Vehicle", val("vehicle_name"), ""),
        ("Test date (start, UTC)", val("started_utc"), ""),
        ("Report written (UTC)", val("generated_utc"), ""),
        ("Laboratory", val("lab"), ""),
        ("Operator", val("operator"), ""),
        ("Run", duration, ""),
        ("Notes", ident.get("notes") or "none", "notes-text"),
    ]


def run_context(
    record: RunRecord, metrics: dict[str, Metric], results: list[CheckResult],
    ident: dict[str, Any], plan: idn.PlanCopy, figures: list[FigureSpec],
    files: list[dict[str, Any]], can_logs: list[dict[str, Any]],
) -> dict[str, Any]:
    """The run template's context (see ``templates/run.html.j2``)."""
    setup = record.setup
    verdict = idn.overall_verdict(record, results)
    n_pass = sum(1 for r in results if r.passed)
    try:
        plan_text = plan.content.decode("utf-8")
    except UnicodeDecodeError:
        plan_text = plan.content.decode("latin-1")
    return {
        "ident": ident,
        "identity_rows": identity_rows(ident),
        "verdict": verdict,
        "verdict_cls": verdict.replace(" ", "-"),
        "checks": {"total": len(results), "passed": n_pass, "failed": len(results) - n_pass},
        "stop": idn.stop_info(record),
        "safe_stop_rows": safe_stop_rows(record),
        "key_rows": [metric_row(k, metrics[k]) for k in KEY_METRICS if k in metrics],
        "vehicle_rows": st.vehicle_table(setup),
        "regen_rows": st.regen_table(setup),
        "eds_rows": st.eds_table(setup),
        "battery_rows": st.battery_table(setup),
        "ocv_rows": st.ocv_rows(setup),
        "dyno_rows": st.dyno_table(setup),
        "controller_rows": st.controller_table(setup),
        "latency_rows": st.latency_rows(setup),
        "delay_rows": st.delay_table(setup),
        "limits_rows": st.limits_table(setup),
        "bench_is_sim": str(ident.get("bench_kind", "")).lower() in ("sim", "simulated", ""),
        "verdict_rows": verdict_rows(results),
        "failed_rows": [r for r in verdict_rows(results) if not r["passed"]],
        "table2_rows": table2_rows(results),
        "groups": metric_groups(metrics),
        "figures": figures,
        "timing": loop_timing(record.extras),
        "can_log": can_logs[0] if can_logs else None,
        "files": files,
        "plan_text": plan_text,
        "dt_ms": record.dt_s * MS_PER_S,
        "weighted_missing": "WTVC" in str(ident.get("cycle_name", "")).upper() and not any(
            "weighted" in k for k in metrics),
    }
