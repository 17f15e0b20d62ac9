"""The comparison report: several drive systems, one vehicle and cycle (the paper's Table 3).

Rows, each with the best value marked (ties all marked):

- **Peak efficiency (%)**, measured: the run's operating points are binned into 70 × 60
  speed/torque cells over the EDS envelope (every sample); per motoring cell the efficiency is
  energy-weighted, Σ T·ω·Δt / Σ U·I·Δt; the figure is the highest of the cells that carry at
  least 1 % of the run's motoring DC energy (so a cell grazed for a few samples cannot set it).
- **Peak map efficiency in the operated region (%)**: the highest value of the EDS's own map
  η(N, T) at map points inside cells the run visited (only when the map file is readable).
- **Torque density (N·m/kg)**: peak torque of the EDS definition / EDS mass.
- **Torque response time t90 (ms)**: the run's torque-step t90 (``torque_t90_ms``), when the plan
  ran a torque step.
- **Energy consumption (kWh/100 km, DC side)**: ``consumption_kwh_per_100km``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from edtest.checks.result import CheckResult
from edtest.constants import PCT_PER_UNIT
from edtest.metrics import Metric
from edtest.record import RunRecord
from edtest.report import identity as idn
from edtest.report import plotstyle as ps
from edtest.report.decimate import minmax_envelope
from edtest.report.effmap import (
    load_map,
    operating_grid_of,
    peak_map_efficiency_pct,
    peak_measured_efficiency_pct,
)
from edtest.report.folder import file_sha256, make_folder
from edtest.report.formatting import fmt_fixed, fmt_num, mpl_text, safe_filename
from edtest.report.plotstyle import FigureSpec
from edtest.report.render import render_html, render_pdf
from edtest.report.results import metric_value
from edtest.report.summary import jsonable, write_summary
from edtest.signals import COL_SOC, COL_TIME_S

Entry = tuple[str, RunRecord, dict[str, Metric], list[CheckResult]]


@dataclass(frozen=True)
class RowDef:
    """One Table 3 row: key, label, unit, decimals shown, which way is better (None = info)."""

    key: str
    label: str
    short: str  # bar-chart title
    unit: str
    decimals: int | None  # None: 4 significant digits
    better: str | None  # "max", "min" or None


ROWS: tuple[RowDef, ...] = (
    RowDef("peak_efficiency_pct", "Peak efficiency, measured (energy-weighted, best cell)",
           "Peak efficiency, measured", "%", 1, "max"),
    RowDef("peak_map_efficiency_pct", "Peak map efficiency in the operated region",
           "Peak map efficiency, operated region", "%", 1, "max"),
    RowDef("torque_density_nm_per_kg", "Torque density (peak torque / mass)", "Torque density",
           "N·m/kg", 2, "max"),
    RowDef("torque_t90_ms", "Torque response time t90", "Torque response time t90", "ms", 0,
           "min"),
    RowDef("consumption_kwh_per_100km", "Energy consumption, DC side", "Energy consumption, DC",
           "kWh/100 km", 1, "min"),
)
INFO_ROWS: tuple[RowDef, ...] = (
    RowDef("peak_torque_nm", "Peak torque (EDS definition)", "", "N·m", 0, None),
    RowDef("mass_kg", "EDS mass", "", "kg", 1, None),
    RowDef("cycles_completed", "Cycles completed", "", "–", 0, None),
    RowDef("distance_km", "Distance driven", "", "km", 1, None),
    RowDef("regen_share_pct", "Regenerated share", "", "%", 1, None),
    RowDef("speed_rms_kmh", "Speed tracking error, RMS", "", "km/h", None, None),
)


def entry_figures(label: str, record: RunRecord, metrics: dict[str, Metric]) -> dict[str, float]:
    """The Table 3 figures of one entry (NaN where not available)."""
    eds = record.setup.eds
    grid = operating_grid_of(record)
    mapgrid, _reason = load_map(eds)
    out = {
        "peak_efficiency_pct": peak_measured_efficiency_pct(grid),
        "peak_map_efficiency_pct": (peak_map_efficiency_pct(mapgrid, grid)
                                    if mapgrid is not None else math.nan),
        "torque_density_nm_per_kg": eds.max_torque_nm / eds.mass_kg if eds.mass_kg > 0
        else math.nan,
        "peak_torque_nm": eds.max_torque_nm,
        "mass_kg": eds.mass_kg,
        "cycles_completed": float(record.cycles_completed),
    }
    for key in ("torque_t90_ms", "consumption_kwh_per_100km", "distance_km", "regen_share_pct",
                "speed_rms_kmh"):
        out[key] = metric_value(metrics, key)
    return out


def _best(values: list[float], row: RowDef) -> list[bool]:
    """Which cells hold the best value (ties at the displayed precision all count)."""
    if row.better is None:
        return [False] * len(values)
    digits = 3 if row.decimals is None else row.decimals
    shown = [round(v, digits) if math.isfinite(v) else None for v in values]
    finite = [v for v in shown if v is not None]
    if len(finite) < 1:
        return [False] * len(values)
    best = max(finite) if row.better == "max" else min(finite)
    return [v is not None and v == best for v in shown]


def _text(value: float, decimals: int | None) -> str:
    if not math.isfinite(value):
        return "not measured"
    return fmt_num(value) if decimals is None else fmt_fixed(value, decimals)


def table3(figs: list[dict[str, float]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(marked rows, info rows): each ``{label, unit, cells: [{value, text, best}], better}``."""
    def build(defs: tuple[RowDef, ...]) -> list[dict[str, Any]]:
        rows = []
        for rd in defs:
            values = [float(f.get(rd.key, math.nan)) for f in figs]
            if rd.key == "peak_map_efficiency_pct" and not any(map(math.isfinite, values)):
                continue  # no readable maps: leave the row out rather than print dashes
            best = _best(values, rd)
            rows.append({
                "key": rd.key, "label": rd.label, "short": rd.short, "unit": rd.unit,
                "better": rd.better,
                "cells": [{"value": v, "text": _text(v, rd.decimals), "best": b}
                          for v, b in zip(values, best, strict=False)],
            })
        return rows
    return build(ROWS), build(INFO_ROWS)


def _bar_figure(labels: list[str], rows: list[dict[str, Any]], folder: Path) -> FigureSpec:
    n = len(rows)
    ncols = 2
    nrows = -(-n // ncols)
    with ps.style():
        fig, axes = ps.new_figure(6.0 * nrows + 0.5, nrows, ncols)
        for ax, row in zip(axes.ravel(), rows, strict=False):
            values = [c["value"] if math.isfinite(c["value"]) else 0.0 for c in row["cells"]]
            colors = [ps.GREEN if c["best"] else ps.SKY for c in row["cells"]]
            x = np.arange(len(labels))
            bars = ax.bar(x, values, color=colors, edgecolor=ps.BLACK, linewidth=0.6)
            for bar, c in zip(bars, row["cells"], strict=False):
                ax.annotate(c["text"], (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                            ha="center", va="bottom", fontsize=8.0, xytext=(0, 1.5),
                            textcoords="offset points")
            ax.set_xticks(x, [mpl_text(s) for s in labels])
            ax.set_title(mpl_text(f"{row['short']} ({row['unit']})"), fontsize=9.0, loc="left")
            finite = [v for v in values if v > 0]
            if finite and row["unit"] == "%":
                ax.set_ylim(min(finite) - 5.0, min(100.0, max(finite) + 2.0))
            else:
                ax.set_ylim(0, max(finite) * 1.15 if finite else 1.0)
            ax.grid(axis="x", visible=False)
        for ax in axes.ravel()[n:]:
            ax.set_visible(False)
        ps.save_svg(fig, folder / "figures" / "comparison_bars.svg")
    return FigureSpec("figures/comparison_bars.svg", "Drive systems compared",
                      "One bar per drive system for each row of the comparison table; the best "
                      "value of each row in green. Efficiency axes start 5 percentage points "
                      "below the lowest value; other axes start at zero.")


def _soc_figure(entries: list[Entry], folder: Path) -> FigureSpec:
    with ps.style():
        fig, axes = ps.new_figure(8.0)
        ax = axes[0, 0]
        longest = max(e[1].duration_s for e in entries)
        tax = ps.time_axis(longest)
        for label, rec, _m, _r in entries:
            t, soc = minmax_envelope(rec.data[:, COL_TIME_S], rec.data[:, COL_SOC])
            ax.plot(tax(t), soc * PCT_PER_UNIT, lw=1.0, label=mpl_text(label))
        ax.set_xlabel(tax.label)
        ax.set_ylabel("SOC (%)")
        ax.legend(loc="upper right")
        ps.save_svg(fig, folder / "figures" / "comparison_soc.svg")
    return FigureSpec("figures/comparison_soc.svg", "State of charge over the run",
                      "Battery-model SOC of each drive system's run over run time (min/max "
                      "envelope); a steeper fall means a higher consumption on the same cycle.")


def _like_for_like(entries: list[Entry]) -> list[str]:
    """Warnings when the entries do not share the vehicle and cycle."""
    first = entries[0][1].setup
    warn = []
    for label, rec, _m, _r in entries[1:]:
        if rec.setup.vehicle != first.vehicle:
            warn.append(f"{label}: vehicle parameters differ from {entries[0][0]}")
        if rec.setup.cycle != first.cycle:
            warn.append(f"{label}: cycle {rec.setup.cycle} differs from {first.cycle}")
    return warn


def write_comparison(
    entries: list[Entry],
    *,
    out_root: Path = Path("reports"),
    name: str | None = None,
    plan_path: Path | None = None,
    plan_text: str | None = None,
    pdf: bool = True,
) -> Path:
    """Write the comparison report of several drive systems on the same vehicle and cycle.

    Parameters
    ----------
    entries
        ``(label, record, metrics, results)`` per drive system, in table order.
    out_root
        Parent folder.
    name
        Folder name (default ``<plan>-compare-<timestamp>``).
    plan_path, plan_text
        The comparison plan (copied to ``plan.yaml``, hash on page one).
    pdf
        Also render ``comparison.pdf``.

    Returns
    -------
    Path
        The folder holding ``comparison.html``, ``comparison.pdf``, ``comparison.json``,
        ``plan.yaml`` and ``figures/``.
    """
    if not entries:
        raise ValueError("write_comparison needs at least one entry")
    first = entries[0][1]
    plan = idn.resolve_plan(first.meta, plan_path, plan_text)
    ident = idn.identity(first, plan)
    if plan_path is not None:  # the comparison plan's own name, not the first system's run
        ident["plan_name"] = Path(plan_path).stem
    stem = Path(plan_path).stem if plan_path is not None else (ident["plan_name"] or "compare")
    folder_name = name or f"{safe_filename(stem)}-compare-{idn.run_timestamp(first.meta)}"
    folder = make_folder(Path(out_root), "", first.meta, folder_name)
    if plan.content:
        (folder / "plan.yaml").write_bytes(plan.content)
    labels = [e[0] for e in entries]
    figs = [entry_figures(label, rec, m) for label, rec, m, _r in entries]
    rows, info = table3(figs)
    figures = [_bar_figure(labels, rows, folder), _soc_figure(entries, folder)]
    runs = [{"label": label, "eds": rec.setup.eds.name,
             "verdict": idn.overall_verdict(rec, res), "stop": idn.stop_info(rec),
             "passed": sum(1 for r in res if r.passed), "total": len(res),
             "failed": [r.name for r in res if not r.passed],
             "bench": str(rec.meta.get("bench_description") or rec.meta.get("bench_kind") or "")}
            for label, rec, _m, res in entries]
    ctx = {"ident": ident, "labels": labels, "rows": rows, "info_rows": info, "runs": runs,
           "figures": figures, "warnings": _like_for_like(entries),
           "plan_text": plan.content.decode("utf-8", errors="replace"),
           "generated": idn.readable_utc(datetime.now(UTC).isoformat())}
    html = render_html("compare.html.j2", ctx, folder / "comparison.html")
    pages = render_pdf(html, folder / "comparison.pdf") if pdf else None
    doc = {"schema": "edtest.comparison/1", "identity": ident, "entries": labels,
           "table": {r["key"]: {"label": r["label"], "unit": r["unit"], "better": r["better"],
                                "values": dict(zip(labels, [c["value"] for c in r["cells"]], strict=False)),
                                "best": [lb for lb, c in zip(labels, r["cells"], strict=False) if c["best"]]}
                     for r in rows + info},
           "runs": runs, "warnings": ctx["warnings"], "report": {"pdf_pages": pages},
           "files": [{"name": p.relative_to(folder).as_posix(), "bytes": p.stat().st_size,
                      "sha256": file_sha256(p)} for p in sorted(folder.rglob("*")) if p.is_file()]}
    write_summary(jsonable(doc), folder / "comparison.json")
    return folder
