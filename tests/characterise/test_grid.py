"""The operating-point grid: envelope skipping, dyno limits, zero torque, serpentine order."""

from __future__ import annotations

import pytest

from edtest.characterise.grid import build_grid, envelope_nm
from edtest.params import DynoParams, EdsParams

EDS = EdsParams()  # 2500 N*m, 250 kW, 3500 rpm; regen 2000 N*m, 200 kW
DYNO = DynoParams()


def test_absolute_torques_beyond_the_envelope_are_skipped_and_listed() -> None:
    points, skipped = build_grid([614.0], [1000.0, 3000.0], torques_nm=[-2000, -100, 0, 800, 2500],
                                 eds=EDS, dyno=DYNO)
    t_max_3000, t_min_3000 = envelope_nm(3000.0, EDS)
    assert t_max_3000 == pytest.approx(250_000 / (3000 * 3.141592653589793 / 30))  # 795.8 N*m
    measured = {(p.speed_rpm, p.torque_nm) for p in points}
    # 1000 rpm: 2387 N*m motoring, 1910 N*m generating -> 2500 and -2000 beyond, 0 undefined
    assert measured == {(1000.0, -100), (1000.0, 800), (3000.0, -100)}
    reasons = {(s.speed_rpm, s.torque_nm): s.reason for s in skipped}
    assert set(reasons) == {(1000.0, -2000), (1000.0, 0), (1000.0, 2500), (3000.0, -2000),
                            (3000.0, 0), (3000.0, 800), (3000.0, 2500)}
    assert reasons[(1000.0, 2500)].startswith("beyond the motoring envelope (2387.3 N*m")
    assert reasons[(3000.0, 800)].startswith("beyond the motoring envelope (795.8 N*m")
    assert reasons[(1000.0, -2000)].startswith("beyond the generating envelope (-1909.9 N*m")
    assert "efficiency undefined" in reasons[(1000.0, 0)]


def test_fractions_follow_the_envelope_and_the_maximum_speed_has_no_torque() -> None:
    points, skipped = build_grid([614.0], [500.0, 2000.0, 3500.0], fractions=[-1.0, 0.5, 1.0],
                                 eds=EDS, dyno=DYNO)
    at_2000 = sorted(p.torque_nm for p in points if p.speed_rpm == 2000.0)
    t_max, t_min = envelope_nm(2000.0, EDS)
    assert at_2000 == pytest.approx([t_min, 0.5 * t_max, t_max])
    assert [s.speed_rpm for s in skipped if s.torque_nm == 0.0] == [3500.0, 3500.0]
    assert len(points) == 7  # 3 + 3, and only the generating point at 3500 rpm


def test_the_dynamometer_limits_skip_points_too() -> None:
    small_dyno = DynoParams(max_torque_nm=1500.0, max_speed_rpm=2000.0)
    points, skipped = build_grid([614.0], [1000.0, 2500.0], torques_nm=[500, 2000],
                                 eds=EDS, dyno=small_dyno)
    assert [(p.speed_rpm, p.torque_nm) for p in points] == [(1000.0, 500)]
    why = {(s.speed_rpm, s.torque_nm): s.reason for s in skipped}
    assert "dynamometer's torque 1500" in why[(1000.0, 2000)]
    assert "dynamometer's maximum speed 2000" in why[(2500.0, 500)]
    assert why[(2500.0, 2000)].startswith("beyond the motoring envelope")


def test_order_is_by_speed_serpentine_in_torque_for_each_voltage() -> None:
    points, _ = build_grid([540.0, 672.0], [500.0, 1000.0, 1500.0], torques_nm=[-500, 500, 1000],
                           eds=EDS, dyno=DYNO)
    seq = [(p.dc_voltage_v, p.speed_rpm, p.torque_nm) for p in points]
    assert seq[:9] == [(540.0, 500.0, -500), (540.0, 500.0, 500), (540.0, 500.0, 1000),
                       (540.0, 1000.0, 1000), (540.0, 1000.0, 500), (540.0, 1000.0, -500),
                       (540.0, 1500.0, -500), (540.0, 1500.0, 500), (540.0, 1500.0, 1000)]
    assert seq[9] == (672.0, 500.0, 1000)  # the serpentine goes on at the next voltage
    assert [p.index for p in points] == list(range(18))


def test_exactly_one_torque_form() -> None:
    with pytest.raises(ValueError, match="exactly one"):
        build_grid([614.0], [500.0], eds=EDS, dyno=DYNO)
