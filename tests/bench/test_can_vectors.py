"""docs/can.md F6: the test-vector frames of the specification are what edtest's codec sends,
and their checksums are what an independent bit-by-bit CRC-8 SAE J1850 computes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from spec_devices import (
    crc8_j1850,  # the second device set's own CRC (tests/bench on the path)
)

from edtest.bench.codec import crc8_sae_j1850
from edtest.bench.profile import load_profile

DOC = Path(__file__).resolve().parents[2] / "docs" / "can.md"
ROW = re.compile(r"^\| `(\w+)` \| (.+), counter (\d+) \| `([0-9A-F ]{23})` \| `0x([0-9A-F]{2})` \|$")


def _vectors() -> list[tuple[str, dict, int, bytes, int]]:
    out = []
    for line in DOC.read_text(encoding="utf-8").splitlines():
        m = ROW.match(line)
        if m:
            values = {}
            for item in m.group(2).split(", "):
                key, value = item.split("=")
                try:
                    values[key] = float(value)
                except ValueError:
                    values[key] = value
            out.append((m.group(1), values, int(m.group(3)), bytes.fromhex(m.group(4)), int(m.group(5), 16)))
    return out


VECTORS = _vectors()


def test_every_message_of_the_dbc_has_a_vector() -> None:
    profile = load_profile()
    assert {v[0] for v in VECTORS} == {c.name for c in profile.commands + profile.feedback}


def test_the_crc_check_value() -> None:
    assert crc8_sae_j1850(b"123456789") == crc8_j1850(b"123456789") == 0x4B


@pytest.mark.parametrize("name,values,counter,frame,crc", VECTORS, ids=[v[0] for v in VECTORS])
def test_vector(name: str, values: dict, counter: int, frame: bytes, crc: int) -> None:
    profile = load_profile()
    codec = next(c for c in profile.commands + profile.feedback if c.name == name)
    assert codec.encode(values, counter) == frame
    assert frame[7] == crc == crc8_j1850(frame[:7] + b"\0")
    decoded = codec.decode(frame)
    assert decoded.checksum_ok and decoded.counter == counter
    for key, value in values.items():
        assert decoded.values[key] == (pytest.approx(value) if isinstance(value, float) else value)
    corrupt = bytes([frame[0] ^ 0x01]) + frame[1:]
    assert codec.decode(corrupt).checksum_ok is False
