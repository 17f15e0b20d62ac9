"""The realistic plant's parts, one step at a time: shaft, PI, sensors, EDS losses."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from edtest.plant.dyno_pi import decay, feedforward_step, pi_speed_step
from edtest.plant.eds_losses import (
    drag_torque_nm,
    field_weakening_current_a,
    floored_dc_w,
    noload_dc_w,
    resistance_ohm,
    revolution_angle,
    ripple_mean,
    ripple_period_rad,
)
from edtest.plant.sensors import (
    encoder_counts,
    encoder_speed_rpm,
    normal,
    seed_state,
    uniform,
)
from edtest.plant.shaft import (
    coupling_torque_nm,
    damping_nm_s_per_rad,
    shaft_step,
    shaft_zoh,
    torsional_frequency_hz,
)

J1, J2, K = 1.2, 2.5, 50_000.0


def test_shaft_step_is_exact_against_an_ode_solver():
    c = damping_nm_s_per_rad(K, 0.05, J1, J2)
    h = 0.001
    zoh = shaft_zoh(J1, J2, K, c, h)
    x = (10.0, 9.0, 0.002)
    t_eds, t_dyno = 300.0, -100.0

    def rhs(_t, s):
        tc = K * s[2] + c * (s[0] - s[1])
        return [(t_eds - tc) / J1, (tc + t_dyno) / J2, s[0] - s[1]]

    ref = solve_ivp(rhs, (0.0, h), x, rtol=1e-12, atol=1e-14).y[:, -1]
    got = shaft_step(zoh, 0, *x, t_eds, t_dyno)
    assert np.allclose(got, ref, rtol=1e-9, atol=1e-12)


def test_shaft_conserves_momentum_and_rings_at_its_torsional_mode():
    c = 0.0
    h = 0.0005
    zoh = shaft_zoh(J1, J2, K, c, h)
    w1, w2, th = 0.0, 0.0, 0.01  # a twisted coupling let go
    p0 = J1 * w1 + J2 * w2
    tc = []
    for _ in range(4000):
        w1, w2, th = shaft_step(zoh, 0, w1, w2, th, 0.0, 0.0)
        tc.append(coupling_torque_nm(K, c, w1, w2, th))
    assert J1 * w1 + J2 * w2 == pytest.approx(p0, abs=1e-9)
    tc = np.asarray(tc)
    crossings = np.flatnonzero(np.diff(np.sign(tc)) != 0).size
    f_measured = crossings / 2.0 / (4000 * h)
    assert f_measured == pytest.approx(torsional_frequency_hz(K, J1, J2), rel=0.01)
    assert torsional_frequency_hz(K, J1, J2) == pytest.approx(39.5, abs=0.1)


def test_pi_anti_windup_holds_the_integral_at_the_limit():
    integ, tref = 0.0, 0.0
    for _ in range(1000):  # a large error the limit cannot follow
        tref, integ, lim = pi_speed_step(integ, tref, 50.0, 0.0, 60.0, 400.0, 1000.0, 1e7, 0.001)
    assert tref == 1000.0 and lim
    # without anti-windup the integral would be 400 * 50 * 1 s = 20 000 N*m
    assert integ < 1000.0
    # and it recovers at once when the error reverses
    tref, integ, _ = pi_speed_step(integ, tref, -5.0, 0.0, 60.0, 400.0, 1000.0, 1e7, 0.001)
    assert tref < 1000.0


def test_pi_slew_rate_limits_the_reference():
    tref, _, lim = pi_speed_step(0.0, 0.0, 100.0, 0.0, 60.0, 0.0, 4000.0, 400_000.0, 0.001)
    assert tref == pytest.approx(400.0) and lim


def test_feedforward_is_delayed_and_filtered():
    ring = np.zeros(3)
    ff, d = 0.0, decay(0.005, 0.001)
    out = []
    for k in range(30):
        ff = feedforward_step(ring, k, 2, 100.0, ff, d)
        out.append(ff)
    assert out[0] == 0.0 and out[1] == 0.0  # two sub-steps of delay
    assert out[2] == pytest.approx(100.0 * (1.0 - d))
    assert out[-1] == pytest.approx(100.0 * (1.0 - d ** 28))


def test_noise_generator_is_deterministic_and_normal_enough():
    s = seed_state(1, 2)
    a = []
    for _ in range(20_000):
        g, s = normal(s)
        a.append(g)
    a = np.asarray(a)
    assert abs(a.mean()) < 0.03 and a.std() == pytest.approx(1.0, rel=0.03)
    s1, s2 = seed_state(1, 2), seed_state(2, 2)
    assert uniform(s1)[0] != uniform(s2)[0]
    assert uniform(s1) == uniform(seed_state(1, 2))


def test_encoder_quantises_speed():
    cpr = 4 * 1024
    gate = 0.010
    quantum = 60.0 / (cpr * gate)
    assert quantum == pytest.approx(1.4648, rel=1e-4)
    w = 1000.3 / 9.549296585513721  # rad/s
    c0, c1 = encoder_counts(5.0, cpr), encoder_counts(5.0 + w * gate, cpr)
    v = encoder_speed_rpm(c1, c0, cpr, gate)
    assert abs(v - 1000.3) < quantum and (v / quantum) == pytest.approx(round(v / quantum))


def test_ripple_mean_is_the_exact_mean_over_the_substep():
    th0, d, a6, a12 = 0.3, 0.05, 0.01, 0.005
    grid = np.linspace(th0, th0 + d, 200_001)
    numeric = np.mean(a6 * np.sin(6 * grid) + a12 * np.sin(12 * grid))
    assert ripple_mean(th0, d, 6.0, a6, 12.0, a12) == pytest.approx(numeric, rel=1e-6)
    # far above the sub-step's frequency the ripple averages away
    assert abs(ripple_mean(0.1, 100.0, 6.0, a6, 12.0, a12)) < 1e-4


def test_the_ripple_on_the_angle_within_a_revolution_is_the_ripple_on_the_whole_angle():
    """A rotor turned 2e6 rad (late in a depletion run): the ripple evaluated on the angle within
    one revolution equals the ripple on the whole angle (the orders times the pole pairs are whole
    numbers) to the precision the whole angle itself carries (2e6 rad: 4.7e-10 rad)."""
    pp, h = 4.0, 1e-3
    period = ripple_period_rad(pp, 6.0, 12.0)
    assert period == 2.0 * math.pi
    for phi in (0.0, 1.0, 2.0 * math.pi, 123.456, 2.0e6 + 0.7, -3.0):
        phi_r = revolution_angle(phi, period)
        assert 0.0 <= phi_r < period and phi_r == math.fmod(phi, period) % period  # exact
        assert math.isclose(math.cos(phi_r), math.cos(phi), abs_tol=1e-9)
        for w in (0.5, 200.0):
            whole = ripple_mean(pp * phi, pp * w * h, 6.0, 0.01, 12.0, 0.005)
            within = ripple_mean(pp * phi_r, pp * w * h, 6.0, 0.01, 12.0, 0.005)
            # each sine's mean moves by at most 2 a eps / (w h) for an angle error eps: the
            # whole angle's few ulps (the in-revolution angle is exact to its own ulps)
            eps = 4.0 * math.ulp(phi) + 4.0 * math.ulp(period)
            assert abs(within - whole) <= 2.0 * (0.01 + 0.005) * eps / (w * h)
    # an order that is no whole harmonic of a revolution: no period, the whole angle is kept
    assert ripple_period_rad(4.0, 6.1, 12.0) == 0.0 and ripple_period_rad(3.0, 1.0, 2.5) == 0.0
    assert ripple_period_rad(2.0, 1.5, 3.0) == 2.0 * math.pi  # 2 x 1.5 = 3: whole
    assert revolution_angle(2.0e6, 0.0) == 2.0e6
    assert math.isnan(revolution_angle(math.nan, period))  # a plant gone NaN is not a crash here


def test_drag_torque_opposes_motion_and_matches_the_map_loss_model():
    w_max = 3500 / 9.549296585513721
    t = drag_torque_nm(w_max, 1.1, 1e-5, 3150.0, w_max)
    assert t == pytest.approx(1.1 + 1e-5 * w_max**2 + 3150.0 / w_max)
    assert drag_torque_nm(-w_max, 1.1, 1e-5, 3150.0, w_max) == -t
    assert drag_torque_nm(0.0, 1.1, 1e-5, 3150.0, w_max) == 0.0


def test_zero_torque_is_not_zero_dc_power():
    w = 2000 / 9.549296585513721
    i_d = field_weakening_current_a(w, 100.0, 250.0)
    assert i_d == pytest.approx(250.0 * (1 - 100.0 / w))
    drag = drag_torque_nm(w, 1.1, 1e-5, 3150.0, 366.5)
    noload = noload_dc_w(i_d, 0.012, 150.0, 6.6, 0.0045)
    # T_EDS = 0: the shaft gives -drag; the map (generating, eta 0.9) would say DC power < 0
    p_dc = floored_dc_w(-drag * w * 0.9, -drag * w, drag * w, noload)
    assert p_dc == pytest.approx(noload) and p_dc > 150.0
    # at load the map's larger loss stands
    assert floored_dc_w(105_000.0, 100_000.0, drag * w, noload) == 105_000.0


def test_winding_resistance_rises_with_temperature():
    assert resistance_ohm(0.012, 95.0, 95.0, 3.93e-3) == 0.012
    assert resistance_ohm(0.012, 40.0, 95.0, 3.93e-3) == pytest.approx(0.012 * (1 - 55 * 3.93e-3))
    assert math.isclose(resistance_ohm(0.012, 145.0, 95.0, 3.93e-3), 0.012 * 1.1965)
