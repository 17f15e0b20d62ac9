"""The sweep report: ``sweep.html`` and ``sweep.pdf`` with the figures beside them.

Section 1 the sweep's identity and tally; 2 pass/fail over two parameters (a heat map of the share
of variants passing every check; a scatter for values drawn from intervals); 3 the Pareto front
of consumption against range; 4 the sensitivity of each metric to each parameter (Spearman rank
correlation); 5 the table of every variant. It reads only the results table; it reuses the run
report's style (:mod:`edtest.report.plotstyle`), number formats and templates.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from edtest.report.formatting import fmt_num, fmt_unit, mpl_text
from edtest.report.plotstyle import (
    BLUE,
    GREEN,
    ORANGE,
    VERMILION,
    FigureSpec,
    new_figure,
    save_svg,
    style,
)
from edtest.report.render import render_html, render_pdf
from edtest.sweep.analysis import (
    CONSUMPTION,
    RANGE,
    metric_columns,
    numeric,
    pareto_front,
    pass_map,
    ran,
    sensitivity,
    strongest,
)
from edtest.sweep.model import Sweep

#: The pass map's row when only one parameter is swept.
ONE_ROW = "_one_row"
#: Metrics shown in the variants table beside the parameters.
KEY_METRICS = [CONSUMPTION, RANGE, "speed_rms_kmh", "soc_final", "peak_dc_power_kw"]


def write_sweep_report(sweep: Sweep, frame: pd.DataFrame, units: dict[str, str], folder: Path,
                       ident: dict[str, Any], *, pdf: bool = True) -> Path:
    """Write ``sweep.html`` (and ``sweep.pdf``) with ``figures/*.svg`` into ``folder``."""
    params = [p.name for p in sweep.parameters]
    figures: list[FigureSpec] = []
    with style():
        axes = sweep.model.report.heatmap or params[:2]
        if len(ran(frame)):
            figures.append(_pass_figure(frame, axes, folder))
            pareto = _pareto_figure(frame, units, folder)
            if pareto is not None:
                figures.append(pareto)
        sens = sensitivity(frame, params)
        top = strongest(sens)
        if not top.empty:
            figures.append(_sensitivity_figure(top, folder))
    context = {
        "ident": ident,
        "generated": datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "tally": _tally(frame),
        "figures": figures,
        "params": params,
        "param_units": {p: _param_unit(p) for p in params},
        "key_metrics": [(m, units.get(m, "")) for m in KEY_METRICS if m in frame.columns],
        "rows": _rows(frame, params),
        "sensitivity": _sensitivity_rows(sens, units),
        "sens_params": list(sens.columns),
        "front": pareto_front(frame)["label"].tolist(),
        "errors": frame[frame["status"] == "error"][["label", "error"]].to_dict("records"),
    }
    html = render_html("sweep.html.j2", context, folder / "sweep.html.part")
    final = html.replace(folder / "sweep.html")
    if pdf:
        tmp = folder / "sweep.pdf.part"
        render_pdf(final, tmp)
        tmp.replace(folder / "sweep.pdf")
    return final


def _param_unit(name: str) -> str:
    """The unit a plan key's name ends in (``payload_kg`` -> kg), else none."""
    suffix = name.rsplit(".", 1)[-1].rsplit("_", 1)[-1]
    known = {"kg": "kg", "kwh": "kWh", "kw": "kW", "nm": "N*m", "rpm": "rpm", "pct": "%",
             "s": "s", "m": "m", "m2": "m2", "v": "V", "a": "A", "ohm": "ohm", "c": "degC",
             "kmh": "km/h", "ms": "ms"}
    return known.get(suffix, "")


def _tally(frame: pd.DataFrame) -> dict[str, int]:
    return {"variants": len(frame), "passed": int(frame["passed"].sum()),
            "failed_check": int(((frame["status"] == "ok") & ~frame["passed"]).sum()),
            "aborted": int((frame["status"] == "aborted").sum()),
            "error": int((frame["status"] == "error").sum())}


def _rows(frame: pd.DataFrame, params: list[str]) -> list[dict[str, Any]]:
    checks = [c[len("check."):-len(".verdict")] for c in frame.columns
              if c.startswith("check.") and c.endswith(".verdict")]
    out = []
    for _, r in frame.iterrows():
        failed = [c for c in checks if r[f"check.{c}.verdict"] == "FAIL"]
        verdict = ("ERROR" if r["status"] == "error" else "ABORTED" if r["status"] == "aborted"
                   else "PASS" if r["passed"] else "FAIL")
        out.append({"label": r["label"], "cells": [r[p] for p in params], "verdict": verdict,
                    "metrics": [r[m] for m in KEY_METRICS if m in frame.columns],
                    "failed": ", ".join(failed) if failed else (r["error"] or r["stop"]
                                                                if r["status"] != "ok" else "")})
    return out


def _sensitivity_rows(sens: pd.DataFrame, units: dict[str, str]) -> list[dict[str, Any]]:
    return [{"metric": m, "unit": units.get(m, ""),
             "rho": [(None if not np.isfinite(v) else float(v)) for v in sens.loc[m].to_numpy()]}
            for m in sens.index]


def _pass_figure(frame: pd.DataFrame, axes: list[str], folder: Path) -> FigureSpec:
    if len(axes) == 1:  # one parameter: a single row of cells
        frame = frame.assign(**{ONE_ROW: "all variants"})
        axes = [axes[0], ONE_ROW]
    x, y = axes
    continuous = any(frame[a].nunique() > 12 and numeric(frame, a) for a in (x, y))
    fig, ax = new_figure(9.0)
    ax = ax[0][0]
    if continuous:  # values drawn from intervals: each variant a point
        rows = ran(frame)
        for passed, colour, marker, label in ((True, GREEN, "o", "passes every check"),
                                              (False, VERMILION, "x", "a check fails")):
            sel = rows[rows["passed"] == passed]
            ax.scatter(sel[x], sel[y], c=colour, marker=marker, s=18, label=label)
        ax.legend(loc="best")
        caption = "Each variant that ran, at its two parameter values."
    else:
        pm = pass_map(frame, x, y)
        from matplotlib.colors import LinearSegmentedColormap

        cmap = LinearSegmentedColormap.from_list("passfail", [VERMILION, "#f7f7f7", GREEN])
        image = ax.imshow(np.ma.masked_invalid(pm.share), cmap=cmap, vmin=0, vmax=1,
                          origin="lower", aspect="auto")
        ax.set_xticks(range(len(pm.x_values)), [fmt_num(v) for v in pm.x_values])
        ax.set_yticks(range(len(pm.y_values)), [fmt_num(v) for v in pm.y_values])
        ax.grid(False)
        for i in range(len(pm.y_values)):
            for j in range(len(pm.x_values)):
                n = pm.count[i, j]
                text = "–" if n == 0 else ("PASS" if pm.share[i, j] == 1 else "FAIL"
                                           if pm.share[i, j] == 0 else
                                           f"{round(pm.share[i, j] * n)}/{n}")
                ax.text(j, i, text, ha="center", va="center", fontsize=8)
        fig.colorbar(image, ax=ax, label="share passing every check")
        caption = ("Share of the variants in each cell that pass every check of the plan"
                   + (" (other swept parameters vary within a cell)." if pm.count.max() > 1
                      else "."))
    ax.set_xlabel(mpl_text(_label(x)))
    ax.set_ylabel("" if y == ONE_ROW else mpl_text(_label(y)))
    title = f"Pass/fail over {x}" + ("" if y == ONE_ROW else f" and {y}")
    spec = FigureSpec("figures/pass_map.svg", title, caption)
    save_svg(fig, folder / spec.file)
    return spec


def _label(param: str) -> str:
    unit = fmt_unit(_param_unit(param))
    return param if unit == "–" else f"{param} ({unit})"


def _pareto_figure(frame: pd.DataFrame, units: dict[str, str], folder: Path) -> FigureSpec | None:
    rows = ran(frame)
    if CONSUMPTION not in rows or RANGE not in rows:
        return None
    ok = rows[np.isfinite(rows[CONSUMPTION]) & np.isfinite(rows[RANGE])]
    if ok.empty:
        return None
    front = pareto_front(frame)
    fig, ax = new_figure(9.0)
    ax = ax[0][0]
    ax.scatter(ok[CONSUMPTION], ok[RANGE], c=BLUE, s=14, label="variants", zorder=2)
    ax.plot(front[CONSUMPTION], front[RANGE], "-o", c=ORANGE, ms=5, lw=1.2,
            label="Pareto front", zorder=3)
    for _, r in front.iterrows():
        ax.annotate(r["label"], (r[CONSUMPTION], r[RANGE]), textcoords="offset points",
                    xytext=(4, 4), fontsize=7)
    ax.set_xlabel(f"Energy consumption, DC side ({fmt_unit(units.get(CONSUMPTION, 'kWh/100km'))})")
    ax.set_ylabel(f"Range to the SOC threshold ({fmt_unit(units.get(RANGE, 'km'))})")
    ax.legend(loc="best")
    spec = FigureSpec("figures/pareto.svg", "Pareto front: consumption against range",
                      "Each variant that ran; the front joins the variants that no other beats "
                      "on both lower consumption and longer range (labels: variant). Range is "
                      "extrapolated linearly in SOC when a variant stops before the threshold.")
    save_svg(fig, folder / spec.file)
    return spec


def _sensitivity_figure(top: pd.DataFrame, folder: Path) -> FigureSpec:
    from matplotlib.colors import LinearSegmentedColormap

    fig, ax = new_figure(2.5 + 0.55 * len(top))
    ax = ax[0][0]
    cmap = LinearSegmentedColormap.from_list("rho", [BLUE, "#f7f7f7", VERMILION])
    image = ax.imshow(top.to_numpy(dtype=float), cmap=cmap, vmin=-1, vmax=1, aspect="auto")
    ax.set_xticks(range(len(top.columns)), [mpl_text(c) for c in top.columns])
    ax.set_yticks(range(len(top.index)), [mpl_text(m) for m in top.index])
    ax.grid(False)
    for i in range(len(top.index)):
        for j in range(len(top.columns)):
            v = top.iloc[i, j]
            ax.text(j, i, "–" if not np.isfinite(v) else f"{v:+.2f}", ha="center", va="center",
                    fontsize=8)
    fig.colorbar(image, ax=ax, label="Spearman rank correlation")
    spec = FigureSpec("figures/sensitivity.svg", "Sensitivity of the metrics to the parameters",
                      f"Spearman rank correlation of the {len(top)} metrics that move most with a "
                      "parameter (+1: rises with it in every step, -1: falls, 0: no monotonic "
                      "relation); every metric is in the table of section 4.")
    save_svg(fig, folder / spec.file)
    return spec


__all__ = ["metric_columns", "write_sweep_report"]
