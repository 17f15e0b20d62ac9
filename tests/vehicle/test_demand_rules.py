"""Torque demand by both regen rules, the regen envelope and the friction-brake power."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from edtest.cycles import Cycle, load_cycle
from edtest.params import ConversionParams, EdsParams, VehicleParams
from edtest.vehicle import compute_demand

BUS = VehicleParams()
EDS = EdsParams()  # regen 2000 N*m / 200 kW, drive 2500 N*m / 250 kW / 3500 rpm
PAPER = ConversionParams(regen_rule="paper", regen_torque_nm=600.0)
PHYSICAL = ConversionParams(regen_rule="physical", regen_fade_speed_kmh=2.0)
OMEGA_36 = 130.0  # rad/s at 36 km/h (10 m/s, r 0.5 m, i0 6.5)


def three(v0: float, v1: float, dt_s: float = 1.0) -> Cycle:
    return Cycle("three", time_s=[0.0, dt_s, 2 * dt_s], speed_kmh=[v0, v1, v1])


def test_traction_torque_one_step() -> None:
    # 36 -> 37.8 km/h in 1 s: a = 0.5 m/s^2, F = 10557.4278 N, T = 0.5 F / (6.5*0.93)
    for rule in (PAPER, PHYSICAL):
        d = compute_demand(three(36.0, 37.8), BUS, rule, EDS)
        assert d.accel_mps2[0] == pytest.approx(0.5, rel=1e-12)
        assert d.force_n[0] == pytest.approx(10557.427804255, rel=1e-10)
        assert d.motor_torque_nm[0] == pytest.approx(873.236377523, rel=1e-10)
        assert d.motor_speed_rpm[0] == pytest.approx(1241.40855612, rel=1e-10)
        assert d.brake_power_w[0] == 0.0


def test_gentle_deceleration_that_needs_traction() -> None:
    # 36 -> 35.9 km/h in 1 s: a = -0.02778 m/s^2, F = 1333.7044 + 298.7234 - 495.8333 = 1136.5945 N
    physical = compute_demand(three(36.0, 35.9), BUS, PHYSICAL, EDS)
    assert physical.force_n[0] == pytest.approx(1136.59447092, rel=1e-10)
    assert physical.motor_torque_nm[0] == pytest.approx(94.0111224915, rel=1e-10)  # > 0: traction
    paper = compute_demand(three(36.0, 35.9), BUS, PAPER, EDS)
    assert paper.motor_torque_nm[0] == -600.0  # the paper calls every deceleration regen
    assert paper.brake_power_w[0] == 0.0


def test_last_sample_has_no_deceleration() -> None:
    cycle = Cycle("end", time_s=[0.0, 1.0], speed_kmh=[36.0, 32.4])
    d = compute_demand(cycle, BUS, PAPER, EDS)
    assert d.accel_mps2[1] == 0.0
    # last sample: cruise at 32.4 km/h: (1333.7044 + 241.9659) * 0.5 / 6.045
    assert d.motor_torque_nm[1] == pytest.approx(130.32840012, rel=1e-9)


def test_strong_deceleration_unlimited_regen() -> None:
    # 36 -> 32.4 km/h in 1 s: a = -1, F = 1333.7044 + 298.7234 - 17850 = -16217.5722 N
    d = compute_demand(three(36.0, 32.4), BUS, PHYSICAL, EDS)
    assert d.force_n[0] == pytest.approx(-16217.5721957, rel=1e-10)
    # T = r F eta / i0 = 0.5 * -16217.5722 * 0.93 / 6.5 ; |T| omega = 150.8 kW < 200 kW
    assert d.motor_torque_nm[0] == pytest.approx(-1160.18016477, rel=1e-10)
    assert d.brake_power_w[0] == 0.0
    assert not d.over_envelope.any()


def test_regen_torque_limit_and_brake_power() -> None:
    eds = dataclasses.replace(EDS, max_regen_torque_nm=800.0)
    d = compute_demand(three(36.0, 32.4), BUS, PHYSICAL, eds)
    assert d.motor_torque_nm[0] == -800.0
    # brake = |F| v - |T| omega / eta = 16217.5722*10 - 800*130/0.93
    assert d.brake_power_w[0] == pytest.approx(50347.7649682, rel=1e-10)
    assert not d.over_envelope[0]


def test_regen_power_limit_and_brake_power() -> None:
    eds = dataclasses.replace(EDS, max_regen_power_w=91_000.0)
    d = compute_demand(three(36.0, 32.4), BUS, PHYSICAL, eds)
    assert d.motor_torque_nm[0] == pytest.approx(-700.0, rel=1e-12)  # 91 kW / 130 rad/s
    assert d.brake_power_w[0] == pytest.approx(64326.2595919, rel=1e-10)  # 162175.72 - 91000/0.93
    assert not d.over_envelope[0]  # exactly on the limit is inside


def test_regen_fades_out_below_the_fade_speed() -> None:
    # 1 -> 0 km/h in 0.1 s: a = -2.7778, F = 1333.7044 + 0.2305 - 49583.333 = -48249.3984 N;
    # wanted -3451.69 N*m, limit 2000 * (1/2) = 1000 N*m
    d = compute_demand(three(1.0, 0.0, dt_s=0.1), BUS, PHYSICAL, EDS)
    assert d.force_n[0] == pytest.approx(-48249.3984369, rel=1e-10)
    assert d.motor_torque_nm[0] == pytest.approx(-1000.0, rel=1e-12)
    # brake = 48249.3984/3.6 - 1000 * (130/36) / 0.93
    assert d.brake_power_w[0] == pytest.approx(9519.69550367, rel=1e-9)
    # at rest afterwards: no torque, no brake power
    assert d.motor_torque_nm[1] == 0.0 and d.brake_power_w[1] == 0.0


def test_paper_rule_brake_power_is_what_tk_does_not_absorb() -> None:
    d = compute_demand(three(36.0, 32.4), BUS, PAPER, EDS)
    assert d.motor_torque_nm[0] == -600.0
    assert d.brake_power_w[0] == pytest.approx(78304.7542155, rel=1e-10)  # 162175.72 - 600*130/0.93


def test_standstill_demands_no_torque() -> None:
    cycle = Cycle("launch", time_s=[0.0, 1.0, 2.0], speed_kmh=[0.0, 0.0, 3.6])
    d = compute_demand(cycle, BUS, PHYSICAL, EDS)
    assert d.motor_torque_nm[0] == 0.0
    # launching: (1333.7044 + 17850) * 0.5 / 6.045
    assert d.motor_torque_nm[1] == pytest.approx(1586.74147229, rel=1e-10)


def test_drive_envelope_flagged_not_clipped() -> None:
    small = dataclasses.replace(EDS, max_torque_nm=500.0)
    d = compute_demand(three(36.0, 37.8), BUS, PHYSICAL, small)
    assert d.motor_torque_nm[0] == pytest.approx(873.236377523, rel=1e-10)  # not clipped
    np.testing.assert_array_equal(d.over_envelope, [True, False, False])
    weak = dataclasses.replace(EDS, max_power_w=100_000.0)  # 873.2 N*m * 130 rad/s = 113.5 kW
    assert compute_demand(three(36.0, 37.8), BUS, PHYSICAL, weak).over_envelope[0]
    slow = dataclasses.replace(EDS, max_speed_rpm=1000.0)
    assert compute_demand(three(36.0, 37.8), BUS, PHYSICAL, slow).over_envelope.all()


def test_paper_tk_beyond_regen_envelope_is_flagged() -> None:
    big_tk = dataclasses.replace(PAPER, regen_torque_nm=2500.0)
    d = compute_demand(three(36.0, 32.4), BUS, big_tk, EDS)
    np.testing.assert_array_equal(d.over_envelope, [True, False, False])


def test_demand_arrays_are_read_only_and_labelled() -> None:
    d = compute_demand(load_cycle("CCBC"), BUS, PHYSICAL, EDS)
    assert d.regen_rule == "physical" and d.cycle_name == "CCBC"
    for name in ("time_s", "speed_kmh", "accel_mps2", "motor_speed_rpm", "motor_torque_nm",
                 "force_n", "rolling_n", "grade_n", "aero_n", "inertial_n", "brake_power_w",
                 "over_envelope"):
        array = getattr(d, name)
        assert array.shape == (1314,), name
        assert not array.flags.writeable, name
    np.testing.assert_allclose(d.force_n, d.rolling_n + d.grade_n + d.aero_n + d.inertial_n)


def test_physical_rule_energy_balance_on_ccbc() -> None:
    # Over every braking sample: wheel braking power = regen at the wheel + friction brakes.
    d = compute_demand(load_cycle("CCBC"), BUS, PHYSICAL, EDS)
    braking = d.force_n < 0
    wheel_w = -d.force_n[braking] * d.speed_kmh[braking] / 3.6
    regen_at_wheel_w = -d.motor_torque_nm[braking] * d.motor_speed_radps[braking] / 0.93
    np.testing.assert_allclose(wheel_w, regen_at_wheel_w + d.brake_power_w[braking], rtol=1e-9,
                               atol=1e-6)
    assert np.all(d.motor_torque_nm[braking] <= 0.0)
    assert np.all(d.motor_torque_nm[~braking] >= 0.0)


def test_regen_limit_and_envelope_flags_pin_their_values() -> None:
    from edtest.vehicle import envelope_flags, regen_torque_limit_nm

    omega = np.array([-5.0, 0.0, 50.0, 100.0, 200.0])
    v = np.full(omega.shape, 36.0)
    limit = regen_torque_limit_nm(v, omega, EDS, 2.0)
    assert limit[:3].tolist() == [2000.0, 2000.0, 2000.0]  # a negative omega counts as 0
    assert limit[3:].tolist() == [200_000.0 / 100.0, 200_000.0 / 200.0]
    assert regen_torque_limit_nm(np.array([1.0]), np.array([10.0]), EDS, 2.0)[0] == 1000.0  # fade
    rpm = np.array([1000.0, 1000.0, 1000.0, 1000.0, 3500.0, 3500.0 * (1 + 2e-9), 1000.0, 1000.0])
    w = rpm * np.pi / 30.0
    torque = np.array([250_000.0 / w[0], 250_000.0 / w[1] * (1 + 2e-9), -200_000.0 / w[2],
                       -200_000.0 / w[3] * (1 + 2e-9), 0.0, 0.0, 2500.0 * (1 + 2e-9), 0.0])
    np.testing.assert_array_equal(envelope_flags(torque, rpm, EDS),
                                  [False, True, False, True, False, True, True, False])
