"""Latency identification: the fit on known data, and on both simulated plants."""

import math
from dataclasses import replace

import numpy as np
import pytest

from edtest.bench.sim import SimBench
from edtest.control.identify import fit_delay, yaml_lines
from edtest.control.preview import implied_latency_s
from edtest.params import REALISTIC_PLANT, TestSetup
from edtest.run.identify import identify_latency


def test_fit_recovers_a_known_delay_gain_and_offset():
    rng = np.random.default_rng(3)
    dt = 0.01
    t = np.arange(0, 200, dt)
    u = np.cumsum(rng.normal(size=t.size))  # a random walk: rich, slow excitation
    u = np.convolve(u, np.ones(50) / 50, mode="same")
    true_d = 0.0537
    y = 0.9 * np.interp(t - true_d, t, u) + 3.0 + rng.normal(0, 0.05, t.size)
    fit = fit_delay(t, u, y, dt)
    assert fit.delay_s == pytest.approx(true_d, abs=1e-3)
    assert fit.latency_s == pytest.approx(true_d - dt / 2, abs=1e-3)
    assert fit.gain == pytest.approx(0.9, rel=0.01) and fit.offset == pytest.approx(3.0, abs=0.2)
    assert 0.0 < fit.uncertainty_s < 2e-3
    assert abs(fit.delay_s - true_d) < 4 * fit.uncertainty_s


def test_fit_without_excitation_gives_no_uncertainty():
    t = np.arange(0, 10, 0.01)
    fit = fit_delay(t, np.ones_like(t), np.ones_like(t), 0.01)
    assert math.isnan(fit.uncertainty_s)


def test_identification_on_the_ideal_plant_finds_the_implied_speed_latency():
    setup = TestSetup()
    with SimBench(setup) as bench:
        ident, stop, _ = identify_latency(setup, bench)
    assert stop is None
    speed_l, _ = implied_latency_s(setup.eds, setup.dyno, setup.delays)
    assert ident.speed.latency_s == pytest.approx(speed_l, abs=0.002)
    assert ident.speed.uncertainty_s < 0.002
    lines = yaml_lines(ident.speed, ident.torque)
    assert lines[0] == "control:" and lines[1].startswith("  speed_latency_s: 0.07")


def test_identification_on_the_realistic_plant_is_not_the_hand_computed_figure():
    setup = replace(TestSetup(), bench_plant=REALISTIC_PLANT)
    with SimBench(setup) as bench:
        ident, _, _ = identify_latency(setup, bench)
    speed_l, _ = implied_latency_s(setup.eds, setup.dyno, setup.delays)
    # the PI loop, the shaft, the encoder gate and the filters: not the first-order figure
    assert abs(ident.speed.latency_s - speed_l) > 0.01
    assert 0.02 < ident.speed.latency_s < 0.15 and 0.02 < ident.torque.latency_s < 0.15
    assert ident.speed.uncertainty_s < 0.005 and ident.torque.uncertainty_s < 0.005
    # 30 ms more set-point filter in the dyno drive is measured as ~30 ms more latency
    slow = replace(setup, bench_plant=replace(REALISTIC_PLANT, drive=replace(
        REALISTIC_PLANT.drive, setpoint_filter_s=0.040)))
    with SimBench(slow) as bench:
        ident_slow, _, _ = identify_latency(slow, bench)
    assert ident_slow.speed.latency_s - ident.speed.latency_s == pytest.approx(0.030, abs=0.008)
