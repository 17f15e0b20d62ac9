"""SIGINT, SIGTERM and SIGHUP: one way into the safe stop, never out of it.

While a plan runs (:func:`stop_signals_handled`, entered by :func:`edtest.session.execute_plan`
for the pytest plugin and ``edtest run``), each of the three signals raises :class:`StopSignal`
(a ``KeyboardInterrupt``) in the main thread, so the run loop stops the run exactly as for Ctrl-C:
the run record keeps every row, the stop says which signal, the bench runs its safe stop.

During a safe stop (:func:`shielded`, entered by the bench) a signal never raises: the first
one is acknowledged on stderr ("safe stop in progress"), the next one requests the emergency
stop (:func:`estop_requested`), nothing abandons the ramp. The shield works without the session
too (a library user's own script): it installs its counting handler for its duration when it
runs in the main thread.

Counted Ctrl-C from the operator's point of view: the first stops the run (ramp to standstill),
the second is acknowledged, the third escalates to the emergency stop.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

#: The signals that lead to the safe stop (SIGHUP where the platform has it).
STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)


class StopSignal(KeyboardInterrupt):
    """A stop signal (SIGINT, SIGTERM, SIGHUP) received while a plan ran."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.name = signal.Signals(signum).name
        super().__init__(self.name)


class _State:
    def __init__(self) -> None:
        self.shield_depth = 0
        self.during_shield = 0  # signals received inside the current shield
        self.estop = False
        self.received: list[str] = []  # every signal's name, in order

    def reset_shield(self) -> None:
        self.during_shield = 0
        self.estop = False


_STATE = _State()


def _say(text: str) -> None:
    try:
        sys.stderr.write(f"\nedtest: {text}\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed terminal (SIGHUP): keep going
        pass


def _handler(signum: int, frame: FrameType | None) -> None:
    name = signal.Signals(signum).name
    _STATE.received.append(name)
    if _STATE.shield_depth > 0:
        _STATE.during_shield += 1
        if _STATE.during_shield >= 2:
            if not _STATE.estop:
                _say(f"{name}: emergency stop of every device")
            _STATE.estop = True
        else:
            _say(f"{name}: safe stop in progress (ramping to standstill); "
                 "signal once more for an emergency stop")
        return
    raise StopSignal(signum)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _install() -> dict[signal.Signals, Any]:
    old = {}
    for s in STOP_SIGNALS:
        try:
            old[s] = signal.signal(s, _handler)
        except (ValueError, OSError):  # not the main thread / not allowed here
            pass
    return old


def _restore(old: dict[signal.Signals, Any]) -> None:
    for s, h in old.items():
        try:
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        except (ValueError, OSError):
            pass


def handlers_installed() -> bool:
    """True when edtest's handler is the SIGINT handler now."""
    return signal.getsignal(signal.SIGINT) is _handler


@contextmanager
def stop_signals_handled() -> Iterator[None]:
    """SIGINT/SIGTERM/SIGHUP raise :class:`StopSignal` in the block (main thread only)."""
    if not _in_main_thread() or handlers_installed():
        yield
        return
    old = _install()
    try:
        yield
    finally:
        _restore(old)


@contextmanager
def shielded() -> Iterator[None]:
    """Signals in the block are counted, never raised (the safe stop runs to its end)."""
    old: dict[signal.Signals, Any] = {}
    if _in_main_thread() and not handlers_installed():
        old = _install()
    if _STATE.shield_depth == 0:
        _STATE.reset_shield()
    _STATE.shield_depth += 1
    try:
        yield
    finally:
        _STATE.shield_depth -= 1
        if old:
            _restore(old)


def estop_requested() -> bool:
    """True when the operator asked for the emergency stop during the current safe stop."""
    return _STATE.estop


def last_signal() -> str | None:
    """The name of the last stop signal received, or None."""
    return _STATE.received[-1] if _STATE.received else None
