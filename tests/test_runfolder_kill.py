"""A real-time run killed with SIGKILL: `edtest report` on its folder covers it to the last flush."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from edtest.run import journal as jr
from edtest.run.stream import read_segment

PLAN = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus_quick.yaml"
FLUSH_S = 1.0
DT_S = 0.01
START_TIMEOUT_S = 120.0  # start-up under load (imports, kernel cache, emulator)


def edtest(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "edtest", *args], capture_output=True,
                          text=True, timeout=300, **kw)


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_sigkill_of_a_real_time_virtual_run_then_report_covers_it_to_the_last_flush(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "edtest", "run", str(PLAN), "--bench", "virtual", "--realtime",
         "--report-dir", str(tmp_path), "--no-pdf", "--flush-s", str(FLUSH_S)],
        stdout=(tmp_path / "out.txt").open("w"), stderr=subprocess.STDOUT)
    try:
        seen: list[int] = []  # rows on disk, polled every 0.1 s
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline and proc.poll() is None:
            segs = list(tmp_path.glob("*/recording.0.arrows"))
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
    folder = next(tmp_path.glob("ccbc_bus_quick-*"))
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
