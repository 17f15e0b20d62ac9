"""The run report's figures, as SVG files under ``figures/``.

Whole-run plots are drawn from min/max envelopes (:mod:`edtest.report.decimate`), so a
four-million-sample depletion run plots in well under a second and its spikes stay visible;
zoomed windows are drawn at full rate. Every figure returns a :class:`FigureSpec` with the caption
the report prints under it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from edtest.constants import PCT_PER_UNIT
from edtest.metrics.tracking import tolerance_band
from edtest.report import plotstyle as ps
from edtest.report.figures_more import more_figures
from edtest.report.plotstyle import FigureSpec
from edtest.report.decimate import (
    DEFAULT_BUCKETS, band_buckets, busiest_window, envelope_indices, minmax_envelope,
)
from edtest.report.formatting import fmt_num
from edtest.record import RunRecord
from edtest.signals import (
    COL_CMD_TORQUE_NM, COL_CYCLE_INDEX, COL_DC_CURRENT_A, COL_DC_VOLTAGE_V, COL_DEMAND_SPEED_KMH,
    COL_DEMAND_TORQUE_NM, COL_INVERTER_TEMP_C, COL_MEAS_SPEED_KMH, COL_MEAS_TORQUE_NM, COL_OCV_V,
    COL_SOC, COL_TIME_S, COL_WINDING_TEMP_C,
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
    """Builds the figures of one run record into ``folder / "figures"``."""

    def __init__(self, record: RunRecord, folder: Path) -> None:
        self.record = record
        self.dir = folder / "figures"
        self.t = record.data[:, COL_TIME_S]
        self.ax = ps.time_axis(record.duration_s)
        self.cycle = record.data[:, COL_CYCLE_INDEX]
        self.windows = self._zoom_windows()
        self.bucket_s = record.duration_s / DEFAULT_BUCKETS
        self._idx = envelope_indices(record.data, DEFAULT_BUCKETS)  # every channel, one pass

    # -- helpers -------------------------------------------------------------------------------
    def col(self, c: int) -> np.ndarray:
        return self.record.data[:, c]

    def env(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Min/max envelope of a derived series (e.g. an error), time in the axis unit."""
        t, y = minmax_envelope(self.t, values)
        return self.ax(t), y

    def cenv(self, c: int, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Min/max envelope of recorded channel ``c`` (times ``scale`` > 0)."""
        idx = self._idx[:, c]
        return self.ax(self.t[idx]), self.record.data[idx, c] * scale

    @staticmethod
    def zenv(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Min/max envelope for a zoomed window (run time kept in s)."""
        return minmax_envelope(t, values, ZOOM_BUCKETS)

    def _zoom_windows(self) -> list[Window]:
        """The busiest 60 s of the first cycle, and the same cycle time in the last full one."""
        if self.record.n_steps < 3:
            return []
        first = self.cycle == self.cycle[0]
        t_first = self.t[first]
        t0, t1 = busiest_window(self.t, self.col(COL_DEMAND_SPEED_KMH), ZOOM_S,
                                start_s=float(t_first[0]), end_s=float(t_first[-1]))
        wins = [Window(t0, t1, int(self.cycle[0]))]
        offset = t0 - float(t_first[0])
        for k in np.unique(self.cycle)[::-1]:
            if int(k) == wins[0].cycle_index:
                break
            tk = self.t[self.cycle == k]
            if tk.size and tk[0] + offset + (t1 - t0) <= tk[-1]:
                wins.append(Window(float(tk[0] + offset), float(tk[0] + offset + t1 - t0), int(k)))
                break
        return wins

    def window_slice(self, w: Window, margin_s: float = 0.0) -> slice:
        i0 = int(np.searchsorted(self.t, w.t0_s - margin_s))
        i1 = int(np.searchsorted(self.t, w.t1_s + margin_s, side="right"))
        return slice(i0, i1)

    def _limit(self, ax: Any, y: float, text: str, color: str = ps.VERMILION) -> None:
        ax.axhline(y, color=color, lw=0.9, ls="--", label=text)

    # -- the figures ---------------------------------------------------------------------------
    def speed_run(self) -> FigureSpec:
        demand, meas = self.col(COL_DEMAND_SPEED_KMH), self.col(COL_MEAS_SPEED_KMH)
        fig, axes = ps.new_figure(10.0, 2, 1, sharex=True, height_ratios=[3, 2])
        a, b = axes[0, 0], axes[1, 0]
        a.plot(*self.cenv(COL_DEMAND_SPEED_KMH), color=ps.DEMAND_COLOR, lw=0.8,
               label="demand (cycle)")
        a.plot(*self.cenv(COL_MEAS_SPEED_KMH), color=ps.BLUE, lw=0.8, alpha=0.85, label="measured")
        a.set_ylabel("Vehicle speed (km/h)")
        a.legend(loc="upper right", ncols=2)
        b.plot(*self.env(meas - demand), color=ps.BLUE, lw=0.8, label="measured − demand")
        self._limit(b, BAND_KMH, "±2 km/h")
        b.axhline(-BAND_KMH, color=ps.VERMILION, lw=0.9, ls="--")
        b.set_ylabel("Speed error (km/h)")
        b.set_xlabel(self.ax.label)
        b.legend(loc="upper right", ncols=2)
        ps.save_svg(fig, self.dir / "speed_run.svg")
        n_cyc = int(np.unique(self.cycle).size)
        return FigureSpec(
            "figures/speed_run.svg", "Vehicle speed, whole run",
            f"Cycle demand and measured vehicle speed over the whole run ({n_cyc} cycles "
            f"driven, {fmt_num(self.record.duration_s)} s), top; speed error measured − demand, "
            f"bottom, with ±{BAND_KMH:g} km/h dashed. Each plotted point pair is the minimum and "
            f"maximum of about {fmt_num(self.bucket_s, 3)} s of samples (min/max envelope), so "
            f"short spikes remain visible.")

    def speed_zoom(self) -> FigureSpec | None:
        if not self.windows:
            return None
        fig, axes = ps.new_figure(5.4 * len(self.windows) + 1.0, len(self.windows), 1)
        notes = []
        for ax, w in zip(axes[:, 0], self.windows):
            sl = self.window_slice(w, margin_s=2 * BAND_S)
            t = self.t[sl]
            demand, meas = self.col(COL_DEMAND_SPEED_KMH)[sl], self.col(COL_MEAS_SPEED_KMH)[sl]
            lower, upper = tolerance_band(np.ascontiguousarray(demand), self.record.dt_s,
                                          BAND_KMH, BAND_S)
            view = (t >= w.t0_s) & (t <= w.t1_s)
            tv = t[view]
            ax.fill_between(*band_buckets(tv, lower[view], upper[view], ZOOM_BUCKETS),
                            color=ps.GREEN, alpha=0.22, lw=0, label="tolerance band ±2 km/h, ±1 s")
            ax.plot(*self.zenv(tv, demand[view]), color=ps.DEMAND_COLOR, lw=2.2, alpha=0.55,
                    label="demand (cycle)")
            ax.plot(*self.zenv(tv, meas[view]), color=ps.BLUE, lw=1.1, label="measured")
            out = view & ((meas < lower) | (meas > upper))
            if out.any():
                ax.plot(t[out], meas[out], ls="none", marker="o", ms=2.5, color=ps.VERMILION,
                        label="outside the band")
            ax.set_xlim(w.t0_s, w.t1_s)
            ax.set_ylabel("Vehicle speed (km/h)")
            ax.set_title(f"Cycle {w.cycle_index + 1}, run time {w.t0_s:.0f}–{w.t1_s:.0f} s",
                         loc="left")
            ax.legend(loc="upper right", fontsize=8.0)
            notes.append(f"cycle {w.cycle_index + 1}: {int(out.sum())} of {int(view.sum())} "
                         f"samples outside")
        axes[-1, 0].set_xlabel("Run time (s)")
        ps.save_svg(fig, self.dir / "speed_zoom.svg")
        which = "the first cycle" + (" and the same stretch of the last full cycle"
                                    if len(self.windows) > 1 else "")
        return FigureSpec(
            "figures/speed_zoom.svg", "Vehicle speed, zoomed, with the tolerance band",
            f"{ZOOM_S:g} s of {which} (the stretch with the most speed change), every sample: "
            f"demand, measured speed and the tolerance band (±{BAND_KMH:g} km/h around the trace "
            f"min/max within ±{BAND_S:g} s). Samples outside the band in red ({'; '.join(notes)}).")

    def torque(self) -> FigureSpec | None:
        if not self.windows:
            return None
        w = self.windows[0]
        sl = self.window_slice(w)
        fig, axes = ps.new_figure(10.0, 2, 1, height_ratios=[3, 2])
        a, b = axes[0, 0], axes[1, 0]
        t = self.t[sl]
        a.plot(*self.zenv(t, self.col(COL_DEMAND_TORQUE_NM)[sl]), color=ps.DEMAND_COLOR, lw=2.2,
               alpha=0.55,
               label="demand T_t (vehicle model)")
        a.plot(*self.zenv(t, self.col(COL_CMD_TORQUE_NM)[sl]), color=ps.ORANGE, lw=0.9, ls="--",
               label="command to the motor controller")
        a.plot(*self.zenv(t, self.col(COL_MEAS_TORQUE_NM)[sl]), color=ps.BLUE, lw=1.1,
               label="measured")
        a.set_xlim(w.t0_s, w.t1_s)
        a.set_xlabel("Run time (s)")
        a.set_ylabel("Motor torque (N·m)")
        a.set_title(f"Cycle {w.cycle_index + 1}, run time {w.t0_s:.0f}–{w.t1_s:.0f} s", loc="left")
        a.legend(loc="upper right", fontsize=8.0)
        err = self.col(COL_MEAS_TORQUE_NM) - self.col(COL_DEMAND_TORQUE_NM)
        b.plot(*self.env(err), color=ps.BLUE, lw=0.8)
        b.set_ylabel("Torque error (N·m)")
        b.set_xlabel(self.ax.label)
        ps.save_svg(fig, self.dir / "torque.svg")
        return FigureSpec(
            "figures/torque.svg", "Motor torque, demand against measured",
            f"Top: torque demand of the vehicle model, torque command sent (after the controller) "
            f"and measured shaft torque over the zoom window of the speed figure, every sample. "
            f"Bottom: torque error measured − demand over the whole run (min/max envelope).")

    def battery(self) -> FigureSpec:
        setup = self.record.setup
        fig, axes = ps.new_figure(13.0, 3, 1, sharex=True)
        a, b, c = axes[:, 0]
        a.plot(*self.cenv(COL_SOC, PCT_PER_UNIT), color=ps.BLUE, lw=1.0, label="SOC")
        self._limit(a, setup.termination.soc_threshold * PCT_PER_UNIT,
                    f"threshold {setup.termination.soc_threshold * PCT_PER_UNIT:g} %")
        a.set_ylabel("SOC (%)")
        a.legend(loc="upper right")
        b.plot(*self.cenv(COL_DC_VOLTAGE_V), color=ps.BLUE, lw=0.8, label="U measured")
        b.plot(*self.cenv(COL_OCV_V), color=ps.DEMAND_COLOR, lw=0.9, label="OCV (model)")
        self._limit(b, setup.limits.min_voltage_v,
                    f"under-voltage limit {setup.limits.min_voltage_v:g} V")
        b.set_ylabel("DC voltage (V)")
        b.legend(loc="lower left", ncols=3)
        c.plot(*self.cenv(COL_DC_CURRENT_A), color=ps.BLUE, lw=0.8,
               label="I (+ discharge)")
        self._limit(c, setup.battery.max_discharge_current_a,
                    f"±I_max {setup.battery.max_discharge_current_a:g} / "
                    f"{setup.battery.max_charge_current_a:g} A")
        c.axhline(-setup.battery.max_charge_current_a, color=ps.VERMILION, lw=0.9, ls="--")
        c.set_ylabel("DC current (A)")
        c.set_xlabel(self.ax.label)
        c.legend(loc="lower left", ncols=2)
        ps.save_svg(fig, self.dir / "battery.svg")
        return FigureSpec(
            "figures/battery.svg", "Battery simulator: SOC, voltage and current",
            "State of charge of the battery model (by energy), measured DC-link voltage with the "
            "model's open-circuit voltage, and DC current (positive = discharge) with the "
            "discharge and charge current limits, over the whole run (min/max envelope).")

    def temperatures(self) -> FigureSpec:
        setup = self.record.setup
        fig, axes = ps.new_figure(7.0)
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
        a.legend(loc="center right", fontsize=8.0)
        ps.save_svg(fig, self.dir / "temperatures.svg")
        return FigureSpec(
            "figures/temperatures.svg", "Temperatures",
            "Measured motor-winding and inverter temperatures over the whole run (min/max "
            "envelope) with the limit monitor's limits and the coolant temperature.")

    def all(self) -> list[FigureSpec]:
        """Every figure of the run, in report order (optional ones only with their data)."""
        makers: list[Callable[[], FigureSpec | None]] = [
            self.speed_run, self.speed_zoom, self.torque, self.battery, self.temperatures,
        ]
        makers += more_figures(self)
        with ps.style():
            specs = [m() for m in makers]
        return [s for s in specs if s is not None]
