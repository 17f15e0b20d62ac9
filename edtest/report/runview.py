"""A run record reduced once for the report's figures: what every figure module reads.

:class:`RunView` holds the record, the per-cycle statistics, the zoom windows and the min/max
envelopes of the whole-run channels; :class:`~edtest.report.figures.RunPlots` draws the run's
figures from it, and so do :mod:`edtest.report.figures_cycles` and
:mod:`edtest.report.figures_more` (which need the view, not the figures that call them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from edtest.checks.result import CheckResult
from edtest.metrics._arrays import Side, row_search
from edtest.record import RunRecord
from edtest.report import plotstyle as ps
from edtest.report.cyclestats import cycle_stats
from edtest.report.decimate import (
    DEFAULT_BUCKETS,
    busiest_window,
    coarsen_envelope,
    envelope_indices,
    minmax_envelope,
)
from edtest.signals import (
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


@dataclass(frozen=True)
class Window:
    """A zoom window: run-time span [t0_s, t1_s] and the cycle it lies in."""

    t0_s: float
    t1_s: float
    cycle_index: int


class TimeBase:
    """A record's time base, s, read where it is indexed: a slice, an index array or one row
    (a streamed run's 44 MB channel is never held whole by the figures)."""

    def __init__(self, record: RunRecord) -> None:
        self._record, self._data = record, record.data

    def __getitem__(self, key: Any) -> Any:
        return self._data[key, COL_TIME_S]

    def searchsorted(self, value: float, side: Side = "left") -> int:
        """``numpy.searchsorted(time, value, side)`` of the increasing time base (channel files
        bisect, reading a row a step)."""
        return row_search(self._record, COL_TIME_S, value, side)


class RunView:
    """One run record reduced for its figures, drawn into ``folder / "figures"``.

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
        self.t = TimeBase(record)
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
        def window(pos: int, c0: float, c1: float) -> Window | None:
            i0, i1 = int(st.start[pos]), int(st.stop[pos])
            tc = self.col(COL_CYCLE_TIME_S, slice(i0, i1))  # that cycle's rows only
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
            base = float(self.t[i0] - self.record.data[i0, COL_CYCLE_TIME_S])
            c0, c1 = t0 - base, t1 - base
        wins = [w for w in [window(0, c0, c1)] if w is not None]
        whole = np.flatnonzero(st.complete)
        if wins and whole.size and int(whole[-1]) > 0:
            last = window(int(whole[-1]), c0, c1)
            if last is not None:
                wins.append(last)
        return wins

    def window_slice(self, w: Window, margin_s: float = 0.0) -> slice:
        """Rows of window ``w``, widened by ``margin_s`` (s) on both sides."""
        i0 = self.t.searchsorted(w.t0_s - margin_s)
        i1 = self.t.searchsorted(w.t1_s + margin_s, side="right")
        return slice(i0, i1)


def _zoom_request(meta: dict[str, Any]) -> tuple[float, float] | None:
    """The plan's ``report.zoom_window_s`` from the run's identity, if it gave one."""
    value = meta.get("zoom_window_s")
    if not value or len(value) != 2:
        return None
    c0, c1 = float(value[0]), float(value[1])
    return (c0, c1) if c1 > c0 else None
