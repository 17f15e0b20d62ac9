"""The composed plant step: delays, torque t90, DC power through the map, limits, heat."""

import math

import numpy as np
import pytest

from edtest.vectors import (
    CMD_BAT_MAX_CHARGE_A,
    CMD_BAT_MAX_DISCHARGE_A,
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FEEDBACK_AGE_S,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    MEAS_TORQUE_NM,
    N_CMD,
    N_MEAS,
    STATUS_CURRENT_LIMITED,
    STATUS_TORQUE_LIMITED,
)
from edtest.params import BenchDelays, DynoParams, EdsParams
from edtest.plant.eds import map_efficiency
from edtest.plant.plant import X, make_plant, plant_step

DT = 0.01
RPM = 60.0 / (2.0 * math.pi)


def command(speed_rpm=0.0, torque_nm=0.0, enable=1.0, max_discharge_a=600.0):
    cmd = np.zeros(N_CMD)
    cmd[CMD_SPEED_RPM], cmd[CMD_TORQUE_NM], cmd[CMD_ENABLE] = speed_rpm, torque_nm, enable
    cmd[CMD_BAT_VOLTAGE_V], cmd[CMD_BAT_RESISTANCE_OHM] = 630.0, 0.06
    cmd[CMD_BAT_MAX_DISCHARGE_A], cmd[CMD_BAT_MAX_CHARGE_A] = max_discharge_a, 400.0
    return cmd


def plant(delays=BenchDelays(0.0, 0.0, 0.0), eds=EdsParams(), dyno=DynoParams(), before=None):
    return make_plant(eds, dyno, delays, DT, command(enable=0.0) if before is None else before)


def run(model, state, cmd, n):
    meas = np.zeros(N_MEAS)
    rows = []
    for _ in range(n):
        plant_step(model, state, cmd, 0.0, 0.0, DT, meas)
        rows.append(meas.copy())
    return np.array(rows)


def test_rest_state_measures_the_battery_set_point():
    model, state = plant()
    rows = run(model, state, command(enable=0.0), 3)
    assert rows[-1, MEAS_DC_VOLTAGE_V] == 630.0 and rows[-1, MEAS_DC_CURRENT_A] == 0.0
    assert rows[-1, MEAS_SPEED_RPM] == 0.0


def test_torque_step_t90_equals_the_setting_within_one_step():
    model, state = plant()
    state.x[X.SPEED_RADPS] = 1000.0 / RPM  # the dyno holds 1000 rpm
    rows = run(model, state, command(1000.0, 1000.0), 30)
    first = int(np.argmax(rows[:, MEAS_TORQUE_NM] >= 900.0))
    assert abs((first + 1) * DT - 0.060) <= DT
    assert rows[-1, MEAS_TORQUE_NM] == pytest.approx(1000.0, rel=1e-4)


def test_command_and_measurement_delays():
    model, state = plant(BenchDelays(0.020, 0.010, 0.0), before=command(1000.0, 0.0))
    state.x[X.SPEED_RADPS] = 1000.0 / RPM
    rows = run(model, state, command(1000.0, 1000.0), 6)
    # command sent at tick 0 acts from tick 2 (20 ms), seen 1 tick later (10 ms)
    assert list(rows[:3, MEAS_TORQUE_NM]) == [0.0, 0.0, 0.0]
    tau = 0.060 / math.log(10.0)
    assert rows[3, MEAS_TORQUE_NM] == pytest.approx(1000.0 * (1.0 - math.exp(-DT / tau)))
    assert rows[0, MEAS_FEEDBACK_AGE_S] == pytest.approx(0.010)


def test_dc_power_through_the_map_and_voltage_sag():
    model, state = plant()
    state.x[X.SPEED_RADPS] = 1500.0 / RPM
    state.x[X.TORQUE_NM] = 800.0
    meas = run(model, state, command(1500.0, 800.0), 1)[-1]
    p_mech = state.x[X.MECH_POWER_W]
    assert p_mech == pytest.approx(800.0 * 1500.0 / RPM)
    eta = map_efficiency(1500.0, 800.0, model.map_speed_rpm, model.map_torque_nm, model.map_eta)
    p_dc = p_mech / eta
    i = 2.0 * p_dc / (630.0 + math.sqrt(630.0**2 - 4.0 * 0.06 * p_dc))
    assert meas[MEAS_DC_CURRENT_A] == pytest.approx(i, rel=1e-9)
    assert meas[MEAS_DC_VOLTAGE_V] == pytest.approx(630.0 - 0.06 * i, rel=1e-12)


def test_battery_current_limit_derates_the_torque_and_is_reported():
    model, state = plant()
    state.x[X.SPEED_RADPS] = 1500.0 / RPM
    state.x[X.TORQUE_NM] = 800.0
    meas = run(model, state, command(1500.0, 800.0, max_discharge_a=100.0), 1)[-1]
    assert meas[MEAS_DC_CURRENT_A] == 100.0
    assert int(meas[MEAS_STATUS_BITS]) & STATUS_CURRENT_LIMITED
    eta = map_efficiency(1500.0, 800.0, model.map_speed_rpm, model.map_torque_nm, model.map_eta)
    # the shaft power is what 100 A at 624 V gives through eta
    assert state.x[X.MECH_POWER_W] == pytest.approx(100.0 * 624.0 * eta, rel=1e-9)


def test_torque_beyond_the_envelope_is_clipped_and_reported():
    model, state = plant()
    state.x[X.SPEED_RADPS] = 2000.0 / RPM
    meas = run(model, state, command(2000.0, 2500.0), 50)[-1]
    assert int(meas[MEAS_STATUS_BITS]) & STATUS_TORQUE_LIMITED
    assert meas[MEAS_TORQUE_NM] == pytest.approx(250_000.0 / (2000.0 / RPM), rel=1e-3)


def test_disable_brings_torque_and_speed_to_zero():
    model, state = plant()
    state.x[X.SPEED_RADPS] = 100.0
    state.x[X.TORQUE_NM] = 500.0
    meas = run(model, state, command(1000.0, 500.0, enable=0.0), 300)[-1]
    assert abs(meas[MEAS_TORQUE_NM]) < 1e-6 and abs(meas[MEAS_SPEED_RPM]) < 1e-6
