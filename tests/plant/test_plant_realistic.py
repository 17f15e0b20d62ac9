"""The realistic plant through plant_step: what a real bench does that the ideal one does not."""

from dataclasses import replace

import numpy as np
import pytest

from edtest.vectors import (
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_SPEED_RPM,
    MEAS_TORQUE_NM,
    N_MEAS,
)
from edtest.control.system import make_control
from edtest.params import REALISTIC_PLANT, BenchDelays, TestSetup
from edtest.plant.plant import X, make_plant, plant_step
from edtest.plant.shaft import torsional_frequency_hz

NO_DELAY = BenchDelays(0.0, 0.0, 0.0)


def plant(model="realistic", dt=0.01, **changes):
    s = TestSetup()
    bp = replace(REALISTIC_PLANT, model=model, **changes)
    cmd = make_control(s).prepared_command()
    return make_plant(s.eds, s.dyno, NO_DELAY, dt, cmd, bp), cmd


def hold(m, st, cmd, seconds, dt=0.01, keep=None):
    meas = np.zeros(N_MEAS)
    rows = []
    for _ in range(int(round(seconds / dt))):
        plant_step(m, st, cmd, 0.0, 0.0, dt, meas)
        rows.append(meas.copy() if keep is None else keep(st))
    return np.asarray(rows)


def test_zero_torque_at_speed_draws_dc_power_and_the_flange_reads_the_drag():
    m, cmd = plant()
    st = m[1]
    cmd = cmd.copy()
    cmd[CMD_ENABLE], cmd[CMD_SPEED_RPM], cmd[CMD_TORQUE_NM] = 1.0, 2000.0, 0.0
    rows = hold(m[0], st, cmd, 8.0)
    last = rows[-200:]
    p_dc = (last[:, MEAS_DC_VOLTAGE_V] * last[:, MEAS_DC_CURRENT_A]).mean()
    assert p_dc > 500.0  # inverter idle + field-weakening current at 2000 rpm
    assert -20.0 < last[:, MEAS_TORQUE_NM].mean() < -5.0  # the drag, supplied by the dyno
    assert last[:, MEAS_SPEED_RPM].mean() == pytest.approx(2000.0, abs=1.5)
    ideal, _ = plant("ideal")
    rows_i = hold(ideal[0], ideal[1], cmd, 8.0)
    assert abs((rows_i[-200:, MEAS_DC_VOLTAGE_V] * rows_i[-200:, MEAS_DC_CURRENT_A]).mean()) < 1.0


def test_measured_speed_is_quantised_and_noisy():
    m, cmd = plant()
    cmd = cmd.copy()
    cmd[CMD_ENABLE], cmd[CMD_SPEED_RPM] = 1.0, 1000.0
    speed = hold(m[0], m[1], cmd, 6.0)[-300:, MEAS_SPEED_RPM]
    assert 0.3 < speed.std() < 2.0  # 1.46 rpm counts + 0.5 rpm noise
    quiet, _ = plant(sensors=replace(REALISTIC_PLANT.sensors, speed_noise_rpm=0.0))
    q = hold(quiet[0], quiet[1], cmd, 6.0)[-300:, MEAS_SPEED_RPM]
    quantum = 60.0 / (4 * 1024 * 0.010)
    assert np.allclose(q / quantum, np.round(q / quantum), atol=1e-6)


def test_torque_step_rings_the_torsional_mode_in_the_shaft():
    dt = 0.001  # tick the plant at its sub-step to see the coupling torque itself
    m, cmd = plant(dt=dt, eds=replace(REALISTIC_PLANT.eds, ripple_a_pct=0.0, ripple_b_pct=0.0))
    cmd = cmd.copy()
    cmd[CMD_ENABLE], cmd[CMD_SPEED_RPM] = 1.0, 500.0
    hold(m[0], m[1], cmd, 3.0, dt)
    cmd[CMD_TORQUE_NM] = 1000.0
    tc = hold(m[0], m[1], cmd, 1.0, dt, keep=lambda st: st.x[X.SHAFT_TORQUE_NM])
    ripple = tc - np.convolve(tc, np.ones(51) / 51, mode="same")
    spec = np.abs(np.fft.rfft(ripple[100:900] * np.hanning(800)))
    freq = np.fft.rfftfreq(800, dt)
    band = (freq > 15.0) & (freq < 150.0)  # above the speed loop's own response
    peak = freq[band][np.argmax(spec[band])]
    f0 = torsional_frequency_hz(50_000.0, 1.2, 2.5)
    assert peak == pytest.approx(f0, rel=0.1)


def test_ripple_grows_with_its_amplitude_in_the_plan():
    def ripple_rms(pct):
        m, cmd = plant(eds=replace(REALISTIC_PLANT.eds, ripple_a_pct=pct, ripple_b_pct=0.0),
                       sensors=replace(REALISTIC_PLANT.sensors, torque_noise_nm=0.0))
        cmd = cmd.copy()
        cmd[CMD_ENABLE], cmd[CMD_SPEED_RPM], cmd[CMD_TORQUE_NM] = 1.0, 60.0, 1500.0
        t = hold(m[0], m[1], cmd, 6.0)[-300:, MEAS_TORQUE_NM]
        return t.std()
    low, high = ripple_rms(0.0), ripple_rms(10.0)
    assert low < 2.0 and high > 10.0 * max(low, 0.5)
