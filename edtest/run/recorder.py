"""Between the run loop and the run folder: the streamed rows, the cycle-end states, the resume.

:class:`StreamSink` is what :func:`edtest.run.loop.drive_cycles` hands its rows and cycle ends
to: rows go to the :class:`~edtest.run.stream.RunStream`, each cycle end becomes a ``cycle``
journal entry with everything a resume needs (control state, measurement, command, the bench's
own state). :class:`ResumePoint` is that entry read back with the rows recorded up to it
(:func:`resume_point`), which :func:`edtest.run.runner.run_test` continues from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from edtest.bench.base import Bench
from edtest.control.system import ControlSystem
from edtest.errors import EdtestError
from edtest.record import RecordData
from edtest.run import journal as jr
from edtest.run.stream import RunStream, unpack_recording


class StreamSink:
    """Rows and cycle ends of a running loop, into the run folder's stream and journal."""

    def __init__(self, stream: RunStream, bench: Bench) -> None:
        self.stream, self.bench = stream, bench

    def rows(self, rows: np.ndarray) -> None:
        """Queue the rows (copied) for the writer."""
        self.stream.rows(rows)

    def failure(self) -> str:
        """"" while the writer is well, else its error (the run then stops)."""
        error = self.stream.error
        return "" if error is None else f"{type(error).__name__}: {error}"

    def cycle_end(self, next_cycle: int, control: ControlSystem) -> None:
        """Journal the state at a cycle's end (taken now, written once the rows are on disk)."""
        self.stream.note({
            "kind": "cycle", "cycle_index": next_cycle, "step": control.step,
            "time_s": control.time_s, "soc": control.soc, "control_state": control.state,
            "meas": control.meas, "cmd": control.cmd, "bench_state": self.bench.snapshot(),
        })


@dataclass
class ResumePoint:
    """Where an interrupted run continues: the last completed cycle's end.

    Attributes
    ----------
    rows
        Recorded rows up to that point, [n, N_CHANNELS] (the folder's channel files).
    cycle
        The ``cycle`` journal entry (see :mod:`edtest.run.journal`).
    torque_step
        The torque-step test's arrays of the first session, if it ran one.
    recorded_rows
        Rows the folder holds in all (those driven after the last completed cycle included).
    """

    rows: RecordData
    cycle: dict[str, Any]
    torque_step: dict[str, Any] | None = None
    extras: dict[str, Any] = field(default_factory=dict)
    recorded_rows: int = 0

    @property
    def next_cycle(self) -> int:
        """Index of the cycle to drive next."""
        return int(self.cycle["cycle_index"])

    def restore(self, control: ControlSystem, bench: Bench) -> bool:
        """Put the saved state into ``control`` and the bench; True when the bench took its own
        state too (then the saved measurement stands, no first exchange is needed)."""
        control.state[:] = jr.as_array(self.cycle["control_state"])
        control.cmd[:] = jr.as_array(self.cycle["cmd"])
        restored = bench.restore(self.cycle.get("bench_state"))
        if restored:
            control.meas[:] = jr.as_array(self.cycle["meas"])
        return restored


def resume_point(folder: Path, entries: list[dict[str, Any]] | None = None) -> ResumePoint:
    """The last completed cycle of a run folder with its rows.

    Raises
    ------
    EdtestError
        No cycle was completed (nothing to resume from), or the recording holds fewer rows
        than the journal says were written.
    """
    entries = jr.read_journal(folder) if entries is None else entries
    cycle = jr.last(entries, "cycle")
    if cycle is None:
        raise EdtestError(f"{folder}: no cycle was driven to its end: nothing to resume from "
                          "(run the plan again)")
    rows, _ = unpack_recording(folder, entries)
    n = int(cycle["rows"])
    if rows.shape[0] < n:
        raise EdtestError(f"{folder}: the recording holds {rows.shape[0]} rows, the journal "
                          f"says {n} were written at the end of cycle {cycle['cycle_index']}")
    ts = jr.last(entries, "torque_step")
    torque = None if ts is None else {k: (np.asarray(v) if isinstance(v, list) else v)
                                      for k, v in ts["extras"].items()}
    return ResumePoint(rows.head(n), cycle, torque, recorded_rows=rows.shape[0])
