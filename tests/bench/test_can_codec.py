"""The shipped DBC through cantools: round trips of every message, counters, checksums."""

from __future__ import annotations

import copy
import random

import can
import cantools
import pytest

from edtest.bench.codec import crc8_sae_j1850, xor8
from edtest.bench.frame import Frame
from edtest.bench.profile import DEFAULT_DBC_PATH, load_profile
from edtest.errors import BenchError

PROFILE = load_profile()

# Logical values per message: a typical operating point and the range ends, each exactly
# representable at the DBC's resolution (0.1 rpm, 0.1 N*m, 0.1 V, 0.1 A, 0.1 mOhm, 0.1 degC).
CASES = {
    "EStop": [{"emergency_stop": "clear"}, {"emergency_stop": "stop"}],
    "DynoCmd": [
        {"cmd_speed_rpm": 1523.7, "dyno_ramp_rate_rpm_per_s": 1000.0, "dyno_mode": "run"},
        {"cmd_speed_rpm": -20000.0, "dyno_ramp_rate_rpm_per_s": 0.0, "dyno_mode": "ramp_down"},
        {"cmd_speed_rpm": 20000.0, "dyno_ramp_rate_rpm_per_s": 20000.0, "dyno_mode": "idle"},
    ],
    "EdsCmd": [
        {"cmd_torque_nm": 2345.6, "eds_mode": "run"},
        {"cmd_torque_nm": -10000.0, "eds_mode": "idle"},
        {"cmd_torque_nm": 10000.0, "eds_mode": "run"},
    ],
    "BsimCmd": [
        {"cmd_bat_voltage_v": 637.4, "cmd_bat_resistance_ohm": 0.0601, "bat_mode": "run"},
        {"cmd_bat_voltage_v": 0.0, "cmd_bat_resistance_ohm": 0.0, "bat_mode": "idle"},
        {"cmd_bat_voltage_v": 1500.0, "cmd_bat_resistance_ohm": 6.5535, "bat_mode": "run"},
    ],
    "BsimLimits": [
        {"cmd_bat_max_discharge_a": 600.0, "cmd_bat_max_charge_a": 400.0},
        {"cmd_bat_max_discharge_a": 0.0, "cmd_bat_max_charge_a": 3000.0},
    ],
    "DynoFb": [
        {"meas_speed_rpm": 1498.3, "meas_torque_nm": -812.4, "dyno_mode_fb": "run", "dyno_fault": 0.0,
         "dyno_limited": 1.0},
        {"meas_speed_rpm": -20000.0, "meas_torque_nm": 10000.0, "dyno_mode_fb": "ramp_down",
         "dyno_fault": 1.0, "dyno_limited": 0.0},
    ],
    "EdsFb": [
        {"eds_speed_rpm": 2999.9, "eds_torque_nm": 2500.0, "eds_mode_fb": "run", "eds_fault": 0.0,
         "torque_limited": 1.0},
        {"eds_speed_rpm": -0.1, "eds_torque_nm": -10000.0, "eds_mode_fb": "idle", "eds_fault": 1.0,
         "torque_limited": 0.0},
    ],
    "EdsDcLink": [
        {"eds_dc_voltage_v": 612.3, "eds_dc_current_a": -245.7},
        {"eds_dc_voltage_v": 1500.0, "eds_dc_current_a": 3000.0},
    ],
    "EdsTemp": [
        {"winding_temp_c": 87.4, "inverter_temp_c": -12.3},
        {"winding_temp_c": 250.0, "inverter_temp_c": -50.0},
    ],
    "BsimFb": [
        {"dc_voltage_v": 598.2, "dc_current_a": 412.9, "bat_mode_fb": "run", "bat_fault": 0.0,
         "current_limited": 1.0, "power_limited": 0.0},
        {"dc_voltage_v": 0.0, "dc_current_a": -3000.0, "bat_mode_fb": "idle", "bat_fault": 1.0,
         "current_limited": 0.0, "power_limited": 1.0},
    ],
}


def _codec(name: str):
    return next(c for c in PROFILE.commands + PROFILE.feedback if c.name == name)


def test_every_message_of_the_dbc_has_round_trip_cases() -> None:
    db = cantools.database.load_file(str(DEFAULT_DBC_PATH))
    assert sorted(m.name for m in db.messages) == sorted(CASES)
    assert all(m.cycle_time == 10 for m in db.messages)  # GenMsgCycleTime, ms


@pytest.mark.parametrize("name,values", [(n, v) for n, vs in CASES.items() for v in vs])
def test_round_trip(name: str, values: dict) -> None:
    codec = _codec(name)
    assert set(values) == set(codec.logical_names)
    for counter in (0, 7, 15, 16, 33):
        data = codec.encode(values, counter)
        assert len(data) == 8
        decoded = codec.decode(data)
        assert decoded.checksum_ok is True
        assert decoded.counter == counter % 16
        for key, value in values.items():
            if isinstance(value, str):
                assert decoded.values[key] == value
            else:
                assert decoded.values[key] == pytest.approx(value, abs=1e-9)


def test_resolution_rounds_to_the_nearest_step() -> None:
    codec = _codec("DynoCmd")
    decoded = codec.decode(codec.encode({"cmd_speed_rpm": 1234.56, "dyno_mode": "run"}))
    assert decoded.values["cmd_speed_rpm"] == pytest.approx(1234.6)
    codec = _codec("BsimCmd")
    decoded = codec.decode(codec.encode({"cmd_bat_voltage_v": 600.0, "cmd_bat_resistance_ohm": 0.06004}))
    assert decoded.values["cmd_bat_resistance_ohm"] == pytest.approx(0.0600)


def test_crc8_sae_j1850_check_value_and_frame_checksum() -> None:
    assert crc8_sae_j1850(b"123456789") == 0x4B  # the catalogue check value of CRC-8/SAE-J1850
    assert xor8(b"\x01\x02\x04\x80") == 0x87
    codec = _codec("EdsCmd")
    data = codec.encode({"cmd_torque_nm": 100.0, "eds_mode": "run"}, 3)
    # torque 1000 raw = 0x0003E8 little-endian, mode 1 in byte 3, counter 3 in byte 6
    assert data[:7] == bytes([0xE8, 0x03, 0x00, 0x01, 0x00, 0x00, 0x03])
    assert data[7] == crc8_sae_j1850(data[:7] + b"\x00")


def test_a_flipped_bit_fails_the_checksum() -> None:
    codec = _codec("BsimFb")
    data = bytearray(codec.encode(CASES["BsimFb"][0], 5))
    data[2] ^= 0x10
    decoded = codec.decode(bytes(data))
    assert decoded.checksum_ok is False
    assert decoded.checksum_rx != decoded.checksum_calc


def test_out_of_range_command_is_an_error_and_feedback_saturates() -> None:
    with pytest.raises(BenchError, match=r"DynoCmd.DynoCmd_SpeedSetpoint: cmd_speed_rpm = 25000"):
        _codec("DynoCmd").encode({"cmd_speed_rpm": 25000.0})
    codec = _codec("EdsTemp")
    decoded = codec.decode(codec.encode({"winding_temp_c": 400.0, "inverter_temp_c": 20.0}, clip=True))
    assert decoded.values["winding_temp_c"] == pytest.approx(250.0)


def test_decode_dbc_names_every_signal_with_choices() -> None:
    codec = _codec("DynoCmd")
    signals = codec.decode_dbc(codec.encode({"cmd_speed_rpm": 10.0, "dyno_mode": "ramp_down"}, 2))
    assert signals["DynoCmd_Mode"] == "RampDown"
    assert signals["DynoCmd_AliveCounter"] == 2
    assert signals["DynoCmd_SpeedSetpoint"] == pytest.approx(10.0)


def _reference_frame(codec, values: dict, counter: int) -> bytes:
    """The frame as cantools encodes it with every value scaled by cantools, the checksum
    computed over the frame encoded with checksum 0 and the frame encoded again with it."""
    data = {s.name: 0.0 if s.minimum is None else min(max(0.0, s.minimum), s.maximum or 0.0)
            for s in codec.message.signals}
    for m in codec.maps:
        if m.logical in values:
            v = values[m.logical]
            data[m.signal] = dict(m.states)[v] if m.states else (float(v) - m.offset) / m.factor
    data[codec.alive_signal] = counter % codec.alive_modulo
    data[codec.checksum_signal] = 0
    zeroed = codec.message.encode(data, strict=False)
    data[codec.checksum_signal] = crc8_sae_j1850(zeroed)
    return codec.message.encode(data, strict=False)


def test_frames_are_cantools_frames_whether_packed_or_kept() -> None:
    """The codec packs raw values and ORs in the checksum's own frame, and keeps the frames it
    packed: every frame equals the one cantools encodes from the scaled values, twice over."""
    rng = random.Random(7)
    for codec in PROFILE.commands + PROFILE.feedback:
        for _ in range(300):
            values = {}
            for m in codec.maps:
                if m.states:
                    values[m.logical] = rng.choice([s for s, _ in m.states])
                else:
                    sig = codec.message.get_signal_by_name(m.signal)
                    lo, hi = sig.minimum * m.factor + m.offset, sig.maximum * m.factor + m.offset
                    values[m.logical] = rng.choice([lo, hi, 0.0, -0.0, round(rng.uniform(lo, hi), 1),
                                                    rng.uniform(lo, hi)])
            counter = rng.randrange(64)
            expected = _reference_frame(codec, values, counter)
            assert codec.encode(values, counter) == expected, (codec.name, values, counter)
            assert codec.encode(values, counter) == expected  # kept
            decoded = codec.decode(expected)
            decoded.values.clear()  # a caller's change does not reach the kept decode
            assert codec.decode(expected).values == codec.decode(bytes(bytearray(expected))).values != {}


def test_a_frame_copies_as_a_message_does() -> None:
    """The virtual bus deep-copies every frame it carries: a Frame's copy is the message's."""
    fields = dict(arbitration_id=0x110, is_extended_id=False, data=b"\x01\x02\x03", timestamp=12.5,
                  is_rx=False, channel="lab")
    frame, message = Frame(**fields), can.Message(**fields)
    a, b = copy.deepcopy(frame), copy.deepcopy(message)
    assert type(a) is can.Message and a.equals(b, timestamp_delta=None) and a.channel == b.channel
    assert all(getattr(a, slot) == getattr(b, slot) for slot in can.Message.__slots__ if slot != "__weakref__")
    assert a.data is not frame.data
