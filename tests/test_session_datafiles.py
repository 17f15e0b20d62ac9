"""The session starts the data files as soon as the run has ended, and never leaves them
half-written when it is interrupted after the run."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

import edtest.metrics.core as metrics_core
import edtest.report.folder as report_folder
from edtest.fsutil import atomic_path
from edtest.plan import load_plan
from edtest.report import datajob
from edtest.session import BenchOptions, execute_plan

PLAN = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus_quick.yaml"


@pytest.mark.slow
def test_the_data_files_start_when_the_run_ends_before_the_metrics(tmp_path, monkeypatch):
    order: list[str] = []
    start, compute = report_folder.start_run_data_files, metrics_core.compute_metrics

    def started(*args, **kwargs):
        order.append("data files")
        return start(*args, **kwargs)

    def computed(*args, **kwargs):
        order.append("metrics")
        return compute(*args, **kwargs)

    allowed: list[bool] = []
    fork_allowed = datajob.fork_allowed
    monkeypatch.setattr(datajob, "fork_allowed", lambda: allowed.append(fork_allowed()) or
                        allowed[-1])
    monkeypatch.setattr(report_folder, "start_run_data_files", started)
    monkeypatch.setattr(metrics_core, "compute_metrics", computed)
    run = execute_plan(load_plan(PLAN), None, bench=BenchOptions("sim"), report_root=tmp_path,
                       pdf=False)
    assert order[:2] == ["data files", "metrics"]
    summary = json.loads((run.report / "summary.json").read_text())
    writer = summary["report"]["data_files"]
    # a child where fork is there and no other Python thread runs (the suite may have left one)
    assert writer["mode"] == ("process" if allowed == [True] else "thread")
    files = {f["name"]: f for f in summary["files"]}
    assert len(files["signals.mf4"]["sha256"]) == 64 and files["signals.parquet"]["bytes"] > 0


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="the child process needs fork")
def test_ctrl_c_during_the_metrics_leaves_no_data_file_half_written(tmp_path, monkeypatch):
    compute = metrics_core.compute_metrics

    def slow(record, path, *, identity=None):  # a depletion run's MDF4 file takes seconds
        with atomic_path(path) as tmp:
            tmp.write_bytes(b"half")
            time.sleep(5.0)
        return path

    def interrupted(*args, **kwargs):
        compute(*args, **kwargs)
        time.sleep(0.2)  # the data files are being written now
        raise KeyboardInterrupt

    monkeypatch.setitem(datajob.WRITERS, "signals.parquet", slow)
    monkeypatch.setattr(datajob, "fork_allowed", lambda: True)  # the child's path
    monkeypatch.setattr(metrics_core, "compute_metrics", interrupted)
    run = execute_plan(load_plan(PLAN), None, bench=BenchOptions("sim"), report_root=tmp_path,
                       pdf=False)
    assert "while computing the metrics" in str(run.error)
    folder = next(p for p in tmp_path.iterdir() if p.name.startswith("ccbc_bus_quick-"))
    names = sorted(p.name for p in folder.iterdir())
    assert "journal.jsonl" in names and "recording.0.arrows" in names  # reportable, resumable
    assert not [n for n in names if n.startswith(("signals.", ".signals."))], names
