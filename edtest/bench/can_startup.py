"""The CAN bench's start and hold: the first step, the battery simulator's output on, the keeper.

:meth:`CanStartup._start` reads what is queued, waits (real time) until every feedback message was
heard once, then starts the clock; :meth:`CanStartup._await_bsim` keeps the first step's commands
going until the battery simulator reports its output on; the keeper thread
(:meth:`CanStartup._keep`) holds the bench while the control loop is away between steps.
"""

from __future__ import annotations

import threading
import time

from edtest.bench.can_safestop import CanSafeStop
from edtest.bench.pacing import freeze_heap
from edtest.vectors import (
    FAULT_BATTERY_SIM,
    FAULT_COMM_TIMEOUT,
    MEAS_DC_VOLTAGE_V,
)


class CanStartup(CanSafeStop):
    """The start-up and hold layer of :class:`~edtest.bench.can.CanBench`."""

    def _start(self) -> None:
        """The first step: feedback queued so far is read (and logged); in real time the bench
        waits until every feedback message has been heard once, so that the first measurement is
        a measurement; then the clock starts and counters and ages are judged from here on."""
        self._drain()
        wait_s = self.profile.startup.wait_s
        missing = {key for key, s in self.supervisor.streams.items() if not s.frames}
        deadline = time.perf_counter() + wait_s
        while self.realtime and missing and (left := deadline - time.perf_counter()) > 0:
            msg = self.bus.recv(timeout=left)
            if msg is not None:
                self._on_rx(msg)
                missing.discard((msg.arbitration_id, bool(msg.is_extended_id)))
        if self.realtime:  # no 200 ms collector pass between two control steps (pacing.py)
            freeze_heap()
            self._heap_frozen = True
        self.pacer.start()
        self._clock0 = self.pacer.t0
        self.supervisor.restart(0.0)
        if self.realtime and missing:
            names = ", ".join(self.supervisor.streams[key].codec.name for key in sorted(missing))
            self.supervisor.latch(FAULT_COMM_TIMEOUT, f"no {names} within {wait_s:g} s of the "
                                  "start (startup.wait_s): is the bench powered and on this bus?", 0.0)
        if self.realtime:
            self._keeper = threading.Thread(target=self._keep, name="edtest-can-keeper", daemon=True)
            self._keeper.start()

    def _await_bsim(self) -> None:
        """The first step's commands (battery simulator on, drives idle) go on until the battery
        simulator reports its output on (docs/can.md G2, E3): its mode echo BatteryEmulation, or, in
        a profile without that echo, a voltage at the plan's minimum; ``startup.bsim_ready_s``
        at most, then a battery-simulator fault. Only then is there a first measurement, so the
        under-voltage limit is armed only after the output is on."""
        limit_s = self.profile.startup.bsim_ready_s
        echo = self.profile.has("bat_mode_fb")
        t0 = self.now_s()

        def ready() -> bool:
            if echo:
                return self.supervisor.values.get("bat_mode_fb") == "run"
            return float(self.supervisor.meas[MEAS_DC_VOLTAGE_V]) >= self.setup.limits.min_voltage_v

        while self.supervisor.fault is None and not ready():
            if self.now_s() - t0 > limit_s:
                shown = self.supervisor.values.get("bat_mode_fb", "-")
                self.supervisor.latch(
                    FAULT_BATTERY_SIM, f"battery simulator did not report its output on within "
                    f"{limit_s:g} s of BatteryEmulation (startup.bsim_ready_s): mode echo {shown}, "
                    f"{self.supervisor.meas[MEAS_DC_VOLTAGE_V]:.1f} V", self.now_s())
                return
            self._send(self._command_values(self._last_cmd), all_messages=not self.realtime)
            self._end_step()
            self.supervisor.check_timeouts(self.now_s())  # a silent bus is a timeout, named as such
        if ready():  # (not when a fault ended the wait: the output never came on)
            self._bsim_ready_s = self.now_s() - t0

    def _keep(self) -> None:
        """The keeper thread: hold the bench while the control loop is away (see the module text)."""
        max_hold = self.profile.safe_stop.max_hold_s
        while not self._keeper_stop.wait(self._keep_s):
            with self._lock:
                if self._stopped is not None:
                    return
                now = time.perf_counter()
                if now - self._exchange_end < self._stall_s:
                    continue
                if self._hold_since is None:
                    self._hold_since = self._exchange_end
                    self._stalls.append(0.0)
                held = now - self._hold_since
                self._stalls[-1] = held
                if held > max_hold and self.supervisor.fault is None:
                    self.supervisor.latch(FAULT_COMM_TIMEOUT, f"control loop stalled for {held:.3f} s "
                                          f"> {max_hold:g} s at t = {self.now_s():.3f} s", self.now_s())
                if self.supervisor.fault is not None:
                    self._send_safe(all_messages=False, by_step=False)
                else:
                    self._send(self._command_values(self._last_cmd), all_messages=False, by_step=False)
                self._drain()
                self.supervisor.check_timeouts(self.now_s())
