"""Energy-weighted EDS efficiency over an operating region."""

from __future__ import annotations

import math

import numpy as np
import pytest
from metrics_synth import make_record

from edtest.errors import InputError
from edtest.metrics.efficiency import region_efficiency, region_efficiency_of

DT = 0.01
W_1000_RPM = 1000.0 * 2.0 * math.pi / 60.0  # rad/s


def _record():
    """100 samples 500 N*m at eta 0.9, 100 samples 800 N*m at eta 0.8 (both 1000 rpm),
    100 samples elsewhere (3000 rpm, 100 N*m, eta 0.5), 100 samples regenerating at
    -500 N*m, 1000 rpm, eta 0.85."""
    speed = np.repeat([1000.0, 1000.0, 3000.0, 1000.0], 100)
    torque = np.repeat([500.0, 800.0, 100.0, -500.0], 100)
    mech_w = torque * speed * 2.0 * math.pi / 60.0
    eta = np.repeat([0.9, 0.8, 0.5, 0.85], 100)
    dc_w = np.where(torque > 0, mech_w / eta, mech_w * eta)
    return make_record(400, meas_speed_rpm=speed, meas_torque_nm=torque, dc_power_w=dc_w)


def test_motoring_region_is_sum_of_mech_over_sum_of_dc():
    r = region_efficiency_of(_record(), (800.0, 1200.0), (400.0, 1000.0))
    p1, p2 = 500.0 * W_1000_RPM, 800.0 * W_1000_RPM
    assert r.mode == "motoring"
    assert r.efficiency_pct == pytest.approx(100.0 * (p1 + p2) / (p1 / 0.9 + p2 / 0.8))
    assert r.n_samples == 200 and r.time_s == pytest.approx(2.0)
    assert r.mech_energy_kwh == pytest.approx((p1 + p2) * 1.0 / 3.6e6)
    assert r.ok and r.reason == ""


def test_single_operating_point_gives_its_exact_efficiency():
    r = region_efficiency_of(_record(), (900.0, 1100.0), (450.0, 550.0))
    assert r.efficiency_pct == pytest.approx(90.0, rel=1e-12)
    r = region_efficiency_of(_record(), (2500.0, 3500.0), (0.0, 200.0))
    assert r.efficiency_pct == pytest.approx(50.0, rel=1e-12)


def test_regeneration_region_is_inverted():
    r = region_efficiency_of(_record(), (500.0, 1500.0), (-1000.0, -100.0))
    assert r.mode == "regeneration"
    assert r.efficiency_pct == pytest.approx(85.0, rel=1e-12)
    assert r.mech_energy_kwh == pytest.approx(500.0 * W_1000_RPM * 1.0 / 3.6e6)
    assert r.dc_energy_kwh == pytest.approx(0.85 * r.mech_energy_kwh)


def test_region_never_visited_is_nan_with_a_reason():
    r = region_efficiency_of(_record(), (2000.0, 2500.0), (1500.0, 2500.0))
    assert math.isnan(r.efficiency_pct) and not r.ok
    assert r.n_samples == 0 and r.time_s == 0.0
    assert "2000-2500 rpm, 1500..2500 N*m was never visited" in r.reason


def test_zero_torque_samples_belong_to_neither_mode():
    z = np.zeros(10)
    r = region_efficiency(np.full(10, 1000.0), z, z, DT, (0.0, 2000.0), (0.0, 100.0))
    assert r.n_samples == 0


def test_bad_regions_are_input_errors():
    rec = _record()
    with pytest.raises(InputError, match="one side of zero torque"):
        region_efficiency_of(rec, (0.0, 1000.0), (-100.0, 100.0))
    with pytest.raises(InputError, match="low, high"):
        region_efficiency_of(rec, (1000.0, 0.0), (0.0, 100.0))


def _braking_rotor(inertia_kgm2: float, eta: float = 0.9):
    """A rotor braked from 2000 to 500 rpm in 3 s at -800 N*m on its shaft side (after the air
    gap and the drag): the flange reads that torque minus J alpha, the DC side returns eta of the
    shaft-side power (the steady-state efficiency at every sample)."""
    n = 300
    speed = np.linspace(2000.0, 500.0, n)
    alpha = np.gradient(speed * 2.0 * math.pi / 60.0, DT)
    shaft_nm = np.full(n, -800.0)
    flange_nm = shaft_nm - inertia_kgm2 * alpha
    dc_w = eta * shaft_nm * speed * 2.0 * math.pi / 60.0
    return speed, flange_nm, dc_w


def test_braking_rotor_kinetic_energy_is_taken_out():
    # 1.2 kg*m^2 decelerating at 52 rad/s^2: the flange sees 62.8 N*m less braking torque than
    # the shaft side converts, so the flange's figure over-reads by 7.9 points (97.9 vs 90 %)
    speed, flange_nm, dc_w = _braking_rotor(1.2)
    flange_only = region_efficiency(speed, flange_nm, dc_w, DT, (0.0, 3000.0), (-2000.0, -100.0))
    assert flange_only.efficiency_pct > 97.0
    fixed = region_efficiency(speed, flange_nm, dc_w, DT, (0.0, 3000.0), (-2000.0, -100.0),
                              rotor_inertia_kgm2=1.2)
    assert fixed.efficiency_pct == pytest.approx(90.0, abs=0.05)


def test_kinetic_energy_is_summed_over_each_stretch_in_the_region():
    # the region 600-1500 rpm cuts the ramp: only that stretch's kinetic energy counts
    speed, flange_nm, dc_w = _braking_rotor(1.2)
    fixed = region_efficiency(speed, flange_nm, dc_w, DT, (600.0, 1500.0), (-2000.0, -100.0),
                              rotor_inertia_kgm2=1.2)
    assert fixed.efficiency_pct == pytest.approx(90.0, abs=0.05)
    # the same region visited twice (a second, identical braking): the same figure
    twice = [np.concatenate([a, a]) for a in (speed, flange_nm, dc_w)]
    again = region_efficiency(*twice, DT, (600.0, 1500.0), (-2000.0, -100.0),
                              rotor_inertia_kgm2=1.2)
    assert again.efficiency_pct == pytest.approx(fixed.efficiency_pct, abs=1e-9)
    assert again.mech_energy_kwh == pytest.approx(2.0 * fixed.mech_energy_kwh, rel=1e-12)


def test_record_takes_the_eds_rotor_inertia():
    speed, flange_nm, dc_w = _braking_rotor(1.2)
    rec = make_record(speed.size, meas_speed_rpm=speed, meas_torque_nm=flange_nm, dc_power_w=dc_w)
    assert rec.setup.eds.rotor_inertia_kgm2 == 1.2
    r = region_efficiency_of(rec, (0.0, 3000.0), (-2000.0, -100.0))
    assert r.efficiency_pct == pytest.approx(90.0, abs=0.05)
