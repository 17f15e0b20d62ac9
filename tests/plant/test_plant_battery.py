"""Battery model and battery simulator: hand-computed single steps."""

import math

import numpy as np
import pytest

from edtest.vectors import STATUS_CURRENT_LIMITED, STATUS_POWER_LIMITED
from edtest.params import BatteryParams
from edtest.plant.battery import (
    battery_sim_step,
    source_step,
    charge_limit_a,
    current_for_power,
    interp_table,
    ocv_v,
    soc_step,
)

SOC = np.asarray(BatteryParams().ocv_soc)
OCV = np.asarray(BatteryParams().ocv_v)


def test_current_for_a_power_request_and_voltage_sag():
    # 200 kW from 620 V behind 60 mOhm: disc = 620^2 - 4*0.06*2e5 = 336400 = 580^2
    current, status = current_for_power(620.0, 0.06, 200_000.0)
    assert current == pytest.approx((620.0 - 580.0) / 0.12, rel=1e-12)  # 333.33 A
    assert status == 0
    current, voltage, status = battery_sim_step(620.0, 0.06, 600.0, 400.0, 200_000.0)
    assert voltage == pytest.approx(600.0, rel=1e-12)  # 620 - 333.33 * 0.06
    assert voltage * current == pytest.approx(200_000.0, rel=1e-12)
    assert status == 0


def test_charge_raises_the_voltage():
    current, voltage, status = battery_sim_step(620.0, 0.06, 600.0, 400.0, -100_000.0)
    # I = 2P / (OCV + sqrt(OCV^2 - 4RP)), P = -1e5: sqrt(384400 + 24000) = 639.0618...
    assert current == pytest.approx(-200_000.0 / (620.0 + math.sqrt(408_400.0)), rel=1e-12)
    assert voltage == pytest.approx(620.0 - current * 0.06, rel=1e-12)
    assert voltage > 620.0 and status == 0


def test_zero_resistance_gives_p_over_ocv():
    current, status = current_for_power(600.0, 0.0, 60_000.0)
    assert current == 100.0 and status == 0


def test_beyond_the_maximum_power_point_is_reported():
    # P_max = OCV^2 / (4 R) = 600^2 / 0.24 = 1.5 MW; ask 2 MW
    current, status = current_for_power(600.0, 0.06, 2.0e6)
    assert current == pytest.approx(5000.0)
    assert status == STATUS_POWER_LIMITED


def test_discharge_limit_clips_and_reports():
    # 500 kW at 620 V / 60 mOhm needs 881.7 A > 600 A
    current, voltage, status = battery_sim_step(620.0, 0.06, 600.0, 400.0, 500_000.0)
    assert current == 600.0
    assert voltage == pytest.approx(620.0 - 600.0 * 0.06)  # 584 V
    assert status == STATUS_CURRENT_LIMITED


def test_charge_limit_clips_and_reports():
    # -300 kW needs -463.1 A, beyond the 400 A charge limit
    current, voltage, status = battery_sim_step(620.0, 0.06, 600.0, 400.0, -300_000.0)
    assert current == -400.0
    assert voltage == pytest.approx(644.0)
    assert status == STATUS_CURRENT_LIMITED


def test_the_inverter_derates_to_what_a_clipping_source_delivers():
    # 500 kW asked, 600 A x 584 V = 350.4 kW delivered: torque and shaft power scale by 0.7008
    current, voltage, status, scale, dc_w = source_step(620.0, 0.06, 600.0, 400.0, 500_000.0)
    assert (current, status) == (600.0, STATUS_CURRENT_LIMITED)
    assert dc_w == pytest.approx(600.0 * 584.0) and scale == pytest.approx(350_400.0 / 500_000.0)
    # nothing clipped: everything as asked
    assert source_step(620.0, 0.06, 600.0, 400.0, 100_000.0)[2:] == (0, 1.0, 100_000.0)


def test_ocv_table_points_midpoints_and_clamping():
    assert ocv_v(0.5, SOC, OCV) == 633.6
    assert ocv_v(0.25, SOC, OCV) == pytest.approx((624.0 + 628.8) / 2)
    assert ocv_v(0.975, SOC, OCV) == pytest.approx((652.8 + 672.0) / 2)
    assert ocv_v(-0.1, SOC, OCV) == 537.6
    assert ocv_v(1.2, SOC, OCV) == 672.0
    assert interp_table(2.5, np.array([1.0, 2.0, 4.0]), np.array([10.0, 20.0, 0.0])) == 15.0


def test_soc_step_by_energy():
    # 600 V * 100 A * 1 s = 60 kJ out of 200 kWh = 720 MJ
    assert soc_step(0.8, 600.0, 100.0, 1.0, 200_000.0 * 3600.0) == pytest.approx(
        0.8 - 60_000.0 / 7.2e8, rel=1e-15)
    assert soc_step(0.8, 640.0, -50.0, 1.0, 7.2e8) > 0.8  # charge raises it


def test_soc_integration_conserves_energy():
    rng = np.random.default_rng(7)
    u = rng.uniform(580.0, 660.0, 10_000)
    i = rng.uniform(-300.0, 400.0, 10_000)
    dt, e_a = 0.01, 200_000.0 * 3600.0
    soc = 0.9
    for uk, ik in zip(u, i):
        soc = soc_step(soc, uk, ik, dt, e_a)
    assert np.sum(u * i) * dt == pytest.approx(e_a * (0.9 - soc), rel=1e-9)


def test_charge_limit_tapers_to_zero_at_full():
    assert charge_limit_a(0.90, 400.0, 0.95) == 400.0
    assert charge_limit_a(0.975, 400.0, 0.95) == pytest.approx(200.0)
    assert charge_limit_a(1.0, 400.0, 0.95) == 0.0
