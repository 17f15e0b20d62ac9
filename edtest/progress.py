"""The live progress line of a run on the terminal (``edtest run``, ``pytest --testplan``).

``ccbc_bus: cycle 3 of ~27  SOC 91.2 %  elapsed 0:00:02  ETA 0:00:19`` while the cycles run, then
one line per phase after them (metrics, comparison cycle, report) with its elapsed time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from edtest.report.formatting import hms

if TYPE_CHECKING:
    from edtest.params import TestSetup


class ProgressLine:
    """The live line: ``ccbc_bus: cycle 3 of ~27  SOC 91.2 %  elapsed 0:00:02  ETA 0:00:19``.

    ``write(text, newline)`` puts it out: on a terminal it overwrites itself (at most 5 times a
    second); otherwise a new line at most every 5 s. ``n`` is the plan's cycle count, or estimated
    from the SOC drop per finished cycle. After the cycles, :meth:`phase` shows each phase
    (metrics, comparison cycle, report) while it runs and ends it with its elapsed time, so the
    last line on the terminal is never stale.
    """

    TTY_EVERY_S = 0.2  # redraw period on a terminal, s
    LINE_EVERY_S = 5.0  # period of a new line otherwise (CI logs), s

    def __init__(self, label: str, setup: TestSetup, write: Callable[[str, bool], None],
                 tty: bool) -> None:
        self.label, self.setup, self.write, self.tty = label, setup, write, tty
        self.every_s = self.TTY_EVERY_S if tty else self.LINE_EVERY_S
        self.last_shown = -math.inf
        self.soc0: float | None = None
        self.cycle_start: dict[int, float] = {}
        self.shown = False
        self.current: str | None = None  # the phase running, if any
        self.last: tuple[int, float, float] | None = None  # last (cycle, SOC, elapsed) shown

    def phase(self, name: str, done: str | None = None) -> Any:
        """Context: ``edtest bus: <name> …`` while it runs, ``<name> done in 1.2 s`` after;
        the first phase first ends the cycle line (``done``: what the run drove)."""
        @contextmanager
        def running() -> Any:
            if self.current is None and self.last is not None:  # the cycles are over
                k, soc, elapsed = self.last
                what = done or f"{k + 1} driven, SOC {100 * soc:.1f} %"
                self._put(f"edtest {self.label}: cycles done: {what}, {hms(elapsed)}",
                          final=True)
            self.current, t0 = name, time.monotonic()
            if self.tty:
                self._put(f"edtest {self.label}: {name} …", final=False)
            try:
                yield
            finally:
                self.current = None
                self._put(f"edtest {self.label}: {name} done in {time.monotonic() - t0:.1f} s",
                          final=True)
                self.last = None
        return running()

    def _put(self, line: str, final: bool) -> None:
        """Show ``line``: overwriting the live line on a terminal; ``final`` ends it."""
        if self.tty:
            self.write("\r" + line.ljust(78), final)
            self.shown = not final
        else:
            self.write(line, True)

    def estimate_cycles(self, cycle_index: int, soc: float) -> str:
        """The cycle count to the end, as text: exact, ``~n`` estimated, or ``?``."""
        term = self.setup.termination
        if term.max_cycles:
            return str(term.max_cycles)
        self.cycle_start.setdefault(cycle_index, soc)
        if self.soc0 is None or cycle_index < 1:
            return "?"
        drop = (self.soc0 - self.cycle_start[cycle_index]) / cycle_index
        if not drop > 0:
            return "?"
        left = (self.cycle_start[cycle_index] - term.soc_threshold) / drop  # this one included
        return f"~{cycle_index + max(1, math.ceil(left - 1e-9))}"

    def __call__(self, cycle_index: int, soc: float, elapsed_s: float, eta_s: float) -> None:
        if self.current is not None:  # a run inside a phase (the comparison cycle)
            return
        self.last = (int(cycle_index), soc, elapsed_s)
        if self.soc0 is None:
            self.soc0 = soc
        n = self.estimate_cycles(int(cycle_index), soc)
        now = time.monotonic()
        if now - self.last_shown < self.every_s:
            return
        self.last_shown = now
        line = (f"edtest {self.label}: cycle {int(cycle_index) + 1} of {n}  SOC {100 * soc:.1f} %  "
                f"elapsed {hms(elapsed_s)}  ETA {hms(eta_s)}")
        self.write(("\r" + line.ljust(78)) if self.tty else line, not self.tty)
        self.shown = True

    def close(self) -> None:
        """Clear the overwritten line on a terminal."""
        if self.shown and self.tty:
            self.write("\r" + " " * 80 + "\r", False)
