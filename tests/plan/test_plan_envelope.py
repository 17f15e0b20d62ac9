"""The cycle's demand against the envelopes before any run (edtest.plan.envelope, issue 10).

Each finding is triggered by a shipped plan changed by one value, and its message is checked for
the numbers: what the cycle demands, where, the limit, and how long / how much energy it affects.
The truck plan's numbers (C-WTVC, 18.6 t): peak 3313.6 rpm at t = 1688 s (87.8 km/h), 1428.9 N*m at
t = 50 s, 205.0 kW at t = 1442 s; the EDS 2500 N*m / 250 kW / 3500 rpm; the dyno 4000 N*m /
4500 rpm; the battery 500 V x 900 A.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from plan_text import line_of

from edtest import session, session_run
from edtest.cli import main
from edtest.errors import PlanError
from edtest.plan import load_plan
from edtest.plan.cli import validate_command
from edtest.plan.envelope import plan_findings
from edtest.plan.envelope_power import map_eta
from edtest.plan.findings import Finding
from edtest.plant.eds import map_arrays, map_efficiency
from edtest.session_run import load_checked_plan

REPO = Path(__file__).resolve().parents[2]
PLANS = REPO / "testplans"
TRUCK = (PLANS / "cwtvc_truck.yaml").read_text(encoding="utf-8")
TRUCK_VEHICLE = "vehicle: vehicles/rigid_truck_18t.yaml"
SHIPPED = sorted(p.name for p in PLANS.glob("*.yaml"))


def truck(plan_dir: Path, old: str, new: str) -> Path:
    """The truck plan with one text replaced (it must occur)."""
    assert old in TRUCK
    path = plan_dir / "truck.yaml"
    path.write_text(TRUCK.replace(old, new, 1), encoding="utf-8")
    return path


def with_section(plan_dir: Path, section: str) -> Path:
    """The truck plan with one value of a section set in the plan (over its vehicle file)."""
    return truck(plan_dir, TRUCK_VEHICLE, f"{TRUCK_VEHICLE}\n{section}")


def findings_of(path: Path) -> list[Finding]:
    return plan_findings(load_plan(path))


def only(findings: list[Finding], field: str) -> Finding:
    matching = [f for f in findings if f.field == field]
    assert len(matching) == 1, [f.format() for f in findings]
    return matching[0]


# --- the shipped plans ------------------------------------------------------------------------
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_plans_are_within_every_envelope(name: str) -> None:
    path = PLANS / name
    assert plan_findings(load_plan(path)) == []
    out, err = io.StringIO(), io.StringIO()
    assert validate_command(path, out=out, err=err) == 0
    assert err.getvalue() == "" and "valid" in out.getvalue()


# --- errors: the plan cannot be run as written ------------------------------------------------
def test_demand_above_the_eds_max_speed_is_an_error(plan_dir: Path) -> None:
    # i0 7.0 -> 7.5: 87.8 km/h is 3550.3 rpm, above the EDS's 3500 rpm (and nothing else)
    path = truck(plan_dir, TRUCK_VEHICLE,
                 "vehicle: {file: vehicles/rigid_truck_18t.yaml, final_drive_ratio: 7.5}")
    found = findings_of(path)
    f = only(found, "eds.max_speed_rpm")
    assert f.severity == "error" and len(found) == 1
    vfile = plan_dir / "vehicles" / "rigid_truck_18t.yaml"
    assert (f.file, f.line) == (str(vfile), line_of(vfile.read_text(), "max_speed_rpm: 3500"))
    assert f.message == ("the cycle demands 3550.3 rpm at t = 1688.0 s (87.8 km/h), the EDS gives "
                         "3500.0 rpm (above it for 174.0 s of the cycle)")


def test_demand_above_the_dyno_max_speed_is_an_error(plan_dir: Path) -> None:
    path = truck(plan_dir, "    max_speed_rpm: 4500", "    max_speed_rpm: 3000")
    f = only(findings_of(path), "plant.dyno.max_speed_rpm")
    assert f.severity == "error"
    assert (f.file, f.line) == (str(path), line_of(TRUCK, "    max_speed_rpm: 4500"))
    assert f.format() == (f"{path}:{f.line} plant.dyno.max_speed_rpm: the cycle demands 3313.6 rpm "
                          "at t = 1688.0 s (87.8 km/h), the dyno gives 3000.0 rpm at the motor "
                          "shaft (above it for 288.0 s of the cycle)")


def test_demand_above_the_limit_monitor_speed_is_an_error(plan_dir: Path) -> None:
    path = truck(plan_dir, "  max_speed_rpm: 3600 ", "  max_speed_rpm: 3000 ")
    f = only(findings_of(path), "limits.max_speed_rpm")
    assert f.severity == "error" and f.line == line_of(TRUCK, "  max_speed_rpm: 3600 ")
    assert "the limit monitor stops the run above 3000.0 rpm (above it for 288.0 s" in f.message


def test_torque_beyond_the_dyno_rating_is_an_error(plan_dir: Path) -> None:
    # the dyno holds the EDS's 1428.9 N*m less the 48.3 N*m accelerating 3.7 kg*m^2 at t = 50 s
    path = truck(plan_dir, "    max_torque_nm: 4000", "    max_torque_nm: 1000")
    f = only(findings_of(path), "plant.dyno.max_torque_nm")
    assert f.severity == "error" and f.line == line_of(TRUCK, "    max_torque_nm: 4000")
    assert f.message == ("the dyno must apply 1380.7 N*m at the motor shaft at t = 50.0 s (EDS "
                         "torque 1428.9 N*m, inertia torque (J_rotor + J_dyno) d(omega)/dt 48.3 "
                         "N*m), its rating is 1000.0 N*m (above it for 75.0 s of the cycle)")


def test_eds_torque_beyond_the_limit_monitor_is_an_error(plan_dir: Path) -> None:
    path = truck(plan_dir, "  max_torque_nm: 2700 ", "  max_torque_nm: 1400 ")
    f = only(findings_of(path), "limits.max_torque_nm")
    assert f.severity == "error"
    assert f.message == ("the EDS delivers 1428.9 N*m at t = 50.0 s, the limit monitor stops the "
                         "run above 1400.0 N*m")


def test_validate_and_a_run_refuse_an_envelope_error(plan_dir: Path) -> None:
    path = truck(plan_dir, "    max_speed_rpm: 4500", "    max_speed_rpm: 3000")
    out, err = io.StringIO(), io.StringIO()
    assert validate_command(path, out=out, err=err) == 4
    assert out.getvalue() == "" and "Traceback" not in err.getvalue()
    assert err.getvalue().splitlines() == [only(findings_of(path), "plant.dyno.max_speed_rpm")
                                           .format()]
    with pytest.raises(PlanError, match=r"plant.dyno.max_speed_rpm: the cycle demands 3313.6 rpm"):
        load_checked_plan(path)


# --- warnings: runnable, with the numbers -----------------------------------------------------
def test_too_little_eds_power_is_a_warning_with_time_and_energy(plan_dir: Path) -> None:
    path = with_section(plan_dir, "eds: {max_power_kw: 150}")
    found = findings_of(path)
    f = only(found, "eds.max_power_kw")
    assert f.severity == "warning" and len(found) == 1
    assert (f.file, f.line) == (str(path), line_of(TRUCK, TRUCK_VEHICLE) + 1)
    assert f.format() == (f"{path}:{f.line} eds.max_power_kw: warning: the cycle demands 205.0 kW "
                          "at t = 1442.0 s, the EDS gives 150.0 kW (torque-limited for 5.0 s, "
                          "0.2 % of the motoring energy)")
    out, err = io.StringIO(), io.StringIO()
    assert validate_command(path, out=out, err=err) == 0  # valid, with the warning
    assert err.getvalue() == f.format() + "\n" and "valid plan" in out.getvalue()
    assert load_checked_plan(path)[1] == [f.format()]


def test_too_little_eds_torque_is_a_warning(plan_dir: Path) -> None:
    f = only(findings_of(with_section(plan_dir, "eds: {max_torque_nm: 1200}")), "eds.max_torque_nm")
    assert f.severity == "warning"
    assert f.message == ("the cycle demands 1428.9 N*m at t = 50.0 s, the EDS gives 1200.0 N*m "
                         "(torque-limited for 13.0 s, 0.1 % of the motoring energy)")


def test_a_heavy_truck_is_torque_and_power_limited(plan_dir: Path) -> None:
    # the example: a 49 t truck on an EDS too small for it (here 250 kW, needing 499 kW)
    path = truck(plan_dir, TRUCK_VEHICLE,
                 "vehicle: {file: vehicles/rigid_truck_18t.yaml, payload_kg: 37500}")
    found = findings_of(path)
    assert [f.field for f in found] == ["eds.max_torque_nm", "eds.max_power_kw"]
    assert all(f.severity == "warning" for f in found)
    assert found[0].message == ("the cycle demands 3764.2 N*m at t = 50.0 s, the EDS gives "
                                "2500.0 N*m (torque-limited for 47.0 s, 0.5 % of the motoring "
                                "energy)")
    assert found[1].message == ("the cycle demands 498.8 kW at t = 1442.0 s, the EDS gives "
                                "250.0 kW (torque-limited for 159.0 s, 4.0 % of the motoring "
                                "energy)")


def test_a_map_narrower_than_the_eds_speed_is_a_warning(plan_dir: Path) -> None:
    f = only(findings_of(with_section(plan_dir, "eds: {max_speed_rpm: 6000}")),
             "eds.efficiency_map_file")
    assert f.severity == "warning"
    assert f.line == line_of((plan_dir / "vehicles" / "rigid_truck_18t.yaml").read_text(),
                             "efficiency_map_file:")
    assert f.message == ("the map covers 0.0 to 3500.0 rpm, the EDS runs to 6000.0 rpm: beyond "
                         "the map eta is held at its edge (the cycle spends 0.0 s beyond it; its "
                         "peak is 3313.6 rpm)")


def test_a_map_narrower_than_the_eds_torque_is_a_warning(plan_dir: Path) -> None:
    f = only(findings_of(with_section(plan_dir, "eds: {max_torque_nm: 3000}")),
             "eds.efficiency_map_file")
    assert f.message == ("the map covers -2500.0 to 2500.0 N*m, the EDS runs from -2000.0 to "
                         "3000.0 N*m: beyond the map eta is held at its edge (the cycle spends "
                         "0.0 s beyond it)")


def test_a_battery_short_at_its_minimum_voltage_is_a_warning(plan_dir: Path) -> None:
    path = with_section(plan_dir, "battery: {max_discharge_current_a: 300}")
    f = only(findings_of(path), "battery.max_discharge_current_a")
    assert f.severity == "warning" and f.line == line_of(TRUCK, TRUCK_VEHICLE) + 1
    assert f.message == ("the EDS draws up to 214.3 kW at t = 1442.0 s (205.0 kW at the shaft, "
                         "eta 95.6 % from the map), the battery gives 500.0 V x 300.0 A = 150.0 kW "
                         "at its minimum voltage (short for 8.0 s of the cycle)")


def test_the_paper_rule_recovering_more_than_the_cycle_spends_is_a_warning(plan_dir: Path) -> None:
    # C-WTVC with T_k = 600 N*m (the example); its -600 N*m also exceeds the 200 kW regen
    # power at high speed
    found = findings_of(with_section(plan_dir, "conversion: {regen_rule: paper}"))
    f = only(found, "conversion.regen_torque_nm")
    assert f.severity == "warning"
    assert f.line == line_of((plan_dir / "vehicles" / "rigid_truck_18t.yaml").read_text(),
                             "regen_torque_nm: 600")
    assert f.message == ("the paper rule with T_k = 600.0 N*m recovers 20.23 kWh at the shaft a "
                         "cycle, more than the 18.40 kWh it spends (110.0 %; braking frees 7.78 "
                         "kWh at the wheels): the battery gains charge over the cycle")
    regen = only(found, "eds.max_regen_power_kw")
    assert regen.message == ("the cycle demands -208.2 kW at t = 1688.0 s, the EDS gives -200.0 kW "
                             "(torque-limited for 119.0 s, 0.9 % of the regenerated energy)")


def test_a_comparison_plan_names_the_system_field(plan_dir: Path) -> None:
    text = (PLANS / "compare_eds.yaml").read_text(encoding="utf-8")
    mass = "      mass_kg: 200.0 "  # system A's eds
    assert mass in text
    path = plan_dir / "compare.yaml"
    path.write_text(text.replace(mass, "      max_power_kw: 140\n" + mass, 1), encoding="utf-8")
    line = line_of(text, mass)
    f = only(findings_of(path), "systems[0].eds.max_power_kw")  # A only: B and C have 250 kW
    assert f.severity == "warning" and f.line == line
    assert f.message.startswith("the cycle demands 146.6 kW at t = ")
    assert "the EDS gives 140.0 kW (torque-limited for " in f.message


@pytest.mark.slow
def test_the_pytest_plugin_refuses_errors_and_shows_warnings_at_the_start(
        plan_dir: Path, pytester: pytest.Pytester) -> None:
    bad = truck(plan_dir, "    max_speed_rpm: 4500", "    max_speed_rpm: 3000")
    # in a subprocess: an in-process pytester run drops the compiled modules it imported, and
    # the next test that imports them fails (numba's duplicate registration)
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--testplan", str(bad),
                                           "--no-report")
    assert result.ret == 4
    result.stderr.fnmatch_lines(["*plant.dyno.max_speed_rpm: the cycle demands 3313.6 rpm*"])
    warned = with_section(plan_dir, "eds: {max_power_kw: 150}")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--testplan", str(warned),
                                           "--no-report", "--collect-only")
    assert result.ret == 0
    result.stdout.fnmatch_lines(["edtest: *eds.max_power_kw: warning: the cycle demands 205.0 kW*"])


def test_the_map_lookup_is_the_plants() -> None:
    speed, torque, eta = map_arrays(load_plan(PLANS / "cwtvc_truck.yaml").to_setup().eds)
    rng = np.random.default_rng(1)
    n = np.concatenate([rng.uniform(-500.0, 4000.0, 200), speed[:3], [speed[-1], 0.0]])
    t = np.concatenate([rng.uniform(-3000.0, 3000.0, 200), torque[:3], [torque[-1], 0.0]])
    expected = [map_efficiency(a, b, speed, torque, eta) for a, b in zip(n, t, strict=True)]
    np.testing.assert_allclose(map_eta(n, t, speed, torque, eta), expected, rtol=1e-12)


def test_edtest_run_refuses_an_envelope_error_before_the_bench(
        plan_dir: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(session_run, "execute_plan",
                        lambda *args, **kwargs: pytest.fail("the bench was opened"))
    path = truck(plan_dir, "    max_speed_rpm: 4500", "    max_speed_rpm: 3000")
    assert main(["run", str(path), "--bench", "sim", "--report-dir", str(plan_dir / "r")]) == 4
    err = capsys.readouterr().err
    assert err.splitlines() == [f"edtest: {path}:{line_of(TRUCK, '    max_speed_rpm: 4500')} "
                                "plant.dyno.max_speed_rpm: the cycle demands 3313.6 rpm at t = "
                                "1688.0 s (87.8 km/h), the dyno gives 3000.0 rpm at the motor shaft "
                                "(above it for 288.0 s of the cycle)"]


def test_edtest_run_prints_the_warnings_once_at_the_start(
        plan_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    runs: list[str | None] = []

    def execute(plan: object, system: str | None, **kwargs: object) -> session.PlanRun:
        runs.append(system)
        return session.PlanRun(plan, system, session.BenchOptions())  # type: ignore[arg-type]

    monkeypatch.setattr(session_run, "execute_plan", execute)
    path = with_section(plan_dir, "eds: {max_power_kw: 150}")
    stream = io.StringIO()
    session_run.run_plan_file(path, report_dir=None, progress_stream=stream)
    assert runs == [None]
    warning = only(findings_of(path), "eds.max_power_kw").format()
    assert stream.getvalue().splitlines()[0] == f"edtest: {warning}"
    assert stream.getvalue().count("warning:") == 1


# --- the torque step (issue 9: inside the EDS envelope, as the bench can run it) -----------------
QUICK = (PLANS / "ccbc_bus_quick.yaml").read_text(encoding="utf-8")


def quick(plan_dir: Path, old: str, new: str) -> Path:
    assert old in QUICK
    path = plan_dir / "quick.yaml"
    path.write_text(QUICK.replace(old, new, 1), encoding="utf-8")
    return path


def test_a_torque_step_beyond_the_eds_envelope_is_an_error(plan_dir: Path) -> None:
    # 2450 N*m is below the EDS's 2500 N*m peak, but at 1000 rpm its 250 kW allow 2387.3 N*m
    path = quick(plan_dir, "  to_torque_nm: 1000 ", "  to_torque_nm: 2450 ")
    f = only(findings_of(path), "torque_step.to_torque_nm")
    assert f.severity == "error" and f.line == line_of(QUICK, "  to_torque_nm: 1000 ")
    assert f.message == ("2450.0 N*m at 1000.0 rpm is outside the EDS envelope there (-1909.9 ... "
                         "2387.3 N*m, eds): the EDS would clip the step")
    assert validate_command(path) == 4


def test_a_torque_step_too_fast_for_the_bench_is_an_error(plan_dir: Path) -> None:
    path = quick(plan_dir, "  speed_rpm: 1000 ", "  speed_rpm: 3550 ")
    f = only(findings_of(path), "torque_step.speed_rpm")
    assert f.severity == "error"
    assert f.message.startswith("the torque step runs at 3550.0 rpm, the bench allows below 3500.0 rpm")


def test_a_regenerative_torque_step_inside_the_envelope_is_accepted(plan_dir: Path) -> None:
    path = quick(plan_dir, "  to_torque_nm: 1000 ", "  to_torque_nm: -1500 ")
    assert not [f for f in findings_of(path) if f.field.startswith("torque_step")]
