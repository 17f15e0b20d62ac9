"""Atomic writes and the incomplete-run marker (edtest.fsutil), and their use by the run folder."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from edtest.fsutil import (
    INCOMPLETE_MARKER,
    atomic_open,
    atomic_path,
    atomic_write_text,
    incomplete_reason,
    mark_complete,
    mark_incomplete,
    run_folder_writing,
)

sys.path.insert(0, str(Path(__file__).parent / "report"))


def test_atomic_write_replaces_only_when_complete(tmp_path: Path) -> None:
    target = tmp_path / "summary.json"
    atomic_write_text(target, "old\n")
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(target, "w") as f:
            f.write("half of the new")
            raise KeyboardInterrupt  # Ctrl-C in the middle of the write
    assert target.read_text() == "old\n"  # the old file, whole
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]  # no temporary left


def test_atomic_path_keeps_the_suffix_and_needs_a_file(tmp_path: Path) -> None:
    with atomic_path(tmp_path / "signals.mf4") as tmp:
        assert tmp.suffix == ".mf4" and tmp.parent == tmp_path and tmp.name.startswith(".")
        tmp.write_bytes(b"x")
    assert (tmp_path / "signals.mf4").read_bytes() == b"x"
    with pytest.raises(FileNotFoundError, match="created no file"):
        with atomic_path(tmp_path / "nothing.bin"):
            pass
    assert not (tmp_path / "nothing.bin").exists()


def test_marker(tmp_path: Path) -> None:
    assert incomplete_reason(tmp_path) is None
    mark_incomplete(tmp_path, "killed")
    assert incomplete_reason(tmp_path) == "killed"
    assert json.loads((tmp_path / INCOMPLETE_MARKER).read_text())["incomplete"] is True
    mark_complete(tmp_path)
    assert incomplete_reason(tmp_path) is None
    with pytest.raises(RuntimeError):
        with run_folder_writing(tmp_path, "the report"):
            assert "writing the report" in (incomplete_reason(tmp_path) or "")
            raise RuntimeError("disk full")
    assert incomplete_reason(tmp_path) == ("writing the report was interrupted: RuntimeError: "
                                           "disk full")


@pytest.mark.slow
def test_run_folder_interrupted_in_the_parquet_writer(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """A kill while signals.parquet is written leaves no signals.parquet under its final name
    (before: an unreadable half file) and the folder says it is incomplete."""
    import pyarrow.parquet as pq
    from report_synth import synthetic_metrics, synthetic_record, synthetic_results

    from edtest.report import write_run_folder

    real = pq.ParquetWriter.write_table
    calls = {"n": 0}

    def dying(self, table, *a, **k):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        real(self, table, *a, **k)  # one row group on disk, then the process "dies"
        raise KeyboardInterrupt

    monkeypatch.setattr(pq.ParquetWriter, "write_table", dying)
    record = synthetic_record(1, 0.1, meta={"plan_name": "p"})
    with pytest.raises(KeyboardInterrupt):
        write_run_folder(record, synthetic_metrics(), synthetic_results(), plan_path=None,
                         out_root=tmp_path, name="run", pdf=False)
    folder = tmp_path / "run"
    assert calls["n"] == 1
    assert not (folder / "signals.parquet").exists()
    assert not (folder / "summary.json").exists()
    assert not [p for p in folder.iterdir() if ".part-" in p.name]
    assert "interrupted" in (incomplete_reason(folder) or "")
