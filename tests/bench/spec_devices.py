"""A second bench device set, written from docs/can.md alone (not from edtest/bench/emulator.py).

What a lab would build from the specification: the DBC through cantools, its own CRC-8 (bit by
bit), counters that start where they like, its own timing (each message on its own offset, one
timer thread), and its own plant: a speed-controlled dynamometer with a rate limit and a lag, an
EDS torque loop with a dead time, the rotor's inertia on the torque flange, and a battery
simulator that needs a pre-charge before its output is on and whose DC link decays slowly when
it is Off (D3 allows any voltage from 0 to the last output).

Knobs make it break one clause at a time (tests of edtest's own side of the contract):
``period_factor`` (feedback slower or faster), ``extended_ids`` (29-bit frames with the DBC's
numbers), ``echo_stuck`` (a device whose mode echo never follows), ``precharge_s`` / ``never_on``
(the battery simulator's output), ``bad_crc_every`` (an isolated bad checksum every n frames).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import can
import cantools

from edtest.bench.profile import DEFAULT_DBC_PATH

MODES = {"DynoCmd_Mode": {0: "off", 1: "speed", 2: "ramp"}, "EdsCmd_Mode": {0: "standby", 1: "torque"},
         "BsimCmd_Mode": {0: "off", 1: "emulation"}}
OWN_RAMP_RPM_PER_S = 800.0  # D1: the converter's own safe rate, used for RampRate 0
WATCHDOG_S = 0.1  # D8
RESET_S = 1.0  # D6


def crc8_j1850(data: bytes) -> int:
    """CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF), bit by bit as the spec gives it."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


@dataclass
class _Device:
    name: str  # dyno | eds | bsim
    mode: str  # the active mode
    fault: bool = False
    last_valid_s: float | None = None
    idle_since_s: float | None = None
    counters: dict[str, int | None] = field(default_factory=dict)


class SpecDevices:
    """DYNO, EDS and BSIM of the shipped DBC on a python-can bus (real time or lock-step)."""

    def __init__(self, bus: can.BusABC, profile: Any = None, *, dt_s: float = 0.01, period_factor: float = 1.0,
                 extended_ids: bool = False, echo_stuck: dict[str, str] | None = None,
                 precharge_s: float = 0.3, never_on: bool = False, bad_crc_every: int = 0) -> None:
        self.bus, self.dt_s = bus, dt_s
        self.db = cantools.database.load_file(str(DEFAULT_DBC_PATH))
        self.period_factor, self.extended_ids = period_factor, extended_ids
        self.echo_stuck = echo_stuck or {}
        self.precharge_s, self.never_on, self.bad_crc_every = precharge_s, never_on, bad_crc_every
        self.dev = {n: _Device(n, m) for n, m in (("dyno", "off"), ("eds", "standby"), ("bsim", "off"))}
        self.cmd: dict[str, float] = {}
        self.mode_log: list[tuple[float, str, str]] = []  # (time, device, mode) of every change
        self.now_s = 0.0
        # plant state
        self.speed_rpm = 0.0
        self.ramp_rpm = 0.0
        self.torque_nm = 0.0
        self.flange_nm = 0.0
        self.torque_queue: list[float] = [0.0] * 2  # 2 ticks of dead time
        self.volts = 0.0
        self.amps = 0.0
        self.enable_since: float | None = None
        self.winding_c = self.inverter_c = 35.0
        # timing: each feedback message on its own offset; counters start where they like
        self.feedback = [m for m in self.db.messages if m.senders and m.senders[0] != "EDTEST"]
        self.next_s = {m.name: 0.001 * i for i, m in enumerate(self.feedback)}
        self.counter = {m.name: (7 + 3 * i) % 16 for i, m in enumerate(self.feedback)}
        self.sent = {m.name: 0 for m in self.feedback}
        self.by_id = {m.frame_id: m for m in self.db.messages if m.senders and m.senders[0] == "EDTEST"}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = 0.0

    # --- running --------------------------------------------------------------------------
    def start(self) -> None:
        self._t0 = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True, name="spec-devices")
        self._thread.start()

    def _run(self) -> None:
        last = 0.0
        while not self._stop.is_set():
            wake = min(self.next_s.values())
            self._stop.wait(max(0.0, wake - (time.monotonic() - self._t0)))
            now = time.monotonic() - self._t0
            while (msg := self.bus.recv(timeout=0.0)) is not None:
                self._command(msg, now)
            self._advance(now - last, now)
            last = now
            self._send_due(now)

    def step(self) -> None:
        """Lock-step: the commands queued, one tick of the plant, the frames due."""
        self.now_s += self.dt_s
        while (msg := self.bus.recv(timeout=0.0)) is not None:
            self._command(msg, self.now_s)
        self._advance(self.dt_s, self.now_s)
        self._send_due(self.now_s + 1e-9)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.bus.shutdown()

    # --- commands (D6, D7, D8) ------------------------------------------------------------
    def _command(self, msg: can.Message, now: float) -> None:
        m = self.by_id.get(msg.arbitration_id)
        if m is None or msg.is_extended_id != m.is_extended_frame:
            return
        dev = self.dev[{"DynoCmd": "dyno", "EdsCmd": "eds"}.get(m.name, "bsim")]
        data = bytes(msg.data)
        if len(data) != m.length or crc8_j1850(data[:7] + b"\0") != data[7]:
            dev.fault, dev.idle_since_s = True, None  # D7: checked, ignored, latched
            return
        sig = m.decode(data, decode_choices=False)
        counter = int(sig[f"{m.name}_AliveCounter"])
        last = dev.counters.get(m.name)
        dev.counters[m.name] = counter
        if last is not None and counter != (last + 1) % 16:
            dev.fault, dev.idle_since_s = True, None
            return
        dev.last_valid_s = now
        self.cmd.update({k: float(v) for k, v in sig.items()})
        mode_sig = f"{m.name}_Mode"
        if mode_sig in sig:
            wanted = MODES[mode_sig][int(sig[mode_sig])]
            idle = wanted in ("off", "standby")
            dev.idle_since_s = (dev.idle_since_s if dev.idle_since_s is not None else now) if idle else None
            if dev.fault and dev.idle_since_s is not None and now - dev.idle_since_s >= RESET_S:
                dev.fault = False  # D6
            if not dev.fault:
                if dev.name == "bsim" and wanted == "emulation" and dev.mode != "emulation":
                    self.enable_since = self.enable_since if self.enable_since is not None else now
                    if self.never_on or now - self.enable_since < self.precharge_s:
                        return  # pre-charging: still Off (D3)
                if dev.name == "dyno" and wanted == "ramp" and dev.mode != "ramp":
                    self.ramp_rpm = self.speed_rpm  # D1: from the measured speed
                if wanted != "emulation":
                    self.enable_since = None if dev.name == "bsim" else self.enable_since
                if wanted != dev.mode:
                    self.mode_log.append((now, dev.name, wanted))
                dev.mode = wanted

    def _watchdog(self, now: float) -> None:
        for dev in self.dev.values():
            if dev.last_valid_s is None or now - dev.last_valid_s <= WATCHDOG_S:
                continue
            dev.last_valid_s = None
            dev.counters = {}
            if dev.mode in ("off", "standby"):
                continue  # D9: silence while idle is no fault
            dev.fault = True
            if dev.name == "dyno":
                self.ramp_rpm, dev.mode = self.speed_rpm, "ramp"
            elif dev.name == "bsim":
                dev.mode, self.enable_since = "off", None
            else:
                dev.mode = "standby" if dev.name == "eds" else "off"

    # --- the plant ------------------------------------------------------------------------
    def _advance(self, dt: float, now: float) -> None:
        self._watchdog(now)
        if dt <= 0:
            return
        dyno, eds, bsim = self.dev["dyno"], self.dev["eds"], self.dev["bsim"]
        if dyno.fault and dyno.mode == "speed":
            self.ramp_rpm, dyno.mode = self.speed_rpm, "ramp"
        w0 = self.speed_rpm
        if dyno.mode == "speed":
            target = self.cmd.get("DynoCmd_SpeedSetpoint", 0.0)
            step = (target - self.speed_rpm) * (1 - math.exp(-dt / 0.05))
            self.speed_rpm += max(-3000 * dt, min(3000 * dt, step))
        elif dyno.mode == "ramp":
            rate = self.cmd.get("DynoCmd_RampRate", 0.0) or OWN_RAMP_RPM_PER_S
            self.ramp_rpm = math.copysign(max(abs(self.ramp_rpm) - rate * dt, 0.0), self.ramp_rpm)
            self.speed_rpm = self.ramp_rpm
        else:  # Off: converter disabled, the shaft coasts
            self.speed_rpm *= math.exp(-dt / 5.0)
        want = self.cmd.get("EdsCmd_TorqueSetpoint", 0.0) if eds.mode == "torque" and not eds.fault else 0.0
        if bsim.mode != "emulation":
            want = 0.0  # no DC link, no torque
        self.torque_queue.append(max(-1500.0, min(1500.0, want)))
        self.torque_nm += (self.torque_queue.pop(0) - self.torque_nm) * (1 - math.exp(-dt / 0.02))
        accel = (self.speed_rpm - w0) * math.pi / 30 / dt
        self.flange_nm = self.torque_nm - 0.4 * accel  # the rotor's inertia, 0.4 kg*m^2
        ocv = self.cmd.get("BsimCmd_VoltageSetpoint", 0.0)
        r = self.cmd.get("BsimCmd_Resistance", 0.0)
        if bsim.mode == "emulation" and not bsim.fault:
            p = self.torque_nm * self.speed_rpm * math.pi / 30
            p = p / 0.93 if p > 0 else p * 0.93
            amps = p / max(self.volts, 1.0)
            amps = max(-self.cmd.get("BsimLimits_MaxChargeCurrent", 0.0),
                       min(self.cmd.get("BsimLimits_MaxDischargeCurrent", 0.0), amps))
            self.amps, self.volts = amps, ocv - amps * r
        else:
            if bsim.fault:
                bsim.mode, self.enable_since = "off", None
            self.amps = 0.0
            if self.enable_since is not None and not self.never_on:  # pre-charging towards the OCV
                self.volts = min(ocv, self.volts + ocv * dt / max(self.precharge_s, dt))
            else:
                self.volts *= math.exp(-dt / 0.5)  # the DC link discharges
        heat = abs(self.torque_nm) * 1e-4 * dt
        self.winding_c += heat
        self.inverter_c += 0.5 * heat

    # --- feedback (F1-F5) -----------------------------------------------------------------
    def _values(self) -> dict[str, dict[str, float]]:
        dyno, eds, bsim = self.dev["dyno"], self.dev["eds"], self.dev["bsim"]
        code = {"off": 0, "speed": 1, "ramp": 2, "standby": 0, "torque": 1, "emulation": 1}
        stuck = {n: {"off": 0, "idle": 0, "standby": 0, "run": 1}[s] for n, s in self.echo_stuck.items()}

        def clip(x: float, lo: float, hi: float) -> float:
            return max(lo, min(hi, x))

        return {
            "DynoFb": {"DynoFb_Speed": self.speed_rpm, "DynoFb_Torque": self.flange_nm,
                       "DynoFb_Mode": stuck.get("dyno", code[dyno.mode]), "DynoFb_Fault": int(dyno.fault),
                       "DynoFb_TorqueLimited": 0},
            "EdsFb": {"EdsFb_Speed": self.speed_rpm, "EdsFb_Torque": self.torque_nm,
                      "EdsFb_Mode": stuck.get("eds", code[eds.mode]), "EdsFb_Fault": int(eds.fault),
                      "EdsFb_TorqueLimited": int(abs(self.torque_queue[-1]) >= 1500)},
            "EdsDcLink": {"EdsDcLink_Voltage": clip(self.volts, 0, 1500), "EdsDcLink_Current": self.amps},
            "EdsTemp": {"EdsTemp_Winding": self.winding_c, "EdsTemp_Inverter": self.inverter_c},
            "BsimFb": {"BsimFb_Voltage": clip(self.volts, 0, 1500), "BsimFb_Current": self.amps,
                       "BsimFb_Mode": stuck.get("bsim", code[bsim.mode]), "BsimFb_Fault": int(bsim.fault),
                       "BsimFb_CurrentLimited": 0, "BsimFb_PowerLimited": 0},
        }

    def _send_due(self, now: float) -> None:
        values = None
        for m in self.feedback:
            if now < self.next_s[m.name]:
                continue
            period = m.cycle_time / 1000.0 * self.period_factor
            self.next_s[m.name] = max(self.next_s[m.name] + period, now - period)  # no bursts after a stall
            values = values or self._values()
            sig = {**values[m.name], f"{m.name}_AliveCounter": self.counter[m.name], f"{m.name}_Checksum": 0}
            data = bytearray(m.encode(sig, strict=False))
            data[7] = crc8_j1850(bytes(data[:7]) + b"\0")
            self.sent[m.name] += 1
            if self.bad_crc_every and self.sent[m.name] % self.bad_crc_every == 0:
                data[7] ^= 0xFF
            self.counter[m.name] = (self.counter[m.name] + 1) % 16
            self.bus.send(can.Message(arbitration_id=m.frame_id, data=bytes(data),
                                      is_extended_id=self.extended_ids or m.is_extended_frame))
