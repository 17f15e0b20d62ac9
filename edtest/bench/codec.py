"""One CAN message of the bench: logical values <-> frame bytes, through cantools only.

A :class:`MessageCodec` binds one DBC message (a ``cantools`` message object) to edtest's logical
signals as a bench profile says (:mod:`edtest.bench.profile`). Encoding and decoding go through
``cantools`` (``Message.encode`` / ``Message.decode``); nothing here packs bits by hand.

Alive counter
    a signal that goes up by one per frame, modulo ``2**length`` (or the profile's modulo).
Checksum
    computed over the 8 (or DLC) payload bytes *as cantools encoded them* with the checksum
    signal's bits cleared: the frame is encoded once with checksum 0, the checksum is computed on
    those bytes, and the frame is encoded again with it. The receiver clears the checksum bits with
    a mask that cantools itself produced (the frame of all-zero signals with an all-ones checksum)
    and recomputes. Algorithms: CRC-8 SAE J1850 (poly 0x1D, init 0xFF, final XOR 0xFF; check value
    0x4B for ``b"123456789"``) and XOR-8.

Logical values are in edtest's units (rpm, N*m, V, A, ohm, degC, rpm/s); a DBC signal in other
units is converted with the profile's ``logical = factor * dbc + offset``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import cantools

from edtest.errors import BenchError

ChecksumAlgorithm = Literal["crc8_sae_j1850", "xor8"]

# CRC-8 SAE J1850 lookup table (poly 0x1D, MSB first).
_CRC8_TABLE = []
for _byte in range(256):
    _crc = _byte
    for _ in range(8):
        _crc = ((_crc << 1) ^ 0x1D) & 0xFF if _crc & 0x80 else (_crc << 1) & 0xFF
    _CRC8_TABLE.append(_crc)
del _byte, _crc


def crc8_sae_j1850(data: bytes) -> int:
    """CRC-8 SAE J1850 of ``data`` (init 0xFF, final XOR 0xFF)."""
    crc = 0xFF
    for b in data:
        crc = _CRC8_TABLE[crc ^ b]
    return crc ^ 0xFF


def xor8(data: bytes) -> int:
    """XOR of all bytes of ``data``."""
    out = 0
    for b in data:
        out ^= b
    return out


CHECKSUMS = {"crc8_sae_j1850": crc8_sae_j1850, "xor8": xor8}
#: Frames (and payloads) a codec keeps by their inputs, per direction; then it starts afresh.
_CACHED = 4096
_ABSENT = object()  # a logical value not given


def _keep(store: dict[Any, Any], key: Any, value: Any) -> Any:
    """``value``, kept in ``store`` under ``key``; a full store (:data:`_CACHED`) starts afresh."""
    if len(store) >= _CACHED:
        store.clear()
    store[key] = value
    return value


@dataclass(frozen=True)
class SignalMap:
    """One logical signal carried by one DBC signal.

    ``logical = factor * dbc + offset``; for a mode signal ``states`` maps the logical state
    names (``"idle"``, ``"run"``, ``"ramp_down"``) to the DBC value.
    """

    logical: str
    signal: str
    factor: float = 1.0
    offset: float = 0.0
    states: tuple[tuple[str, float], ...] = ()


@dataclass(slots=True)
class Decoded:
    """One received frame, decoded.

    Attributes
    ----------
    values
        Logical values (floats; mode signals as their state name, or ``None`` when the DBC value
        maps to no state).
    counter
        Alive counter value, or None when the message has none.
    checksum_ok
        True/False, or None when the message has no checksum.
    checksum_rx, checksum_calc
        The received and the recomputed checksum (None without checksum).
    """

    values: dict[str, Any]
    counter: int | None
    checksum_ok: bool | None
    checksum_rx: int | None = None
    checksum_calc: int | None = None


class MessageCodec:
    """Encode and decode one DBC message in logical units, with its counter and checksum.

    Parameters
    ----------
    message
        The ``cantools`` message.
    direction
        ``"command"`` (edtest sends it) or ``"feedback"`` (a device sends it).
    cycle_time_s
        Send period, s.
    maps
        The logical signals it carries.
    alive_signal, alive_modulo
        Alive-counter signal and its modulo (None: no counter).
    checksum_signal, checksum_algorithm
        Checksum signal and algorithm (None: no checksum).
    constants
        Fixed DBC values for the message's other signals (default 0, or the signal's minimum when
        0 is outside its range).
    """

    def __init__(
        self,
        message: cantools.database.can.Message,
        direction: Literal["command", "feedback"],
        cycle_time_s: float,
        maps: tuple[SignalMap, ...],
        *,
        alive_signal: str | None = None,
        alive_modulo: int = 16,
        checksum_signal: str | None = None,
        checksum_algorithm: ChecksumAlgorithm = "crc8_sae_j1850",
        constants: dict[str, float] | None = None,
    ) -> None:
        self.message = message
        self.name: str = message.name
        self.frame_id: int = message.frame_id
        self.is_extended_id: bool = message.is_extended_frame
        self.direction = direction
        self.cycle_time_s = cycle_time_s
        self.maps = maps
        self.alive_signal = alive_signal
        self.alive_modulo = alive_modulo
        self.checksum_signal = checksum_signal
        self.checksum_algorithm = checksum_algorithm
        self._checksum = CHECKSUMS[checksum_algorithm]
        self.logical_names = tuple(m.logical for m in maps)
        self._ranges: dict[str, tuple[float | None, float | None]] = {
            s.name: (s.minimum, s.maximum) for s in message.signals
        }
        base: dict[str, float] = {}
        for sig in message.signals:
            default = 0.0 if sig.minimum is None else max(0.0, sig.minimum)
            base[sig.name] = default if sig.maximum is None else min(default, sig.maximum)
        base.update(constants or {})
        self._state_value = {m.logical: dict(m.states) for m in maps if m.states}
        self._value_state = {m.logical: {v: k for k, v in m.states} for m in maps if m.states}
        self._keep_mask = b""
        self._keep_int = 0
        self._checksum_bits = 0
        self._checksum_frames: list[int] | None = None
        self._checksum_to_raw: Callable[[float], int | float] = int
        if checksum_signal is not None:
            sig = message.get_signal_by_name(checksum_signal)
            self._checksum_bits = (1 << sig.length) - 1
            self._checksum_to_raw = sig.conversion.numeric_scaled_to_raw
            raw: dict[str, int | float] = {s.name: 0 for s in message.signals}
            raw[checksum_signal] = self._checksum_bits
            mask = message.encode(raw, scaling=False, strict=False)
            self._keep_mask = bytes(~b & 0xFF for b in mask)  # every bit but the checksum's
            self._keep_int = int.from_bytes(self._keep_mask, "little")
            # The frame of each checksum value alone (every other signal 0), as cantools encodes
            # it; cantools itself ORs the signals' packed bits into the frame, so the frame
            # encoded with checksum 0, ORed with the checksum's own frame, is the frame encoded
            # with that checksum (checked once below; otherwise the frame is encoded twice).
            table = []
            for value in range(self._checksum_bits + 1 if self._checksum_bits <= 0xFF else 0):
                raw[checksum_signal] = sig.conversion.numeric_scaled_to_raw(value)
                table.append(int.from_bytes(message.encode(raw, scaling=False, strict=False), "big"))
            probe = dict(base)
            probe[checksum_signal] = 0
            zero = int.from_bytes(message.encode(probe, strict=False), "big")
            probe[checksum_signal] = self._checksum_bits
            full = message.encode(probe, strict=False)
            if table and int.from_bytes(full, "big") == zero | table[-1]:
                self._checksum_frames = table
        # The frame as a row of raw values, one per DBC signal in the DBC's order: each value is
        # turned into its raw value by the signal's own cantools conversion (what cantools'
        # encode does with a number), and cantools packs the row (scaling=False). Per map:
        # (logical, signal, place in the row, states -> DBC value or None, factor, offset, lo,
        # hi, the signal's conversion to raw).
        signals = message.signals
        self._names = tuple(sig.name for sig in signals)
        place = {name: i for i, name in enumerate(self._names)}
        to_raw = [sig.conversion.numeric_scaled_to_raw for sig in signals]
        self._row = [to_raw[i](base[name]) for i, name in enumerate(self._names)]
        self._encode_maps = tuple(
            (m.logical, place[m.signal], self._state_value.get(m.logical), m.factor, m.offset,
             -math.inf if lo is None else lo, math.inf if hi is None else hi, to_raw[place[m.signal]], m)
            for m in maps for lo, hi in (self._ranges[m.signal],))
        self._alive = None if alive_signal is None else (place[alive_signal], to_raw[place[alive_signal]])
        if checksum_signal is not None:
            self._row[place[checksum_signal]] = to_raw[place[checksum_signal]](0)
        # Encoded frames and decoded payloads, by their raw values and their bytes: cantools'
        # packing and decoding are pure functions of them, and a frame whose values do not
        # change at the DBC's resolution (a constant command, a mode echo, a temperature)
        # repeats every alive-counter cycle. (A float signal's raw value keeps the sign of -0.0,
        # which compares equal to 0.0: a message with one packs every frame.)
        self._cache_frames = not any(sig.is_float for sig in signals)
        self._encoded: dict[tuple[Any, ...], bytes] = {}
        # per map: (logical, signal, DBC value -> state or None, factor, offset)
        self._decode_maps = tuple((m.logical, m.signal, self._value_state.get(m.logical), m.factor, m.offset)
                                  for m in maps)
        self._decoded: dict[bytes, tuple[dict[str, Any], int | None, bool | None, int | None, int | None]] = {}

    # --- sending ----------------------------------------------------------------------------
    def encode(self, values: dict[str, Any], counter: int = 0, *, clip: bool = False) -> bytes:
        """Frame payload for ``values`` (logical units) and alive counter ``counter``.

        Parameters
        ----------
        values
            Logical values by logical name; logical signals not given keep the DBC default.
        counter
            Alive counter value (taken modulo the counter's modulo).
        clip
            True: clamp each value into its DBC signal range (a device's sensor saturates).
            False: a value outside the range raises :class:`~edtest.errors.BenchError`.
        """
        row = self._row.copy()
        for logical, i, states, factor, offset, lo, hi, to_raw, m in self._encode_maps:
            value = values.get(logical, _ABSENT)
            if value is _ABSENT:
                continue
            if states is not None:
                dbc_value = states[value]
            else:
                dbc_value = (float(value) - offset) / factor
                if dbc_value < lo or dbc_value > hi:  # (no bound: an infinite one)
                    dbc_value = self._outside(m, value, dbc_value, clip)
            row[i] = to_raw(dbc_value)
        if self._alive is not None:
            i, to_raw = self._alive
            row[i] = to_raw(counter % self.alive_modulo)
        if not self._cache_frames:
            return self._pack(row)
        key = tuple(row)
        frame = self._encoded.get(key)
        if frame is None:
            frame = _keep(self._encoded, key, self._pack(row))
        return frame

    def _outside(self, m: SignalMap, value: Any, dbc_value: float, clip: bool) -> float:
        """A DBC value outside its signal's range: clamped into it, or the error."""
        lo, hi = self._ranges[m.signal]
        if not clip:
            raise BenchError(
                f"{self.name}.{m.signal}: {m.logical} = {value:g} is outside the DBC "
                f"range [{lo:g}, {hi:g}] (profile factor {m.factor:g}, offset {m.offset:g})"
            )
        return min(max(dbc_value, lo if lo is not None else dbc_value), hi if hi is not None else dbc_value)

    def _pack(self, row: list[Any]) -> bytes:
        """cantools' frame of the raw values ``row`` (checksum 0), with its checksum."""
        # Ranges were checked in encode (values) and when the profile was bound (constants, states,
        # counter), so cantools' own range check (strict) is not repeated on every frame.
        data = dict(zip(self._names, row, strict=True))
        zeroed = self.message.encode(data, scaling=False, strict=False)
        if self.checksum_signal is None:
            return zeroed
        checksum = self._checksum(zeroed) & self._checksum_bits
        if self._checksum_frames is None:
            data[self.checksum_signal] = self._checksum_to_raw(checksum)
            return self.message.encode(data, scaling=False, strict=False)
        return (int.from_bytes(zeroed, "big") | self._checksum_frames[checksum]).to_bytes(len(zeroed), "big")

    # --- receiving --------------------------------------------------------------------------
    def decode(self, payload: bytes) -> Decoded:
        """Decode a received payload to logical values, with counter and checksum verdict."""
        if type(payload) is not bytes:
            payload = bytes(payload)
        cached = self._decoded.get(payload)
        if cached is None:
            cached = _keep(self._decoded, payload, self._decode_dbc(payload))
        values, counter, ok, rx, calc = cached
        return Decoded(dict(values), counter, ok, rx, calc)

    def _decode_dbc(self, payload: bytes) -> tuple[dict[str, Any], int | None, bool | None, int | None, int | None]:
        phys = self.message.decode(payload, decode_choices=False, scaling=True, allow_truncated=True)
        values: dict[str, Any] = {}
        for logical, signal, states, factor, offset in self._decode_maps:
            v = phys.get(signal, _ABSENT)
            if v is _ABSENT:
                continue
            if states is not None:
                values[logical] = states.get(v)
            else:
                values[logical] = factor * float(v) + offset
        counter = None
        if self.alive_signal is not None and self.alive_signal in phys:
            counter = int(phys[self.alive_signal])
        if self.checksum_signal is None:
            return values, counter, None, None, None
        rx = int(phys.get(self.checksum_signal, -1))
        n = len(payload)
        keep = self._keep_int if n == len(self._keep_mask) else int.from_bytes(self._keep_mask[:n], "little")
        zeroed = (int.from_bytes(payload, "little") & keep).to_bytes(n, "little")
        calc = self._checksum(zeroed) & self._checksum_bits
        return values, counter, rx == calc, rx, calc

    def decode_dbc(self, payload: bytes) -> dict[str, Any]:
        """All DBC signals of a payload (physical DBC units, choice names), for logs and reports."""
        try:
            return dict(self.message.decode(payload, decode_choices=True, allow_truncated=True))
        except Exception as error:  # a malformed frame is shown, not fatal, in a log
            return {"error": str(error)}
