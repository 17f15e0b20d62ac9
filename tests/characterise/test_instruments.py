"""Instrument accuracies from the bench profile replace the plan's, key by key."""

from __future__ import annotations

from pathlib import Path

import pytest

from char_synth import write_plan
from edtest.bench.profile import DEFAULT_DBC_PATH, DEFAULT_PROFILE_PATH, load_profile
from edtest.characterise.run import bench_instruments
from edtest.errors import ProfileError
from edtest.plan import load_plan


def profile_with(tmp: Path, lines: str) -> Path:
    text = DEFAULT_PROFILE_PATH.read_text().replace("dbc: edtest_bench.dbc",
                                                    f"dbc: {DEFAULT_DBC_PATH}\n{lines}")
    path = tmp / "lab.yaml"
    path.write_text(text)
    return path


def test_profile_instruments_replace_the_plans(tmp_path: Path) -> None:
    plan = load_plan(write_plan(tmp_path))
    prof = load_profile(profile_with(tmp_path, "instruments:\n  torque_pct_of_full_scale: 0.2\n"
                                               "  speed_rpm: 2.0\n"))
    merged, source = bench_instruments(plan, prof)
    assert merged.torque_pct_of_full_scale == 0.2 and merged.speed_rpm == 2.0
    assert merged.voltage_pct_of_reading == plan.characterisation.instruments.voltage_pct_of_reading
    assert source == f"bench profile {prof.path}"
    assert bench_instruments(plan, load_profile())[1] == "plan"  # the shipped profile has none


def test_a_wider_torque_bound_widens_every_points_uncertainty(tmp_path: Path) -> None:
    from edtest.bench.sim import SimBench
    from edtest.characterise.run import run_characterisation

    plan = load_plan(write_plan(tmp_path, **{"characterisation.external": None,
                                             "characterisation.continuous": None}))
    prof = load_profile(profile_with(tmp_path, "instruments:\n  torque_pct_of_full_scale: 0.5\n"))
    runs = []
    for inst in (None, bench_instruments(plan, prof)[0]):
        with SimBench(plan.to_setup()) as bench:
            runs.append(run_characterisation(plan, bench, instruments=inst))
    assert runs[1].settings["instruments"]["torque_pct_of_full_scale"] == 0.5
    for a, b in zip(runs[0].points, runs[1].points):
        assert b.measured.efficiency == a.measured.efficiency
        assert b.measured.u_efficiency > a.measured.u_efficiency


def test_an_unknown_instrument_key_in_the_profile_is_one_line(tmp_path: Path) -> None:
    plan = load_plan(write_plan(tmp_path))
    prof = load_profile(profile_with(tmp_path, "instruments:\n  torque_accuracy: 0.1\n"))
    with pytest.raises(ProfileError, match="instruments.torque_accuracy: Extra inputs are not "
                                           "permitted"):
        bench_instruments(plan, prof)
