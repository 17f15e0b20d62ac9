"""The sweep's results: a journal written as variants finish, and the Parquet table from it.

``journal.jsonl`` gets one line per finished variant (its key, index, values and row), flushed
and synced as it comes, so an interrupted sweep keeps everything it ran; started again, the
sweep skips every variant whose key has a result there (``ok`` or ``aborted``; ``error`` rows
are run again). ``results.parquet`` (written under a temporary name, then renamed) has a row per
variant of the current sweep, in variant order::

    variant, label, key, <parameter columns by plan path>, status, passed, checks_failed,
    error, stop, <every metric of summary.json>, check.<name>.verdict, check.<name>.measured,
    wall_s, cpu_s, worker, run_folder

Each column's unit is in its field metadata (``unit``); the schema metadata ``edtest.sweep``
holds the sweep's identity (file, SHA-256, base plan, parameters, design).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TextIO

import pandas as pd

from edtest.sweep.worker import STATUS_ABORTED, STATUS_ERROR, STATUS_OK, UNITS

JOURNAL = "journal.jsonl"
TABLE = "results.parquet"
#: Rows with these statuses are results: a restarted sweep does not run their variant again.
FINISHED = (STATUS_OK, STATUS_ABORTED)
LEAD = ["variant", "label", "key"]
STATUS_COLUMNS = ["status", "passed", "checks_failed", "error", "stop"]
TAIL = ["wall_s", "cpu_s", "worker", "run_folder"]


class Journal:
    """The append-only record of finished variants in ``folder/journal.jsonl``."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / JOURNAL
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: TextIO | None = None

    def read(self) -> dict[str, dict[str, Any]]:
        """The last entry of each key (a line cut short by a crash is skipped)."""
        out: dict[str, dict[str, Any]] = {}
        if not self.path.is_file():
            return out
        with self.path.open(encoding="utf-8") as f:
            for line in f:
                try:
                    entry = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if isinstance(entry, dict) and "key" in entry and "row" in entry:
                    out[entry["key"]] = entry
        return out

    def finished(self) -> dict[str, dict[str, Any]]:
        """Entries that are results (``ok``/``aborted``), by key."""
        return {k: e for k, e in self.read().items() if e["row"].get("status") in FINISHED}

    def append(self, key: str, index: int, values: dict[str, Any], row: dict[str, Any]) -> None:
        """Write one finished variant (flushed and synced before returning)."""
        if self._file is None:
            self._file = self.path.open("a", encoding="utf-8")
            if self._file.tell() and not self.path.read_bytes().endswith(b"\n"):
                self._file.write("\n")  # end a line cut short by a crash
        f = self._file
        f.write(json.dumps({"key": key, "index": index, "values": values, "row": row},
                           allow_nan=True) + "\n")
        f.flush()
        os.fsync(f.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def results_frame(entries: Iterable[tuple[int, str, dict[str, Any], dict[str, Any]]],
                  parameters: list[str]) -> tuple[pd.DataFrame, dict[str, str]]:
    """The table from ``(index, key, values, row)`` of each variant, and each column's unit."""
    records = []
    units: dict[str, str] = {}
    for index, key, values, row in sorted(entries, key=lambda e: e[0]):
        row = dict(row)
        units.update(row.pop(UNITS, None) or {})
        row.pop("key", None)
        records.append({"variant": index, "label": f"v{index:04d}", "key": key, **values, **row})
    frame = pd.DataFrame.from_records(records)
    if frame.empty:
        frame = pd.DataFrame(columns=LEAD + parameters + STATUS_COLUMNS + TAIL)
    checks = sorted(c for c in frame.columns if c.startswith("check."))
    fixed = set(LEAD + parameters + STATUS_COLUMNS + TAIL + checks)
    metrics = [c for c in frame.columns if c not in fixed]
    order = LEAD + parameters + STATUS_COLUMNS + metrics + checks + TAIL
    for col in order:
        if col not in frame.columns:
            frame[col] = math.nan if col in metrics else ""
    frame = frame[order]
    for col in metrics + [c for c in checks if c.endswith(".measured")] + ["wall_s", "cpu_s"]:
        frame[col] = pd.to_numeric(frame[col], errors="coerce").astype("float64")
    for col in [c for c in checks if c.endswith(".verdict")]:
        frame[col] = frame[col].fillna("").astype(str)
    frame["passed"] = frame["passed"].fillna(False).astype(bool)
    frame["checks_failed"] = pd.to_numeric(frame["checks_failed"], errors="coerce").fillna(0)\
        .astype("int64")
    for col in ("error", "stop", "worker", "run_folder", "status"):
        frame[col] = frame[col].fillna("").astype(str)
    units["wall_s"] = units["cpu_s"] = "s"
    return frame.reset_index(drop=True), units


def write_table(frame: pd.DataFrame, units: dict[str, str], path: Path,
                identity: dict[str, Any]) -> Path:
    """Write ``frame`` as Parquet (zstd) with units in the field metadata; atomic rename."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    fields = [f.with_metadata({"unit": units.get(f.name, "")}) if f.name in units else f
              for f in table.schema]
    meta = dict(table.schema.metadata or {})
    meta[b"edtest.sweep"] = json.dumps(identity, default=str).encode()
    meta[b"edtest.units"] = json.dumps(units).encode()
    table = table.cast(pa.schema(fields, metadata=meta))
    tmp = path.with_name(path.name + ".part")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, path)
    return path


def read_table(path: Path) -> pd.DataFrame:
    """A results table written by :func:`write_table`."""
    return pd.read_parquet(path)


__all__ = [
    "FINISHED",
    "JOURNAL",
    "STATUS_ERROR",
    "TABLE",
    "Journal",
    "read_table",
    "results_frame",
    "write_table",
]
