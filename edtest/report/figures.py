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

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from edtest.checks.result import CheckResult
from edtest.constants import PCT_PER_UNIT
from edtest.metrics.tracking import tolerance_band
from edtest.record import RunRecord
from edtest.report import plotstyle as ps
from edtest.report.cyclestats import STEP_NM, Span, cycle_stats, limited_spans, spans_text
from edtest.report.decimate import (
    DEFAULT_BUCKETS,
    band_buckets,
    busiest_window,
    coarsen_envelope,
    envelope_indices,
    minmax_envelope,
)
from edtest.report.figures_cycles import overlay_figure, trends_figure
from edtest.report.figures_more import more_figures
from edtest.report.formatting import fmt_num
from edtest.report.plotstyle import FigureSpec, legend_above, pad_ylim
from edtest.signals import (
    COL_CMD_TORQUE_NM,
    COL_CYCLE_TIME_S,
    COL_DC_CURRENT_A,
    COL_DC_VOLTAGE_V,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_TORQUE_NM,
    COL_OCV_V,
    COL_SOC,
    COL_TIME_S,
    COL_WINDING_TEMP_C,
)

#: Width of the zoomed window, s.
ZOOM_S = 60.0
#: Buckets across a zoomed window (60 s at 10 ms is 6000 samples; 800 px-wide buckets keep
#: every feature at print resolution and a quarter of the SVG size).
ZOOM_BUCKETS = 800
BAND_KMH, BAND_S = 2.0, 1.0


@dataclass(frozen=True)
class Window:
    """A zoom window: run-time span [t0_s, t1_s] and the cycle it lies in."""

    t0_s: float
    t1_s: float
    cycle_index: int


class RunPlots:
    """Builds the figures of one run record into ``folder / "figures"``.

    The full-rate record is reduced once, here, and shared by every figure: the per-cycle
    figures (:func:`~edtest.report.cyclestats.cycle_stats`) and the min/max envelope of the
    whole-run channels.
    """

    #: Channels drawn over the whole run, statically or interactively: their envelope is
    #: computed once, together, at the interactive view's resolution (:data:`FINE`), and
    #: coarsened for the static figures.
    WHOLE_RUN = (COL_SOC, COL_DC_VOLTAGE_V, COL_OCV_V, COL_DC_CURRENT_A, COL_WINDING_TEMP_C,
                 COL_INVERTER_TEMP_C, COL_DEMAND_SPEED_KMH, COL_MEAS_SPEED_KMH,
                 COL_DEMAND_TORQUE_NM, COL_MEAS_TORQUE_NM)
    FINE = 6

    def __init__(self, record: RunRecord, folder: Path,
                 results: list[CheckResult] | None = None) -> None:
        self.record = record
        self.results = results or []
        self.dir = folder / "figures"
        self.t = record.data[:, COL_TIME_S]
        self.ax = ps.time_axis(record.duration_s)
        self.stats = cycle_stats(record)
        self.zoom_requested = _zoom_request(record.meta)
        self.windows = self._zoom_windows()
        self.bucket_s = record.duration_s / DEFAULT_BUCKETS
        cols = list(self.WHOLE_RUN)
        fine = envelope_indices(record.data, DEFAULT_BUCKETS * self.FINE, cols)  # one pass
        self.fine_idx = {c: fine[:, k] for k, c in enumerate(cols)}
        idx = coarsen_envelope(record.data, fine, cols, self.FINE)
        self._idx = {c: idx[:, k] for k, c in enumerate(cols)}

    # -- helpers -------------------------------------------------------------------------------
    def col(self, c: int, rows: slice = slice(None)) -> np.ndarray:
        """Channel ``c`` (its ``rows`` only: a streamed run's record reads no more than that)."""
        return self.record.data[rows, c]

    def cenv(self, c: int, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Min/max envelope of whole-run channel ``c`` (times ``scale`` > 0), time in the axis
        unit."""
        idx = self._idx[c]
        return self.ax(self.t[idx]), self.record.data[idx, c] * scale

    @staticmethod
    def zenv(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Min/max envelope for a zoomed window (run time kept in s)."""
        return minmax_envelope(t, values, ZOOM_BUCKETS)

    def _zoom_windows(self) -> list[Window]:
        """The plan's ``report.zoom_window_s`` (cycle time) in the first cycle and in the last
        whole cycle; without it, the busiest 60 s of the first cycle."""
        st = self.stats
        if self.record.n_steps < 3 or len(st) == 0:
            return []
        t_cyc = self.col(COL_CYCLE_TIME_S)

        def window(pos: int, c0: float, c1: float) -> Window | None:
            i0, i1 = int(st.start[pos]), int(st.stop[pos])
            tc = t_cyc[i0:i1]
            if tc.size < 2 or c0 >= float(tc[-1]):
                return None
            base = float(self.t[i0] - tc[0])
            return Window(base + max(c0, float(tc[0])), base + min(c1, float(tc[-1])),
                          int(st.number[pos]) - 1)

        if self.zoom_requested is not None:
            c0, c1 = self.zoom_requested
        else:
            i0, i1 = int(st.start[0]), int(st.stop[0])
            t0, t1 = busiest_window(self.t[i0:i1], self.col(COL_DEMAND_SPEED_KMH, slice(i0, i1)),
                                    ZOOM_S, start_s=float(self.t[i0]),
                                    end_s=float(self.t[i1 - 1]))
            base = float(self.t[i0] - t_cyc[i0])
            c0, c1 = t0 - base, t1 - base
        wins = [w for w in [window(0, c0, c1)] if w is not None]
        whole = np.flatnonzero(st.complete)
        if wins and whole.size and int(whole[-1]) > 0:
            last = window(int(whole[-1]), c0, c1)
            if last is not None:
                wins.append(last)
        return wins

    def window_slice(self, w: Window, margin_s: float = 0.0) -> slice:
        i0 = int(np.searchsorted(self.t, w.t0_s - margin_s))
        i1 = int(np.searchsorted(self.t, w.t1_s + margin_s, side="right"))
        return slice(i0, i1)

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
        return [s for s in specs if s is not None]


def _zoom_request(meta: dict[str, Any]) -> tuple[float, float] | None:
    """The plan's ``report.zoom_window_s`` from the run's identity, if it gave one."""
    value = meta.get("zoom_window_s")
    if not value or len(value) != 2:
        return None
    c0, c1 = float(value[0]), float(value[1])
    return (c0, c1) if c1 > c0 else None
