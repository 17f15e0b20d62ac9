"""The ``edtest`` command line: demand export, a plan run without pytest, bad input."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from edtest.cli import main

REPO = Path(__file__).resolve().parents[1]
BUS = REPO / "testplans" / "vehicles" / "ccbc_bus.yaml"


def test_demand_export_writes_the_cycle_samples(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demand.csv"
    assert main(["demand", "--cycle", "CCBC", "--vehicle", str(BUS), "--out", str(out),
                 "--regen", "paper"]) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["time_s", "vehicle_speed_kmh", "motor_speed_rpm", "motor_torque_nm",
                             "force_n"]
    assert len(rows) == 1314  # CCBC's own samples
    # the paper's rule: every decelerating sample is -T_k = -600 N*m (the Table 1 bus file)
    assert min(float(r["motor_torque_nm"]) for r in rows) == pytest.approx(-600.0)
    # 60 km/h * 6.5 / (0.37699 * 0.5 m) = 2069.0 rpm
    assert max(float(r["motor_speed_rpm"]) for r in rows) == pytest.approx(2069.01, abs=0.01)
    assert "regen rule paper" in capsys.readouterr().out


def test_demand_with_an_unknown_cycle_is_one_line_and_exit_4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demand", "--cycle", "CCBX", "--vehicle", str(BUS),
                 "--out", str(tmp_path / "d.csv")]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did you mean CCBC?" in err[0]


def _plan_copy(tmp_path: Path, replace: tuple[str, str] | None = None) -> Path:
    shutil.copytree(REPO / "testplans" / "vehicles", tmp_path / "vehicles")
    text = (REPO / "testplans" / "ccbc_bus_quick.yaml").read_text(encoding="utf-8")
    if replace:
        assert replace[0] in text
        text = text.replace(*replace)
    path = tmp_path / "quick.yaml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow
def test_run_a_plan_without_pytest(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = _plan_copy(tmp_path)
    code = main(["run", str(plan), "--bench", "sim", "--report-dir", str(tmp_path / "r"), "--no-pdf"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "stop: cycle count reached" in out and "; 1 whole cycle," in out
    assert "checks: 11 passed, 0 failed" in out
    (folder,) = (tmp_path / "r").iterdir()
    assert (folder / "report.html").is_file() and (folder / "summary.json").is_file()


@pytest.mark.slow
def test_run_with_a_violated_limit_exits_1_and_names_the_check(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # one CCBC cycle of the bus uses ~77 kWh/100 km; a 50 kWh/100 km ceiling must fail
    plan = _plan_copy(tmp_path, ("max_kwh_per_100km: 130", "max_kwh_per_100km: 50"))
    code = main(["run", str(plan), "--bench", "sim", "--report-dir", str(tmp_path / "r"), "--no-pdf"])
    out = capsys.readouterr().out
    assert code == 1
    assert "checks: 10 passed, 1 failed (energy_consumption)" in out
    assert "FAILED energy_consumption:" in out and "kWh/100 km" in out


def test_run_with_a_bad_plan_is_one_line_and_exit_4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = _plan_copy(tmp_path, ("  name: CCBC", "  name: CCBC\n  speed_unitt: kmh"))
    assert main(["run", str(plan)]) == 4
    err = capsys.readouterr().err
    assert "quick.yaml:" in err and "cycle.speed_unitt: unknown key" in err


def test_run_with_a_bad_bench_profile_is_one_line_and_exit_4_before_any_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    profile = tmp_path / "lab.yaml"
    profile.write_text("dbc: lab.dbc\n")
    plan = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus_quick.yaml"
    assert main(["run", str(plan), "--bench", "virtual", "--bench-profile", str(profile),
                 "--report-dir", str(tmp_path / "r")]) == 4
    captured = capsys.readouterr()
    assert captured.err.strip() == f"edtest: {profile}:1 name: missing key 'name'"
    assert "run failed" not in captured.out and not list((tmp_path / "r").glob("*"))  # no run folder


@pytest.mark.slow
def test_a_plan_can_drive_one_cycle_without_preview_beside_its_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    line = next(ln for ln in (REPO / "testplans" / "ccbc_bus_quick.yaml").read_text().splitlines()
                if ln.strip().startswith("torque_feedback_gain:"))
    plan = _plan_copy(tmp_path, (line, line + "\n  compare_without_preview: true"))
    assert main(["run", str(plan), "--report-dir", str(tmp_path / "r"), "--no-pdf"]) == 0
    (folder,) = (tmp_path / "r").iterdir()
    metrics = json.loads((folder / "summary.json").read_text())["metrics"]
    rms_preview = metrics["speed_rms_kmh"]["value"]
    rms_none = metrics["speed_rms_no_preview_kmh"]["value"]
    # no preview lags the trace by the whole loop latency (~50-60 ms identified): an error of
    # order 0.05 s * 3.6 km/h/s on the ramps. On the realistic plant (PI dyno loop, shaft, noisy
    # quantised sensors) preview with the identified latency removes more than half of it
    # (bench practice 30-70 %, the paper "over 60 %"); it cannot remove the noise and the loop's
    # own dynamics, so it must not remove nearly all of it either
    assert 0.03 < rms_none < 0.3
    assert 0.15 * rms_none < rms_preview < 0.5 * rms_none
    assert metrics["preview_reduction_pct"]["value"] == pytest.approx(
        100 * (1 - rms_preview / rms_none))
    assert (folder / "figures" / "preview_vs_none.svg").is_file()


def test_a_reader_that_goes_away_ends_the_listing_without_a_traceback() -> None:
    """`edtest cycles | head -1`: the pipe is closed before edtest writes."""
    import os
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)  # the reader is gone before edtest has imported anything
    try:
        done = subprocess.run([sys.executable, "-m", "edtest", "cycles"], stdout=write,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert done.returncode == 141, done.stderr
    assert done.stderr == ""


@pytest.mark.parametrize("argv, message", [
    (["run", "p.yaml", "--flush-s", "inf"], "argument --flush-s: expected a finite number > 0, got inf"),
    (["run", "p.yaml", "--flush-s", "soon"], "argument --flush-s: expected a finite number > 0, got soon"),
    (["conformance", "--speed-rpm", "nan"], "argument --speed-rpm: expected a finite number, got nan"),
    (["conformance", "--torque-nm=-inf"], "argument --torque-nm: expected a finite number, got -inf"),
    (["fit-battery", "h.csv", "--capacity-ah", "-1"],
     "argument --capacity-ah: expected a finite number > 0, got -1"),
    (["fit-battery", "h.csv", "--capacity-ah", "1", "--max-pulse-s", "inf"],
     "argument --max-pulse-s: expected a finite number > 0, got inf"),
])
def test_a_non_finite_or_out_of_range_option_is_one_usage_line(
        argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    # (--speed-rpm nan was a traceback; --flush-s inf was taken: never an fsync)
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert capsys.readouterr().err.rstrip().endswith(message)


def test_conformance_with_an_unwritable_out_is_refused_before_the_sequence(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "report.json"  # its folder is a file
    assert main(["conformance", "--bench", "virtual", "--out", str(out)]) == 4
    assert capsys.readouterr().err.startswith(f"edtest: --out {out}: ")
