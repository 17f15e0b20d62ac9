"""The run report's further figures: operating points over the efficiency map, preview against
no preview (when the run carries a comparison run), and the torque step (when one was run)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from edtest.constants import PCT_PER_UNIT
from edtest.metrics.tracking import tracking_error
from edtest.report import plotstyle as ps
from edtest.report.effmap import envelope_outline, load_map, map_display_name, operating_grid_of
from edtest.report.figures_ident import identification_figure
from edtest.report.formatting import fmt_num
from edtest.report.plotstyle import FigureSpec
from edtest.signals import (
    COL_DEMAND_SPEED_KMH,
    COL_MEAS_SPEED_KMH,
    COL_TIME_S,
)

if TYPE_CHECKING:
    from edtest.report.runview import RunView

#: Time-share classes of the operating-point markers: (lower bound %, legend text); each class
#: spans one decade (the last one upwards).
SHARE_CLASSES: tuple[tuple[float, str], ...] = (
    (1e-3, "< 0.01 % of run time"), (1e-2, "0.01–0.1 %"), (1e-1, "0.1–1 %"), (1.0, "1–10 %"),
    (10.0, "≥ 10 %"))

#: Marker area (pt²) and fill of each class: each class at least twice the area of the one below
#: and one step darker, so that the legend's classes are told apart at a glance.
SHARE_AREAS: tuple[float, ...] = (3.0, 8.0, 20.0, 45.0, 90.0)
SHARE_FILLS: tuple[str, ...] = ("#ffffff", "#d9d9d9", "#a6a6a6", "#6e6e6e", "#262626")

#: Map contour levels, % (fractions in the map file).
MAP_LEVELS_PCT = (70, 80, 85, 88, 90, 92, 93, 94, 95, 96, 97)


def _envelope_patch(eds: Any) -> Any:
    """The EDS torque envelope (motoring above, regen below) as a closed polygon patch."""
    from matplotlib.patches import Polygon

    n, t_max, t_min = envelope_outline(eds)
    outline = np.concatenate([np.column_stack([n, t_max]), np.column_stack([n, t_min])[::-1]])
    return Polygon(outline, closed=True, facecolor="none", edgecolor="none")


def effmap_figure(plots: RunView) -> FigureSpec:
    """Operating points (time per cell, every sample) over the EDS map inside its envelope."""
    rec = plots.record
    eds = rec.setup.eds
    grid = operating_grid_of(rec)
    mapgrid, reason = load_map(eds)
    fig, axes = ps.new_figure(11.5)
    ax = axes[0, 0]
    if mapgrid is not None:
        eta = np.ma.masked_invalid(mapgrid.efficiency) * PCT_PER_UNIT
        levels = [lv for lv in MAP_LEVELS_PCT if eta.min() < lv < eta.max()]
        if len(levels) >= 2:
            filled = ax.contourf(mapgrid.speed_rpm, mapgrid.torque_nm, eta.T,
                                 levels=[float(eta.min())] + levels + [float(eta.max())],
                                 cmap="viridis", alpha=0.75)
            lines = ax.contour(mapgrid.speed_rpm, mapgrid.torque_nm, eta.T, levels=levels,
                               colors=ps.BLACK, linewidths=0.5)
            labels = ax.clabel(lines, fmt=lambda v: f"{v:.0f} %", fontsize=7.5, inline_spacing=2)
            for text in labels:  # above the operating-point markers, on a white ground
                text.set_zorder(6)
                text.set_bbox({"boxstyle": "round,pad=0.15", "facecolor": "white",
                               "edgecolor": "none", "alpha": 0.85})
            clip = _envelope_patch(eds)
            ax.add_patch(clip)
            filled.set_clip_path(clip)  # the map only where the EDS can operate
            lines.set_clip_path(clip)
            for label in lines.labelTexts:
                label.set_clip_path(clip)
            cb = fig.colorbar(filled, ax=ax, pad=0.01)
            cb.set_ticks(levels, labels=[f"{lv:.0f}" for lv in levels])
            cb.set_label("EDS efficiency η (%)")
    share = grid.time_s / max(rec.duration_s, 1e-12) * PCT_PER_UNIT
    share = np.where(share > 0.0, np.maximum(share, SHARE_CLASSES[0][0]), 0.0)
    centres_n = 0.5 * (grid.speed_edges_rpm[:-1] + grid.speed_edges_rpm[1:])
    centres_t = 0.5 * (grid.torque_edges_nm[:-1] + grid.torque_edges_nm[1:])
    # One scatter per decade of time share: few distinct markers, a compact SVG, an exact legend.
    for k, (lo, label) in enumerate(SHARE_CLASSES):
        hi = SHARE_CLASSES[k + 1][0] if k + 1 < len(SHARE_CLASSES) else np.inf
        sel = (share >= lo) & (share < hi)
        ii, jj = np.nonzero(sel)
        if ii.size:
            ax.scatter(centres_n[ii], centres_t[jj], s=SHARE_AREAS[k], facecolors=SHARE_FILLS[k],
                       edgecolors=ps.BLACK, linewidths=0.5, zorder=3, label=label)
    n, t_max, t_min = envelope_outline(eds)
    ax.plot(n, t_max, color=ps.VERMILION, lw=1.3, label="torque envelope")
    ax.plot(n, t_min, color=ps.VERMILION, lw=1.3)
    ax.axhline(0.0, color=ps.DEMAND_COLOR, lw=0.6)
    ax.set_xlim(grid.speed_edges_rpm[0], grid.speed_edges_rpm[-1])
    ax.set_ylim(grid.torque_edges_nm[0] * 1.05, grid.torque_edges_nm[-1] * 1.05)
    ax.set_xlabel("Motor speed (rpm)")
    ax.set_ylabel("Motor torque (N·m)")
    ax.grid(False)
    ps.legend_above(ax, ncols=3, title="time share per cell", title_fontsize=8.0)
    ps.save_svg(fig, plots.dir / "efficiency_map.svg")
    map_text = (f"colour and contours: the EDS efficiency map η(N, T) from "
                f"{map_display_name(eds)}, inside the torque envelope"
                if mapgrid is not None else f"no map shown: {reason}")
    return FigureSpec(
        "figures/efficiency_map.svg", "Operating points over the efficiency map",
        f"Measured operating points of the whole run: every sample binned into "
        f"{grid.time_s.shape[0]} × {grid.time_s.shape[1]} speed/torque cells, one circle per "
        f"visited cell, its size and shade giving the decade of the share of run time spent "
        f"there (larger and darker: longer). Look for where the run spends its time against the "
        f"map's efficient region; "
        f"{map_text}; red: the EDS torque envelope (peak torque, then constant power; regen "
        f"below zero).")




def _baseline_arrays(base: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(time_s, demand_kmh, measured_kmh) of a baseline given as a RunRecord or a dict."""
    if hasattr(base, "data") and hasattr(base, "dt_s"):
        d = base.data
        return d[:, COL_TIME_S], d[:, COL_DEMAND_SPEED_KMH], d[:, COL_MEAS_SPEED_KMH]
    if isinstance(base, dict) and {"time_s", "meas_speed_kmh"} <= set(base):
        t = np.asarray(base["time_s"], float)
        dem = np.asarray(base.get("demand_speed_kmh", np.full(t.shape, np.nan)), float)
        return t, dem, np.asarray(base["meas_speed_kmh"], float)
    return None


def preview_figure(plots: RunView) -> FigureSpec | None:
    """Preview against no preview over the speed zoom window, when the run carries a baseline.

    Three panels: the demand (context), the speed error without preview, the speed error with
    preview, each error on its own scale (preview's error can be a hundredth of the other).
    """
    base = plots.record.extras.get("baseline_none")
    arrays = _baseline_arrays(base) if base is not None else None
    if arrays is None or not plots.windows:
        return None
    tb, demb, measb = arrays
    w = plots.windows[0]
    sl = plots.window_slice(w)
    t = plots.t[sl]
    vb = (tb >= w.t0_s) & (tb <= w.t1_s)
    fig, axes = ps.new_figure(13.0, 3, 1, sharex=True, height_ratios=[2, 2, 2])
    a, b, c = axes[:, 0]
    demand = plots.col(COL_DEMAND_SPEED_KMH, sl)
    meas = plots.col(COL_MEAS_SPEED_KMH, sl)
    z = plots.zenv
    a.plot(*z(t, demand), color=ps.DEMAND_COLOR, lw=1.0, label="demand (cycle)")
    a.set_ylabel("Demand speed\n(km/h)")
    b.plot(*z(tb[vb], measb[vb] - demb[vb]), color=ps.VERMILION, lw=0.9,
           label="no preview: measured − demand")
    b.set_ylabel("Speed error,\nno preview (km/h)")
    c.plot(*z(t, meas - demand), color=ps.BLUE, lw=0.9, label="preview: measured − demand")
    c.set_ylabel("Speed error,\npreview (km/h)")
    c.set_xlabel("Run time (s)")
    c.set_xlim(w.t0_s, w.t1_s)
    for ax in (a, b, c):
        ax.axhline(0.0, color=ps.DEMAND_COLOR, lw=0.5)
        ps.pad_ylim(ax)
        ps.legend_above(ax, ncols=1)
    ps.save_svg(fig, plots.dir / "preview_vs_none.svg")
    # The run's RMS from the per-cycle pass (every sample, summed once), the baseline's here.
    rms = [plots.stats.run_speed_rms_kmh,
           tracking_error(np.asarray(measb, float), np.asarray(demb, float)).rms]
    peak = [float(np.nanmax(np.abs(e))) if e.size else float("nan")
            for e in (measb[vb] - demb[vb], meas - demand)]
    return FigureSpec(
        "figures/preview_vs_none.svg", "Preview control against no preview",
        f"The same plan driven for one cycle with the plain controller ('none') beside the "
        f"run with the preview controller, over the window of the zoomed speed figure: the "
        f"demand (top), the speed error without preview (middle, largest "
        f"{fmt_num(peak[0], 3)} km/h here) and with preview (bottom, largest "
        f"{fmt_num(peak[1], 3)} km/h here). The two error panels have their own scales: look at "
        f"the axis values. Speed error RMS over each whole run: preview "
        f"{fmt_num(rms[0], 3)} km/h, no preview {fmt_num(rms[1], 3)} km/h.")


def torque_step_figure(plots: RunView) -> FigureSpec | None:
    """The torque step run before the cycles, when the plan ran one."""
    step = plots.record.extras.get("torque_step")
    if not step or "time_s" not in step:
        return None
    t = np.asarray(step["time_s"], float)
    fig, axes = ps.new_figure(7.0)
    ax = axes[0, 0]
    if "cmd_torque_nm" in step:
        ax.plot(t, np.asarray(step["cmd_torque_nm"], float), color=ps.ORANGE, lw=1.0,
                drawstyle="steps-post", label="command")
    if "meas_torque_nm" in step:
        ax.plot(t, np.asarray(step["meas_torque_nm"], float), color=ps.BLUE, lw=1.1,
                label="measured")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Motor torque (N·m)")
    ps.pad_ylim(ax)
    ps.legend_above(ax, ncols=2)
    ps.save_svg(fig, plots.dir / "torque_step.svg")
    return FigureSpec(
        "figures/torque_step.svg", "Torque step response",
        "Torque command step and measured shaft torque of the torque-step test run before the "
        "cycles, every sample; the response time t90 is in the dynamics table.")


def more_figures(plots: RunView) -> list[Callable[[], FigureSpec | None]]:
    """The makers of this module, bound to ``plots``, in report order."""
    return [lambda: effmap_figure(plots), lambda: preview_figure(plots),
            lambda: identification_figure(plots.record, plots.dir),
            lambda: torque_step_figure(plots)]
