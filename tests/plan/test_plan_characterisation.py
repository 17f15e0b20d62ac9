"""``kind: characterisation`` plans: the same loader, the same file:line messages, their own rules."""

from __future__ import annotations

from pathlib import Path

import pytest
from plan_text import line_of
from test_plan_loader import error_of, write

from edtest.plan import load_plan
from edtest.plan.cli import validate_command

REPO = Path(__file__).resolve().parents[2]
PLANS = REPO / "testplans"
MAP = (PLANS / "bus_eds_map.yaml").read_text(encoding="utf-8")
QUICK = (PLANS / "ccbc_bus_quick.yaml").read_text(encoding="utf-8")


def test_the_shipped_plan_loads_with_the_vehicle_files_eds_and_a_constant_voltage_source() -> None:
    plan = load_plan(PLANS / "bus_eds_map.yaml")
    assert plan.kind == "characterisation" and plan.name == "bus_eds_map"
    setup = plan.to_setup()
    assert setup.eds.max_torque_nm == 2500 and setup.eds.efficiency_map_file.endswith(
        "data/eds/bus_pmsm_map.csv")
    assert setup.battery.ocv_v == (614.0, 614.0) and setup.battery.resistance_ohm == 0.0
    assert setup.control.mode == "none" and setup.control.dt_s == 0.05
    assert [c.type for c in plan.checks] == ["min_high_efficiency_zone_pct",
                                             "min_peak_efficiency_pct", "min_torque_at_speed",
                                             "min_power_at_speed", "min_continuous_power_kw"]
    assert plan.meta()["plan_sha256"] == plan.sha256


def test_a_misspelt_key_is_one_line_with_file_line_and_did_you_mean(plan_dir: Path) -> None:
    text = MAP.replace("    measure_s: 5.0", "    measure_sec: 5.0")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'measure_sec')} "
                              "characterisation.map.measure_sec: unknown key; did you mean "
                              "'measure_s'?")


def test_a_bad_value_names_the_field(plan_dir: Path) -> None:
    text = MAP.replace("      timeout_s: 20", "      timeout_s: -20")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'timeout_s: -20')} "
                              "characterisation.map.settle.timeout_s: expected a number > 0, "
                              "got -20")


def test_unknown_plan_kind(plan_dir: Path) -> None:
    text = MAP.replace("kind: characterisation", "kind: caracterisation")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'kind:')} kind: unknown plan kind "
                              "'caracterisation'; did you mean 'characterisation'?")


def test_a_cycle_check_in_a_characterisation_plan_is_an_error(plan_dir: Path) -> None:
    text = MAP.replace("checks:\n", "checks:\n  - name: speed_tracking\n    type: speed_rms\n"
                                    "    max_kmh: 1.0\n", 1)
    msg = error_of(write(plan_dir, text))
    assert f":{line_of(text, 'type: speed_rms')} checks[0].type: check type 'speed_rms' judges a " \
           "cycle run" in msg


def test_a_characterisation_check_in_a_cycle_plan_is_an_error(plan_dir: Path) -> None:
    text = QUICK.replace("checks:\n", "checks:\n  - name: zone\n    type: "
                                      "min_high_efficiency_zone_pct\n    min_pct: 70\n", 1)
    msg = error_of(write(plan_dir, text))
    assert ("checks[0].type: check type 'min_high_efficiency_zone_pct' needs a characterisation "
            "section in the plan") in msg


def test_continuous_voltage_must_be_one_of_the_maps(plan_dir: Path) -> None:
    text = MAP.replace("    speed_rpm: 1500                # above base speed",
                       "    dc_voltage_v: 700\n    speed_rpm: 1500                # above base speed")
    msg = error_of(write(plan_dir, text))
    assert msg.endswith("characterisation.continuous.dc_voltage_v: expected one of the map's "
                        "dc_voltages_v [614.0], got 700")


def test_exactly_one_torque_form_in_the_grid(plan_dir: Path) -> None:
    text = MAP.replace("      fractions: [", "      torques_nm: [100, 200]\n      fractions: [")
    msg = error_of(write(plan_dir, text))
    assert "characterisation.map.torque: give exactly one of torques_nm or fractions" in msg


def test_validate_prints_the_characterisation(capsys: pytest.CaptureFixture[str]) -> None:
    assert validate_command(PLANS / "bus_eds_map.yaml") == 0
    out = capsys.readouterr().out
    assert "valid characterisation plan 'bus_eds_map'" in out
    assert "grid 14 speeds x 14 fractions of the envelope" in out


def test_a_set_point_speed_above_the_eds_or_the_limit_is_refused_before_the_run(
        plan_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # (it ran until the over-speed limit tripped at 3614 rpm, 293 s into the external curve)
    from edtest.plan.envelope import plan_findings

    assert plan_findings(load_plan(PLANS / "bus_eds_map.yaml")) == []  # the shipped grid: 3500
    external = "    speeds_rpm: [250, 500, 750, 1000, 1500, 2000, 2500, 3000, 3400]"
    assert external in MAP
    text = MAP.replace(external, "    speeds_rpm: [250, 500, 9000]").replace(
        "max_speed_rpm: 3600 ", "max_speed_rpm: 3450 ")
    path = write(plan_dir, text)
    assert validate_command(path) == 4
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"{path}:{line_of(text, 'speeds_rpm: [250, 500, 750')} characterisation.map.speeds_rpm: "
        "the plan asks for 3500 rpm, the limit monitor stops the run above 3450 rpm "
        "(limits.max_speed_rpm)",
        f"{path}:{line_of(text, 'speeds_rpm: [250, 500, 9000]')} "
        "characterisation.external.speeds_rpm: the plan asks for 9000 rpm, the limit monitor "
        "stops the run above 3450 rpm (limits.max_speed_rpm)"]
