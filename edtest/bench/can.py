"""CanBench: the bench over CAN, with python-can on any of its interfaces and cantools for the DBC.

Each control step :meth:`CanBench.exchange` turns the command vector into the profile's command
frames (alive counter + checksum), sends them, lets the step pass, reads every feedback frame that
arrived, checks it (:class:`~edtest.bench.supervisor.Supervisor`) and returns the newest
measurement vector. Two ways to let the step pass:

real time (``realtime=True``, every real bench)
    the loop is paced on a fixed grid (:class:`~edtest.bench.pacing.Pacer`: sleep, then spin the
    last 0.5 ms); the *lateness* of each tick (wake-up time minus the tick's deadline, s) is
    recorded, and :meth:`extras` gives its p50/p99/max. Each command message goes out when its
    cycle time has passed (every step at the shipped DBC's 10 ms). While the control loop is away
    between steps (a run block's end, a slow allocation) a keeper thread holds the bench: the last
    commands keep going out at their cycle times and the feedback is still judged; a stall longer
    than ``safe_stop.max_hold_s`` turns the hold into the safe state.
lock-step (``realtime=False``)
    the step ends when every feedback message has answered once. With ``peer`` (the in-process
    emulator) the peer is stepped right after the commands are sent, so a run goes as fast as the
    frames go and is deterministic. The bench clock is then ``k*dt``.

Safety: after any fault, and in :meth:`safe_stop`, the bench runs the safe-stop sequence
(:mod:`edtest.bench.safestop`) instead of the commands: zero torque (motor controller idle),
battery simulator current limits at 0 A, a dynamometer speed ramp from the *measured* speed to
standstill, checked step by step against the measured values, escalated to the emergency stop of
every device when a device does not follow; then every device idle. Signals during the sequence
never abandon it (:func:`edtest.interrupts.shielded`). A failed CAN write during the sequence is
counted and retried on the next step, never raised. Every frame sent and received goes to a
python-can logger (BLF or ASC) whose path :meth:`extras` reports.

The class is built in layers, one job each: :mod:`~edtest.bench.can_link` (the state, the
command frames, the end of a step, the received frames), :mod:`~edtest.bench.can_safestop` (the
frames of the safe stop), :mod:`~edtest.bench.can_startup` (the first step, the battery
simulator's output on, the keeper thread); this module adds the Bench interface and the results.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from edtest import interrupts
from edtest.bench.can_startup import CanStartup
from edtest.bench.pacing import unfreeze_heap
from edtest.bench.supervisor import Fault


class CanBench(CanStartup):
    """The :class:`~edtest.bench.base.Bench` interface over a python-can bus.

    Parameters
    ----------
    bus
        An open python-can bus (see :func:`edtest.bench.factory.open_bus`); closed by :meth:`close`.
    setup
        The test setup (control step ``setup.control.dt_s``, feedback timeout in ``setup.limits``).
    profile
        The bench profile (messages, signals, cycle times, safe stop).
    identity
        What the report prints as the bench.
    realtime
        True: paced on the wall clock; False: lock-step (see the module text).
    log_path
        Where the CAN log goes (suffix ``.blf`` or ``.asc``); None: no log.
    peer
        Lock-step only: called after each set of command frames (the in-process emulator).
    lockstep_wait_s
        Lock-step without a peer: how long to wait for the feedback of one step, s.
    spin_s
        Real time: the last part of each tick is waited by spinning on ``perf_counter`` instead
        of ``time.sleep`` (whose wake-up is late by 0.1-1 ms), s; at most half a step.
    """

    # --- the Bench interface (the constructor is CanLink's) ---------------------------------
    def exchange(self, cmd: np.ndarray) -> np.ndarray:
        """Send the commands of one step, let the step pass, return the newest measurements."""
        with self._lock:
            first = self._tick == 0
            if first:
                self._start()
            self._hold_since = None
            if self.supervisor.fault is not None or self._stopped is not None:
                self._send_safe(all_messages=not self.realtime)
            else:
                self._last_cmd = np.array(cmd, dtype=np.float64)
                self._send(self._command_values(cmd), all_messages=not self.realtime)
            self._end_step()
            if first:
                self._await_bsim()
            if self.supervisor.fault is None and self._stopped is None:
                self.supervisor.check_modes(self._modes, self.now_s())
            meas = self.supervisor.check_timeouts(self.now_s()).copy()
            self._exchange_end = time.perf_counter()
            return meas

    def begin_phase(self, name: str) -> None:
        """A run phase (torque step, cycles) starts with the next step: from here on every
        "at t = ..." the bench writes is on that phase's clock, the record's (steps * dt)."""
        with self._lock:
            self._phase_tick = self._tick

    def safe_stop(self, reason: str) -> None:
        """Run the safe-stop sequence to its end (:mod:`edtest.bench.safestop`): ramp from the
        measured speed to standstill, escalate to the emergency stop when a device does not
        follow, then every device idle. Signals cannot abandon it; a third Ctrl-C escalates it.
        Idempotent; never raises for a failed CAN write (it is counted in the record)."""
        with self._lock, interrupts.shielded():
            if self._stopped is not None:
                return
            self._stopped = reason
            if self._tick == 0:
                self._start()
            fresh = self.sequence is None
            seq = self._begin_sequence(reason)
            if fresh:  # judge the start at once (at standstill: straight to idle)
                seq.update(self.now_s(), self.supervisor.check_timeouts(self.now_s()))
            while not seq.done:
                if interrupts.estop_requested():
                    seq.request_estop(self.now_s(), "the operator (signal during the safe stop)")
                self._send_safe(all_messages=not self.realtime)
                self._end_step()
                seq.update(self.now_s(), self.supervisor.check_timeouts(self.now_s()))

    def close(self) -> None:
        """Safe stop (if not done), close the log and the bus, stop attached helpers."""
        try:
            if self._stopped is None:
                self.safe_stop("bench closed")
        finally:
            if self._heap_frozen:
                unfreeze_heap()
                self._heap_frozen = False
            self._keeper_stop.set()
            if self._keeper is not None:
                self._keeper.join(timeout=1.0)
            if self._logger is not None:
                self._logger.stop()
                self._logger = None
            for closer in self._closers:
                closer()
            self._closers.clear()
            self.bus.shutdown()

    # --- results ----------------------------------------------------------------------------
    @property
    def fault(self) -> Fault | None:
        """The first fault the supervisor latched (code, one-line message, time), or None."""
        return self.supervisor.fault

    def extras(self) -> dict[str, Any]:
        """What the run record keeps of this bench: ``loop_lateness_s``, ``can_log``,
        ``last_frames``, ``bench_fault``, frame counts, ``unmeasured`` (the measured quantities
        no feedback frame brought, with their messages)."""
        out: dict[str, Any] = {
            "can_log": str(self.log_path) if self.log_path is not None else None,
            "last_frames": self.last_frames(),
            "can_frames": {"tx": self._n_tx, "rx": self._n_rx},
            "bench_mode": "real time" if self.realtime else "lock-step",
        }
        stats = self.pacer.stats() if self.realtime else None
        if stats is not None:
            out["loop_lateness_s"] = stats
            out["loop_stalls"] = {"n": len(self._stalls), "max_s": max(self._stalls, default=0.0)}
        out["feedback_period_s"] = self.supervisor.periods()
        unmeasured = self.supervisor.unmeasured()
        if unmeasured:  # their channels hold NaN (Supervisor: unknown until a frame brings them)
            out["unmeasured"] = unmeasured
        out["feedback_period_tolerance_pct"] = self.setup.limits.feedback_period_tolerance_pct
        if self._bsim_ready_s is not None:
            out["bsim_ready_after_s"] = self._bsim_ready_s
        ew = self.profile.error_window
        if ew is not None:  # reported whenever it is used (docs/can.md E7)
            out["can_error_window"] = {"frames": ew.frames, "max_errors": ew.max_errors,
                                       "errors": self.supervisor.error_counts()}
        if self.fault is not None:
            out["bench_fault"] = {"code": self.fault.code.name, "message": self.fault.message,
                                  "time_s": self.fault.time_s}
        if self.sequence is not None:
            out["safe_stop"] = self.sequence.record()
            out["safe_stop"]["send_errors"] = list(self._send_errors)
            out["safe_stop"]["estop_signal"] = self.profile.has("emergency_stop")
        return out

    def add_closer(self, closer: Callable[[], None]) -> None:
        """Run ``closer`` when the bench closes (e.g. stop an emulator thread)."""
        self._closers.append(closer)
