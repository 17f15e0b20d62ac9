"""The sweep's progress bar: variants done and failed, rate, ETA, and Dask's dashboard link.

::

    sweep bus_payload_ratio [#########...........]  9/12 done, 1 failed, 3 skipped  2.41/s
      elapsed 0:00:04  ETA 0:00:01  dashboard http://127.0.0.1:8787/status

On a terminal the bar overwrites itself (at most 5 times a second); in a log (CI) it is a new
line at most every 5 s and at the end. The rate counts the variants run in this session (the
skipped ones were finished before), the ETA divides what is left by it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from edtest.report.formatting import hms

BAR_WIDTH = 20


class SweepProgress:
    """Progress of a sweep of ``total`` variants, ``skipped`` of them finished before."""

    TTY_EVERY_S = 0.2  # redraw period on a terminal, s
    LINE_EVERY_S = 5.0  # period of a new line otherwise, s

    def __init__(self, label: str, total: int, skipped: int, write: Callable[[str, bool], None],
                 tty: bool, dashboard: str | None = None, clock: Callable[[], float] = time.monotonic
                 ) -> None:
        self.label, self.total, self.skipped = label, total, skipped
        self.write, self.tty, self.dashboard, self.clock = write, tty, dashboard, clock
        self.every_s = self.TTY_EVERY_S if tty else self.LINE_EVERY_S
        self.start = clock()
        self.ran = 0
        self.failed = 0
        self.last_shown = -math.inf
        self.shown = False

    @property
    def done(self) -> int:
        """Variants with a row: skipped (finished before) and run now."""
        return self.skipped + self.ran

    def rate_per_s(self) -> float:
        """Variants run per second in this session (NaN before the first)."""
        elapsed = self.clock() - self.start
        return self.ran / elapsed if self.ran and elapsed > 0 else math.nan

    def eta_s(self) -> float:
        """Seconds to the last variant at the current rate (NaN while unknown)."""
        rate = self.rate_per_s()
        return (self.total - self.done) / rate if rate > 0 else math.nan

    def line(self) -> str:
        """The progress line as shown."""
        filled = int(BAR_WIDTH * self.done / self.total) if self.total else BAR_WIDTH
        rate = self.rate_per_s()
        text = (f"sweep {self.label} [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] "
                f"{self.done}/{self.total} done, {self.failed} failed"
                + (f", {self.skipped} skipped" if self.skipped else "")
                + (f"  {rate:.3g}/s" if math.isfinite(rate) else "")
                + f"  elapsed {hms(self.clock() - self.start)}  ETA {hms(self.eta_s())}")
        if self.dashboard:
            text += f"  dashboard {self.dashboard}"
        return text

    def update(self, failed: bool) -> None:
        """One more variant finished (``failed``: its row is an error)."""
        self.ran += 1
        self.failed += int(failed)
        self.show(force=self.done >= self.total)

    def show(self, force: bool = False) -> None:
        """Draw the line if it is time (or ``force``)."""
        now = self.clock()
        if not force and now - self.last_shown < self.every_s:
            return
        self.last_shown = now
        line = self.line()
        self.write(("\r" + line) if self.tty else line, not self.tty)
        self.shown = True

    def close(self) -> None:
        """End the overwritten line on a terminal."""
        if self.shown and self.tty:
            self.write("", True)
