"""The data files written beside the rest of the folder: in a forked child, or in threads."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from report_synth import synthetic_record

from edtest.fsutil import atomic_path
from edtest.report import datajob
from edtest.report.datajob import DataFileError, start_data_files
from edtest.report.folder import file_sha256

IDENT = {"title": "job", "plan_name": "p", "plan_sha256": "ab" * 32}
needs_fork = pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")


@pytest.fixture(scope="module")
def record():
    return synthetic_record(1, 0.05)


def _read_mdf4(path: Path) -> dict[str, np.ndarray]:
    from asammdf import MDF

    with MDF(path) as mdf:
        return {name: mdf.get(name).samples for name in ("time_s", "meas_speed_rpm", "soc")}


@needs_fork
def test_a_child_process_and_threads_write_the_same_files(record, tmp_path: Path) -> None:
    out = {}
    for mode in ("process", "thread"):
        folder = tmp_path / mode
        folder.mkdir()
        job = start_data_files(record, folder, IDENT, mode=mode)
        assert job.mode == mode
        hashes = job.hashes()
        job.close()
        assert set(hashes) == {"signals.parquet", "signals.mf4"}
        for name, sha in hashes.items():  # the hash is the file's, as the report lists it
            assert sha == file_sha256(folder / name)
        timing = job.timing()
        assert 0 < timing["signals.parquet_done"] <= timing["signals.mf4_done"] < 60
        if mode == "process":  # its own memory, beside the pages it shares with its parent
            assert 0 < timing["child_added_mb"] < timing["child_peak_rss_mb"]
        out[mode] = folder
        assert sorted(p.name for p in folder.iterdir()) == ["signals.mf4", "signals.parquet"]
    assert file_sha256(out["process"] / "signals.parquet") == \
        file_sha256(out["thread"] / "signals.parquet")
    a, b = _read_mdf4(out["process"] / "signals.mf4"), _read_mdf4(out["thread"] / "signals.mf4")
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])


def test_the_child_is_chosen_only_while_no_other_thread_runs(record, tmp_path: Path,
                                                             monkeypatch) -> None:
    with monkeypatch.context() as m:  # the main thread alone (the suite may have left others)
        m.setattr(threading, "active_count", lambda: 1)
        assert datajob.fork_allowed() is hasattr(os, "fork")
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:  # a fork would copy this thread's locks, not the thread
        assert not datajob.fork_allowed()
        job = start_data_files(record, tmp_path, IDENT)
        assert job.mode == "thread"
        job.hashes()
    finally:
        stop.set()
        other.join()


def _failing(record, path, *, identity=None):
    raise OSError(28, "No space left on device")


@pytest.mark.parametrize("mode", ["process", "thread"])
def test_a_writer_error_names_the_file_and_the_cause(record, tmp_path: Path, monkeypatch,
                                                     mode: str) -> None:
    if mode == "process" and not hasattr(os, "fork"):
        pytest.skip("no fork")
    monkeypatch.setitem(datajob.WRITERS, "signals.mf4", _failing)
    job = start_data_files(record, tmp_path, IDENT, mode=mode)
    with pytest.raises(DataFileError, match="signals.mf4: OSError: .*No space left on device"):
        job.hashes()
    job.close()
    assert not (tmp_path / "signals.mf4").exists()


def _slow(record, path, *, identity=None):
    """A writer that takes its time, under a temporary name as the real ones."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(b"half")
        time.sleep(2.0)
        tmp.write_bytes(b"whole")
    return path


@needs_fork
def test_ctrl_c_reaches_the_parent_only_and_close_ends_a_writing_child(record, tmp_path: Path,
                                                                         monkeypatch) -> None:
    monkeypatch.setitem(datajob.WRITERS, "signals.parquet", _slow)
    monkeypatch.setitem(datajob.WRITERS, "signals.mf4", _slow)
    job = start_data_files(record, tmp_path, IDENT, mode="process")
    time.sleep(0.5)
    os.kill(job._pid, signal.SIGINT)  # Ctrl-C goes to the whole process group: ignored there
    hashes = job.hashes()  # ... so the child wrote both files
    assert (tmp_path / "signals.mf4").read_bytes() == b"whole"
    assert hashes["signals.mf4"] == file_sha256(tmp_path / "signals.mf4")
    # the parent stops (an error, a second Ctrl-C): close ends the child at once, nothing left
    folder = tmp_path / "stopped"
    folder.mkdir()
    job = start_data_files(record, folder, IDENT, mode="process")
    pid = job._pid
    time.sleep(0.5)
    assert any(p.name.startswith(".signals.part-") for p in folder.iterdir())
    t0 = time.monotonic()
    job.close()
    assert time.monotonic() - t0 < datajob.TERM_WAIT_S
    assert list(folder.iterdir()) == []  # neither a final nor a temporary file
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)  # reaped
    with pytest.raises(DataFileError, match="closed before it was done"):
        job.hashes()


@needs_fork
def test_a_failed_fork_falls_back_to_threads_and_unfreezes_the_heap(record, tmp_path: Path,
                                                                    monkeypatch) -> None:
    import gc

    def no_fork():
        raise OSError(11, "Resource temporarily unavailable")

    frozen = gc.get_freeze_count()
    monkeypatch.setattr(os, "fork", no_fork)
    job = start_data_files(record, tmp_path, IDENT, mode="process")
    assert job.mode == "thread"
    assert set(job.hashes()) == {"signals.parquet", "signals.mf4"}
    assert gc.get_freeze_count() == frozen  # the parent's objects are collectable again
