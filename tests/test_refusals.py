"""Refused up front, one line, exit 4, no traceback (issue 9): bench names, report folders,
ignored options, YAML alias bombs and huge plans, bad maps, files that are not regular files."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from edtest.cli import main
from edtest.errors import PlanError
from edtest.plan import load_plan

REPO = Path(__file__).resolve().parents[1]
QUICK = REPO / "testplans" / "ccbc_bus_quick.yaml"


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def _plan_dir(tmp_path: Path) -> Path:
    shutil.copytree(REPO / "testplans" / "vehicles", tmp_path / "vehicles")
    shutil.copy(QUICK, tmp_path / "p.yaml")
    return tmp_path / "p.yaml"


def test_unknown_bench_name_lists_the_choices(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(QUICK), "--bench", "simm"]) == 4
    line = _one_line(capsys)
    assert "bench simm: not a bench (did you mean 'sim'?)" in line
    assert "sim, virtual, a SocketCAN channel" in line and "pcan" in line


@pytest.mark.parametrize("kind", ["file", "missing_parent_is_a_file"])
def test_report_dir_is_checked_before_the_run(tmp_path: Path, kind: str,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "f"
    target.write_text("x")
    report_dir = target if kind == "file" else target / "sub"
    assert main(["run", str(QUICK), "--bench", "sim", "--report-dir", str(report_dir)]) == 4
    line = _one_line(capsys)
    assert line.startswith("edtest: --report-dir: ") and str(report_dir) in line


def test_realtime_on_sim_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(QUICK), "--bench", "sim", "--realtime",
                 "--report-dir", str(tmp_path)]) == 4
    assert "--realtime: applies to CAN benches" in _one_line(capsys)


@pytest.mark.slow
def test_report_dir_with_no_report_is_a_usage_error(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "--testplan",
                           str(QUICK), "--no-report", "--report-dir", str(tmp_path / "r")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 4
    assert "--report-dir is ignored with --no-report" in done.stderr + done.stdout


@pytest.mark.slow
def test_plan_report_pdf_false_is_honoured(tmp_path: Path) -> None:
    plan = _plan_dir(tmp_path)
    text = plan.read_text()
    assert "  pdf: true" in text
    plan.write_text(text.replace("  pdf: true", "  pdf: false", 1)
                    .replace("max_time_s: 3600", "max_time_s: 20"))
    assert main(["run", str(plan), "--bench", "sim", "--report-dir", str(tmp_path / "r")]) in (0, 1)
    folder = next((tmp_path / "r").iterdir())
    assert (folder / "report.html").is_file() and not (folder / "report.pdf").exists()


def test_yaml_alias_bomb_is_refused_quickly(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    (tmp_path / "bomb.yaml").write_text("\n".join(lines) + "\n")
    with pytest.raises(PlanError, match="expands to more than 200 000 values"):
        load_plan(tmp_path / "bomb.yaml")


def test_huge_plan_is_refused_with_the_limit(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_text("notes: |\n" + ("  " + "x" * 98 + "\n") * 60_000)  # 6 MB
    with pytest.raises(PlanError, match="limit"):
        load_plan(big)


def test_plan_that_is_a_fifo_is_refused_not_read(tmp_path: Path) -> None:
    fifo = tmp_path / "plan.yaml"
    os.mkfifo(fifo)
    with pytest.raises(PlanError, match="is a FIFO, not a regular file"):
        load_plan(fifo)  # reading it would hang


@pytest.mark.parametrize("vehicle_key,value,message", [
    ("efficiency_map_file", "package:../../etc/passwd",
     "a package: path must stay inside the edtest package"),
    ("efficiency_map_file", "/proc/kmsg", "not a regular file"),
])
def test_path_rules(tmp_path: Path, vehicle_key: str, value: str, message: str) -> None:
    plan = _plan_dir(tmp_path)
    vehicle = tmp_path / "vehicles" / "ccbc_bus.yaml"
    text = vehicle.read_text()
    old = next(line for line in text.splitlines() if line.strip().startswith(f"{vehicle_key}:"))
    vehicle.write_text(text.replace(old, old.split(":")[0] + f": {value}"))
    with pytest.raises(PlanError, match=message):
        load_plan(plan)


def test_non_utf8_map_is_one_line(tmp_path: Path) -> None:
    plan = _plan_dir(tmp_path)
    bad = tmp_path / "map.csv"
    bad.write_bytes(b"speed_rpm,torque_nm,efficiency\n0,0,0.9\xff\xfe\n")
    vehicle = tmp_path / "vehicles" / "ccbc_bus.yaml"
    text = vehicle.read_text()
    old = next(line for line in text.splitlines() if "efficiency_map_file:" in line)
    vehicle.write_text(text.replace(old, old.split(":")[0] + ": ../map.csv"))
    with pytest.raises(PlanError, match="expected UTF-8 text") as info:
        load_plan(plan)
    assert "map.csv" in str(info.value) and "\n" not in str(info.value)


def test_report_switches_that_cannot_work_are_errors(tmp_path: Path) -> None:
    plan = _plan_dir(tmp_path)
    plan.write_text(plan.read_text().replace("  mdf4: true", "  mdf4: false", 1))
    with pytest.raises(PlanError, match="report.mdf4: expected true: the run folder always holds"):
        load_plan(plan)



@pytest.mark.slow
def test_control_characters_and_lone_surrogates_never_lose_the_report(tmp_path: Path) -> None:
    """Stored escaped (\\x07, \\ud800) in the MDF4 header, the report and summary.json."""
    import json

    plan = _plan_dir(tmp_path)
    text = plan.read_text()
    old = next(line for line in text.splitlines() if line.startswith("title:"))
    plan.write_text(text.replace(old, 'title: "bell \\a nul \\0 lone \\ud800 end"', 1)
                    .replace("max_time_s: 3600", "max_time_s: 20").replace("  pdf: true", "  pdf: false"))
    assert main(["run", str(plan), "--bench", "sim", "--report-dir", str(tmp_path / "r")]) in (0, 1)
    folder = next((tmp_path / "r").iterdir())
    doc = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    assert doc["identity"]["title"] == "bell \\x07 nul \\x00 lone \\ud800 end"
    assert (folder / "signals.mf4").stat().st_size > 0
    assert "bell \\x07 nul" in (folder / "report.html").read_text(encoding="utf-8")


def test_what_the_run_would_allocate_is_checked_up_front(tmp_path: Path) -> None:
    """A cycle CSV with a 1e9 s gap: refused with the size, not a MemoryError at run time."""
    plan = _plan_dir(tmp_path)
    (tmp_path / "gap.csv").write_text("time_s,speed_kmh\n0,0\n10,20\n1000000000,0\n")
    text = plan.read_text()
    old = next(line for line in text.splitlines() if line.startswith("  name: CCBC"))
    plan.write_text(text.replace(old, "  path: gap.csv", 1))
    with pytest.raises(PlanError) as info:
        load_plan(plan)
    message = str(info.value)
    assert "one cycle (1,000,000,000 s at a 10 ms step) would record" in message
    assert "16,000.0 GB; the limit is 4 GB" in message and "p.yaml:" in message
