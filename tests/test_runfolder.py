"""Run folders: streamed while running, reported from disk, resumed after an interruption."""

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from stream_reader import read_recording, read_segment

from edtest.errors import EdtestError, InputError
from edtest.plan import load_plan
from edtest.record import StopCode
from edtest.run import journal as jr
from edtest.runfolder import record_from_folder, report_folder, resume_folder
from edtest.session import BenchOptions, execute_plan

PLANS = Path(__file__).resolve().parents[1] / "testplans"

#: Resumed against uninterrupted: the resumed run continues from the journal's float64 state (on
#: the simulated bench bit for bit), but its record comes back from the recording, whose channels
#: but time are float32 (relative resolution 6e-8): final SOC and consumption agree to 1e-6.
REL_TOL = 1e-6


def three_cycle_plan(tmp_path: Path) -> Path:
    shutil.copytree(PLANS, tmp_path / "plans")
    path = tmp_path / "plans" / "ccbc_bus_quick.yaml"
    text = path.read_text().replace("max_cycles: 1 ", "max_cycles: 3 ").replace(
        "max_time_s: 3600 ", "max_time_s: 7200 ")
    assert "max_cycles: 3" in text and "max_time_s: 7200" in text
    path.write_text(text)
    return path


class InterruptAt:
    """A progress callback that presses Ctrl-C once the run is inside cycle ``cycle``."""

    def __init__(self, cycle: int) -> None:
        self.cycle = cycle

    def __call__(self, cycle_index, soc, elapsed_s, eta_s):
        if cycle_index >= self.cycle:
            raise KeyboardInterrupt


def metric(run, key):
    return run.metrics[key].value


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("resume")
    plan = load_plan(three_cycle_plan(tmp))
    whole = execute_plan(plan, None, bench=BenchOptions("sim"), report_root=tmp / "whole",
                         pdf=False)
    cut = execute_plan(plan, None, bench=BenchOptions("sim"), report_root=tmp / "cut",
                       pdf=False, progress=InterruptAt(1))
    folder = cut.report
    cut_copy = tmp / "cut-copy"
    shutil.copytree(folder, cut_copy)
    resumed = resume_folder(folder, pdf=False)
    return whole, cut, resumed, cut_copy


@pytest.mark.slow
def test_an_interrupted_run_keeps_its_stream_and_journal(runs):
    _, cut, _, copy = runs
    assert cut.record.stop.code == StopCode.INTERRUPTED
    entries = jr.read_journal(copy)
    assert [e["kind"] for e in entries][:3] == ["start", "segment", "meta"]
    cycles = [e for e in entries if e["kind"] == "cycle"]
    assert [c["cycle_index"] for c in cycles] == [1]
    rows, whole = read_recording(copy)
    assert whole and rows.shape[0] == cut.record.n_steps > cycles[0]["rows"]
    # the streamed rows are the run's rows (float32 where the stream stores float32)
    np.testing.assert_allclose(rows, cut.record.data, rtol=1e-7, atol=1e-6)


@pytest.mark.slow
def test_resume_gives_the_uninterrupted_run_s_soc_and_consumption(runs):
    whole, cut, resumed, _ = runs
    assert resumed.error is None, resumed.error
    assert whole.record.stop.code == resumed.record.stop.code == StopCode.MAX_CYCLES
    assert resumed.record.n_steps == whole.record.n_steps
    assert metric(resumed, "soc_final") == pytest.approx(metric(whole, "soc_final"), rel=REL_TOL)
    assert metric(whole, "soc_final") < metric(cut, "soc_final") - 0.01  # the cut run was short
    # the run went on exactly: the journal's state at the end holds the float64 SOC
    end_soc = [e for e in jr.read_journal(resumed.report) if e["kind"] == "cycle"][-1]["soc"]
    whole_soc = [e for e in jr.read_journal(whole.report) if e["kind"] == "cycle"][-1]["soc"]
    assert end_soc == whole_soc
    for key in ("consumption_kwh_per_100km", "distance_km", "regen_share_pct"):
        assert metric(resumed, key) == pytest.approx(metric(whole, key), rel=REL_TOL), key
    assert resumed.passed == whole.passed


@pytest.mark.slow
def test_the_resumed_report_says_when_and_for_how_long_it_was_interrupted(runs):
    _, _, resumed, _ = runs
    summary = json.loads((resumed.report / "summary.json").read_text())
    assert summary["verdict"] != "ABORTED"
    notes = " ".join(summary["stop"]["notes"])
    assert "Interrupted and resumed" in notes and "NON-STANDARD" in notes
    assert "from the end of cycle 1" in notes
    html = (resumed.report / "report.html").read_text()
    assert "Interrupted and resumed" in html
    assert not list(resumed.report.glob("recording.*.arrows"))  # ended normally: parquet holds it


@pytest.mark.slow
def test_a_finished_run_is_not_resumed_and_a_changed_plan_is_refused(runs, tmp_path):
    whole, _, _, copy = runs
    with pytest.raises(EdtestError, match="ended normally"):
        resume_folder(whole.report, pdf=False)
    with pytest.raises(InputError, match="not 'can0'"):
        resume_folder(copy, bench_spec="can0", pdf=False)
    head = jr.read_journal(copy)[0]
    plan = Path(head["plan_path"])
    original = plan.read_text()
    try:
        plan.write_text(original + "\n# edited\n")
        with pytest.raises(InputError, match="plan changed since the run"):
            resume_folder(copy, pdf=False)
    finally:
        plan.write_text(original)


@pytest.mark.slow
def test_report_of_a_folder_whose_plan_changed_uses_the_plan_as_run(runs, tmp_path):
    _, _, _, copy = runs
    head = jr.read_journal(copy)[0]
    plan = Path(head["plan_path"])
    original = plan.read_text()
    title = load_plan(plan).title
    try:
        for edit in ("title", "removed"):
            folder = tmp_path / edit
            shutil.copytree(copy, folder)
            if edit == "title":  # a later edit of the plan file: not what was run
                plan.write_text(re.sub(r"(?m)^title: .*$", "title: edited later", original))
                assert load_plan(plan).title == "edited later"
            else:
                plan.unlink()
            folder_out, _, _ = report_folder(folder, pdf=False)
            summary = json.loads((folder_out / "summary.json").read_text())
            assert summary["identity"]["title"] == title
            assert summary["identity"]["plan_sha256"] == head["plan_sha256"]
            notes = " ".join(summary["stop"]["notes"])
            assert "with the plan as run" in notes
            assert ("changed since the run" if edit == "title" else "not there any more") in notes
            assert (folder_out / "plan.yaml").read_text() == original  # byte-identical, as run
            plan.write_text(original)
    finally:
        plan.write_text(original)


@pytest.mark.slow
def test_report_of_a_folder_cut_off_mid_batch_keeps_the_whole_batches(runs, tmp_path):
    _, _, _, copy = runs
    folder = tmp_path / "killed"
    shutil.copytree(copy, folder)
    lines = (folder / jr.JOURNAL).read_text().splitlines()
    # a kill before the stop entry, and half of the last batch never reached the disk
    (folder / jr.JOURNAL).write_text("\n".join(l for l in lines if '"kind":"end"' not in l)
                                     + '\n{"kind":"cyc')
    seg = folder / "recording.0.arrows"
    full, _ = read_segment(seg)
    seg.write_bytes(seg.read_bytes()[:-5000])
    cut_rows, whole = read_segment(seg)
    assert not whole and 0 < cut_rows.shape[0] < full.shape[0]
    np.testing.assert_array_equal(cut_rows, full[: cut_rows.shape[0]])
    _, record = record_from_folder(folder)
    assert record.stop.code == StopCode.INCOMPLETE
    assert record.n_steps == cut_rows.shape[0]
    assert f"recorded up to t = {cut_rows.shape[0] * record.dt_s:.2f} s" in record.stop.message
    assert "cut off mid-write" in record.stop.message
    folder_out, record, _ = report_folder(folder, pdf=False)
    summary = json.loads((folder_out / "summary.json").read_text())
    assert summary["verdict"] == "ABORTED"
    assert summary["stop"]["code"] == "INCOMPLETE"
    assert math.isclose(summary["identity"]["duration_s"], record.duration_s)


def test_report_of_a_folder_without_a_journal_is_one_clear_line(tmp_path):
    with pytest.raises(InputError, match="not a run folder"):
        report_folder(tmp_path, pdf=False)
    with pytest.raises(InputError, match="missing: no such folder"):
        report_folder(tmp_path / "missing", pdf=False)
    (tmp_path / "a.txt").write_text("x")
    with pytest.raises(InputError, match="a.txt: a file, not a folder"):
        report_folder(tmp_path / "a.txt", pdf=False)


def test_a_failing_stream_writer_never_stalls_or_breaks_the_run(tmp_path, monkeypatch):
    from edtest.run import stream as st
    from edtest.run.stream import close_stream

    monkeypatch.setattr(st, "MAX_PENDING_BYTES", 1000)
    s = st.RunStream(tmp_path, 0.01)
    monkeypatch.setattr(st, "_sync", lambda f: (_ for _ in ()).throw(OSError(28, "No space left")))
    for _ in range(50):  # far more than MAX_PENDING_BYTES: rows() must not block on a dead writer
        s.rows(np.zeros((600, 20)))
    assert "No space left" in close_stream(s)


@pytest.mark.slow
def test_edtest_report_starts_the_data_files_before_the_metrics(runs, tmp_path, monkeypatch):
    import edtest.metrics.core as metrics_core
    import edtest.report.folder as report_folder_module

    _, _, _, copy = runs
    folder = tmp_path / "again"
    shutil.copytree(copy, folder)
    order: list[str] = []
    start, compute = report_folder_module.start_run_data_files, metrics_core.compute_metrics
    monkeypatch.setattr(report_folder_module, "start_run_data_files",
                        lambda *a, **k: order.append("data files") or start(*a, **k))
    monkeypatch.setattr(metrics_core, "compute_metrics",
                        lambda *a, **k: order.append("metrics") or compute(*a, **k))
    folder_out, _, _ = report_folder(folder, pdf=False)
    assert order == ["data files", "metrics"]
    summary = json.loads((folder_out / "summary.json").read_text())
    assert {f["name"] for f in summary["files"]} >= {"signals.mf4", "signals.parquet"}
