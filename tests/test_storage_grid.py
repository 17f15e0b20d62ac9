"""The run folder's storage grid: below the bench's DBC step, so every value read from CAN comes
back by rounding to the step; a lab DBC with a finer step gets a finer grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from edtest.bench.factory import open_virtual_bench
from edtest.bench.profile import load_profile
from edtest.params import TestSetup
from edtest.run.stream import stored
from edtest.signals import (
    CHANNEL_INDEX,
    CHANNELS,
    DBC_STEP,
    QUANTA,
    grid_below,
    grid_meta,
    quanta_of,
    storage_quanta,
)

PROFILE = Path(load_profile().path)


@pytest.mark.parametrize("step, grid", [(0.1, 2.0**-4), (0.01, 2.0**-7), (0.125, 2.0**-4),
                                        (1.0, 0.5), (0.5, 0.25), (2.0, 1.0)])
def test_the_grid_is_the_largest_power_of_two_below_the_step(step, grid):
    assert grid_below(step) == grid
    assert grid < step <= 2 * grid


@pytest.mark.parametrize("step", [0.1, 0.01, 0.05, 1.0])
def test_every_value_on_the_dbc_step_comes_back_from_the_stored_one(step):
    quanta = storage_quanta(step)
    for name, top in (("meas_speed_rpm", 6000.0), ("meas_torque_nm", 5000.0),
                      ("dc_voltage_v", 1000.0), ("winding_temp_c", 250.0)):
        col = CHANNEL_INDEX[name]
        k = np.arange(-round(top / step), round(top / step) + 1)
        sent = k * step  # what a device sends, decoded from its raw value
        kept = stored(sent, col, np.dtype(np.float32), quanta).astype(np.float64)
        assert np.array_equal(np.round(kept / step), k), name  # rounded to the step: exact
        assert np.abs(kept - sent).max() < step / 2
        assert len(np.unique(kept)) == len(k)  # no two values the bus carried become one


def test_a_grid_as_coarse_as_the_step_would_lose_values():
    """The property the grid keeps is a real one: on a grid of the step itself (not below it)
    values half a step apart are merged."""
    col = CHANNEL_INDEX["meas_speed_rpm"]
    sent = np.arange(0, 2000) * 0.0625
    coarse = stored(sent, col, np.dtype(np.float32), tuple(0.125 if q else 0.0 for q in QUANTA))
    assert len(np.unique(coarse)) < len(sent)


def test_the_shipped_dbc_step_is_the_one_the_defaults_assume():
    assert load_profile().recorded_step() == DBC_STEP
    assert QUANTA == storage_quanta(DBC_STEP)
    assert QUANTA[CHANNEL_INDEX["meas_speed_rpm"]] == 2.0**-4
    assert QUANTA[CHANNEL_INDEX["meas_speed_kmh"]] == 2.0**-10
    assert QUANTA[CHANNEL_INDEX["dc_power_w"]] == 1.0
    assert QUANTA[CHANNEL_INDEX["soc"]] == QUANTA[CHANNEL_INDEX["time_s"]] == 0.0


def _lab_profile(tmp_path: Path) -> Path:
    """The shipped profile with the flange speed sent in 0.01 rpm (a DBC scale of 0.1, the
    profile's factor 0.1)."""
    text = PROFILE.read_text(encoding="utf-8")
    text = text.replace("meas_speed_rpm: DynoFb_Speed ",
                        "meas_speed_rpm: {signal: DynoFb_Speed, factor: 0.1} ")
    assert "factor: 0.1}" in text
    dbc = tmp_path / "edtest_bench.dbc"
    dbc.write_bytes((PROFILE.parent / "edtest_bench.dbc").read_bytes())
    path = tmp_path / "lab_profile.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_lab_dbc_with_a_finer_step_gets_a_finer_grid(tmp_path):
    profile = load_profile(_lab_profile(tmp_path))
    assert profile.recorded_step() == pytest.approx(0.01)
    bench = open_virtual_bench(TestSetup(), profile=profile, log_dir=tmp_path)
    try:
        assert bench.identity.signal_step == pytest.approx(0.01)
    finally:
        bench.close()
    quanta = storage_quanta(bench.identity.signal_step)
    assert quanta[CHANNEL_INDEX["meas_speed_rpm"]] == 2.0**-7
    assert quanta_of({"storage_grid": grid_meta(quanta)}) == quanta  # through the run's meta
    assert quanta_of({}) == QUANTA  # a record that does not say: the shipped grid
    assert set(grid_meta(quanta)) == {c.name for c, q in zip(CHANNELS, quanta) if q}
