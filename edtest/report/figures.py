"""The run report's figures, as SVG files under ``figures/``.

A depletion run is shown cycle by cycle (:mod:`edtest.report.figures_cycles`: per-cycle trends
and the first, middle and last cycle overlaid); only SOC, battery and temperatures are drawn over
the whole run, from min/max envelopes (:mod:`edtest.report.decimate`), so a five-million-sample
run plots in well under a second and its spikes stay visible. Zoomed windows (the plan's
``report.zoom_window_s``) are drawn from every sample, with the limited stretches (status bits)
shaded. Every figure returns a :class:`FigureSpec` with the caption
the report prints under it.
"""

from __future__ import annotations

import gc
from collections.abc import Callable
from typing import Any

import numpy as np

from edtest.constants import PCT_PER_UNIT
from edtest.metrics.band import tolerance_band
from edtest.report import plotstyle as ps
from edtest.report.cyclestats import STEP_NM, Span, limited_spans, spans_text
from edtest.report.decimate import band_buckets
from edtest.report.figures_cycles import overlay_figure, trends_figure
from edtest.report.figures_more import more_figures
from edtest.report.formatting import fmt_num
from edtest.report.plotstyle import FigureSpec, legend_above, pad_ylim
from edtest.report.runview import ZOOM_BUCKETS, ZOOM_S, RunView, Window
from edtest.signals import (
    COL_CMD_TORQUE_NM,
    COL_DC_CURRENT_A,
    COL_DC_VOLTAGE_V,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
    COL_OCV_V,
    COL_SOC,
    COL_WINDING_TEMP_C,
)

#: The tolerance band drawn on the speed zoom: km/h and s around the demand trace.
BAND_KMH, BAND_S = 2.0, 1.0


class RunPlots(RunView):
    """Builds the figures of one run record into ``folder / "figures"`` (from its
    :class:`~edtest.report.runview.RunView`)."""

    def _limit(self, ax: Any, y: float, text: str, color: str = ps.VERMILION) -> None:
        ax.axhline(y, color=color, lw=0.9, ls="--", label=text)

    def shade(self, ax: Any, sl: slice, seen: set[str]) -> list[Span]:
        """Shade the limited stretches (status bits) of samples ``sl``; returns them."""
        spans = limited_spans(self.record, sl, self.t[sl])
        for sp in spans:
            ax.axvspan(sp.t0_s, sp.t1_s, color=sp.color, alpha=0.28, lw=0,
                       label=None if sp.name in seen else sp.name)
            seen.add(sp.name)
        return spans

    def _window_title(self, ax: Any, w: Window) -> None:
        c0 = w.t0_s - float(self.t[int(self.stats.start[self.stats.index_of(w.cycle_index + 1)])])
        ax.set_title(f"Cycle {w.cycle_index + 1}: cycle time {c0:.0f}–{c0 + w.t1_s - w.t0_s:.0f} s"
                     f" (run time {w.t0_s:.0f}–{w.t1_s:.0f} s)", loc="left")

    def _zoom_text(self) -> str:
        which = "the first cycle" + (" and the same stretch of the last whole cycle"
                                    if len(self.windows) > 1 else "")
        if self.zoom_requested is not None:
            c0, c1 = self.zoom_requested
            return (f"cycle time {c0:g}–{c1:g} s (the plan's report.zoom_window_s) of {which}")
        return f"{ZOOM_S:g} s of {which} (the stretch with the most speed change)"

    # -- the figures ---------------------------------------------------------------------------
    def speed_zoom(self) -> FigureSpec | None:
        if not self.windows:
            return None
        fig, axes = ps.new_figure(5.8 * len(self.windows) + 1.6, len(self.windows), 1)
        notes: list[str] = []
        for ax, w in zip(axes[:, 0], self.windows, strict=False):
            sl = self.window_slice(w, margin_s=2 * BAND_S)
            t = self.t[sl]
            demand, meas = self.col(COL_DEMAND_SPEED_KMH, sl), self.col(COL_MEAS_SPEED_KMH, sl)
            lower, upper = tolerance_band(np.ascontiguousarray(demand), self.record.dt_s,
                                          BAND_KMH, BAND_S)
            view = (t >= w.t0_s) & (t <= w.t1_s)
            tv = t[view]
            ax.fill_between(*band_buckets(tv, lower[view], upper[view], ZOOM_BUCKETS),
                            color=ps.GREEN, alpha=0.22, lw=0, label="tolerance band ±2 km/h, ±1 s")
            ax.plot(*self.zenv(tv, demand[view]), color=ps.DEMAND_COLOR, lw=2.2, alpha=0.55,
                    label="demand (cycle)")
            ax.plot(*self.zenv(tv, meas[view]), color=ps.BLUE, lw=1.0, label="measured")
            out = view & ((meas < lower) | (meas > upper))
            if out.any():
                ax.plot(t[out], meas[out], ls="none", marker="o", ms=2.5, color=ps.VERMILION,
                        label="outside the band")
            ax.set_xlim(w.t0_s, w.t1_s)
            ax.set_ylabel("Vehicle speed (km/h)")
            self._window_title(ax, w)
            pad_ylim(ax)
            notes.append(f"cycle {w.cycle_index + 1}: {int(out.sum())} of {int(view.sum())} "
                         f"samples outside")
        legend_above(axes[0, 0], ncols=4)
        axes[-1, 0].set_xlabel("Run time (s)")
        ps.save_svg(fig, self.dir / "speed_zoom.svg")
        return FigureSpec(
            "figures/speed_zoom.svg", "Vehicle speed, zoomed, with the tolerance band",
            f"{self._zoom_text()[:1].upper()}{self._zoom_text()[1:]}, every sample: demand, "
            f"measured speed and the tolerance band (±{BAND_KMH:g} km/h around the trace "
            f"min/max within ±{BAND_S:g} s). Look for the measured trace leaving the green band: "
            f"samples outside it are marked red ({'; '.join(notes)}).")

    def torque(self) -> FigureSpec | None:
        if not self.windows:
            return None
        fig, axes = ps.new_figure(6.2 * len(self.windows) + 1.6, len(self.windows), 1)
        seen: set[str] = set()
        spans: list[Span] = []
        for ax, w in zip(axes[:, 0], self.windows, strict=False):
            sl = self.window_slice(w)
            t = self.t[sl]
            spans += self.shade(ax, sl, seen)
            ax.plot(*self.zenv(t, self.col(COL_DEMAND_TORQUE_NM, sl)), color=ps.DEMAND_COLOR,
                    lw=2.2, alpha=0.55, label="demand (vehicle model)")
            ax.plot(*self.zenv(t, self.col(COL_CMD_TORQUE_NM, sl)), color=ps.ORANGE, lw=0.9,
                    ls="--", label="command to the motor controller")
            ax.plot(*self.zenv(t, self.col(COL_MEAS_TORQUE_NM, sl)), color=ps.BLUE, lw=1.0,
                    label="measured")
            ax.set_xlim(w.t0_s, w.t1_s)
            ax.set_ylabel("Motor torque (N·m)")
            self._window_title(ax, w)
            pad_ylim(ax)
        legend_above(axes[0, 0], ncols=3)
        axes[-1, 0].set_xlabel("Run time (s)")
        ps.save_svg(fig, self.dir / "torque.svg")
        note = self.stats.torque_note
        explain = ""
        if np.isfinite(note["max_nm"]):
            explain = (f" The largest torque error of the run (metric torque_max_error_nm) is "
                       f"{fmt_num(note['max_nm'])} N·m at t = {fmt_num(note['time_s'])} s in "
                       f"cycle {int(note['cycle'])}")
            explain += (f", where the demand changes by {fmt_num(note['step_nm'])} N·m within "
                        f"about 0.5 s: the response lag of the torque loop (t90), not a fault."
                        if note["step_nm"] > STEP_NM else ".")
            if np.isfinite(note["limited_max_nm"]):
                explain += (f" In the limited stretches ({fmt_num(note['limited_s'])} s of the "
                            f"run in all) the measured torque misses the demand by up to "
                            f"{fmt_num(note['limited_max_nm'])} N·m: there the bench cannot "
                            f"deliver the demand (at a high SOC the battery simulator holds the "
                            f"charge current at its limit, so the regenerative torque is cut).")
            if np.isfinite(note["steady_max_nm"]):
                explain += (f" Elsewhere, away from demand steps, the error stays within "
                            f"{fmt_num(note['steady_max_nm'])} N·m.")
        return FigureSpec(
            "figures/torque.svg", "Motor torque, demand against measured",
            f"Torque demand of the vehicle model, torque command sent (after the preview "
            f"controller) and measured shaft torque over {self._zoom_text()}, every sample; "
            f"{spans_text(spans)}.{explain}")

    def battery(self) -> FigureSpec:
        setup = self.record.setup
        fig, axes = ps.new_figure(13.5, 3, 1, sharex=True)
        a, b, c = axes[:, 0]
        a.plot(*self.cenv(COL_SOC, PCT_PER_UNIT), color=ps.BLUE, lw=1.0, label="SOC")
        self._limit(a, setup.termination.soc_threshold * PCT_PER_UNIT,
                    f"threshold {setup.termination.soc_threshold * PCT_PER_UNIT:g} %")
        a.set_ylabel("SOC (%)")
        b.plot(*self.cenv(COL_DC_VOLTAGE_V), color=ps.BLUE, lw=0.8, label="U measured")
        b.plot(*self.cenv(COL_OCV_V), color=ps.DEMAND_COLOR, lw=0.9, label="OCV (model)")
        self._limit(b, setup.limits.min_voltage_v,
                    f"under-voltage limit {setup.limits.min_voltage_v:g} V")
        b.set_ylabel("DC voltage (V)")
        c.plot(*self.cenv(COL_DC_CURRENT_A), color=ps.BLUE, lw=0.8,
               label="I (+ discharge)")
        self._limit(c, setup.battery.max_discharge_current_a,
                    f"±I_max {setup.battery.max_discharge_current_a:g} / "
                    f"{setup.battery.max_charge_current_a:g} A")
        c.axhline(-setup.battery.max_charge_current_a, color=ps.VERMILION, lw=0.9, ls="--")
        c.set_ylabel("DC current (A)")
        c.set_xlabel(self.ax.label)
        for ax, n in ((a, 2), (b, 3), (c, 2)):
            pad_ylim(ax)
            legend_above(ax, ncols=n)
        ps.save_svg(fig, self.dir / "battery.svg")
        return FigureSpec(
            "figures/battery.svg", "Battery simulator: SOC, voltage and current",
            "State of charge of the battery model (by energy), measured DC-link voltage with the "
            "model's open-circuit voltage, and DC current (positive = discharge) with the "
            "discharge and charge current limits, over the whole run (min/max envelope). Look "
            "for the SOC falling steadily to the threshold, the voltage staying clear of the "
            "under-voltage limit as the battery empties, and the current envelope touching its "
            "limits (the charge limit is reached when braking with a full battery).")

    def temperatures(self) -> FigureSpec:
        setup = self.record.setup
        fig, axes = ps.new_figure(7.5)
        a = axes[0, 0]
        a.plot(*self.cenv(COL_WINDING_TEMP_C), color=ps.VERMILION, lw=1.0,
               label="motor winding")
        a.plot(*self.cenv(COL_INVERTER_TEMP_C), color=ps.BLUE, lw=1.0, label="inverter")
        a.axhline(setup.limits.max_winding_temp_c, color=ps.VERMILION, lw=0.9, ls="--",
                  label=f"winding limit {setup.limits.max_winding_temp_c:g} °C")
        a.axhline(setup.limits.max_inverter_temp_c, color=ps.BLUE, lw=0.9, ls="--",
                  label=f"inverter limit {setup.limits.max_inverter_temp_c:g} °C")
        a.axhline(setup.eds.coolant_temp_c, color=ps.DEMAND_COLOR, lw=0.8, ls=":",
                  label=f"coolant {setup.eds.coolant_temp_c:g} °C")
        a.set_ylabel("Temperature (°C)")
        a.set_xlabel(self.ax.label)
        pad_ylim(a)
        legend_above(a, ncols=3)
        ps.save_svg(fig, self.dir / "temperatures.svg")
        return FigureSpec(
            "figures/temperatures.svg", "Temperatures",
            "Measured motor-winding and inverter temperatures over the whole run (min/max "
            "envelope) with the limit monitor's limits and the coolant temperature. Look for "
            "the temperatures settling below their limits; the per-cycle peaks are in the "
            "per-cycle figure.")

    def all(self) -> list[FigureSpec]:
        """Every figure of the run, in report order (optional ones only with their data)."""
        makers: list[Callable[[], FigureSpec | None]] = [
            lambda: trends_figure(self, self.stats, self.results),
            lambda: overlay_figure(self, self.stats),
            self.speed_zoom, self.torque, self.battery, self.temperatures,
        ]
        makers += more_figures(self)
        with ps.style():
            specs = [m() for m in makers]
        gc.collect()  # each figure is a reference cycle (figure <-> canvas, axes): freed here
        return [s for s in specs if s is not None]
