"""A real-time run killed with SIGKILL: `edtest report` on its folder covers it to the last flush."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from stream_reader import read_segment

from edtest.run import journal as jr

REPO = Path(__file__).resolve().parents[1]
PLAN = REPO / "testplans" / "ccbc_bus_quick.yaml"
FLUSH_S = 1.0
DT_S = 0.01
START_TIMEOUT_S = 120.0  # start-up under load (imports, kernel cache, emulator)


def tolerant_bench(tmp_path: Path) -> tuple[Path, Path]:
    """The quick plan and the shipped bench profile with a 5 s feedback timeout and hold: on a
    loaded machine the real-time loop may stall for most of a second, which the bench's own
    10-step timeout (rightly) takes for lost feedback; this test is about the kill, not that.
    The latency identification is cut to 2 s of real time (the recording starts with the cycles)."""
    shutil.copytree(REPO / "testplans", tmp_path / "plans")
    plan = tmp_path / "plans" / PLAN.name
    plan.write_text(plan.read_text().replace("feedback_timeout_s: 0.1 ", "feedback_timeout_s: 5.0 ")
                    .replace("identify_s: 300 ", "identify_s: 2 "))
    src = REPO / "edtest" / "bench" / "default_profile.yaml"
    profile = tmp_path / "bench.yaml"
    text = src.read_text().replace("feedback_timeout_s: 0.1 ", "feedback_timeout_s: 5.0 ")
    text = text.replace("max_hold_s: 1.0 ", "max_hold_s: 10.0 ").replace(
        "dbc: edtest_bench.dbc", f"dbc: {src.parent / 'edtest_bench.dbc'}")
    assert "feedback_timeout_s: 5.0" in text and "max_hold_s: 10.0" in text
    profile.write_text(text)
    assert "feedback_timeout_s: 5.0" in plan.read_text() and "identify_s: 2 " in plan.read_text()
    return plan, profile


def edtest(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "edtest", *args], capture_output=True,
                          text=True, timeout=300, **kw)


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_sigkill_of_a_real_time_virtual_run_then_report_covers_it_to_the_last_flush(tmp_path):
    plan, profile = tolerant_bench(tmp_path)
    out_dir = tmp_path / "reports"
    proc = subprocess.Popen(
        [sys.executable, "-m", "edtest", "run", str(plan), "--bench", "virtual", "--realtime",
         "--bench-profile", str(profile), "--report-dir", str(out_dir), "--no-pdf",
         "--flush-s", str(FLUSH_S)],
        stdout=(tmp_path / "out.txt").open("w"), stderr=subprocess.STDOUT)
    try:
        seen: list[int] = []  # rows on disk, polled every 0.1 s
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline and proc.poll() is None:
            segs = list(out_dir.glob("*/recording.0.arrows"))
            if segs:
                rows = read_segment(segs[0])[0].shape[0]
                if not seen or rows != seen[-1]:
                    seen.append(rows)
                if rows * DT_S >= 4.0:  # four seconds of bench time on disk
                    break
            time.sleep(0.1)
        assert proc.poll() is None, (tmp_path / "out.txt").read_text()[-3000:]
        assert seen and seen[-1] * DT_S >= 4.0, f"too little recorded in time: {seen}"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    folder = next(out_dir.glob("ccbc_bus_quick-*"))
    assert jr.last(jr.read_journal(folder), "end") is None  # killed: no stop entry
    on_disk = read_segment(folder / "recording.0.arrows")[0].shape[0]
    # flushed at least every FLUSH_S of bench time: no step between two polls exceeded it
    steps = [b - a for a, b in zip(seen, seen[1:])]
    assert max(steps) <= round(FLUSH_S / DT_S), steps
    assert on_disk >= seen[-1]

    out = edtest("report", str(folder), "--no-pdf")
    assert out.returncode == 1, out.stderr  # an incomplete run: not a pass
    assert "INCOMPLETE" in out.stdout
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["verdict"] == "ABORTED"
    assert summary["stop"]["code"] == "INCOMPLETE"
    assert "process killed or power lost" in summary["stop"]["message"]
    assert summary["identity"]["duration_s"] == pytest.approx(on_disk * DT_S)
    assert (folder / "report.html").is_file() and (folder / "signals.parquet").is_file()
    assert "INCOMPLETE" in (folder / "report.html").read_text()
