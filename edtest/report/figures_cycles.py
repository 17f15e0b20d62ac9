"""The figures a depletion run is read by: per-cycle trends, and the first, middle and last cycle
overlaid on the cycle's own time axis (a whole-run speed trace of 40 cycles is a solid block)."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

import numpy as np

from edtest.checks.result import CheckResult
from edtest.constants import PCT_PER_UNIT
from edtest.report import plotstyle as ps
from edtest.report.cyclestats import CycleStats
from edtest.report.decimate import minmax_envelope
from edtest.report.formatting import fmt_num
from edtest.report.plotstyle import FigureSpec
from edtest.signals import (
    COL_CYCLE_TIME_S,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
)

if TYPE_CHECKING:
    from edtest.report.runview import RunView

#: Buckets across a one-cycle overlay (a CCBC cycle at 10 ms is 131 000 samples).
OVERLAY_BUCKETS = 1000
OVERLAY_COLORS = (ps.BLUE, ps.ORANGE, ps.VERMILION)
OVERLAY_STYLES = ("-", "--", ":")


def check_limit(results: list[CheckResult], kind: str) -> tuple[str, float] | None:
    """(``"<="`` or ``">="``, value) of the first check of type ``kind`` with a numeric limit."""
    for r in results:
        if r.type != kind:
            continue
        m = re.match(r"\s*(<=|>=|<|>)\s*([-+0-9.eE]+)", str(r.limit))
        if m:
            try:
                return ("<=" if "<" in m.group(1) else ">="), float(m.group(2))
            except ValueError:
                continue
    return None


def _draw_limit(ax: Any, limit: tuple[str, float] | None, text: str, unit: str) -> str:
    """Draw a check's limit dashed; returns its description (``"limit ≤ 130 kWh/100 km"``)."""
    if limit is None:
        return ""
    label = f"{text} {'≤' if limit[0] == '<=' else '≥'} {fmt_num(limit[1])} {unit}"
    ax.axhline(limit[1], color=ps.VERMILION, lw=0.9, ls="--", label=label)
    return label


def trends_figure(plots: RunView, stats: CycleStats,
                  results: list[CheckResult]) -> FigureSpec | None:
    """Six panels, one value per cycle: consumption, regen share, SOC at the end, speed RMS,
    band share, peak temperatures; the plan's limits dashed; a partial last cycle hollow."""
    if len(stats) < 2:
        return None
    setup = plots.record.setup
    x = stats.number
    full = stats.complete
    fig, axes = ps.new_figure(15.5, 3, 2, sharex=True)
    limits: list[str] = []

    def series(ax: Any, y: np.ndarray, color: str, label: str | None = None) -> None:
        ax.plot(x[full], y[full], color=color, lw=1.0, marker="o", ms=3.0, label=label)
        if (~full).any():
            ax.plot(x[~full], y[~full], ls="none", marker="o", ms=4.0, mfc="white",
                    mec=color, label=None)

    a = axes[0, 0]
    series(a, stats.consumption_kwh_per_100km, ps.BLUE)
    limits.append(_draw_limit(a, check_limit(results, "energy_consumption"), "limit",
                              "kWh/100 km"))
    a.set_ylabel("Consumption, DC\n(kWh/100 km)")
    a = axes[0, 1]
    series(a, stats.regen_share_pct, ps.GREEN)
    a.set_ylabel("Regenerated share (%)")
    a = axes[1, 0]
    series(a, stats.soc_end_pct, ps.BLUE)
    thr = setup.termination.soc_threshold * PCT_PER_UNIT
    a.axhline(thr, color=ps.VERMILION, lw=0.9, ls="--", label=f"threshold {thr:g} %")
    a.set_ylabel("SOC at cycle end (%)")
    a = axes[1, 1]
    series(a, stats.speed_rms_kmh, ps.BLUE)
    limits.append(_draw_limit(a, check_limit(results, "speed_rms"), "limit", "km/h"))
    a.set_ylabel("Speed error RMS\n(km/h)")
    a = axes[2, 0]
    series(a, stats.band_share_pct, ps.BLUE)
    limits.append(_draw_limit(a, check_limit(results, "cycle_band"), "limit", "%"))
    a.set_ylabel("In tolerance band (%)")
    a = axes[2, 1]
    series(a, stats.peak_winding_c, ps.VERMILION, "winding")
    series(a, stats.peak_inverter_c, ps.BLUE, "inverter")
    a.axhline(setup.limits.max_winding_temp_c, color=ps.VERMILION, lw=0.9, ls="--",
              label=f"winding ≤ {setup.limits.max_winding_temp_c:g} °C")
    a.axhline(setup.limits.max_inverter_temp_c, color=ps.BLUE, lw=0.9, ls="--",
              label=f"inverter ≤ {setup.limits.max_inverter_temp_c:g} °C")
    a.set_ylabel("Peak temperature (°C)")
    for ax in axes.ravel():
        ps.pad_ylim(ax)
        labels = ax.get_legend_handles_labels()[1]
        if labels:  # two columns where the entries are short enough for half a page width
            ps.legend_above(ax, ncols=2 if max(map(len, labels)) <= 20 else 1)
    for ax in axes[-1]:
        ax.set_xlabel("Cycle number")
    ps.save_svg(fig, plots.dir / "cycles.svg")
    partial = "" if full.all() else (f" The hollow marker is cycle {int(x[~full][0])}, "
                                     f"stopped after {fmt_num(stats.duration_s[~full][0])} s "
                                     f"(not a whole cycle).")
    drift = stats.consumption_kwh_per_100km[full]
    trend = ""
    if drift.size >= 2:
        trend = (f" Consumption runs from {fmt_num(drift[0], 3)} (cycle 1) to "
                 f"{fmt_num(drift[-1], 3)} kWh/100 km (cycle {int(x[full][-1])}).")
    limit_text = "; ".join(t for t in limits if t)
    return FigureSpec(
        "figures/cycles.svg", "Per-cycle results",
        f"One point per cycle, computed from every sample of the cycle. Look for a trend as the "
        f"battery empties: changing consumption (lower DC voltage, more current for the same "
        f"power), falling regenerated share, tracking that degrades, temperatures that do not "
        f"settle.{trend} Dashed: the plan's limits"
        f"{' (' + limit_text + ')' if limit_text else ''}, the SOC threshold and the temperature "
        f"limits.{partial}")


def overlay_cycles(stats: CycleStats) -> list[int]:
    """Positions (in ``stats``) of the first, middle and last whole cycle (fewer if fewer)."""
    whole = np.flatnonzero(stats.complete)
    if whole.size == 0:
        return [0] if len(stats) else []
    picks = [int(whole[0]), int(whole[whole.size // 2]), int(whole[-1])]
    return sorted(set(picks))


def overlay_figure(plots: RunView, stats: CycleStats) -> FigureSpec | None:
    """First, middle and last whole cycle on the cycle time axis: speed, speed error, torque
    error."""
    picks = overlay_cycles(stats)
    if not picks or plots.record.n_steps < 3:
        return None
    d = plots.record.data
    fig, axes = ps.new_figure(14.0, 3, 1, sharex=True, height_ratios=[3, 2, 2])
    a, b, c = axes[:, 0]
    demand_drawn = False
    names = []
    for _k, (pos, color, style) in enumerate(zip(picks, OVERLAY_COLORS, OVERLAY_STYLES, strict=False)):
        sl = slice(int(stats.start[pos]), int(stats.stop[pos]))
        t = d[sl, COL_CYCLE_TIME_S]
        num = int(stats.number[pos])
        label = f"cycle {num} (SOC {fmt_num(stats.soc_end_pct[pos] , 3)} % at its end)"
        names.append(str(num))
        if not demand_drawn:
            a.plot(*minmax_envelope(t, d[sl, COL_DEMAND_SPEED_KMH], OVERLAY_BUCKETS),
                   color=ps.DEMAND_COLOR, lw=2.4, alpha=0.35, label="demand (cycle)")
            demand_drawn = True
        a.plot(*minmax_envelope(t, d[sl, COL_MEAS_SPEED_KMH], OVERLAY_BUCKETS), color=color,
               lw=0.8, ls=style, label=label)
        b.plot(*minmax_envelope(t, d[sl, COL_MEAS_SPEED_KMH] - d[sl, COL_DEMAND_SPEED_KMH],
                                OVERLAY_BUCKETS), color=color, lw=0.8, ls=style)
        c.plot(*minmax_envelope(t, d[sl, COL_MEAS_TORQUE_NM] - d[sl, COL_DEMAND_TORQUE_NM],
                                OVERLAY_BUCKETS), color=color, lw=0.8, ls=style)
    a.set_ylabel("Vehicle speed (km/h)")
    b.set_ylabel("Speed error\n(km/h)")
    c.set_ylabel("Torque error\n(N·m)")
    c.set_xlabel("Cycle time (s)")
    for ax in (a, b, c):
        ps.pad_ylim(ax)
    ps.legend_above(a, ncols=2)
    ps.save_svg(fig, plots.dir / "cycle_overlay.svg")
    which = ", ".join(names[:-1]) + (" and " if len(names) > 1 else "") + names[-1]
    numbers = "; ".join(
        f"cycle {int(stats.number[p])}: speed error RMS {fmt_num(stats.speed_rms_kmh[p], 3)} "
        f"km/h, largest torque error {fmt_num(stats.torque_max_error_nm[p], 3)} N·m"
        for p in picks)
    return FigureSpec(
        "figures/cycle_overlay.svg", "First, middle and last cycle overlaid",
        f"Cycles {which} on the cycle's own time axis: measured speed against the demand (top), "
        f"speed error measured − demand (middle) and torque error measured − demand (bottom). "
        f"Where the traces part, the bench behaves differently at low SOC than with a full "
        f"battery ({numbers}). Each plotted point pair is the minimum and maximum of about "
        f"{fmt_num(float(stats.duration_s[picks[0]]) / OVERLAY_BUCKETS, 2)} s of samples, so "
        f"short spikes stay visible.")
