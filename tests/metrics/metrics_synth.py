"""Synthetic run records for the metric tests, built column by column."""

from __future__ import annotations

import numpy as np

from edtest.params import TestSetup
from edtest.record import RunRecord, StopCode, StopReason
from edtest.signals import CHANNEL_INDEX, COL_TIME_S, N_CHANNELS


def make_record(
    n: int,
    dt_s: float = 0.01,
    *,
    setup: TestSetup | None = None,
    stop: StopCode = StopCode.MAX_CYCLES,
    cycles_completed: int = 0,
    extras: dict | None = None,
    **channels: np.ndarray | float,
) -> RunRecord:
    """A record of n steps; time_s = k * dt_s, every other channel 0 unless given by name."""
    data = np.zeros((n, N_CHANNELS))
    data[:, COL_TIME_S] = np.arange(n) * dt_s
    for name, values in channels.items():
        data[:, CHANNEL_INDEX[name]] = values
    return RunRecord(
        setup=setup or TestSetup(),
        data=data,
        dt_s=dt_s,
        stop=StopReason(stop, "synthetic", n * dt_s, max(0, cycles_completed)),
        cycles_completed=cycles_completed,
        extras=extras or {},
    )
