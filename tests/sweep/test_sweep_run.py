"""Sweeps run end to end: LocalCluster, a distributed scheduler, restart, failing variants."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import pandas as pd
import pyarrow.parquet as pq
import pytest
from sweep_synth import GRID_2X2, RUN_COLUMNS, SHIPPED_SWEEP, write_sweep

from edtest.cli import main
from edtest.sweep import run_sweep
from edtest.sweep.table import JOURNAL


@pytest.mark.slow
def test_shipped_sweep_on_a_local_cluster_writes_table_and_report(tmp_path, capsys):
    code = main(["sweep", str(SHIPPED_SWEEP), "--report-dir", str(tmp_path), "--workers", "2",
                 "--no-dashboard"])
    out = capsys.readouterr()
    assert code == 0, out
    folder = tmp_path / "bus_payload_ratio"
    assert "Dask LocalCluster, 2 worker processes on 127.0.0.1" in out.out
    assert "ran 12, skipped 0" in out.out and "0 failed to run" in out.out
    assert "12/12 done, 0 failed" in out.err  # the progress bar's last line
    table = pd.read_parquet(folder / "results.parquet")
    assert len(table) == 12 and (table["status"] == "ok").all()
    assert table["label"].tolist() == [f"v{i:04d}" for i in range(12)]
    # physics, not bookkeeping: at each ratio, a heavier bus needs more energy and goes less far
    for _, same_ratio in table.groupby("vehicle.final_drive_ratio"):
        same_ratio = same_ratio.sort_values("vehicle.payload_kg")
        assert same_ratio["consumption_kwh_per_100km"].is_monotonic_increasing
        assert same_ratio["range_km"].is_monotonic_decreasing
        assert same_ratio["consumption_kwh_per_100km"].nunique() == 4
    # a higher ratio turns the motor faster for the same road speed, in proportion
    top = table.groupby("vehicle.final_drive_ratio")["max_speed_rpm"].mean()
    assert top[7.5] / top[5.5] == pytest.approx(7.5 / 5.5, rel=0.01)
    verdicts = [c for c in table.columns if c.endswith(".verdict")]
    assert "check.energy_consumption.verdict" in verdicts
    assert (table["check.energy_consumption.measured"] == table["consumption_kwh_per_100km"]).all()
    schema = pq.read_schema(folder / "results.parquet")
    assert schema.field("range_km").metadata == {b"unit": b"km"}
    html = (folder / "sweep.html").read_text(encoding="utf-8")
    for part in ("Pass/fail over vehicle.payload_kg and vehicle.final_drive_ratio",
                 "Pareto front", "Sensitivity of the metrics", "v0011"):
        assert part in html
    for name in ("pass_map.svg", "pareto.svg", "sensitivity.svg"):
        assert (folder / "figures" / name).stat().st_size > 1000
    assert (folder / "sweep.pdf").read_bytes()[:5] == b"%PDF-"
    assert not (folder / "runs").exists()  # per-variant run folders are off by default


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def scheduler_address():
    """A distributed scheduler and one worker, as separate processes on 127.0.0.1."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                              "127.0.0.1", "--port", str(port), "--no-dashboard"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                               "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                               "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        from distributed import Client

        with Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=120)
        yield address
    finally:
        for proc in (worker, sched):  # the worker first: without its scheduler it waits to reconnect
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()


@pytest.mark.slow
def test_distributed_scheduler_gives_the_same_table_as_the_local_run(tmp_path, scheduler_address):
    path = write_sweep(tmp_path, GRID_2X2)
    remote = run_sweep(path, report_dir=tmp_path / "remote", scheduler=scheduler_address,
                       report=False)
    local = run_sweep(path, report_dir=tmp_path / "local", workers=1, processes=False,
                      dashboard=False, report=False)
    assert remote.executor == f"Dask scheduler {scheduler_address}"
    assert local.executor.startswith("Dask LocalCluster, 1 worker thread")
    a = pd.read_parquet(remote.table).drop(columns=RUN_COLUMNS)
    b = pd.read_parquet(local.table).drop(columns=RUN_COLUMNS)
    assert len(a) == 4 and (a["status"] == "ok").all()
    pd.testing.assert_frame_equal(a, b)  # every parameter, metric and check, bit for bit
    workers = set(pd.read_parquet(remote.table)["worker"])
    assert len(workers) == 1 and not workers & set(pd.read_parquet(local.table)["worker"])


@pytest.mark.slow
def test_restart_skips_finished_variants(tmp_path):
    path = write_sweep(tmp_path, GRID_2X2.replace("[5.5, 7.5]", "[6.5]"))
    first = run_sweep(path, report_dir=tmp_path, workers=0, report=False)
    assert (first.ran, first.skipped) == (2, 0)
    before = pd.read_parquet(first.table)
    journal = tmp_path / "sweep" / JOURNAL
    with journal.open("a") as f:
        f.write('{"key": "cut short by a cra')  # a crash in the middle of a line
    path.write_text(path.read_text().replace("[0, 7500]", "[0, 2500, 7500]"))
    second = run_sweep(path, report_dir=tmp_path, workers=0, report=False)
    assert (second.ran, second.skipped) == (1, 2)
    table = pd.read_parquet(second.table)
    assert table["vehicle.payload_kg"].tolist() == [0, 2500, 7500]
    assert (table["status"] == "ok").all()
    assert table.loc[[0, 2], "consumption_kwh_per_100km"].tolist() == \
        before["consumption_kwh_per_100km"].tolist()
    third = run_sweep(path, report_dir=tmp_path, workers=0, report=False)
    assert (third.ran, third.skipped) == (0, 3)


@pytest.mark.slow
def test_failing_and_stopped_variants_are_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    import edtest.session

    real = edtest.session.execute_plan

    def flaky(plan, *args, **kwargs):
        if plan.vehicle.payload_kg == 2500:
            raise RuntimeError("bench model blew up")
        return real(plan, *args, **kwargs)

    monkeypatch.setattr(edtest.session, "execute_plan", flaky)
    path = write_sweep(tmp_path, """\
parameters:
  vehicle.payload_kg: [0, 2500]
  limits.max_speed_rpm: [3600, 1900]
report: {pdf: false}
""")
    outcome = run_sweep(path, report_dir=tmp_path, workers=0)
    table = pd.read_parquet(outcome.table).set_index("label")
    assert table["status"].tolist() == ["ok", "aborted", "error", "error"]
    assert table.loc["v0000", "passed"]
    # 1900 rpm is below the 2069 rpm this ratio needs at the cycle's top speed: a limit stop
    assert "speed" in table.loc["v0001", "stop"].lower() and not table.loc["v0001", "passed"]
    assert table.loc["v0002", "error"].startswith("RuntimeError: bench model blew up (")
    assert not outcome.ok and len(outcome.errors) == 2
    assert "FAILED v0002 (vehicle.payload_kg=2500, limits.max_speed_rpm=3600): RuntimeError" \
        in outcome.summary_text()
    html = (tmp_path / "sweep" / "sweep.html").read_text(encoding="utf-8")
    assert "2 variant(s) failed to run" in html
    # failed variants are run again next time; the finished ones are not
    monkeypatch.setattr(edtest.session, "execute_plan", real)
    again = run_sweep(path, report_dir=tmp_path, workers=0, report=False)
    assert (again.ran, again.skipped) == (2, 2) and again.ok


@pytest.mark.slow
def test_crashing_task_on_dask_is_recorded(tmp_path, monkeypatch):
    from edtest.sweep import execute

    def crash(plan, key, runs_dir, pdf):
        raise MemoryError("worker ran out of memory")

    monkeypatch.setattr(execute, "run_variant", crash)
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload_kg: [0]\nreport: {pdf: false}\n")
    t0 = time.perf_counter()
    outcome = run_sweep(path, report_dir=tmp_path, workers=1, processes=False, dashboard=False)
    table = pd.read_parquet(outcome.table)
    assert table["status"].tolist() == ["error"]
    assert table["error"][0] == "worker lost: MemoryError: worker ran out of memory"
    assert outcome.executor == "Dask LocalCluster, 1 worker thread in this process, on 127.0.0.1"
    assert time.perf_counter() - t0 < 120


@pytest.mark.slow
def test_run_folders_on_request(tmp_path):
    path = write_sweep(tmp_path, "parameters:\n  vehicle.payload_kg: [0]\nrun_folders: true\n"
                                 "report: {pdf: false}\n")
    outcome = run_sweep(path, report_dir=tmp_path, workers=0)
    folder = pd.read_parquet(outcome.table)["run_folder"][0]
    html = (tmp_path / "sweep" / "sweep.html").read_text(encoding="utf-8")
    assert "Pass/fail over vehicle.payload_kg." in html  # one parameter: one row of cells
    assert folder.startswith(str((tmp_path / "sweep" / "runs").resolve()))
    assert (tmp_path / "sweep" / "runs").is_dir()
    from pathlib import Path

    assert (Path(folder) / "summary.json").is_file() and (Path(folder) / "report.html").is_file()
