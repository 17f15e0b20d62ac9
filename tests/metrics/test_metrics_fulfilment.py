"""Demand fulfilment: the time and energy share where the EDS did not deliver the demand."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.metrics import fulfilment as fm
from edtest.vectors import STATUS_CURRENT_LIMITED, STATUS_TORQUE_LIMITED

DT = 0.01


def numbers(f: fm.Fulfilment) -> dict[str, float]:
    return {k: v for k, v in asdict(f).items() if k != "reason"}


def _signals():
    """1000 samples at 1000 N*m and 1000 rpm: a 0.8 s gap of 200 N*m (a lasting deviation),
    a 0.2 s one (a transient), 0.3 s torque-limited 100 N*m short, 0.1 s of refused regen."""
    n = 1000
    demand = np.full(n, 1000.0)
    speed = np.full(n, 1000.0)
    meas = demand.copy()
    status = np.zeros(n)
    meas[100:180] -= 200.0  # 0.8 s > 0.5 s window: unfulfilled
    meas[300:320] -= 200.0  # 0.2 s: a transient, not counted
    meas[500:530] -= 100.0
    status[500:530] = STATUS_TORQUE_LIMITED  # limited and short: unfulfilled
    demand[700:710] = -500.0
    meas[700:710] = 0.0
    status[700:710] = STATUS_CURRENT_LIMITED | STATUS_TORQUE_LIMITED  # the source refused regen
    return demand, speed, meas, status


def test_fulfilment_counts_lasting_gaps_and_limits_not_transients_or_refused_regen():
    f = fm.fulfilment(*_signals(), DT)
    assert f.deviation_s == pytest.approx(0.8)
    assert f.torque_limited_s == pytest.approx(0.3)
    assert f.unfulfilled_s == pytest.approx(1.1)
    assert f.regen_refused_s == pytest.approx(0.1)
    # demanded power 1000 N*m x 1000 rpm everywhere but the 10 regen samples (500 N*m)
    assert f.energy_pct == pytest.approx(100.0 * 110 / (990 + 10 * 0.5))


def test_blocks_give_the_one_pass(monkeypatch):
    whole = fm.fulfilment(*_signals(), DT)
    monkeypatch.setattr(fm, "BLOCK_ROWS", 128)  # the 0.8 s gap (rows 100-179) crosses a block
    # the same figures; the energy's sums are added block by block (the last bit may differ)
    assert numbers(fm.fulfilment(*_signals(), DT)) == pytest.approx(numbers(whole), rel=1e-12)


def test_a_record_is_read_in_blocks(monkeypatch):
    demand, speed, meas, status = _signals()
    rec = make_record(demand.size, DT, demand_torque_nm=demand, demand_speed_rpm=speed,
                      meas_torque_nm=meas, status_bits=status)
    monkeypatch.setattr(fm, "BLOCK_ROWS", 300)
    assert numbers(fm.fulfilment_of(rec)) == pytest.approx(
        numbers(fm.fulfilment(demand, speed, meas, status, DT)), rel=1e-12)
