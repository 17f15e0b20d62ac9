"""The characterisation record: every point, pause, curve and attempt a characterisation measured.

What the metrics, the checks and the report read; none of them sees the bench. Kept with whatever
was measured when the test stops early (a limit, a fault, Ctrl-C): ``stop`` says why.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from edtest.characterise.grid import GridPoint, SkippedPoint
from edtest.characterise.measure import Drift, Measurement
from edtest.params import TestSetup
from edtest.record import StopReason


@dataclass(frozen=True)
class PointResult:
    """One measured point of the map sweep.

    Attributes
    ----------
    point
        The grid point (set-points, order).
    settled
        The settle criterion was met before the time-out (only settled points make the map).
    settle_s
        Bench time from the end of the ramp to settled (the time-out when not settled), s.
    drift
        The drifts over the last settle window.
    measured
        Means over the measuring window (also for a point that did not settle: reported).
    start_s
        Bench time at which the ramp to this point began, s.
    """

    point: GridPoint
    settled: bool
    settle_s: float
    drift: Drift
    measured: Measurement
    start_s: float


@dataclass(frozen=True)
class Pause:
    """A cool-down pause (or the preconditioning), with the winding temperature before and after."""

    kind: str  # "cool-down" | "precondition"
    before_point: int
    start_s: float
    duration_s: float
    from_c: float
    to_c: float
    completed: bool  # reached its temperature before its time-out


@dataclass(frozen=True)
class ExternalPoint:
    """One point of the external characteristic (peak torque for a short time)."""

    speed_rpm: float
    commanded_nm: float
    declared_nm: float
    measured: Measurement

    @property
    def quadrant(self) -> str:
        return "motoring" if self.commanded_nm > 0 else "generating"


@dataclass(frozen=True)
class ContinuousAttempt:
    """One attempt of the continuous-power search: held for the duration, or not."""

    power_w: float
    torque_nm: float
    held: bool
    held_s: float
    reason: str
    max_winding_c: float
    max_inverter_c: float
    mean_power_w: float
    time_s: np.ndarray  # 1 s means, from the attempt's start
    winding_c: np.ndarray
    inverter_c: np.ndarray
    power_w_trace: np.ndarray


@dataclass
class CharRecord:
    """A finished (or stopped) characterisation.

    Attributes
    ----------
    setup
        The bench set-up (its battery is the constant-voltage source of the first voltage).
    stop
        Why it ended (normally: ``MAX_TIME`` "completed"; else the limit, fault or Ctrl-C).
    points, skipped, pauses
        The map sweep: every measured point in measuring order, the skipped grid points, the
        cool-down pauses and the preconditioning.
    external, continuous
        The external characteristic and the continuous-power attempts (empty when not run).
    data, dt_s
        Every recorded row of the map sweep and the external characteristic (``edtest.signals``
        columns; ``cycle_index`` holds the point index), control step, s.
    meta
        Identity: plan name, path, SHA-256, started_utc, bench, wall_s, bench_time_s.
    settings
        What the plan asked for, in SI (threshold, voltages, settle limits...), for the report.
    """

    setup: TestSetup
    stop: StopReason
    points: list[PointResult] = field(default_factory=list)
    skipped: list[SkippedPoint] = field(default_factory=list)
    pauses: list[Pause] = field(default_factory=list)
    external: list[ExternalPoint] = field(default_factory=list)
    continuous: list[ContinuousAttempt] = field(default_factory=list)
    data: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    dt_s: float = 0.01
    meta: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def cycles_completed(self) -> int:
        """No cycles in a characterisation (the report's identity block asks)."""
        return 0

    @property
    def n_steps(self) -> int:
        return int(self.data.shape[0]) if self.data.ndim == 2 else 0

    @property
    def duration_s(self) -> float:
        return float(self.meta.get("bench_time_s", self.n_steps * self.dt_s))

    def settled_points(self, voltage_v: float | None = None) -> list[PointResult]:
        """Settled points (of one DC voltage), with a finite efficiency."""
        return [p for p in self.points if p.settled and np.isfinite(p.measured.efficiency)
                and (voltage_v is None or p.point.dc_voltage_v == voltage_v)]

    @property
    def voltages_v(self) -> list[float]:
        return list(self.settings.get("dc_voltages_v", []))
