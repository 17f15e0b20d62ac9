"""The pytest plugin on a fake bench run: collection, verdicts, exit codes, summary, JUnit, bad input."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from plugin_synth import FakeRuns

import edtest.bench.factory  # noqa: F401  (imported once here: pytester's in-process runs
import edtest.metrics.core  # noqa: F401   drop modules first imported inside them, and
import edtest.plan  # noqa: F401           re-importing these each run costs ~1 s)
import edtest.plant.eds  # noqa: F401
import edtest.pytest_plugin  # noqa: F401
import edtest.session as session
from edtest.errors import BenchConnectionError
from edtest.progress import ProgressLine
from edtest.record import StopCode

PLANS = Path(__file__).resolve().parents[2] / "testplans"
QUICK = (PLANS / "ccbc_bus_quick.yaml").read_text(encoding="utf-8")
BASE = QUICK.split("\nchecks:")[0]
CHECKS = """
checks:
  - name: energy
    type: energy_consumption
    max_kwh_per_100km: 300     # the fake run: 277.8 kWh/100 km
  - name: current
    type: battery_current
  - name: winding
    type: temperature
    part: winding
    max_c: {max_c}             # the fake run peaks at 60 degC
"""


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> FakeRuns:
    runs = FakeRuns()
    monkeypatch.setattr(session, "run_on_bench", runs)
    return runs


@pytest.fixture
def plans(pytester: pytest.Pytester) -> Path:
    shutil.copytree(PLANS / "vehicles", pytester.path / "vehicles")
    return pytester.path


def write_plan(where: Path, name: str = "plan.yaml", max_c: float = 160, text: str | None = None) -> Path:
    path = where / name
    path.write_text(text if text is not None else BASE + CHECKS.format(max_c=max_c), encoding="utf-8")
    return path


#: Inner runs leave out plugins that would be re-imported on every in-process run (slow).
FAST = ("-p", "no:hypothesispytest", "-p", "no:benchmark")


def run(pytester: pytest.Pytester, *args: str) -> pytest.RunResult:
    return pytester.runpytest_inprocess(*FAST, "--no-report", *args)


def test_a_passing_plan(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    write_plan(plans)
    result = run(pytester, "--testplan", "plan.yaml", "-v")
    assert result.ret == 0
    result.assert_outcomes(passed=3)
    result.stdout.fnmatch_lines(["*plan.yaml::energy PASSED*", "*plan.yaml::current PASSED*",
                                 "*plan.yaml::winding PASSED*"])
    assert len(fake.calls) == 1, "one bench run per plan, shared by its items"
    bench, setup, meta = fake.calls[0]
    assert bench.spec == "sim" and bench.profile is None and bench.realtime is None
    assert setup.termination.max_cycles == 1 and meta["plan_name"] == "plan"


def test_a_failing_check_exits_1_naming_it(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    write_plan(plans, max_c=50)
    result = run(pytester, "--testplan", "plan.yaml")
    assert result.ret == 1
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.fnmatch_lines([
        "*_ temperature check winding _*",
        "winding: peak winding temperature 60 degC (limit <= 50 degC): FAIL",
        "FAILED plan.yaml::winding - winding: peak winding temperature 60 degC*",
    ])
    assert "Traceback" not in result.stdout.str()


def test_terminal_summary(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    write_plan(plans, max_c=50)
    result = run(pytester, "--testplan", "plan.yaml", "--bench", "virtual")
    result.stdout.fnmatch_lines([
        "*= edtest =*",
        "plan: plan.yaml (sha256 *) on bench virtual",
        "  stop: cycle count reached; 1 whole cycle, 1.0 km, 100 s",
        "  energy 277.8 kWh/100 km (DC side), regen 0.0 %, final SOC 99.0 %",
        "  speed tracking RMS 0 km/h, in band 100.00 %",
        "  checks: 2 passed, 1 failed (winding)",
        "  report: not written (--no-report)",
    ])


def test_junit_xml_carries_the_measured_values(pytester: pytest.Pytester, plans: Path,
                                               fake: FakeRuns) -> None:
    write_plan(plans, max_c=50)
    run(pytester, "--testplan", "plan.yaml", "--junitxml", "out.xml")
    cases = {c.get("name"): c for c in ET.parse(pytester.path / "out.xml").iter("testcase")}
    props = {p.get("name"): p.get("value") for p in cases["winding"].iter("property")}
    assert props["check_type"] == "temperature" and props["unit"] == "degC"
    assert float(props["measured"]) == pytest.approx(60.0) and props["limit"] == "<= 50"
    assert props["verdict"] == "fail" and len(props["plan_sha256"]) == 64
    assert cases["winding"].find("failure") is not None and cases["energy"].find("failure") is None


def test_progress_line(pytester: pytest.Pytester, plans: Path, fake: FakeRuns,
                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ProgressLine, "LINE_EVERY_S", 0.0)
    text = BASE.replace("  max_cycles: 1 ", "  # no cycle count ") + CHECKS.format(max_c=160)
    write_plan(plans, text=text)
    result = run(pytester, "--testplan", "plan.yaml")
    # SOC 1.0 at the start of cycle 1, 0.95 at cycle 2: 5 points per cycle, and the 0.75 left
    # above the 20 % threshold are 15 cycles from cycle 2 on: ~16 in all; at cycle 3 (0.90):
    # still 0.05 per cycle, 14 cycles from cycle 3 on: ~16
    result.stdout.fnmatch_lines([
        "edtest plan: cycle 1 of ?  SOC 100.0 %  elapsed 0:00:10  ETA 0:00:30",
        "edtest plan: cycle 2 of ~16  SOC 95.0 %  elapsed 0:00:20  ETA 0:00:30",
        "edtest plan: cycle 3 of ~16  SOC 90.0 %  elapsed 0:00:30  ETA 0:00:30",
    ])


def test_the_report_is_written_once_per_run(pytester: pytest.Pytester, plans: Path, fake: FakeRuns,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    import edtest.report

    written = []

    def fake_folder(record, metrics, results, *, plan_path, plan_text, out_root, pdf, name=None,
                    data_files=None):
        written.append((plan_path.name, len(results), pdf, plan_text))
        # the session started them into this folder when the run ended (and closes them)
        assert data_files is not None and data_files.folder == Path(out_root) / name
        folder = Path(out_root) / name  # the run folder the run streamed into
        assert (folder / "journal.jsonl").is_file()
        return folder

    monkeypatch.setattr(edtest.report, "write_run_folder", fake_folder)
    write_plan(plans)
    result = pytester.runpytest_inprocess(*FAST, "--testplan", "plan.yaml", "--report-dir", "out",
                                          "--no-pdf")
    assert result.ret == 0
    assert written == [("plan.yaml", 3, False, (plans / "plan.yaml").read_text())]
    result.stdout.fnmatch_lines([f"  report: {plans / 'out'}/plan-*/report.html"])


def test_a_failing_report_writer_is_shown_and_fails_the_session(
        pytester: pytest.Pytester, plans: Path, fake: FakeRuns, monkeypatch: pytest.MonkeyPatch) -> None:
    import edtest.report

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(edtest.report, "write_run_folder", broken)
    write_plan(plans)
    result = pytester.runpytest_inprocess(*FAST, "--testplan", "plan.yaml")
    result.assert_outcomes(passed=3)
    assert result.ret == 1
    result.stdout.fnmatch_lines(["  report: NOT WRITTEN: OSError: disk full"])


@pytest.mark.slow
def test_an_unexpected_run_error_fails_every_item_without_rerunning(
        pytester: pytest.Pytester, plans: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []

    def crash(bench, setup, *, meta, progress, log_dir=None, stream=None, resume=None):
        calls.append(bench.spec)
        raise RuntimeError("bench driver crashed")

    monkeypatch.setattr(session, "run_on_bench", crash)
    write_plan(plans)
    result = run(pytester, "--testplan", "plan.yaml")
    result.assert_outcomes(failed=3)
    assert calls == ["sim"]
    result.stdout.fnmatch_lines(["*RuntimeError: bench driver crashed*", "  run failed: bench driver crashed"])


def test_a_comparison_plan_runs_each_system(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    text = BASE + CHECKS.format(max_c=160) + """
systems:
  - {name: A, eds: {peak_efficiency_pct: 95.0, torque_t90_ms: 50}}
  - {name: B, eds: {peak_efficiency_pct: 94.5, torque_t90_ms: 65}}
"""
    write_plan(plans, text=text)
    result = run(pytester, "--testplan", "plan.yaml", "-v")
    assert result.ret == 0
    result.assert_outcomes(passed=6)
    result.stdout.fnmatch_lines(["*plan.yaml::A::energy PASSED*", "*plan.yaml::B::winding PASSED*"])
    assert [c[1].eds.peak_efficiency for c in fake.calls] == [0.95, 0.945]
    assert [c[2]["plan_name"] for c in fake.calls] == ["plan-A", "plan-B"]


def test_a_comparison_plan_writes_the_comparison(pytester: pytest.Pytester, plans: Path,
                                                fake: FakeRuns, monkeypatch: pytest.MonkeyPatch) -> None:
    import edtest.report

    seen = []

    def fake_compare(entries, *, out_root, plan_path, plan_text, pdf):
        seen.append([label for label, *_ in entries])
        return Path(out_root) / "plan-compare"

    monkeypatch.setattr(edtest.report, "write_run_folder", lambda *a, **k: Path(k["out_root"]) / "r")
    monkeypatch.setattr(edtest.report, "write_comparison", fake_compare)
    text = BASE + CHECKS.format(max_c=160) + "\nsystems:\n  - {name: A}\n  - {name: B}\n"
    write_plan(plans, text=text)
    result = pytester.runpytest_inprocess(*FAST, "--testplan", "plan.yaml", "--report-dir", "out")
    assert result.ret == 0 and seen == [["A", "B"]]
    result.stdout.fnmatch_lines([f"comparison report: {plans / 'out' / 'plan-compare' / 'comparison.html'}"])


def test_an_aborted_run_fails_the_checks_that_need_a_completed_run(
        pytester: pytest.Pytester, plans: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(session, "run_on_bench", FakeRuns(stop=StopCode.LIMIT_CURRENT))
    write_plan(plans)
    result = run(pytester, "--testplan", "plan.yaml")
    assert result.ret == 1
    result.assert_outcomes(passed=2, failed=1)
    result.stdout.fnmatch_lines(["energy: not evaluated: the run was aborted (over-current limit: "
                                 "700 A > 650 A, at t = 100.0 s) and this check needs a completed run: FAIL",
                                 "  stop: ABORTED: over-current limit*"])


def test_fixtures_for_users_own_tests(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    write_plan(plans)
    pytester.makepyfile(test_mine="""
        def test_uses_the_run(plan, run_record):
            assert plan.name == "plan"
            assert run_record.setup == plan.to_setup()
            assert run_record.n_steps == 10_000

        def test_without_plans_elsewhere():
            assert True
    """)
    result = run(pytester, "--testplan", "plan.yaml", "test_mine.py")
    assert result.ret == 0
    result.assert_outcomes(passed=5)  # 3 checks + 2 own tests
    assert len(fake.calls) == 1, "the fixture shares the plan's cached run"


def test_plan_fixture_skips_without_a_testplan(pytester: pytest.Pytester) -> None:
    pytester.makepyfile(test_mine="def test_it(plan):\n    assert False\n")
    result = run(pytester)
    result.assert_outcomes(skipped=1)


@pytest.mark.slow
def test_a_bench_that_cannot_be_opened_exits_4(pytester: pytest.Pytester, plans: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    def no_bench(bench, setup, *, meta, progress, log_dir=None, stream=None, resume=None):
        raise BenchConnectionError("bench can0: SocketCAN channel 'can0' not found — is the interface up?")

    class ReachableBus:  # the up-front probe finds the interface; opening the bench then fails
        def shutdown(self) -> None:
            pass

    monkeypatch.setattr(edtest.bench.factory, "open_bus", lambda spec, **kw: ReachableBus())
    monkeypatch.setattr(session, "run_on_bench", no_bench)
    write_plan(plans)
    result = run(pytester, "--testplan", "plan.yaml", "--bench", "can0")
    assert result.ret == 4
    assert "bench can0: SocketCAN channel 'can0' not found" in result.stdout.str() + result.stderr.str()


def test_a_can_interface_that_is_not_there_is_a_usage_error_before_collection(
        pytester: pytest.Pytester, plans: Path) -> None:
    # this machine has no SocketCAN: the plugin's up-front probe of the interface fails
    write_plan(plans)
    result = run(pytester, "--testplan", "plan.yaml", "--bench", "socketcan:edtest_none0")
    assert result.ret == 4
    err = result.stderr.str()
    assert "ERROR: bench socketcan:edtest_none0:" in err and "not found" in err
    assert "Traceback" not in err + result.stdout.str()


# --- bad input: exit code 4, one line with file:line and field, no traceback -----------------
def usage_error(pytester: pytest.Pytester, *args: str) -> str:
    result = run(pytester, *args)
    assert result.ret == 4
    err = result.stderr.str()
    assert "Traceback" not in err + result.stdout.str()
    return err


BAD = {
    "syntax": (("  mode: preview", "  mode: [preview"), "{p}:{n}: YAML syntax error: ", 1),
    "unknown_key": (("  mode: preview", "  mdoe: preview"),
                    "{p}:{n} control.mdoe: unknown key; did you mean 'mode'?", 0),
    "wrong_type": (("step_s: 0.010", "step_s: fast"), "{p}:{n} control.step_s: expected a number, got 'fast'", 0),
    "missing_cycle": (("  name: CCBC ", "  path: nothere.csv "),
                      "{p}:{n} cycle.path: cycle file not found: 'nothere.csv'", 0),
    "unknown_check": (("type: battery_current", "type: battery_curent"),
                      "{p}:{n} checks[1].type: unknown check type 'battery_curent'; did you mean "
                      "'battery_current'?", 0),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_plan_is_a_usage_error(pytester: pytest.Pytester, plans: Path, case: str) -> None:
    (old, new), expected, extra_line = BAD[case]
    text = (BASE + CHECKS.format(max_c=160)).replace(old, new)
    write_plan(plans, text=text)
    n = next(i for i, line in enumerate(text.splitlines(), 1) if new.strip() in line) + extra_line
    err = usage_error(pytester, "--testplan", "plan.yaml")
    assert f"ERROR: {expected.format(p='plan.yaml', n=n)}" in err, err


def test_negative_mass_is_a_usage_error(pytester: pytest.Pytester, plans: Path) -> None:
    text = (BASE + CHECKS.format(max_c=160)).replace(
        "vehicle: vehicles/ccbc_bus.yaml", "vehicle:\n  file: vehicles/ccbc_bus.yaml\n  payload_kg: -5")
    write_plan(plans, text=text)
    n = next(i for i, line in enumerate(text.splitlines(), 1) if "payload_kg: -5" in line)
    err = usage_error(pytester, "--testplan", "plan.yaml")
    assert f"ERROR: plan.yaml:{n} vehicle.payload_kg: expected a number >= 0, got -5" in err


def test_road_test_row_naming_an_unknown_point_is_a_usage_error(pytester: pytest.Pytester,
                                                                plans: Path) -> None:
    text = BASE + CHECKS.format(max_c=160) + """
operating_points:
  - {name: low_speed_high_torque, speed_rpm: [100, 950], torque_nm: [1000, 2500]}
road_test:
  source: "paper Table 2"
  rows:
    - {point: low_speed_hgih_torque, efficiency_pct: 93.0}
"""
    write_plan(plans, text=text)
    n = len(text.splitlines())
    err = usage_error(pytester, "--testplan", "plan.yaml")
    assert (f"ERROR: plan.yaml:{n} road_test.rows[0].point: unknown operating point "
            "'low_speed_hgih_torque'; did you mean 'low_speed_high_torque'?") in err


def test_missing_testplan_path_is_a_usage_error(pytester: pytest.Pytester) -> None:
    err = usage_error(pytester, "--testplan", "plans/nothere.yaml")
    assert f"ERROR: --testplan plans/nothere.yaml: file not found ({pytester.path / 'plans' / 'nothere.yaml'})" in err


def test_a_testplan_folder_without_plans_is_a_usage_error(pytester: pytest.Pytester) -> None:
    # (it ran the whole testpaths suite instead)
    (pytester.path / "empty").mkdir()
    err = usage_error(pytester, "--testplan", "empty")
    assert f"ERROR: --testplan empty: no *.yaml plan in this folder ({pytester.path / 'empty'})" in err


def test_unknown_bench_interface_is_a_usage_error(pytester: pytest.Pytester, plans: Path) -> None:
    write_plan(plans)
    err = usage_error(pytester, "--testplan", "plan.yaml", "--bench", "nosuchbus:0")
    assert "ERROR: bench nosuchbus:0: python-can has no interface 'nosuchbus'" in err


def test_every_bad_plan_is_reported_at_once(pytester: pytest.Pytester, plans: Path) -> None:
    write_plan(plans, "a.yaml", text=BASE.replace("step_s: 0.010", "step_s: -1") + CHECKS.format(max_c=1))
    write_plan(plans, "b.yaml", text=BASE.replace("jitter_s:", "jiter_s:") + CHECKS.format(max_c=1))
    err = usage_error(pytester, "--testplan", "a.yaml", "--testplan", "b.yaml")
    assert "a.yaml:" in err and "control.step_s: expected a number > 0, got -1" in err
    assert "b.yaml:" in err and "plant.jiter_s: unknown key; did you mean 'jitter_s'?" in err


LAB_PROFILE = Path(__file__).resolve().parents[1] / "bench" / "data" / "lab_profile.yaml"


def test_a_lab_profile_reaches_the_bench(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    write_plan(plans)
    result = run(pytester, "--testplan", "plan.yaml", "--bench", "virtual",
                 "--bench-profile", str(LAB_PROFILE), "--realtime")
    assert result.ret == 0
    bench, _, _ = fake.calls[0]
    assert bench.spec == "virtual" and bench.realtime is True
    assert bench.profile == LAB_PROFILE


def test_a_bad_bench_profile_is_a_usage_error(pytester: pytest.Pytester, plans: Path, fake: FakeRuns) -> None:
    write_plan(plans)
    (plans / "lab.yaml").write_text("name: lab\ndbc: lab.dbc\nbogus_key: 1\n", encoding="utf-8")
    err = usage_error(pytester, "--testplan", "plan.yaml", "--bench", "virtual",
                      "--bench-profile", "lab.yaml")
    assert "lab.yaml" in err
    assert fake.calls == []
