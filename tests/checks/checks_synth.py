"""Synthetic run records and check contexts for the check tests (hand-computable values)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from edtest.checks.reference import OperatingPoint, RoadTestRow
from edtest.checks.registry import CheckContext, Reference, check_types
from edtest.metrics.core import compute_metrics
from edtest.params import TestSetup
from edtest.record import RunRecord, StopCode, StopReason
from edtest.signals import CHANNEL_INDEX, COL_TIME_S, N_CHANNELS


def record(n: int = 10_000, dt_s: float = 0.01, *, stop: StopCode = StopCode.MAX_CYCLES,
           cycles_completed: int = 1, setup: TestSetup | None = None,
           extras: dict[str, Any] | None = None, **channels: Any) -> RunRecord:
    """n steps; time_s = k dt; every channel 0 unless given by name (array or scalar)."""
    data = np.zeros((n, N_CHANNELS))
    data[:, COL_TIME_S] = np.arange(n) * dt_s
    for name, values in channels.items():
        data[:, CHANNEL_INDEX[name]] = values
    message = {StopCode.LIMIT_CURRENT: "over-current limit: 702.4 A > 650.0 A at t = 81.2 s"}.get(
        stop, "synthetic stop")
    return RunRecord(setup=setup or TestSetup(), data=data, dt_s=dt_s,
                     stop=StopReason(stop, message, n * dt_s, max(0, cycles_completed - 1)),
                     cycles_completed=cycles_completed, extras=extras or {})


def steady(n: int = 10_000, **extra: Any) -> RunRecord:
    """A steady drive: trace and measurement 36 km/h (10 m/s), 100 kW DC at 625 V."""
    base = dict(demand_speed_kmh=36.0, meas_speed_kmh=36.0, dc_voltage_v=625.0,
                dc_current_a=160.0, dc_power_w=100_000.0, soc=np.linspace(1.0, 0.99, n),
                winding_temp_c=np.linspace(40.0, 70.0, n), inverter_temp_c=55.0)
    base.update(extra)
    return record(n, **base)


def context(rec: RunRecord, reference: Reference | None = None) -> CheckContext:
    return CheckContext(rec, compute_metrics(rec), reference or Reference())


def params(type_name: str, **values: Any) -> Any:
    """A validated parameter model of check type ``type_name``."""
    return check_types()[type_name].params.model_validate(
        {"name": values.pop("name", type_name), "type": type_name, **values})


def table2_reference() -> Reference:
    points = {
        "motoring": OperatingPoint("motoring", "Medium Speed, Medium Torque", (1000.0, 2000.0),
                                   (500.0, 1500.0)),
        "regen": OperatingPoint("regen", "Regenerative Braking", (1000.0, 2000.0),
                                (-1500.0, -500.0)),
    }
    rows = (RoadTestRow("motoring", 92.0), RoadTestRow("regen", 88.0))
    return Reference(points, rows, "synthetic road test")


def with_setup(**changes: Any) -> TestSetup:
    return replace(TestSetup(), **changes)
