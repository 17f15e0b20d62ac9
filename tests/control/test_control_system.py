"""The control system's step: SOC from U*I, battery simulator state, commands, record row, stops."""

from dataclasses import replace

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
    MEAS_SPEED_RPM,
    MEAS_TORQUE_NM,
    N_MEAS,
)
from edtest.control.preview import D_CYCLE_TIME_S, D_SPEED_KMH, D_SPEED_RPM, D_TORQUE_NM, N_DEMAND
from edtest.control.system import CS, control_step, make_control
from edtest.params import BatteryParams, ControlParams, Limits, TestSetup, Termination
from edtest.record import StopCode
from edtest.signals import CHANNEL_INDEX, N_CHANNELS

E_A = 200_000.0 * 3600.0


def block():
    b = np.zeros((20, N_DEMAND))
    b[:, D_CYCLE_TIME_S] = np.arange(20) * 0.01
    b[:, D_SPEED_KMH] = 30.0
    b[:, D_SPEED_RPM] = 1034.7
    b[:, D_TORQUE_NM] = 500.0
    return b


def measured(u=600.0, i=100.0, speed=1000.0, torque=480.0):
    m = np.zeros(N_MEAS)
    m[MEAS_DC_VOLTAGE_V], m[MEAS_DC_CURRENT_A] = u, i
    m[MEAS_SPEED_RPM], m[MEAS_TORQUE_NM] = speed, torque
    return m


def step(setup, meas, k=3):
    c = make_control(setup)
    c.state[CS.SOC] = setup.battery.initial_soc
    row = np.zeros(N_CHANNELS)
    code = control_step(k, block(), c.model, c.state, meas, c.cmd, row)
    return code, c, row


def test_one_step_by_hand():
    setup = replace(TestSetup(), control=ControlParams(mode="none"))
    code, c, row = step(setup, measured())
    assert code == 0
    soc = 1.0 - 600.0 * 100.0 * 0.01 / E_A
    assert c.soc == soc
    # OCV between 95 % (652.8 V) and 100 % (672 V); charge limit tapered near full
    assert c.cmd[CMD_BAT_VOLTAGE_V] == pytest.approx(652.8 + (soc - 0.95) / 0.05 * 19.2)
    assert c.cmd[CMD_BAT_RESISTANCE_OHM] == 0.06
    assert c.cmd[CMD_BAT_MAX_DISCHARGE_A] == 600.0
    assert c.cmd[CMD_BAT_MAX_CHARGE_A] == pytest.approx(400.0 * (1.0 - soc) / 0.05)
    assert (c.cmd[CMD_SPEED_RPM], c.cmd[CMD_TORQUE_NM], c.cmd[CMD_ENABLE]) == (1034.7, 500.0, 1.0)
    r = {name: row[i] for name, i in CHANNEL_INDEX.items()}
    assert r["time_s"] == 0.0 and r["cycle_time_s"] == 0.03 and r["soc"] == soc
    assert r["dc_power_w"] == 60_000.0 and r["meas_speed_rpm"] == 1000.0
    assert r["meas_speed_kmh"] == pytest.approx(0.377 * 1000.0 * 0.5 / 6.5, rel=1e-3)
    assert c.step == 1


def test_time_is_exact_from_the_step_count():
    c = make_control(TestSetup())
    c.state[CS.STEP] = 4_000_000
    row = np.zeros(N_CHANNELS)
    control_step(0, block(), c.model, c.state, measured(i=0.0), c.cmd, row)
    assert row[CHANNEL_INDEX["time_s"]] == 40_000.0


def test_soc_threshold_stops_after_recording():
    setup = replace(TestSetup(), battery=BatteryParams(initial_soc=0.2 + 1e-7))
    code, c, row = step(setup, measured(i=300.0))
    assert code == int(StopCode.SOC_THRESHOLD)
    assert row[CHANNEL_INDEX["soc"]] < 0.2
    assert c.cmd[CMD_ENABLE] == 1.0  # a normal end: no safe-state command


def test_time_limit():
    setup = replace(TestSetup(), termination=Termination(max_time_s=0.01))
    assert step(setup, measured())[0] == int(StopCode.MAX_TIME)


def test_limit_stop_sends_the_safe_command():
    setup = replace(TestSetup(), limits=Limits(max_speed_rpm=900.0))
    code, c, row = step(setup, measured())
    assert code == int(StopCode.LIMIT_SPEED)
    assert (c.cmd[CMD_SPEED_RPM], c.cmd[CMD_TORQUE_NM], c.cmd[CMD_ENABLE]) == (0.0, 0.0, 0.0)
    assert (c.state[CS.STOP_VALUE], c.state[CS.STOP_LIMIT]) == (1000.0, 900.0)  # value and limit for the message
