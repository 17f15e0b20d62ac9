"""EDS: envelope, torque lag, efficiency map file and lookup, DC power."""

import csv
import math

import numpy as np
import pytest

from edtest.errors import InputError
from edtest.params import EdsParams
from edtest.plant.eds import (
    clip_torque,
    dc_power_w,
    load_efficiency_map,
    map_arrays,
    map_efficiency,
    peak_in_envelope,
    resolve_map_path,
    torque_envelope,
    torque_envelope_nm,
    torque_time_constant_s,
)
from edtest.plant.numerics import first_order_step

RPM = 60.0 / (2.0 * math.pi)


def env(speed_rpm):
    return torque_envelope(speed_rpm / RPM, 2500.0, 250_000.0, 3500.0 / RPM, 2000.0, 200_000.0)


def test_envelope_constant_torque_then_constant_power():
    assert env(500.0) == (2500.0, -2000.0)  # 52.4 rad/s: 131 kW < 250 kW
    t_max, t_min = env(2000.0)  # 209.44 rad/s
    assert t_max == pytest.approx(250_000.0 / (2000.0 / RPM))  # 1193.7 N*m
    assert t_min == pytest.approx(-200_000.0 / (2000.0 / RPM))  # -954.9 N*m
    assert env(3600.0)[0] == 0.0  # beyond max speed


@pytest.mark.parametrize("limits", [(2500.0, 250_000.0, 3500.0, 2000.0, 200_000.0),
                                    (300.0, 90_000.0, 12_000.0, 280.0, 60_000.0),
                                    (2500.0, 250_000.0, 500.0, 2000.0, 200_000.0)])
def test_vectorised_envelope_is_the_scalar_one_element_wise(limits):
    t_peak, p_peak, n_max, t_regen, p_regen = limits
    w_max = n_max / RPM
    corners = [p_peak / t_peak, p_regen / t_regen, w_max]
    near = [np.nextafter(c, d) for c in corners for d in (0.0, np.inf)]
    w = np.concatenate([[0.0, -0.0, 1e-300, np.inf], corners, near, np.linspace(0.0, 1.5 * w_max, 4001),
                        np.geomspace(1e-6, 2.0 * w_max, 2001)])
    w = np.concatenate([w, -w])  # a negative speed: its magnitude
    args = (t_peak, p_peak, w_max, t_regen, p_regen)
    t_max, t_min = torque_envelope_nm(w, *args)
    expected = np.array([torque_envelope(float(x), *args) for x in w])
    assert t_max.dtype == t_min.dtype == np.float64 and t_max.shape == w.shape
    np.testing.assert_array_equal(t_max, expected[:, 0])
    np.testing.assert_array_equal(t_min, expected[:, 1])
    assert np.array_equal(np.signbit(t_min), np.signbit(expected[:, 1]))
    assert torque_envelope_nm(0.0, *args) == (t_peak, -t_regen)  # 0-d arrays from a float


def test_clip_reports():
    assert clip_torque(3000.0, 2500.0, -2000.0) == (2500.0, True)
    assert clip_torque(-2100.0, 2500.0, -2000.0) == (-2000.0, True)
    assert clip_torque(100.0, 2500.0, -2000.0) == (100.0, False)


def test_torque_step_t90_within_one_step():
    tau = torque_time_constant_s(0.055)
    assert tau == pytest.approx(0.055 / math.log(10.0))
    torque, dt, k = 0.0, 0.01, 0
    while torque < 0.9 * 1000.0:
        torque = first_order_step(torque, 1000.0, tau, dt)
        k += 1
    assert abs(k * dt - 0.055) <= dt


def test_dc_power_motoring_and_generating():
    assert dc_power_w(100_000.0, 0.95) == pytest.approx(105_263.157894, rel=1e-9)
    assert dc_power_w(-100_000.0, 0.95) == pytest.approx(-95_000.0)


def _csv_points(path):
    rows = [r for r in csv.reader(open(path)) if r and not r[0].startswith("#")][1:]
    return {(float(a), float(b)): float(c) for a, b, c in rows}


def test_map_lookup_at_grid_points_and_midpoints():
    eds = EdsParams()
    points = _csv_points(resolve_map_path(eds.efficiency_map_file))
    speed, torque, eta = map_arrays(eds)
    for n, t in [(1500.0, 1000.0), (500.0, -750.0), (3500.0, 2500.0), (100.0, 50.0)]:
        assert map_efficiency(n, t, speed, torque, eta) == points[(n, t)]
    mid_n = map_efficiency(1625.0, 1000.0, speed, torque, eta)
    assert mid_n == pytest.approx((points[(1500.0, 1000.0)] + points[(1750.0, 1000.0)]) / 2)
    mid_2d = map_efficiency(1625.0, 1125.0, speed, torque, eta)
    corners = [points[(n, t)] for n in (1500.0, 1750.0) for t in (1000.0, 1250.0)]
    assert mid_2d == pytest.approx(sum(corners) / 4)
    # clamped beyond the grid
    assert map_efficiency(5000.0, 3000.0, speed, torque, eta) == points[(3500.0, 2500.0)]


def test_shipped_map_is_a_plausible_pmsm_map():
    emap = load_efficiency_map(EdsParams().efficiency_map_file)
    peak = peak_in_envelope(emap, EdsParams())
    assert 0.95 <= peak <= 0.965
    eta = np.asarray(emap.efficiency)
    assert eta.min() > 0.0 and eta.max() <= 1.0


def test_peak_efficiency_rescales_the_map():
    speed, torque, eta = map_arrays(EdsParams(peak_efficiency=0.938))
    emap = load_efficiency_map(EdsParams().efficiency_map_file)
    scaled = type(emap)(emap.speed_rpm, emap.torque_nm, tuple(map(tuple, eta)))
    assert peak_in_envelope(scaled, EdsParams()) == pytest.approx(0.938)


def test_bad_map_files(tmp_path):
    bad = tmp_path / "m.csv"
    bad.write_text("speed,torque,eta\n0,0,0.9\n")
    with pytest.raises(InputError, match="m.csv:1 header"):
        load_efficiency_map(bad)
    bad.write_text("# c\nspeed_rpm,torque_nm,efficiency\n0,0,0.9\n0,100,x\n")
    with pytest.raises(InputError, match="m.csv:4 efficiency: expected a number, got 'x'"):
        load_efficiency_map(bad)
    bad.write_text("speed_rpm,torque_nm,efficiency\n0,0,0.9\n0,100,1.2\n")
    with pytest.raises(InputError, match=r"m.csv:3 efficiency: expected 0 < efficiency <= 1"):
        load_efficiency_map(bad)
    bad.write_text("speed_rpm,torque_nm,efficiency\n0,0,0.9\n0,100,0.9\n100,0,0.9\n")
    with pytest.raises(InputError, match=r"incomplete grid: 1 point\(s\) missing, first \(100 rpm, 100"):
        load_efficiency_map(bad)
    with pytest.raises(InputError, match="not found"):
        load_efficiency_map(tmp_path / "none.csv")
