"""The run folder of a characterisation: the report, the measured map and every point beside it.

::

    reports/bus_eds_map-20250101-120000/
        report.html, report.pdf   the characterisation report (templates/characterisation.html.j2)
        efficiency_map.csv        the measured map (first voltage), in the format
                                  eds.efficiency_map_file reads; efficiency_map_<V>V.csv per voltage
        points.csv                every map point: settle time, drifts, means, eta, U95, declared
        skipped.csv               the grid points not measured, and why
        external.csv              the external characteristic
        continuous.csv            the continuous-power attempts' 1 s temperature and power curves
        signals.parquet           every recorded row of the sweep and the external characteristic
        summary.json              identity, verdict, checks, metrics (high_efficiency_zone_pct,
                                  peak_efficiency_pct, continuous_power_kw, ...), set-up
        plan.yaml, figures/*.svg
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any

import numpy as np

from edtest.characterise.analysis import Analysis
from edtest.characterise.mapfile import write_map_csv
from edtest.characterise.record import CharRecord
from edtest.checks.result import CheckResult
from edtest.constants import PCT_PER_UNIT, W_PER_KW
from edtest.record import RunRecord
from edtest.report import identity as idn
from edtest.report import setup_tables as st
from edtest.report.charfigures import all_figures
from edtest.report.context import identity_rows
from edtest.report.datafiles import write_parquet
from edtest.report.folder import file_sha256, make_folder
from edtest.report.render import render_html, render_pdf
from edtest.report.results import metric_row, verdict_rows
from edtest.report.summary import build_summary, jsonable, write_summary

KEY_METRICS = ("high_efficiency_zone_pct", "high_efficiency_zone_motoring_pct",
               "high_efficiency_zone_generating_pct", "declared_map_zone_pct", "peak_efficiency_pct",
               "peak_generating_efficiency_pct", "continuous_power_kw", "points_measured",
               "points_not_settled", "points_skipped", "map_vs_declared_mean_abs_pts",
               "map_vs_declared_max_abs_pts", "map_vs_declared_beyond_uncertainty",
               "bench_time_s")


_NOT_IDENTITY = ("Cycle source", "Cycle file SHA-256")
_NOT_A_LIMIT = ("SOC threshold", "Maximum number of cycles", "Maximum test time")


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> Path:
    tmp = path.with_name(path.name + ".part")
    with tmp.open("w", newline="", encoding="utf-8") as handle:
        w = csv.writer(handle)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in r])
    os.replace(tmp, path)
    return path


def point_rows(rec: CharRecord, a: Analysis) -> list[dict[str, Any]]:
    """Every map point for the report's table and points.csv."""
    declared: dict[int, tuple[float, float]] = {}
    for v in a.voltages:
        for p, d, dec in zip(v.points, v.declared_diff_pts, v.declared_pts):
            declared[p.point.index] = (float(dec), float(d))
    out = []
    for r in rec.points:
        m, p = r.measured, r.point
        dec, diff = declared.get(p.index, (float("nan"), float("nan")))
        out.append({
            "index": p.index + 1, "voltage_v": p.dc_voltage_v, "speed_rpm": p.speed_rpm,
            "torque_nm": p.torque_nm, "fraction": p.fraction, "quadrant": p.quadrant,
            "settled": r.settled, "settle_s": r.settle_s,
            "unsettled": r.drift.unsettled, "meas_speed_rpm": m.speed_rpm,
            "meas_torque_nm": m.torque_nm, "dc_voltage_v": m.dc_voltage_v,
            "dc_current_a": m.dc_current_a, "dc_power_kw": m.dc_power_w / W_PER_KW,
            "mech_power_kw": m.mech_power_w / W_PER_KW, "efficiency_pct": m.efficiency_pct,
            "u95_pct": m.u_efficiency_pct, "declared_pct": dec, "diff_pts": diff,
            "beyond_u": bool(abs(diff) > m.u_efficiency_pct) if np.isfinite(diff) else False,
            "winding_c": m.winding_c,
        })
    return out


def _data_files(folder: Path, rec: CharRecord, a: Analysis, rows: list[dict[str, Any]],
                ident: dict[str, Any]) -> list[Path]:
    files = []
    prov = {"plan": ident["plan_name"], "plan_sha256": ident["plan_sha256"],
            "started_utc": rec.meta.get("started_utc", ""), "bench": rec.meta.get("bench_kind", "")}
    torques = rec.settings.get("map_torques_nm", [])
    for k, v in enumerate(a.voltages):
        if v.lines is None:
            continue
        notes = [f"{len(v.points)} settled points on {len(v.lines.speeds_rpm)} speed lines at "
                 f"{v.voltage_v:g} V; between and beyond them interpolated as "
                 "edtest/characterise/zone.py states (linear in T per line, constant beyond; "
                 "N = 0 repeats the lowest line, T = 0 the smallest motoring torque)."]
        names = [f"efficiency_map_{v.voltage_v:g}V.csv"] + (["efficiency_map.csv"] if k == 0 else [])
        for name in names:
            files.append(write_map_csv(folder / name, v.lines, torques,
                                       {**prov, "dc_voltage_v": f"{v.voltage_v:g}"}, notes))
    keys = list(rows[0]) if rows else ["index"]
    files.append(_write_csv(folder / "points.csv", keys, [[r[k] for k in keys] for r in rows]))
    files.append(_write_csv(folder / "skipped.csv",
                            ["dc_voltage_v", "speed_rpm", "torque_nm", "reason"],
                            [[s.dc_voltage_v, s.speed_rpm, s.torque_nm, s.reason]
                             for s in rec.skipped]))
    if rec.external:
        files.append(_write_csv(folder / "external.csv",
                                ["speed_rpm", "commanded_nm", "declared_nm", "torque_nm",
                                 "mech_power_kw", "dc_power_kw", "efficiency_pct"],
                                [[e.speed_rpm, e.commanded_nm, e.declared_nm, e.measured.torque_nm,
                                  e.measured.mech_power_w / W_PER_KW,
                                  e.measured.dc_power_w / W_PER_KW, e.measured.efficiency_pct]
                                 for e in rec.external]))
    if rec.continuous:
        files.append(_write_csv(folder / "continuous.csv",
                                ["attempt", "target_kw", "held", "time_s", "winding_c",
                                 "inverter_c", "mech_power_kw"],
                                [[i + 1, c.power_w / W_PER_KW, c.held, t, tw, ti, p / W_PER_KW]
                                 for i, c in enumerate(rec.continuous)
                                 for t, tw, ti, p in zip(c.time_s, c.winding_c, c.inverter_c,
                                                         c.power_w_trace)]))
    if rec.n_steps:
        as_run = RunRecord(setup=rec.setup, data=rec.data, dt_s=rec.dt_s, stop=rec.stop,
                           cycles_completed=0, meta=rec.meta)
        files.append(write_parquet(as_run, folder / "signals.parquet", identity=ident))
    return files


def _context(rec: CharRecord, a: Analysis, results: list[CheckResult], ident: dict[str, Any],
             plan: idn.PlanCopy, figures: list[Any], rows: list[dict[str, Any]],
             files: list[dict[str, Any]]) -> dict[str, Any]:
    verdict = idn.overall_verdict(rec, results)  # type: ignore[arg-type]
    n_pass = sum(1 for r in results if r.passed)
    zones = [{"voltage_v": v.voltage_v, **({q: v.zone.share_pct[q] for q in
                                            ("motoring", "generating", "total")}
                                         if v.zone else {})} for v in a.voltages]
    stop = idn.stop_info(rec)  # type: ignore[arg-type]
    if not rec.stop.aborted:  # a completed characterisation has no "time limit" to name
        stop["line"] = rec.stop.message
    rows_id = [r for r in identity_rows(ident) if r[0] not in _NOT_IDENTITY]
    return {
        "ident": ident, "identity_rows": rows_id, "verdict": verdict,
        "verdict_cls": verdict.replace(" ", "-"),
        "checks": {"total": len(results), "passed": n_pass, "failed": len(results) - n_pass},
        "stop": stop,
        "verdict_rows": verdict_rows(results),
        "key_rows": [metric_row(k, a.metrics[k]) for k in KEY_METRICS if k in a.metrics],
        "eds_rows": st.eds_table(rec.setup), "dyno_rows": st.dyno_table(rec.setup),
        "limits_rows": [r for r in st.limits_table(rec.setup)  # no SOC, cycles or time end
                        if not str(r["parameter"]).startswith(_NOT_A_LIMIT)],
        "settings": rec.settings,
        "threshold_pct": rec.settings.get("threshold", 0.8) * PCT_PER_UNIT,
        "zones": zones, "points": rows, "skipped": rec.skipped, "pauses": rec.pauses,
        "beyond": [r for r in rows if r["beyond_u"]],
        "external": rec.external, "continuous": rec.continuous,
        "continuous_kw": a.continuous_w / W_PER_KW, "declared_map": a.declared_map,
        "declared_error": a.declared_error, "figures": figures, "files": files,
        "plan_text": plan.content.decode("utf-8", errors="replace"),
    }


def write_characterisation_folder(rec: CharRecord, a: Analysis, results: list[CheckResult], *,
                                  plan_path: Path | None, plan_text: str | None = None,
                                  out_root: Path = Path("reports"), name: str | None = None,
                                  pdf: bool = True) -> Path:
    """Write a characterisation's report, measured map and data into a new run folder."""
    plan = idn.resolve_plan(rec.meta, plan_path, plan_text)
    ident = idn.identity(rec, plan)  # type: ignore[arg-type]
    ident["bench_time_s"] = rec.meta.get("bench_time_s")
    folder = make_folder(Path(out_root), ident["plan_name"], rec.meta, name)
    if plan.content:
        (folder / "plan.yaml").write_bytes(plan.content)
    rows = point_rows(rec, a)
    written = _data_files(folder, rec, a, rows, ident)
    figures = all_figures(rec, a, folder)
    files = [{"name": p.name, "content": "", "bytes": p.stat().st_size,
              "sha256": file_sha256(p)} for p in written]
    ctx = _context(rec, a, results, ident, plan, figures, rows, files)
    html = render_html("characterisation.html.j2", ctx, folder / "report.html")
    pages = render_pdf(html, folder / "report.pdf") if pdf else None
    summary = build_summary(
        identity=ident, verdict=ctx["verdict"], stop=ctx["stop"], results=results,
        metrics=a.metrics, road_test=[], setup=rec.setup, timing=None, can_log=None,
        files=files, extra={"report": {"pdf_pages": pages, "figures": [f.file for f in figures]},
                            "characterisation": jsonable({
                                "zones": ctx["zones"], "points": rows,
                                "external": [{"speed_rpm": e.speed_rpm, "quadrant": e.quadrant,
                                              "declared_nm": e.declared_nm,
                                              "commanded_nm": e.commanded_nm,
                                              "torque_nm": e.measured.torque_nm,
                                              "mech_power_kw": e.measured.mech_power_w / W_PER_KW}
                                             for e in rec.external],
                                "skipped": rec.skipped, "pauses": rec.pauses,
                                "continuous": [{k: getattr(c, k) for k in
                                                ("power_w", "torque_nm", "held", "held_s",
                                                 "reason", "max_winding_c", "max_inverter_c")}
                                               for c in rec.continuous],
                                "settings": rec.settings})})
    write_summary(summary, folder / "summary.json")
    return folder
