"""Peak temperatures, currents, voltages and powers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.metrics.limits import peaks, within


def test_peaks_by_hand():
    current = np.array([0.0, 250.0, 410.5, -120.0, -333.0, 10.0])
    voltage = np.array([640.0, 625.0, 612.0, 650.0, 661.5, 639.0])
    rec = make_record(
        6,
        dc_current_a=current,
        dc_voltage_v=voltage,
        dc_power_w=current * voltage,
        winding_temp_c=[40.0, 41.0, 95.5, 60.0, 60.0, 59.0],
        inverter_temp_c=[40.0, 70.25, 50.0, 50.0, 50.0, 50.0],
        meas_speed_rpm=[0.0, 1000.0, 3000.0, 3000.0, 2000.0, 10.0],
        meas_torque_nm=[0.0, 2000.0, 700.0, -500.0, -900.0, 1.0],
    )
    p = peaks(rec)
    assert p.winding_temp_c == 95.5 and p.inverter_temp_c == 70.25
    assert p.discharge_current_a == 410.5 and p.charge_current_a == 333.0
    assert p.min_dc_voltage_v == 612.0 and p.max_dc_voltage_v == 661.5
    assert p.discharge_power_kw == pytest.approx(410.5 * 612.0 / 1000.0)
    assert p.regen_power_kw == pytest.approx(333.0 * 661.5 / 1000.0)
    assert p.mech_power_kw == pytest.approx(700.0 * 3000.0 * 2 * math.pi / 60.0 / 1000.0)
    assert (p.max_speed_rpm, p.max_torque_nm, p.min_torque_nm) == (3000.0, 2000.0, -900.0)


def test_a_run_without_regeneration_has_zero_charge_current():
    p = peaks(make_record(4, dc_current_a=[1.0, 2.0, 3.0, 4.0]))
    assert p.charge_current_a == 0.0 and p.regen_power_kw == 0.0


def test_empty_record_gives_nan_peaks():
    assert math.isnan(peaks(make_record(0)).winding_temp_c)


def test_within():
    assert within(5.0, 0.0, 5.0) and within(5.0, high=6.0) and not within(5.0, low=5.1)
    assert not within(math.nan, 0.0, 1.0)


def test_a_nan_current_or_power_is_a_nan_peak_never_zero():
    # max(0.0, nan) is 0.0 in Python: a NaN peak would have passed every current limit
    nan = math.nan
    p = peaks(make_record(3, dc_current_a=[1.0, nan, 3.0], dc_power_w=[1.0, nan, 3.0],
                          meas_torque_nm=[1.0, nan, 1.0], meas_speed_rpm=[1.0, 1.0, 1.0]))
    assert math.isnan(p.discharge_current_a) and math.isnan(p.charge_current_a)
    assert math.isnan(p.discharge_power_kw) and math.isnan(p.regen_power_kw)
    assert math.isnan(p.mech_power_kw)

