"""The figures of a characterisation report: measured map, characteristic curves, continuous test,
measured against declared map. Each reads the finished record and its analysis only."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from edtest.characterise.analysis import Analysis, external_curves
from edtest.characterise.record import CharRecord
from edtest.characterise.zone import field_at
from edtest.constants import PCT_PER_UNIT, rpm_to_radps
from edtest.report import plotstyle as ps
from edtest.report.effmap import torque_envelope
from edtest.report.plotstyle import FigureSpec

LEVELS = (70, 75, 80, 85, 88, 90, 92, 94, 95, 96)


def _field_grid(a: Analysis, eds: Any, n: int = 160) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The measured field on a grid over the envelope (NaN outside it), %."""
    v = a.nominal
    assert v is not None and v.lines is not None
    speeds = np.linspace(v.lines.speeds_rpm.min(), v.lines.speeds_rpm.max(), n)
    torques = np.linspace(-eds.max_regen_torque_nm, eds.max_torque_nm, n)
    sn, tt = np.meshgrid(speeds, torques, indexing="ij")
    eta = np.full(sn.shape, np.nan)
    mot, gen = tt > 0, tt < 0
    eta[mot] = field_at(v.lines, "motoring", sn[mot], tt[mot])
    eta[gen] = field_at(v.lines, "generating", sn[gen], tt[gen])
    env_n, t_max, t_min = torque_envelope(eds, n)
    hi = np.interp(speeds, env_n, t_max)[:, None]
    lo = np.interp(speeds, env_n, t_min)[:, None]
    eta[(tt > hi) | (tt < lo)] = np.nan
    return speeds, torques, eta * PCT_PER_UNIT


def map_figure(rec: CharRecord, a: Analysis, folder: Path) -> FigureSpec | None:
    """Efficiency contour of the measured field with the measured (and unsettled) points."""
    v = a.nominal
    if v is None or v.lines is None:
        return None
    eds = rec.setup.eds
    speeds, torques, eta = _field_grid(a, eds)
    with ps.style():
        fig, axes = ps.new_figure(11.0)
        ax = axes[0, 0]
        filled = ax.contourf(speeds, torques, eta.T, levels=(0,) + LEVELS + (100,), cmap="viridis")
        lines = ax.contour(speeds, torques, eta.T, levels=LEVELS, colors=ps.BLACK, linewidths=0.5)
        ax.clabel(lines, fmt=lambda x: f"{x:.0f}", fontsize=7.5)
        threshold = rec.settings.get("threshold", 0.8) * PCT_PER_UNIT
        ax.contour(speeds, torques, eta.T, levels=[threshold], colors=ps.VERMILION,
                   linewidths=1.4)
        pts = [p for p in rec.points if p.point.dc_voltage_v == v.voltage_v]
        ok = np.array([(p.point.speed_rpm, p.point.torque_nm) for p in pts if p.settled])
        bad = np.array([(p.point.speed_rpm, p.point.torque_nm) for p in pts if not p.settled])
        if len(ok):
            ax.scatter(ok[:, 0], ok[:, 1], s=9, facecolors="white", edgecolors=ps.BLACK,
                       linewidths=0.5, zorder=3, label="measured point")
        if len(bad):
            ax.scatter(bad[:, 0], bad[:, 1], s=22, marker="x", color=ps.VERMILION, zorder=3,
                       label="not settled (not used)")
        n, t_max, t_min = torque_envelope(eds)
        ax.plot(n, t_max, color=ps.BLACK, lw=1.2, label="declared envelope")
        ax.plot(n, t_min, color=ps.BLACK, lw=1.2)
        ax.set_xlabel("Motor speed (rpm)")
        ax.set_ylabel("Motor torque (N·m)")
        ax.grid(False)
        ax.legend(loc="upper right", fontsize=7.5, framealpha=0.95)
        fig.colorbar(filled, ax=ax, pad=0.01).set_label("System efficiency η (%)")
        ps.save_svg(fig, folder / "figures" / "char_map.svg")
    return FigureSpec("figures/char_map.svg", f"Measured efficiency map at {v.voltage_v:g} V",
                      f"System efficiency interpolated between the measured points as "
                      f"edtest/characterise/zone.py states; red contour: the {threshold:g} % "
                      f"high-efficiency boundary; black: the declared torque envelope.")


def curves_figure(rec: CharRecord, folder: Path) -> FigureSpec | None:
    """Measured peak torque and power over speed against the declared envelope."""
    if not rec.external:
        return None
    eds = rec.setup.eds
    n, t_max, t_min = torque_envelope(eds)
    w = rpm_to_radps(n)
    with ps.style():
        fig, axes = ps.new_figure(11.0, 1, 2)
        for q, env, color in (("motoring", t_max, ps.BLUE), ("generating", t_min, ps.GREEN)):
            c = external_curves(rec, q)
            if not len(c["speed_rpm"]):
                continue
            axes[0, 0].plot(n, env, color=ps.DEMAND_COLOR, lw=0.8, ls="--")
            axes[0, 0].plot(c["speed_rpm"], c["torque_nm"], "o-", color=color, ms=3.5,
                            label=f"measured, {q}")
            axes[0, 1].plot(n, env * w / 1000.0, color=ps.DEMAND_COLOR, lw=0.8, ls="--")
            axes[0, 1].plot(c["speed_rpm"], c["power_kw"], "o-", color=color, ms=3.5,
                            label=f"measured, {q}")
        axes[0, 0].set_ylabel("Peak torque (N·m)")
        axes[0, 1].set_ylabel("Peak mechanical power (kW)")
        for ax in axes[0]:
            ax.set_xlabel("Motor speed (rpm)")
            ax.axhline(0.0, color=ps.DEMAND_COLOR, lw=0.5)
            ax.legend(fontsize=7.5)
        ps.save_svg(fig, folder / "figures" / "char_curves.svg")
    hold = (rec.settings.get("external") or {}).get("hold_s", "?")
    return FigureSpec("figures/char_curves.svg", "External characteristic",
                      f"Peak torque and power at each speed, each held for {hold} s (the plan's "
                      f"time limit) and averaged over its end; dashed: the declared envelope.")


def continuous_figure(rec: CharRecord, folder: Path) -> FigureSpec | None:
    """Winding and inverter temperature of every continuous-power attempt."""
    if not rec.continuous:
        return None
    cp = rec.settings.get("continuous") or {}
    with ps.style():
        fig, axes = ps.new_figure(9.0)
        ax = axes[0, 0]
        for a in rec.continuous:
            style = "-" if a.held else ":"
            ax.plot(a.time_s / 60.0, a.winding_c, style, lw=1.0,
                    label=f"{a.power_w / 1000:.1f} kW {'held' if a.held else 'not held'}")
        best = [a for a in rec.continuous if a.held]
        if best:
            top = max(best, key=lambda x: x.power_w)
            ax.plot(top.time_s / 60.0, top.inverter_c, color=ps.DEMAND_COLOR, lw=0.8, ls="--",
                    label=f"inverter at {top.power_w / 1000:.1f} kW")
        if "max_winding_temp_c" in cp:
            ax.axhline(cp["max_winding_temp_c"], color=ps.VERMILION, lw=1.0)
        ax.set_xlabel("Time in the attempt (min)")
        ax.set_ylabel("Temperature (°C)")
        ax.legend(fontsize=7.0, ncols=2)
        ps.save_svg(fig, folder / "figures" / "char_continuous.svg")
    return FigureSpec("figures/char_continuous.svg", "Continuous power: temperature curves",
                      f"Winding temperature of each attempt at {cp.get('speed_rpm', '?')} rpm "
                      f"(solid: held for {cp.get('duration_s', '?')} s, dotted: stopped at the "
                      f"limit, red), inverter of the highest power held (dashed).")


def difference_figure(rec: CharRecord, a: Analysis, folder: Path) -> FigureSpec | None:
    """Measured minus declared efficiency at each settled point, against its uncertainty."""
    v = a.nominal
    if v is None or not len(v.points) or not np.isfinite(v.declared_diff_pts).any():
        return None
    with ps.style():
        fig, axes = ps.new_figure(9.0)
        ax = axes[0, 0]
        sp = np.array([p.point.speed_rpm for p in v.points])
        tq = np.array([p.point.torque_nm for p in v.points])
        u = np.array([p.measured.u_efficiency_pct for p in v.points])
        d = v.declared_diff_pts
        lim = max(float(np.nanmax(np.abs(d))), float(np.nanmax(u)), 1e-3)
        sc = ax.scatter(sp, tq, c=d, cmap="coolwarm", vmin=-lim, vmax=lim, s=18,
                        edgecolors=np.where(np.abs(d) > u, ps.BLACK, "none"), linewidths=0.9)
        fig.colorbar(sc, ax=ax, pad=0.01).set_label("measured − declared (points)")
        ax.set_xlabel("Motor speed (rpm)")
        ax.set_ylabel("Motor torque (N·m)")
        ps.save_svg(fig, folder / "figures" / "char_vs_declared.svg")
    return FigureSpec("figures/char_vs_declared.svg", "Measured against declared map",
                      "Difference of the measured system efficiency from the declared map "
                      "(bilinear at the measured point) in percentage points; a black ring marks "
                      "a difference larger than the point's expanded uncertainty.")


def all_figures(rec: CharRecord, a: Analysis, folder: Path) -> list[FigureSpec]:
    """Every figure that has data."""
    out = [map_figure(rec, a, folder), curves_figure(rec, folder),
           continuous_figure(rec, folder), difference_figure(rec, a, folder)]
    return [f for f in out if f is not None]
