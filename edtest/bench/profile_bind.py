"""Binding a validated bench profile to its DBC: every name checked, every message a ready codec.

:func:`bind_profile` turns the :class:`~edtest.bench.profile_spec.ProfileSpec` read from the YAML
into a :class:`~edtest.bench.profile_model.BenchProfile`: it loads the DBC with cantools, checks
every message and signal name against it (a close name is suggested), maps each logical signal of
:data:`LOGICAL_SIGNALS` with its scaling (``logical = factor * dbc + offset``, or the DBC's own
unit when it is edtest's) and builds the :class:`~edtest.bench.codec.MessageCodec` of each
message. Every problem is a :class:`~edtest.errors.ProfileError` with file, line and field; a
logical name renamed since (:data:`RENAMED`) names its new name.
"""

from __future__ import annotations

import difflib
import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import cantools

from edtest.bench.codec import MessageCodec, SignalMap
from edtest.bench.profile_model import BenchProfile, ErrorWindow, SafeStop, Startup
from edtest.bench.profile_spec import ChecksumSpec, CounterSpec, MessageSpec, ProfileSpec, SignalSpec
from edtest.bench.profile_yaml import line_of
from edtest.errors import ProfileError


@dataclass(frozen=True)
class Logical:
    """One logical bench signal: direction, edtest unit, required or not, states of a mode."""

    name: str
    direction: Literal["command", "feedback"]
    unit: str
    required: bool
    states: tuple[str, ...] = ()  # a mode signal: its logical states (the first two required)


_L = Logical
#: Every logical signal a profile can map; units are the ``CMD_*`` / ``MEAS_*`` units.
LOGICAL_SIGNALS: dict[str, Logical] = {s.name: s for s in (
    _L("cmd_speed_rpm", "command", "rpm", True),
    _L("dyno_ramp_rate_rpm_per_s", "command", "rpm/s", False),
    _L("dyno_mode", "command", "", False, ("idle", "run", "ramp_down")),
    _L("cmd_torque_nm", "command", "Nm", True),
    _L("eds_mode", "command", "", False, ("idle", "run")),
    _L("cmd_bat_voltage_v", "command", "V", True),
    _L("cmd_bat_resistance_ohm", "command", "Ohm", True),
    _L("cmd_bat_max_discharge_a", "command", "A", True),
    _L("cmd_bat_max_charge_a", "command", "A", True),
    _L("bat_mode", "command", "", False, ("idle", "run")),
    _L("emergency_stop", "command", "", False, ("clear", "stop")),
    _L("meas_speed_rpm", "feedback", "rpm", True),
    _L("meas_torque_nm", "feedback", "Nm", True),
    _L("dc_voltage_v", "feedback", "V", True),
    _L("dc_current_a", "feedback", "A", True),
    _L("winding_temp_c", "feedback", "degC", True),
    _L("inverter_temp_c", "feedback", "degC", True),
    _L("dyno_fault", "feedback", "", False),
    _L("eds_fault", "feedback", "", False),
    _L("bat_fault", "feedback", "", False),
    _L("dyno_limited", "feedback", "", False),
    _L("torque_limited", "feedback", "", False),
    _L("current_limited", "feedback", "", False),
    _L("power_limited", "feedback", "", False),
    _L("eds_speed_rpm", "feedback", "rpm", False),
    _L("eds_torque_nm", "feedback", "Nm", False),
    _L("eds_dc_voltage_v", "feedback", "V", False),
    _L("eds_dc_current_a", "feedback", "A", False),
    _L("dyno_mode_fb", "feedback", "", False, ("idle", "run", "ramp_down")),
    _L("eds_mode_fb", "feedback", "", False, ("idle", "run")),
    _L("bat_mode_fb", "feedback", "", False, ("idle", "run")),
)}
del _L

#: Logical signals renamed to their recorded channel's name (one name per quantity; the vector
#: index is the upper-case form: ``cmd_speed_rpm`` <-> ``CMD_SPEED_RPM``): old name -> new name.
#: A profile that still uses an old name gets one line naming the new one.
RENAMED: dict[str, str] = {
    "speed_cmd_rpm": "cmd_speed_rpm",
    "torque_cmd_nm": "cmd_torque_nm",
    "bat_voltage_cmd_v": "cmd_bat_voltage_v",
    "bat_resistance_cmd_ohm": "cmd_bat_resistance_ohm",
    "bat_max_discharge_cmd_a": "cmd_bat_max_discharge_a",
    "bat_max_charge_cmd_a": "cmd_bat_max_charge_a",
    "speed_rpm": "meas_speed_rpm",
    "torque_nm": "meas_torque_nm",
}

# DBC unit spellings accepted as edtest's unit when a profile gives no scaling.
_UNIT_SPELLINGS = {
    "rpm": {"rpm", "1/min", "min-1", "u/min"},
    "rpm/s": {"rpm/s", "1/min/s"},
    "Nm": {"nm", "n*m", "n.m", "n·m", "n m"},
    "V": {"v"},
    "A": {"a"},
    "Ohm": {"ohm", "Ω", "ω"},
    "degC": {"degc", "°c", "c", "deg c", "degrees c"},
}


def bind_profile(spec: ProfileSpec, path: Path, lines: dict[tuple, int]) -> BenchProfile:
    """Bind ``spec`` (read from ``path``, with the line of each key path in ``lines``) to its DBC.

    Raises
    ------
    ProfileError
        With file, line and field, for a name, unit or setting that does not fit the DBC.
    """
    return _Binder(spec, path, lines).bind()


class _Binder:
    def __init__(self, spec: ProfileSpec, path: Path, lines: dict[tuple, int]) -> None:
        self.spec, self.path, self.lines = spec, path, lines

    def error(self, at: tuple, message: str) -> ProfileError:
        return ProfileError(message, file=self.path, line=line_of(self.lines, at),
                            field=".".join(str(p) for p in at))

    def bind(self) -> BenchProfile:
        spec = self.spec
        dbc_path = (self.path.parent / spec.dbc).resolve()
        try:
            db = cantools.database.load_file(str(dbc_path), strict=True)
        except FileNotFoundError:
            raise self.error(("dbc",), f"DBC file not found: {dbc_path}") from None
        except Exception as error:  # cantools raises its own parse errors
            raise self.error(("dbc",), f"cannot read DBC {dbc_path}: {error}") from None
        names = [m.name for m in db.messages]
        seen: dict[str, tuple] = {}
        codecs: dict[str, list[MessageCodec]] = {"commands": [], "feedback": []}
        for section, direction in (("commands", "command"), ("feedback", "feedback")):
            for msg_name, msg_spec in getattr(spec, section).items():
                at = (section, msg_name)
                if msg_name not in names:
                    raise self.error(at, f"no message {msg_name!r} in {dbc_path.name}"
                                     + _suggest(msg_name, names))
                if any(c.name == msg_name for cs in codecs.values() for c in cs):
                    raise self.error(at, f"message {msg_name!r} is listed twice")
                codecs[section].append(self.message(db.get_message_by_name(msg_name), msg_spec,
                                                    direction, at, seen))
        for logical in LOGICAL_SIGNALS.values():
            if logical.required and logical.name not in seen:
                section = "commands" if logical.direction == "command" else "feedback"
                raise self.error((section,), f"logical signal {logical.name!r} ({logical.unit}) "
                                 "is not mapped to any DBC signal")
        timeout = spec.feedback_timeout_s
        for codec in codecs["feedback"]:
            if timeout is not None and codec.cycle_time_s * 2 > timeout:
                raise self.error(("feedback_timeout_s",), f"{timeout:g} s is less than twice the "
                                 f"cycle time of {codec.name} ({codec.cycle_time_s:g} s)")
        ss = spec.safe_stop
        if ss.min_duration_s > ss.max_duration_s:
            raise self.error(("safe_stop", "min_duration_s"), "greater than max_duration_s")
        return BenchProfile(
            name=spec.name, path=self.path, dbc_path=dbc_path,
            dbc_sha256=hashlib.sha256(dbc_path.read_bytes()).hexdigest(),
            commands=tuple(codecs["commands"]), feedback=tuple(codecs["feedback"]),
            feedback_timeout_s=timeout, log_format=spec.log_format, bitrate=spec.bitrate,
            safe_stop=SafeStop(ss.dyno_ramp_rate_rpm_per_s, ss.min_duration_s, ss.max_duration_s,
                               ss.max_hold_s, ss.follow_tolerance_rpm, ss.follow_time_s,
                               ss.torque_tolerance_nm, ss.current_tolerance_a),
            startup=Startup(spec.startup.wait_s, spec.startup.bsim_ready_s),
            mode_echo_timeout_s=spec.mode_echo_timeout_s,
            error_window=None if spec.error_window is None else ErrorWindow(
                spec.error_window.frames, spec.error_window.max_errors),
            instruments=dict(spec.instruments),
        )

    def message(self, msg: Any, ms: MessageSpec, direction: str, at: tuple,
                seen: dict[str, tuple]) -> MessageCodec:
        signals = {s.name: s for s in msg.signals}

        def need(name: str, where: tuple) -> Any:
            if name not in signals:
                raise self.error(where, f"no signal {name!r} in message {msg.name}"
                                 + _suggest(name, list(signals)))
            return signals[name]

        cycle = ms.cycle_time_s
        if cycle is None:
            if not msg.cycle_time:
                raise self.error(at, f"{msg.name} has no GenMsgCycleTime in the DBC: set cycle_time_s")
            cycle = msg.cycle_time / 1000.0
        used: set[str] = set()
        alive_name, modulo = None, 16
        if ms.alive_counter is not None:
            where = at + ("alive_counter",)
            c = ms.alive_counter if isinstance(ms.alive_counter, CounterSpec) else CounterSpec(
                signal=ms.alive_counter)
            sig = need(c.signal, where)
            alive_name, modulo = c.signal, c.modulo or (1 << sig.length)
            if modulo > (1 << sig.length) or sig.scale != 1 or sig.offset != 0:
                raise self.error(where, f"{c.signal} ({sig.length} bits, scale {sig.scale:g}) cannot "
                                 f"count modulo {modulo}")
            used.add(c.signal)
        crc_name, algorithm = None, "crc8_sae_j1850"
        if ms.checksum is not None:
            where = at + ("checksum",)
            c2 = ms.checksum if isinstance(ms.checksum, ChecksumSpec) else ChecksumSpec(signal=ms.checksum)
            sig = need(c2.signal, where)
            if sig.length > 8 or sig.scale != 1 or sig.offset != 0 or c2.signal in used:
                raise self.error(where, f"{c2.signal} must be its own raw signal of at most 8 bits")
            crc_name, algorithm = c2.signal, c2.algorithm
            used.add(c2.signal)
        maps: list[SignalMap] = []
        for logical_name, sspec in ms.signals.items():
            where = at + ("signals", logical_name)
            logical = LOGICAL_SIGNALS.get(logical_name)
            if logical is None and logical_name in RENAMED:
                raise self.error(where, f"renamed to {RENAMED[logical_name]!r} (one name per quantity, "
                                 "as the recorded channel)")
            if logical is None or logical.direction != direction:
                known = [n for n, s in LOGICAL_SIGNALS.items() if s.direction == direction]
                raise self.error(where, f"unknown {direction} signal {logical_name!r}"
                                 + _suggest(logical_name, known, default=f" (known: {', '.join(known)})"))
            if logical_name in seen:
                raise self.error(where, f"{logical_name!r} is already mapped (line "
                                 f"{line_of(self.lines, seen[logical_name])})")
            seen[logical_name] = where
            s = sspec if isinstance(sspec, SignalSpec) else SignalSpec(signal=sspec)
            sig = need(s.signal, where)
            if s.signal in used:
                raise self.error(where, f"{s.signal} already carries another signal of {msg.name}")
            used.add(s.signal)
            maps.append(self.signal_map(logical, s, sig, where))
        for name, value in ms.constants.items():
            sig = need(name, at + ("constants", name))
            if name in used:
                raise self.error(at + ("constants", name), f"{name} is mapped above; not a constant")
            if (sig.minimum is not None and value < sig.minimum) or (sig.maximum is not None and value > sig.maximum):
                raise self.error(at + ("constants", name), f"{value:g} is outside the DBC range "
                                 f"[{sig.minimum}, {sig.maximum}] of {name}")
        return MessageCodec(msg, direction, cycle, tuple(maps), alive_signal=alive_name,
                            alive_modulo=modulo, checksum_signal=crc_name,
                            checksum_algorithm=algorithm, constants=dict(ms.constants))

    def signal_map(self, logical: Logical, s: SignalSpec, sig: Any, where: tuple) -> SignalMap:
        if logical.states:
            if s.values is None or not set(logical.states[:2]) <= set(s.values):
                raise self.error(where, f"a mode signal needs values for the states "
                                 f"{', '.join(logical.states)} (at least {', '.join(logical.states[:2])})")
            extra = set(s.values) - set(logical.states)
            if extra:
                raise self.error(where, f"unknown states {sorted(extra)} (known: {', '.join(logical.states)})")
            lo, hi = sig.minimum, sig.maximum
            for state, value in s.values.items():
                if (lo is not None and value < lo) or (hi is not None and value > hi):
                    raise self.error(where, f"state {state} = {value} is outside {sig.name} [{lo}, {hi}]")
            return SignalMap(logical.name, s.signal, states=tuple(s.values.items()))
        if s.values is not None:
            raise self.error(where, f"{logical.name} is not a mode signal; 'values' is not allowed")
        if s.factor == 0:
            raise self.error(where + ("factor",), "must not be 0")
        unit = (sig.unit or "").strip()
        if logical.unit and unit and s.factor == 1 and s.offset == 0:
            if unit.lower() not in _UNIT_SPELLINGS.get(logical.unit, {logical.unit.lower()}):
                raise self.error(where, f"DBC unit of {sig.name} is {unit!r}, {logical.name} is in "
                                 f"{logical.unit}: give factor/offset (logical = factor*dbc + offset)")
        return SignalMap(logical.name, s.signal, s.factor, s.offset)


def _suggest(name: str, options: list[str], default: str = "") -> str:
    close = difflib.get_close_matches(name, options, n=1)
    return f" (did you mean {close[0]!r}?)" if close else default
