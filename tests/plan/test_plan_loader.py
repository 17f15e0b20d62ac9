"""load_plan: the shipped plans, the SI setup they build, and one clear line per bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from plan_text import line_of

from edtest.errors import PlanError
from edtest.plan import load_plan, load_vehicle_file
from edtest.plan.messages import PlanErrors

REPO = Path(__file__).resolve().parents[2]
PLANS = REPO / "testplans"
QUICK = (PLANS / "ccbc_bus_quick.yaml").read_text(encoding="utf-8")
FULL = (PLANS / "ccbc_bus.yaml").read_text(encoding="utf-8")


def write(plan_dir: Path, text: str, name: str = "plan.yaml") -> Path:
    path = plan_dir / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(path: Path) -> str:
    with pytest.raises(PlanError) as err:
        load_plan(path)
    return str(err.value)


@pytest.mark.parametrize("name", ["ccbc_bus", "ccbc_bus_quick", "cwtvc_truck", "compare_eds"])
def test_shipped_plans_load(name: str) -> None:
    plan = load_plan(PLANS / f"{name}.yaml")
    assert plan.name == name
    assert len(plan.sha256) == 64 and plan.text == (PLANS / f"{name}.yaml").read_text()
    assert plan.checks, "every shipped plan has checks"


def test_bus_setup_is_table_1_in_si() -> None:
    setup = load_plan(PLANS / "ccbc_bus.yaml").to_setup()
    v, b, e = setup.vehicle, setup.battery, setup.eds
    assert (v.curb_mass_kg, v.payload_kg, v.mass_kg) == (12000.0, 5000.0, 17000.0)
    assert (v.final_drive_ratio, v.wheel_radius_m, v.drag_coefficient) == (6.5, 0.5, 0.65)
    assert (v.frontal_area_m2, v.rolling_resistance) == (7.5, 0.008)
    assert b.capacity_wh == 200_000.0  # 200 kWh
    assert b.initial_soc == 1.0 and b.ocv_soc[0] == 0.0 and b.ocv_soc[-1] == 1.0
    assert setup.termination.soc_threshold == pytest.approx(0.20)
    assert e.max_power_w == 250_000.0 and e.max_regen_power_w == 200_000.0  # kW -> W
    assert e.torque_t90_s == pytest.approx(0.060)  # 60 ms
    assert Path(e.efficiency_map_file).is_file()  # package:data/... resolved
    assert setup.control.dt_s == 0.010 and setup.control.mode == "preview"
    assert setup.torque_step is not None and setup.torque_step.to_torque_nm == 1000.0
    assert setup.cycle == "CCBC"


def test_grade_percent_becomes_an_angle(plan_dir: Path) -> None:
    text = QUICK.replace("vehicle: vehicles/ccbc_bus.yaml",
                         "vehicle: vehicles/ccbc_bus.yaml\nconversion:\n  grade_pct: 5.0")
    setup = load_plan(write(plan_dir, text)).to_setup()
    assert setup.vehicle.grade.grade_rad == (pytest.approx(math.atan(0.05)),)  # 0.049958 rad


def test_plan_keys_override_the_vehicle_file_key_by_key(plan_dir: Path) -> None:
    text = QUICK.replace("vehicle: vehicles/ccbc_bus.yaml",
                         "vehicle:\n  file: vehicles/ccbc_bus.yaml\n  payload_kg: 0\n"
                         "eds:\n  max_power_kw: 200\nconversion:\n  regen_rule: paper")
    setup = load_plan(write(plan_dir, text)).to_setup()
    assert setup.vehicle.payload_kg == 0.0 and setup.vehicle.curb_mass_kg == 12000.0
    assert setup.eds.max_power_w == 200_000.0 and setup.eds.max_torque_nm == 2500.0
    assert setup.conversion.regen_rule == "paper" and setup.conversion.regen_torque_nm == 600.0


def test_comparison_systems_take_table_3_inputs() -> None:
    plan = load_plan(PLANS / "compare_eds.yaml")
    assert plan.system_names == ["A", "B", "C"]
    a, b, c = (plan.to_setup(s) for s in "ABC")
    assert [s.eds.peak_efficiency for s in (a, b, c)] == [0.95, 0.945, 0.938]
    assert [s.eds.torque_t90_s for s in (a, b, c)] == pytest.approx([0.050, 0.065, 0.080])
    density = [s.eds.max_torque_nm / s.eds.mass_kg for s in (a, b, c)]
    assert density == pytest.approx([12.5, 11.8, 10.5], abs=0.01)
    # each system's latencies are identified on its own bench (control.latency: identify)
    assert [s.control.latency for s in (a, b, c)] == ["identify"] * 3
    assert a.control.identify_s == 300.0  # the rest of control is the plan's
    assert "consumption" not in plan.text.split("systems:")[1].split("checks:")[0]


def test_meta_identifies_the_plan() -> None:
    plan = load_plan(PLANS / "ccbc_bus.yaml")
    meta = plan.meta()
    assert meta["plan_name"] == "ccbc_bus" and meta["plan_sha256"] == plan.sha256
    assert meta["title"] == plan.title and meta["regen_rule"] == "physical"


def test_vehicle_file_unpacks_for_the_demand_command() -> None:
    vehicle, conversion, eds = load_vehicle_file(PLANS / "vehicles" / "ccbc_bus.yaml")
    parts = load_vehicle_file(PLANS / "vehicles" / "ccbc_bus.yaml")
    assert vehicle.mass_kg == 17000.0 and conversion.regen_torque_nm == 600.0
    assert eds.max_torque_nm == 2500.0
    assert parts.battery is not None and parts.battery.max_discharge_current_a == 600.0


def test_a_plan_given_as_a_vehicle_file_is_one_line() -> None:
    with pytest.raises(PlanError) as err:
        load_vehicle_file(PLANS / "ccbc_bus_quick.yaml")  # edtest demand --vehicle PLAN
    assert str(err.value).startswith(f"{PLANS / 'ccbc_bus_quick.yaml'}: a test plan, not a "
                                     "vehicle file")
    assert "\n" not in str(err.value)


# --- bad input: one line, file:line field: expected ..., got ... -----------------------------
def test_negative_mass(plan_dir: Path) -> None:
    text = QUICK.replace("vehicle: vehicles/ccbc_bus.yaml",
                         "vehicle:\n  file: vehicles/ccbc_bus.yaml\n  curb_mass_kg: -5")
    path = write(plan_dir, text)
    line = line_of(text, "curb_mass_kg: -5")
    assert error_of(path) == f"{path}:{line} vehicle.curb_mass_kg: expected a number > 0, got -5"


def test_negative_mass_in_the_vehicle_file_names_that_file(plan_dir: Path) -> None:
    vfile = plan_dir / "vehicles" / "ccbc_bus.yaml"
    vtext = vfile.read_text().replace("curb_mass_kg: 12000", "curb_mass_kg: -12000")
    vfile.write_text(vtext)
    msg = error_of(write(plan_dir, QUICK))
    assert msg == (f"{vfile}:{line_of(vtext, 'curb_mass_kg')} vehicle.curb_mass_kg: "
                   "expected a number > 0, got -12000")


def test_unknown_key_with_did_you_mean(plan_dir: Path) -> None:
    text = QUICK.replace("  mode: preview", "  mdoe: preview")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'mdoe')} control.mdoe: unknown key; "
                              "did you mean 'mode'?")


def test_unknown_top_level_section(plan_dir: Path) -> None:
    text = QUICK.replace("termination:", "terminaton:")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'terminaton')} terminaton: unknown key; "
                              "did you mean 'termination'?")


def test_wrong_type(plan_dir: Path) -> None:
    text = QUICK.replace("step_s: 0.010", "step_s: fast")
    path = write(plan_dir, text)
    assert error_of(path) == f"{path}:{line_of(text, 'step_s')} control.step_s: expected a number, got 'fast'"


def test_wrong_literal_suggests(plan_dir: Path) -> None:
    text = QUICK.replace("  mode: preview", "  mode: preveiw")
    msg = error_of(write(plan_dir, text))
    assert msg.endswith("control.mode: expected 'preview' or 'none', got 'preveiw'; did you mean 'preview'?")


def test_yaml_syntax_error(plan_dir: Path) -> None:
    text = QUICK.replace("  mode: preview", "  mode: [preview")
    path = write(plan_dir, text)
    msg = error_of(path)
    assert msg.startswith(f"{path}:{line_of(text, 'mode: [preview') + 1}: YAML syntax error: ")
    assert "\n" not in msg


def test_missing_cycle_file(plan_dir: Path) -> None:
    text = QUICK.replace("  name: CCBC ", "  path: cycles/mine.csv ")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'mine.csv')} cycle.path: cycle file not found: "
                              f"'cycles/mine.csv' (looked for {plan_dir / 'cycles' / 'mine.csv'})")


def test_bad_row_in_a_cycle_csv_names_the_csv_line(plan_dir: Path) -> None:
    (plan_dir / "mine.csv").write_text("time_s,speed_kmh\n0,0\n1,-3.2\n2,0\n")
    text = QUICK.replace("  name: CCBC ", "  path: mine.csv ")
    msg = error_of(write(plan_dir, text))
    assert msg.startswith(f"{plan_dir / 'mine.csv'}:3 ") and "-3.2" in msg


def test_missing_vehicle_file(plan_dir: Path) -> None:
    text = QUICK.replace("vehicles/ccbc_bus.yaml", "vehicles/nobus.yaml")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'nobus')} vehicle: vehicle file not found: "
                              f"'vehicles/nobus.yaml' (looked for {plan_dir / 'vehicles' / 'nobus.yaml'})")


def test_missing_efficiency_map_file(plan_dir: Path) -> None:
    text = QUICK.replace("vehicle: vehicles/ccbc_bus.yaml",
                         "vehicle: vehicles/ccbc_bus.yaml\neds:\n  efficiency_map_file: maps/eds.csv")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'maps/eds.csv')} eds.efficiency_map_file: "
                              f"efficiency map file not found: 'maps/eds.csv' (looked for "
                              f"{plan_dir / 'maps' / 'eds.csv'})")


def test_unknown_check_type(plan_dir: Path) -> None:
    text = QUICK.replace("type: speed_rms", "type: speed_rsm")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'speed_rsm')} checks[1].type: unknown check "
                              "type 'speed_rsm'; did you mean 'speed_rms'?")


def test_unknown_check_parameter(plan_dir: Path) -> None:
    text = QUICK.replace("max_kmh: 1.0", "max_kph: 1.0")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'max_kph')} checks[1].max_kph: unknown key; "
                              "did you mean 'max_kmh'?")


def test_road_test_row_naming_an_unknown_point(plan_dir: Path) -> None:
    text = FULL.replace("{point: high_speed_low_torque", "{point: high_speed_low_torq")
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'high_speed_low_torq,')} "
                              "road_test.rows[2].point: unknown operating point "
                              "'high_speed_low_torq'; did you mean 'high_speed_low_torque'?")


def test_check_needing_a_missing_section(plan_dir: Path) -> None:
    text = QUICK.split("torque_step:")[0] + "checks:" + QUICK.split("checks:")[1]
    path = write(plan_dir, text)
    assert error_of(path) == (f"{path}:{line_of(text, 'type: torque_response')} checks[4].type: "
                              "check type 'torque_response' needs a torque_step section in the plan")


def test_several_errors_one_line_each_in_file_order(plan_dir: Path) -> None:
    text = QUICK.replace("step_s: 0.010", "step_s: -1").replace("jitter_s: 0.002", "jiter_s: 0.002")
    path = write(plan_dir, text)
    with pytest.raises(PlanErrors) as err:
        load_plan(path)
    lines = str(err.value).splitlines()
    assert lines == [
        f"{path}:{line_of(text, 'step_s')} control.step_s: expected a number > 0, got -1",
        f"{path}:{line_of(text, 'jiter_s')} plant.jiter_s: unknown key; did you mean 'jitter_s'?",
    ]


def test_duplicate_check_names(plan_dir: Path) -> None:
    text = QUICK.replace("name: speed_tracking", "name: cycle_following")
    path = write(plan_dir, text)
    first = line_of(text, "name: cycle_following")
    second = line_of(text.replace("name: cycle_following", "X", 1), "name: cycle_following")
    assert error_of(path) == (f"{path}:{second} checks[1].name: duplicate check name "
                              f"'cycle_following' (first on line {first})")


def test_threshold_above_initial_soc(plan_dir: Path) -> None:
    text = QUICK.replace("soc_threshold_pct: 20 ", "soc_threshold_pct: 99 ").replace(
        "vehicle: vehicles/ccbc_bus.yaml", "vehicle: vehicles/ccbc_bus.yaml\nbattery:\n  initial_soc_pct: 90")
    msg = error_of(write(plan_dir, text))
    assert msg.endswith("termination.soc_threshold_pct: expected a threshold below the initial SOC "
                        "(90 %), got 99")


def test_an_inline_vehicle_gives_the_same_setup_as_the_vehicle_file(plan_dir: Path) -> None:
    vtext = (PLANS / "vehicles" / "ccbc_bus.yaml").read_text()
    sections = vtext[vtext.index("\nvehicle:"):]  # without the file's own title and notes
    text = QUICK.replace("vehicle: vehicles/ccbc_bus.yaml", sections)
    inline = load_plan(write(plan_dir, text)).to_setup()
    assert inline == load_plan(PLANS / "ccbc_bus_quick.yaml").to_setup()


def test_check_lines_point_at_the_check(plan_dir: Path) -> None:
    plan = load_plan(PLANS / "ccbc_bus_quick.yaml")
    assert plan.line_of("checks", 1) == line_of(QUICK, "- name: speed_tracking")
