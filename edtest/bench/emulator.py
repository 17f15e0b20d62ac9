"""The bench emulator: the simulated plant behind the bench's DBC, on any python-can bus.

It plays the three devices of the bench — dynamometer system, motor controller, battery
simulator — exactly as :class:`edtest.bench.sim.SimBench` simulates them: each tick it calls the
same :func:`edtest.plant.plant.plant_step` (with the plan's bench delays and the same seeded
jitter draws), fed with the commands it received as CAN frames, and answers with the feedback
frames of the bench profile (alive counter + checksum, cantools-encoded).

It implements the device side of the contract in ``docs/can.md`` (clauses F1-F5 and D1-D9; the
conformance test ``edtest conformance`` checks it): feedback at each message's cycle time from
power-up, in every mode; every command frame checked (identifier type, length, checksum, alive
counter): a bad one latches that device's fault flag; commands missing for longer than the
feedback timeout (real time only) put the devices into their safe state with the fault flag set
(the dynamometer ramps to standstill from its measured speed, the motor controller goes to
Standby, the battery simulator's output off); a latched fault clears after the device's idle mode
has been commanded in valid frames for ``FAULT_RESET_S``. The battery simulator reports 0 V and
0 A while its output is off.

Modes
    lock-step (:meth:`BenchEmulator.step_lockstep`, used by ``--bench virtual`` in CI): one plant
    tick per complete set of command frames, answered at once; real time (:meth:`run`, a thread
    with :meth:`start`, or the command line): one tick per ``dt_s`` of wall clock, feedback on each
    message's cycle time.

Command line (dry runs against a real controller, Ctrl-C to stop)::

    python -m edtest.emulate --bench vcan0
    python -m edtest.emulate --bench virtual:lab --plan testplans/ccbc_bus.yaml --lockstep
"""

from __future__ import annotations

import collections
import math
import threading
import time
from typing import Any

import can
import numpy as np

from edtest.bench.emulator_io import MODE_OF, Device, Injection, device_of, feedback_values
from edtest.bench.frame import Frame
from edtest.bench.profile import BenchProfile, load_profile
from edtest.bench.sim import compiled_plant_step
from edtest.control.system import make_control
from edtest.params import TestSetup
from edtest.plant.delays import PATH_COMMAND, PATH_MEASUREMENT, JitterSource
from edtest.plant.plant import make_plant
from edtest.vectors import (
    CMD_BAT_MAX_CHARGE_A,
    CMD_BAT_MAX_DISCHARGE_A,
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    MEAS_DC_VOLTAGE_V,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_WINDING_TEMP_C,
    N_MEAS,
)

#: Real time: how much missed plant time a late wake-up catches up at once, s.
MAX_CATCHUP_S = 0.5

#: A real-time tick woken up later than this is noted in ``BenchEmulator.late_wakeups``, s.
LATE_WAKEUP_S = 0.002
_NO_KINDS: frozenset[str] = frozenset()  # the injections of a run without any
FAULT_RESET_S = 1.0  # docs/can.md D6: idle commanded this long in valid frames clears a fault


def prepared_command(setup: TestSetup) -> np.ndarray:
    """The command in force before t = 0 (the control system's: battery state set, enable 0)."""
    return make_control(setup).prepared_command()


class BenchEmulator:
    """The plant behind the profile's DBC on a python-can bus.

    Parameters
    ----------
    setup
        Test setup: plant parameters, bench delays, control step ``setup.control.dt_s`` (the tick).
    bus
        An open python-can bus; closed by :meth:`close`.
    profile
        Bench profile (the same one the CanBench uses); None: the shipped default.
    injections
        Faults to play (tests, dry runs).
    """

    def __init__(self, setup: TestSetup, bus: can.BusABC, profile: BenchProfile | None = None,
                 *, injections: list[Injection] | None = None) -> None:
        self.setup = setup
        self.bus = bus
        self.profile = profile or load_profile()
        self.dt_s = setup.control.dt_s
        self.injections = list(injections or [])
        self.timeout_s = min(setup.limits.feedback_timeout_s,
                             self.profile.feedback_timeout_s or math.inf)
        self._prepared = prepared_command(setup)
        self.model, self.state = make_plant(setup.eds, setup.dyno, setup.delays, self.dt_s,
                                            self._prepared, setup.bench_plant)
        self._plant_step = compiled_plant_step()  # plant_step, compiled (numba)
        # compiled (or loaded from numba's cache) now, on a copy of the plant, not in the first
        # tick of a real-time run: a cold cache took seconds there, and no frame went out
        self._plant_step(self.model, type(self.state)(*(a.copy() for a in self.state)),
                         np.array(self._prepared, dtype=np.float64), 0.5, 0.5, self.dt_s,
                         np.zeros(N_MEAS))
        self.meas = np.zeros(N_MEAS)
        self.meas[MEAS_DC_VOLTAGE_V] = self._prepared[CMD_BAT_VOLTAGE_V]
        self.meas[MEAS_WINDING_TEMP_C] = self.meas[MEAS_INVERTER_TEMP_C] = setup.eds.initial_temp_c
        self.tick = 0
        # devices start idle; a device whose DBC has no mode signal runs whenever commanded
        self.values: dict[str, Any] = {m: "idle" for m in ("dyno_mode", "eds_mode", "bat_mode")
                                       if self.profile.has(m)}
        self._cmd_by_id = {(c.frame_id, c.is_extended_id): c for c in self.profile.commands}
        self._full_set = frozenset(self._cmd_by_id)
        self._device_of = {key: device_of(c) for key, c in self._cmd_by_id.items()}
        self._rx_counter: dict[tuple[int, bool], int | None] = {k: None for k in self._cmd_by_id}
        self._rx_time: dict[Device, float] = {}
        self._idle_since: dict[Device, float | None] = {}
        self._pending: set[tuple[int, bool]] = set()
        self._fb_counter = {c.name: 0 for c in self.profile.feedback}
        self._fb_period = {c.name: max(1, round(c.cycle_time_s / self.dt_s)) for c in self.profile.feedback}
        self._fb_sent = {c.name: -(10**9) for c in self.profile.feedback}  # tick each went out
        self.faults: dict[Device, str] = {}
        self._ramp_rpm: float | None = None
        self._runaway_rpm: float | None = None
        self.estopped_at_s: float | None = None  # when the emergency stop tripped (latched)
        self._jitter = JitterSource(setup.delays.seed)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        #: (deadline, lateness) of every real-time tick this thread woke up for more than
        #: LATE_WAKEUP_S late (perf_counter, s): the host not scheduling it, not the devices
        #: choosing to be silent (the conformance test reads it, edtest.conformance)
        self.late_wakeups: collections.deque[tuple[float, float]] = collections.deque(
            maxlen=10_000)
        self.frames_rx = self.frames_tx = 0

    @property
    def time_s(self) -> float:
        """Plant time, s (ticks * dt)."""
        return self.tick * self.dt_s

    # --- lock-step --------------------------------------------------------------------------
    def step_lockstep(self, wait_s: float = 0.0) -> None:
        """Consume the command frames on the bus; after a complete set, tick once and answer.

        ``wait_s``: how long to wait for the first frame (0: only what is already queued).
        """
        timeout = wait_s
        while True:
            msg = self.bus.recv(timeout=timeout)
            timeout = 0.0
            if msg is None:
                return
            self._on_command(msg, self.time_s)
            if self._pending >= self._full_set:
                self._pending.clear()
                self._tick_plant()
                self._send_feedback()

    # --- real time --------------------------------------------------------------------------
    def run(self, stop: threading.Event | None = None) -> None:
        """Tick in real time until ``stop`` is set (or Ctrl-C on the command line)."""
        stop = stop or self._stop
        t0 = time.perf_counter()
        k = 0
        while not stop.is_set():
            k += 1
            remaining = t0 + k * self.dt_s - time.perf_counter()
            if remaining > 0:
                time.sleep(remaining)
            # Woken late (a loaded machine): the plant catches up the ticks it missed, so that
            # plant time stays on the wall clock (a real shaft does not slow down when the
            # emulator's thread is not scheduled); beyond MAX_CATCHUP_S it re-anchors instead.
            late = time.perf_counter() - (t0 + k * self.dt_s)
            if late > LATE_WAKEUP_S:
                self.late_wakeups.append((t0 + k * self.dt_s, late))
            behind = int(late / self.dt_s)
            catch_up = min(behind, int(MAX_CATCHUP_S / self.dt_s))
            if behind > catch_up:
                t0 += (behind - catch_up) * self.dt_s
            while (msg := self.bus.recv(timeout=0.0)) is not None:
                self._on_command(msg, self.time_s)
            self._watchdog()
            for _ in range(catch_up):
                self._tick_plant()
                k += 1
            self._tick_plant()
            self._send_feedback()

    def start(self) -> None:
        """Run :meth:`run` in a daemon thread."""
        self._stop.clear()
        self._thread = threading.Thread(target=self.run, args=(self._stop,), name="edtest-emulator",
                                        daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop the thread (if any) and close the bus."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.bus.shutdown()

    # --- the devices ------------------------------------------------------------------------
    def _on_command(self, msg: can.Message, now_s: float) -> None:
        key = (msg.arbitration_id, bool(msg.is_extended_id))  # a 29-bit 0x100 is not DynoCmd
        codec = self._cmd_by_id.get(key)
        if codec is None or msg.is_error_frame or msg.is_remote_frame:
            return
        self.frames_rx += 1
        device = self._device_of[key]
        data = bytes(msg.data)
        if len(data) != codec.message.length:
            self._fault(device, f"{codec.name}: {len(data)} bytes")
            self._idle_since[device] = None
            return
        decoded = codec.decode(data)
        if decoded.checksum_ok is False:
            self._fault(device, f"{codec.name}: bad checksum")
            self._idle_since[device] = None
            return
        last = self._rx_counter[key]
        if decoded.counter is not None:
            self._rx_counter[key] = decoded.counter
            if last is not None and decoded.counter != (last + 1) % codec.alive_modulo:
                self._fault(device, f"{codec.name}: alive counter {last} -> {decoded.counter}")
                self._idle_since[device] = None
                self._pending.add(key)  # the set is complete (lock-step ticks); its values are not used
                return
        self._rx_time[device] = now_s
        self.values.update(decoded.values)
        if decoded.values.get("emergency_stop") == "stop" and self.estopped_at_s is None:
            self.estopped_at_s = now_s  # every device trips, latched until a reset at the bench
        mode_key = MODE_OF.get(device)  # the e-stop message carries no mode
        mode = None if mode_key is None else decoded.values.get(mode_key)
        if mode is not None:
            if mode != "idle":
                self._idle_since[device] = None
            elif self._idle_since.get(device) is None:
                self._idle_since[device] = now_s
        self._pending.add(key)

    def _fault(self, device: Device, why: str) -> None:
        self.faults.setdefault(device, why)
        if device == "estop" and self.estopped_at_s is None:  # a bad e-stop frame trips the chain
            self.estopped_at_s = self.time_s

    def _reset_faults(self) -> None:
        """D6: a latched fault clears once the device's idle mode has been commanded in valid
        frames for FAULT_RESET_S (the cause gone: an injected fault stays)."""
        for device in list(self.faults):
            since = self._idle_since.get(device)
            if since is not None and self.time_s - since >= FAULT_RESET_S:
                del self.faults[device]

    def _watchdog(self) -> None:
        """D8: commands lost -> that device's safe state, its fault flag latched; the next
        command frame's counter is taken as it comes (a new start)."""
        for device in ("dyno", "eds", "bat"):
            seen = self._rx_time.get(device)
            if seen is not None and self.time_s - seen > self.timeout_s:
                if self.values.get(MODE_OF[device], "run") != "idle":  # D9: silence when idle is no fault
                    self._fault(device, "command timeout")
                    self.values[MODE_OF[device]] = "ramp_down" if device == "dyno" else "idle"
                self._idle_since[device] = None
                del self._rx_time[device]
                for key, codec in self._cmd_by_id.items():
                    if device_of(codec) == device:
                        self._rx_counter[key] = None

    def _plant_command(self) -> np.ndarray:
        v = self.values
        cmd = self._prepared.copy()
        for key, index in (("cmd_bat_voltage_v", CMD_BAT_VOLTAGE_V), ("cmd_bat_resistance_ohm", CMD_BAT_RESISTANCE_OHM),
                           ("cmd_bat_max_discharge_a", CMD_BAT_MAX_DISCHARGE_A),
                           ("cmd_bat_max_charge_a", CMD_BAT_MAX_CHARGE_A)):
            if key in v:
                cmd[index] = v[key]
        dyno_mode = v.get("dyno_mode", "run" if "cmd_speed_rpm" in v else "idle")
        eds_run = v.get("eds_mode", "run") == "run"
        bat_run = v.get("bat_mode", "run") == "run"
        if "dyno" in self.faults:
            dyno_mode = "ramp_down" if dyno_mode != "idle" else "idle"
        if dyno_mode == "ramp_down":  # the converter ramps to standstill at the commanded rate
            # D1: RampRate 0 (or none in the DBC) is the converter's own safe rate
            rate = float(v.get("dyno_ramp_rate_rpm_per_s", 0.0)) or self.profile.safe_stop.dyno_ramp_rate_rpm_per_s
            if self._ramp_rpm is None:
                self._ramp_rpm = float(self.meas[MEAS_SPEED_RPM])
            step = rate * self.dt_s
            self._ramp_rpm = math.copysign(max(abs(self._ramp_rpm) - step, 0.0), self._ramp_rpm)
            cmd[CMD_SPEED_RPM] = self._ramp_rpm
        else:
            self._ramp_rpm = None
            cmd[CMD_SPEED_RPM] = float(v.get("cmd_speed_rpm", 0.0))
        cmd[CMD_ENABLE] = 0.0 if dyno_mode == "idle" else 1.0
        cmd[CMD_TORQUE_NM] = float(v.get("cmd_torque_nm", 0.0)) if eds_run and "eds" not in self.faults else 0.0
        if not bat_run or "bat" in self.faults:
            cmd[CMD_BAT_MAX_DISCHARGE_A] = cmd[CMD_BAT_MAX_CHARGE_A] = 0.0
        runaway = next((i for i in self.injections if i.kind == "runaway" and self.time_s >= i.at_s),
                       None)
        if runaway is not None and self.estopped_at_s is None:  # ignores set-point and mode
            if self._runaway_rpm is None:
                self._runaway_rpm = float(self.meas[MEAS_SPEED_RPM])
            self._runaway_rpm += math.copysign(runaway.value * self.dt_s, self._runaway_rpm or 1.0)
            cmd[CMD_SPEED_RPM], cmd[CMD_ENABLE] = self._runaway_rpm, 1.0
        if self.estopped_at_s is not None:  # converter STO + brake, pulses off, contactors open
            cmd[CMD_ENABLE] = cmd[CMD_TORQUE_NM] = cmd[CMD_SPEED_RPM] = 0.0
            cmd[CMD_BAT_MAX_DISCHARGE_A] = cmd[CMD_BAT_MAX_CHARGE_A] = 0.0
        return cmd

    def _tick_plant(self) -> None:
        u_cmd = self._jitter.at(PATH_COMMAND, self.tick)
        u_meas = self._jitter.at(PATH_MEASUREMENT, self.tick)
        self._plant_step(self.model, self.state, self._plant_command(), u_cmd, u_meas, self.dt_s,
                         self.meas)
        self.tick += 1
        self._reset_faults()
        for inj in self.injections:
            if inj.kind == "device_fault" and self.time_s >= inj.at_s:
                self._fault(inj.target, "injected")  # type: ignore[arg-type]

    def _send_feedback(self) -> None:
        """The feedback messages due this tick (each on its own cycle time, F2)."""
        values = feedback_values(self.meas, self.values, self.faults, estopped=self.estopped_at_s is not None,
                                 ramping=self._ramp_rpm is not None)
        now = self.time_s
        for codec in self.profile.feedback:
            if self.tick - self._fb_sent[codec.name] < self._fb_period[codec.name]:  # the first tick sends all
                continue
            self._fb_sent[codec.name] = self.tick
            kinds = ({i.kind for i in self.injections if now >= i.at_s and i.target in ("", codec.name)}
                     if self.injections else _NO_KINDS)
            if "stop_feedback" in kinds:
                continue
            counter = self._fb_counter[codec.name]
            if "freeze_counter" not in kinds:
                self._fb_counter[codec.name] += 2 if "jump_counter" in kinds else 1
            data = codec.encode(values, counter, clip=True)
            if "bad_checksum" in kinds:
                corrupt = bytearray(data)
                corrupt[0] ^= 0x01  # a bit flipped on the wire
                data = bytes(corrupt)
            self.bus.send(Frame(arbitration_id=codec.frame_id, data=data, is_extended_id=codec.is_extended_id))
            self.frames_tx += 1
