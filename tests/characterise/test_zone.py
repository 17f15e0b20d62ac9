"""High-efficiency-zone integration on maps whose answer is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from edtest.characterise.grid import envelope_nm
from edtest.characterise.zone import field_at, speed_lines, zone_share
from edtest.params import EdsParams

EDS = EdsParams()  # 2500 N*m / 250 kW / 3500 rpm; regen 2000 N*m / 200 kW
K_MOT = EDS.max_power_w * 30.0 / math.pi  # T_lim(n) = K / n above base speed, N*m*rpm
N_BASE = K_MOT / EDS.max_torque_nm  # 954.93 rpm (the regen envelope has the same base speed)
SPEEDS = np.arange(500.0, 3001.0, 250.0)


def envelope_area(a: float, b: float, t_peak: float, k: float) -> float:
    """Exact integral of min(t_peak, k / n) dn over [a, b], rpm*N*m."""
    nb = k / t_peak
    if b <= nb:
        return t_peak * (b - a)
    if a >= nb:
        return k * math.log(b / a)
    return t_peak * (nb - a) + k * math.log(b / nb)


def lines_from(eta_of, fractions=(0.1, 0.3, 0.6, 1.0)):
    rows = []
    for n in SPEEDS:
        t_max, t_min = envelope_nm(n, EDS)
        for f in fractions:
            for t in (f * t_max, f * t_min):
                rows.append((n, t, eta_of(n, t)))
    arr = np.array(rows)
    return speed_lines(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 0])


def test_speed_dependent_map_zone_matches_the_closed_form() -> None:
    # motoring eta rises linearly with speed, 80 % at 1750 rpm; generating 90 % everywhere
    sl = lines_from(lambda n, t: 0.70 + 0.20 * (n - 500.0) / 2500.0 if t > 0 else 0.90)
    z = zone_share(sl, EDS, 0.80)
    env_m = envelope_area(500.0, 3000.0, EDS.max_torque_nm, K_MOT)
    env_g = envelope_area(500.0, 3000.0, EDS.max_regen_torque_nm,
                          EDS.max_regen_power_w * 30.0 / math.pi)
    zone_m = envelope_area(1750.0, 3000.0, EDS.max_torque_nm, K_MOT)
    assert z.speed_range_rpm == (500.0, 3000.0)
    assert z.envelope_area["motoring"] == pytest.approx(env_m, rel=2e-3)
    assert z.share_pct["motoring"] == pytest.approx(100.0 * zone_m / env_m, rel=2e-3)
    # K ln(3000/1750) / (2500 (954.93 - 500) + K ln(3000/954.93)), K = 2.387e6 N*m*rpm
    assert z.share_pct["motoring"] == pytest.approx(33.25, abs=0.01)
    assert z.share_pct["generating"] == 100.0
    assert z.share_pct["total"] == pytest.approx(100.0 * (zone_m + env_g) / (env_m + env_g),
                                                 rel=2e-3)


def test_torque_dependent_map_zone_matches_the_closed_form() -> None:
    # eta = 70 % + 20 % * |T| / 1000 N*m: at least 80 % above |T| = 500 N*m, in both quadrants
    sl = lines_from(lambda n, t: 0.70 + 0.20 * abs(t) / 1000.0)
    z = zone_share(sl, EDS, 0.80)
    for q, t_peak, power in (("motoring", EDS.max_torque_nm, EDS.max_power_w),
                             ("generating", EDS.max_regen_torque_nm, EDS.max_regen_power_w)):
        k = power * 30.0 / math.pi
        env = envelope_area(500.0, 3000.0, t_peak, k)
        zone = env - 500.0 * 2500.0  # the envelope stays above 500 N*m up to 3000 rpm
        assert z.share_pct[q] == pytest.approx(100.0 * zone / env, rel=2e-3)


def test_field_is_exact_at_the_points_and_constant_beyond_the_outermost() -> None:
    sl = lines_from(lambda n, t: 0.80 + 1e-5 * n + 2e-5 * abs(t))
    t_max, _ = envelope_nm(1500.0, EDS)
    assert field_at(sl, "motoring", np.array([1500.0]), np.array([0.6 * t_max]))[0] == \
        pytest.approx(0.80 + 1e-5 * 1500 + 2e-5 * 0.6 * t_max)
    low = field_at(sl, "motoring", np.array([1500.0]), np.array([1.0]))[0]
    assert low == pytest.approx(0.80 + 1e-5 * 1500 + 2e-5 * 0.1 * t_max)  # the lowest measured


def test_a_quadrant_that_was_not_swept_is_left_out_of_the_total() -> None:
    arr = np.array([(n, t, 0.9) for n in SPEEDS for t in (200.0, 400.0)])
    sl = speed_lines(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 0])
    z = zone_share(sl, EDS, 0.80)
    assert math.isnan(z.share_pct["generating"])
    assert z.share_pct["total"] == z.share_pct["motoring"] == 100.0


def test_envelope_limit_per_quadrant_pins_its_values() -> None:
    from edtest.characterise.zone import envelope_limit_nm

    n = np.array([0.0, 500.0, N_BASE, 2000.0, 3499.0, 3500.0, 4000.0])
    w = n * math.pi / 30.0
    motoring = envelope_limit_nm(n, EDS, "motoring")
    generating = envelope_limit_nm(n, EDS, "generating")
    assert motoring[:2].tolist() == [2500.0, 2500.0] and generating[:2].tolist() == [2000.0, 2000.0]
    np.testing.assert_allclose(motoring[2:5], 250_000.0 / w[2:5], rtol=1e-12)
    np.testing.assert_allclose(generating[2:], 200_000.0 / w[2:], rtol=1e-12)  # no speed cut
    assert motoring[5:].tolist() == [0.0, 0.0]  # at and above the maximum speed
    assert (generating > 0.0).all() and (motoring >= 0.0).all()
