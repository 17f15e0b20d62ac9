"""SIGINT, SIGTERM and SIGHUP lead to the same safe stop; the record is kept; the devices end in
the safe state on every path out (issue 9, items 3 and 4).

The end-to-end tests run ``edtest run`` on ``--bench virtual`` in a child process that sends
itself the signal (or fails) in one phase of the session, then read the CAN log the devices saw.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import can
import numpy as np
import pytest

from edtest.vectors import CMD_ENABLE, CMD_SPEED_RPM
from edtest.bench.factory import open_virtual_bench
from edtest.bench.profile import load_profile
from edtest.bench.emulator import prepared_command
from edtest.params import TestSetup

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "testplans" / "ccbc_bus_quick.yaml"
PROFILE = load_profile()

#: The child: patch one phase to fail or to signal itself, then ``edtest run``.
CHILD = textwrap.dedent("""
    import os, signal, sys
    phase, what, plan, out = sys.argv[1:5]
    from edtest.bench import can as bench_can

    def hit():
        if what == "error":
            raise RuntimeError("injected failure in " + phase)
        if what == "canwrite":
            import can
            raise can.CanError("injected: transmit buffer full")
        os.kill(os.getpid(), getattr(signal, what))

    calls = {"n": 0, "phase": ""}
    real_exchange = bench_can.CanBench.exchange
    real_send = bench_can.CanBench._send
    real_begin = bench_can.CanBench.begin_phase
    # the bench's phase (CanBench.begin_phase) and the exchange within it that fails
    target, at = {"identification": ("latency_identification", 300),
                  "torque_step": ("torque_step", 300), "cycle": ("cycles", 1000)}.get(phase, ("", 0))

    def begin_phase(self, name):
        calls["n"], calls["phase"] = 0, name
        return real_begin(self, name)

    def due():
        return calls["phase"] == target and calls["n"] == at

    def exchange(self, cmd):
        calls["n"] += 1
        if due() and what != "canwrite":
            hit()
        return real_exchange(self, cmd)

    def send(self, values, **kw):
        if (what == "canwrite" and due() and self._stopped is None
                and getattr(self, "sequence", None) is None):
            hit()
        return real_send(self, values, **kw)

    bench_can.CanBench.begin_phase = begin_phase
    bench_can.CanBench.exchange = exchange
    bench_can.CanBench._send = send
    if phase == "metrics":
        import edtest.metrics.core as core
        real = core.compute_metrics
        def compute_metrics(*a, **k):
            hit()
            return real(*a, **k)
        core.compute_metrics = compute_metrics
    if phase == "report":  # while the figures are drawn and the data files written
        import edtest.report.folder as folder
        real_all = folder.RunPlots.all
        def all_figures(self):
            hit()
            return real_all(self)
        folder.RunPlots.all = all_figures
    from edtest.cli import main
    sys.exit(main(["run", plan, "--bench", "virtual", "--report-dir", out, "--no-pdf"]))
""")


def _short_plan(tmp_path: Path) -> Path:
    """The quick plan cut to 40 s of bench time (a normal end, MAX_TIME) after a 20 s latency
    identification, with its vehicle."""
    (tmp_path / "vehicles").mkdir()
    vehicle = PLAN.parent / "vehicles" / "ccbc_bus.yaml"
    (tmp_path / "vehicles" / "ccbc_bus.yaml").write_bytes(vehicle.read_bytes())
    text = PLAN.read_text(encoding="utf-8")
    assert "max_time_s: 3600" in text
    plan = tmp_path / "short.yaml"
    assert "identify_s: 300" in text
    text = text.replace("max_time_s: 3600", "max_time_s: 40").replace("identify_s: 300", "identify_s: 20")
    plan.write_text(text, encoding="utf-8")
    return plan


def _child(tmp_path: Path, phase: str, what: str) -> subprocess.CompletedProcess:
    out = tmp_path / "reports"
    return subprocess.run([sys.executable, "-c", CHILD, phase, what, str(_short_plan(tmp_path)),
                           str(out)], capture_output=True, text=True, timeout=600, cwd=tmp_path)


def _last_command_frames(root: Path) -> dict[str, dict]:
    logs = sorted(root.rglob("*.blf"))
    assert len(logs) == 1, logs
    by_id = {c.frame_id: c for c in PROFILE.commands}
    last: dict[str, dict] = {}
    for msg in can.BLFReader(logs[0]):
        codec = by_id.get(msg.arbitration_id)
        if codec is not None and not msg.is_rx:
            last[codec.name] = codec.decode_dbc(bytes(msg.data))
    return last


def _assert_safe_state(last: dict[str, dict]) -> None:
    assert set(last) == {"EStop", "DynoCmd", "EdsCmd", "BsimCmd", "BsimLimits"}
    assert last["DynoCmd"]["DynoCmd_Mode"] == "Off"
    assert last["EdsCmd"]["EdsCmd_Mode"] == "Standby"
    assert last["EdsCmd"]["EdsCmd_TorqueSetpoint"] == 0.0
    assert last["BsimCmd"]["BsimCmd_Mode"] == "Off"
    assert last["BsimLimits"]["BsimLimits_MaxDischargeCurrent"] == 0.0
    assert last["BsimLimits"]["BsimLimits_MaxChargeCurrent"] == 0.0


@pytest.mark.parametrize("phase,what", [
    ("identification", "SIGTERM"),
    ("torque_step", "SIGTERM"),
    ("cycle", "SIGTERM"),
    ("cycle", "SIGHUP"),
    ("cycle", "SIGINT"),
    ("cycle", "error"),
    ("cycle", "canwrite"),
    ("metrics", "SIGTERM"),
    ("report", "SIGTERM"),
    ("report", "error"),
])
@pytest.mark.slow
def test_every_way_out_ends_in_the_safe_state(tmp_path: Path, phase: str, what: str) -> None:
    done = _child(tmp_path, phase, what)
    text = done.stdout + done.stderr
    assert "Traceback" not in text, text
    assert done.returncode == 1, text  # aborted (README: exit codes)
    _assert_safe_state(_last_command_frames(tmp_path / "reports"))
    if phase in ("identification", "torque_step", "cycle"):
        doc = json.loads(next((tmp_path / "reports").rglob("summary.json")).read_text())
        assert doc["stop"]["aborted"] is True
        assert doc["verdict"] != "PASS"
        if what.startswith("SIG"):
            assert f"interrupted by the operator ({what})" in doc["stop"]["message"]
        else:
            assert "error in the run loop" in doc["stop"]["message"]
        assert "ABORTED" in done.stdout
        if phase != "cycle":  # stopped before the cycles: the stop line names the phase
            prefix = {"identification": "latency identification: "}.get(phase, "torque step: ")
            assert doc["stop"]["message"].startswith(prefix), doc["stop"]["message"]
    if phase == "metrics":
        assert "interrupted by the operator (SIGTERM) while computing the metrics" in text
    if phase == "report":
        folder = next(p for p in (tmp_path / "reports").iterdir() if p.is_dir()
                      and not p.name.startswith("can-logs"))
        assert (folder / "INCOMPLETE.json").is_file()
        assert not [f for f in folder.rglob("*") if ".part-" in f.name]  # nothing half-written
        if (folder / "signals.parquet").exists():  # finished by its worker: then it is whole
            import pyarrow.parquet as pq

            assert pq.read_metadata(folder / "signals.parquet").num_rows > 0
        assert not (folder / "summary.json").exists()
        assert "NOT WRITTEN" in text


# --- a second and a third Ctrl-C during the ramp (in-process, real time) -------------------------
def _spin_up(bench, rpm: float) -> None:
    setup = TestSetup()
    cmd = prepared_command(setup)
    cmd[CMD_ENABLE] = 1.0
    for k in range(int(rpm / 10) + 30):
        cmd[CMD_SPEED_RPM] = min(10.0 * k, rpm)
        bench.exchange(cmd)


@pytest.mark.slow
@pytest.mark.parametrize("signals,outcome", [(1, "standstill"), (2, "emergency stop")])
def test_more_ctrl_c_during_the_ramp_never_abandon_it(tmp_path: Path, signals: int,
                                                      outcome: str) -> None:
    """The ramp from ~1500 rpm lasts 1.5 s: Ctrl-C during it is acknowledged (one) or escalates
    to the emergency stop (two); it never raises out of the safe stop (before: it did)."""
    bench = open_virtual_bench(TestSetup(), log_dir=tmp_path, realtime=True)
    timers = [threading.Timer(0.3 + 0.2 * i, os.kill, (os.getpid(), signal.SIGINT))
              for i in range(signals)]
    with bench:
        _spin_up(bench, 1500.0)
        for t in timers:
            t.start()
        bench.safe_stop("operator Ctrl-C")  # must not raise KeyboardInterrupt
        record = bench.extras()["safe_stop"]
        speed = float(bench.emulator.meas[0])
    for t in timers:
        t.join()
    assert record["outcome"] == outcome
    if signals == 2:
        assert record["estop_requested_by"].startswith("the operator")
    else:
        assert abs(speed) <= 20.0 and record["duration_s"] > 1.0
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    np.testing.assert_equal(record["end"]["torque_nm"] is not None, True)
