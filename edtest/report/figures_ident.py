"""The latency identification's figure: the data it used, the fit and the result.

Shown when the run identified its latencies (``control.latency: identify``,
:mod:`edtest.run.identify`): for the speed path and the torque path, the residual RMS of the fit
against the delay searched with the chosen delay D marked, and an excerpt of the excitation
(command, measurement, and the command delayed by D: the fit the controller now uses).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from edtest.report import plotstyle as ps
from edtest.report.formatting import fmt_num
from edtest.report.plotstyle import FigureSpec

#: (extras key, excerpt command, excerpt measurement, axis label) of each path.
PATHS = (("speed", "cmd_speed_rpm", "meas_speed_rpm", "Motor speed (rpm)"),
         ("torque", "cmd_torque_nm", "meas_torque_nm", "Motor torque (N·m)"))


def _ms(value: Any) -> str:
    return fmt_num(1e3 * float(value), 3)


def identification_figure(record: Any, out_dir: Any) -> FigureSpec | None:
    """The identification figure of ``record`` (None when the run did not identify)."""
    ident = record.extras.get("latency_identification")
    if not ident or "speed" not in ident:
        return None
    excerpt = ident.get("excerpt") or {}
    fig, axes = ps.new_figure(18.0, 2, 2)
    lines = []
    for col, (key, cmd_key, meas_key, label) in enumerate(PATHS):
        fit = ident[key]
        grid = np.asarray(fit.get("grid_s", ()), float)
        rms = np.asarray(fit.get("grid_rms", ()), float)
        top, bottom = axes[0, col], axes[1, col]
        if grid.size:
            top.plot(grid * 1e3, rms, color=ps.BLUE, lw=1.0, label="fit residual")
            top.axvline(fit["delay_s"] * 1e3, color=ps.VERMILION, lw=1.0,
                        label=f"D = {_ms(fit['delay_s'])} ms")
        top.set_xlabel(f"Delay searched, {key} path (ms)")
        top.set_ylabel("Residual RMS")
        ps.legend_above(top, ncols=1)
        if excerpt.get("time_s"):
            t = np.asarray(excerpt["time_s"], float)
            u = np.asarray(excerpt[cmd_key], float)
            bottom.plot(t, u, color=ps.ORANGE, lw=0.9, drawstyle="steps-post", label="command")
            bottom.plot(t, np.asarray(excerpt[meas_key], float), color=ps.BLUE, lw=1.0,
                        label="measured")
            fitted = fit["gain"] * np.interp(t - fit["delay_s"], t, u) + fit["offset"]
            bottom.plot(t, fitted, color=ps.VERMILION, lw=0.9, ls="--", label="fit (delayed by D)")
        bottom.set_xlabel("Time into the excitation (s)")
        bottom.set_ylabel(label)
        ps.pad_ylim(bottom)
        ps.legend_above(bottom, ncols=2)
        unc = float(fit.get("uncertainty_s") or math.nan)
        unc_text = _ms(unc) if math.isfinite(unc) else "n/a (too little excitation)"
        lines.append(f"{key} path: latency L = {_ms(fit['latency_s'])} ms ± {unc_text} ms "
                     f"(1σ; D = {_ms(fit['delay_s'])} ms less half a control step)")
    ps.save_svg(fig, out_dir / "latency_identification.svg")
    return FigureSpec(
        "figures/latency_identification.svg", "Latency identification",
        f"Before the test, the first {fmt_num(ident.get('excitation_s', float('nan')), 3)} s of "
        f"the cycle were driven without preview and the delay of each measurement behind its "
        f"command fitted by least squares (gain and offset free). Top: the fit's residual "
        f"against the delay searched, the chosen delay D in red. Bottom: the excitation's "
        f"liveliest {fmt_num(len(excerpt.get('time_s', [])) * record.dt_s, 3)} s, with the "
        f"command delayed by D (dashed). Result, used by the preview controller: "
        + "; ".join(lines) + ".")
