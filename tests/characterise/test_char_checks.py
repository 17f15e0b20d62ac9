"""The characterisation checks: each passes on what was measured and fails, for the right reason,
when the limit is above it (or the data it needs is missing)."""

from __future__ import annotations

from pathlib import Path

import pytest
from char_synth import run_plan, write_plan

from edtest.checks.registry import check_types, run_checks


@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory):
    # a 92 % threshold: part of the envelope is in the zone, part is not
    return run_plan(write_plan(tmp_path_factory.mktemp("checks"),
                               **{"characterisation.high_efficiency_threshold_pct": 92.0}))


def judge(measured, **params):
    plan, rec, a = measured
    check = check_types()[params["type"]].params.model_validate({"name": "c", **params})
    return run_checks([check], rec, a.metrics)[0]


@pytest.mark.slow
def test_zone_check(measured) -> None:
    zone = measured[2].nominal.zone.share_pct
    ok = judge(measured, type="min_high_efficiency_zone_pct", min_pct=zone["motoring"] - 0.5,
               quadrant="motoring")
    assert ok.passed and ok.measured == pytest.approx(zone["motoring"])
    bad = judge(measured, type="min_high_efficiency_zone_pct", min_pct=zone["total"] + 0.5)
    assert not bad.passed and bad.measured == pytest.approx(zone["total"])
    assert 0.0 < zone["total"] < 99.0
    assert "high-efficiency zone (eta >= 92 %, total)" in bad.message and "FAIL" in bad.message
    none = judge(measured, type="min_high_efficiency_zone_pct", min_pct=10, dc_voltage_v=540.0)
    assert not none.passed and "no settled points at this voltage" in none.message


@pytest.mark.slow
def test_peak_efficiency_check(measured) -> None:
    peak = measured[2].nominal.peaks["motoring"]
    bad = judge(measured, type="min_peak_efficiency_pct", min_pct=peak.efficiency_pct + 0.1)
    assert not bad.passed and bad.measured == pytest.approx(peak.efficiency_pct)
    assert f"at {peak.speed_rpm:g} rpm" in bad.message
    assert judge(measured, type="min_peak_efficiency_pct", min_pct=peak.efficiency_pct).passed
    gen = judge(measured, type="min_peak_efficiency_pct", min_pct=99.9, quadrant="generating")
    assert not gen.passed and "peak generating system efficiency" in gen.message


def test_torque_and_power_at_speed_checks(measured) -> None:
    ok = judge(measured, type="min_torque_at_speed", speed_rpm=500, min_torque_nm=2450)
    assert ok.passed and ok.measured == pytest.approx(2500.0, abs=0.5)  # the EDS's own limit
    bad = judge(measured, type="min_torque_at_speed", speed_rpm=500, min_torque_nm=2600)
    assert not bad.passed and bad.unit == "N*m"
    out = judge(measured, type="min_torque_at_speed", speed_rpm=3000, min_torque_nm=1)
    assert not out.passed and "outside the measured external characteristic" in out.message
    p = judge(measured, type="min_power_at_speed", speed_rpm=1500, min_power_kw=255)
    assert not p.passed and p.measured == pytest.approx(250.0, abs=0.2)
    g = judge(measured, type="min_power_at_speed", speed_rpm=2500, min_power_kw=199,
              quadrant="generating")
    assert g.passed and g.measured == pytest.approx(200.0, abs=0.2)


@pytest.mark.slow
def test_continuous_power_check(measured, tmp_path: Path) -> None:
    held = measured[2].continuous_w / 1000.0
    bad = judge(measured, type="min_continuous_power_kw", min_kw=held + 1.0)
    assert not bad.passed and bad.measured == pytest.approx(held)
    assert "attempt(s)" in bad.message
    missing = run_plan(write_plan(tmp_path, **{"characterisation.continuous": None,
                                               "characterisation.external": None}))
    res = judge(missing, type="min_continuous_power_kw", min_kw=1.0)
    assert not res.passed and "no continuous test in the plan" in res.message


@pytest.mark.slow
def test_an_aborted_characterisation_fails_every_check(tmp_path: Path) -> None:
    stopped = run_plan(write_plan(tmp_path, **{"limits.max_winding_temp_c": 45.0}))
    res = judge(stopped, type="min_peak_efficiency_pct", min_pct=1.0)
    assert not res.passed and "not evaluated: the run was aborted" in res.message
