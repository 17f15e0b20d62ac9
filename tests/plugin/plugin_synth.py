"""A fake bench run for the plugin tests: a synthetic record, with progress calls."""

from __future__ import annotations

from typing import Any

import numpy as np

from edtest.record import RunRecord, StopCode, StopReason
from edtest.signals import CHANNEL_INDEX, COL_TIME_S, N_CHANNELS

N = 10_000  # 100 s at 10 ms


def synthetic_record(setup: Any, meta: dict[str, Any], stop: StopCode = StopCode.MAX_CYCLES) -> RunRecord:
    """100 s at a steady 36 km/h: 100 kW DC at 625 V, winding 40 -> 60 degC, SOC 1.0 -> 0.99."""
    data = np.zeros((N, N_CHANNELS))
    data[:, COL_TIME_S] = np.arange(N) * 0.01
    for name, value in dict(demand_speed_kmh=36.0, meas_speed_kmh=36.0, dc_voltage_v=625.0,
                            dc_current_a=160.0, dc_power_w=100_000.0,
                            soc=np.linspace(1.0, 0.99, N), winding_temp_c=np.linspace(40, 60, N),
                            inverter_temp_c=50.0).items():
        data[:, CHANNEL_INDEX[name]] = value
    message = "cycle count reached" if stop == StopCode.MAX_CYCLES else "over-current limit: 700 A > 650 A"
    return RunRecord(setup=setup, data=data, dt_s=0.01, stop=StopReason(stop, message, 100.0, 0),
                     cycles_completed=1, meta=dict(meta))


class FakeRuns:
    """Stands in for ``edtest.session.run_on_bench``; remembers each call."""

    def __init__(self, stop: StopCode = StopCode.MAX_CYCLES,
                 socs: tuple[float, ...] = (1.0, 0.95, 0.90)) -> None:
        self.stop, self.socs = stop, socs
        self.calls: list[tuple[str, Any, dict[str, Any]]] = []

    def __call__(self, bench: Any, setup: Any, *, meta: dict[str, Any], progress: Any,
                 log_dir: Any = None) -> RunRecord:
        self.calls.append((bench, setup, meta))
        for k, soc in enumerate(self.socs):
            progress(k, soc, 10.0 * (k + 1), 30.0)
        return synthetic_record(setup, meta, self.stop)
