"""Real-time pacing of the control loop on a fixed grid, with the lateness of every tick.

Tick k is due at ``t0 + k*dt`` on ``time.perf_counter``. :meth:`Pacer.wait` sleeps until
``spin_s`` before the deadline (``time.sleep`` wakes 0.1-1 ms late on a desktop kernel) and spins
the rest, then records the *lateness*: wake-up time minus the deadline, s. A tick later than a
whole step re-anchors the grid (the missed ticks are counted as overruns) instead of running the
missed ticks back to back, which would send a burst of frames.
"""

from __future__ import annotations

import gc
import math
import time
from array import array
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

#: Nesting depth of :func:`freeze_heap` (the heap is unfrozen when the outermost ends).
_frozen = 0


def freeze_heap() -> None:
    """Keep the garbage collector's full passes short while a real-time loop runs.

    Python's collector now and then traverses every tracked object; in a process that holds a
    large heap (pytest with its plug-ins, a report library) that pass stops the interpreter for
    about 200 ms on this machine, twenty control steps. Move every tracked object to the
    permanent generation (``gc.freeze``, which traverses nothing: no pause of its own, while other
    threads, a bench emulator's devices, keep running): later passes traverse only what the loop
    itself allocates. :func:`unfreeze_heap` undoes it.
    """
    global _frozen
    if _frozen == 0:
        gc.freeze()
    _frozen += 1


def unfreeze_heap() -> None:
    """End a :func:`freeze_heap` (the outermost one returns the objects to the collector)."""
    global _frozen
    if _frozen == 0:
        return
    _frozen -= 1
    if _frozen == 0:
        gc.unfreeze()


@contextmanager
def frozen_heap(*, collect: bool = True) -> Iterator[None]:
    """:func:`freeze_heap` for the block; with ``collect=False`` no collector pass at all inside
    it (for a bounded timed sequence that keeps what it records: the pass would traverse it)."""
    freeze_heap()
    enabled = gc.isenabled()
    if not collect:
        gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
        unfreeze_heap()


class Pacer:
    """The tick grid of a real-time loop.

    Parameters
    ----------
    dt_s
        Step, s.
    spin_s
        The part of each wait spent spinning instead of sleeping, s (at most half a step).
    """

    def __init__(self, dt_s: float, spin_s: float = 0.0005) -> None:
        self.dt_s = dt_s
        self.spin_s = min(spin_s, 0.5 * dt_s)
        self.t0 = 0.0
        self.k = 0
        self.overruns = 0
        self._lateness = array("d")

    def start(self) -> None:
        """Tick 0 is now."""
        self.t0 = time.perf_counter()
        self.k = 0

    def wait(self, *, record: bool = True) -> float:
        """Wait for the next tick; return (and, with ``record``, keep) its lateness, s."""
        self.k += 1
        deadline = self.t0 + self.k * self.dt_s
        remaining = deadline - time.perf_counter() - self.spin_s
        if remaining > 0:
            time.sleep(remaining)
        while time.perf_counter() < deadline:
            pass
        late = time.perf_counter() - deadline
        if record:
            self._lateness.append(late)
        if late > self.dt_s:
            missed = math.floor(late / self.dt_s)
            self.t0 += missed * self.dt_s
            self.overruns += missed
        return late

    def stats(self) -> dict[str, float] | None:
        """``p50``, ``p99``, ``max`` lateness (s), ticks ``n``, ``overruns``, ``dt_s``; None before a tick."""
        if not len(self._lateness):
            return None
        late = np.frombuffer(self._lateness, dtype=np.float64)
        return {"p50": float(np.percentile(late, 50)), "p99": float(np.percentile(late, 99)),
                "max": float(late.max()), "n": int(late.size), "overruns": self.overruns,
                "dt_s": self.dt_s}
