"""The run journal: ``journal.jsonl`` in the run folder, one JSON object per line, fsynced.

What ``edtest report`` and ``edtest resume`` need of a run that did not finish, beside its
streamed recording (:mod:`edtest.run.stream`). Entries, each with ``kind``:

``start``
    the run's identity: plan path and SHA-256, the plan text, bench spec, control step, the
    run's metadata, the wall-clock start (``started_unix``, s).
``segment``
    a recording file begins (``file``, ``first_row``: row index of its first row).
``latency_identification``
    the identified speed and torque path latencies with their uncertainties (when the plan
    says ``control.latency: identify``; :mod:`edtest.run.identify`).
``torque_step``
    the torque-step test's arrays (when the plan runs one).
``cycle``
    a cycle was driven to its end: ``cycle_index`` (the next one to drive), ``step``, ``time_s``,
    ``soc``, the control system's state, measurement and command vectors, the bench's own state
    where it has one (``bench_state``: the simulated plant's integrator and delay lines), and
    ``rows``: rows on disk at that point (all of them fsynced before the line was written).
``end``
    the run stopped: stop ``code`` (name), ``message``, ``time_s``, ``cycle_index``,
    ``cycles_completed``, ``wall_s``, ``rows``.
``resume``
    ``edtest resume`` continued the run: ``from_cycle``, ``from_time_s``, ``resumed_unix``,
    ``interrupted_unix`` (the last entry before), ``discarded_s`` (bench time driven after the
    last completed cycle, then dropped).

A line cut off by a crash is ignored by :func:`read_journal`. Floats are written with
``repr`` precision, so a saved state reads back bit for bit.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

JOURNAL = "journal.jsonl"


def plain(value: Any) -> Any:
    """``value`` as JSON data: arrays as lists, non-finite floats as strings float() reads."""
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else repr(v)  # "inf", "nan", "-inf": float() reads them
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


#: How :func:`plain` writes the non-finite floats.
NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def unplain(value: Any) -> Any:
    """Data written by :func:`plain` with its non-finite floats back as floats (nested)."""
    if isinstance(value, str):
        return NON_FINITE.get(value, value)
    if isinstance(value, dict):
        return {k: unplain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [unplain(v) for v in value]
    return value


def as_array(values: list[Any]) -> np.ndarray:
    """A saved vector (or nested list) back as float64 (``"inf"``/``"nan"`` included)."""
    return np.array(values, dtype=np.float64)


class Journal:
    """Appends entries to ``folder/journal.jsonl``, each line flushed and fsynced."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / JOURNAL
        self._f = self.path.open("a", encoding="utf-8")

    def append(self, entry: dict[str, Any]) -> None:
        """Write one entry as one line and fsync it."""
        self._f.write(json.dumps(plain(entry), allow_nan=False, separators=(",", ":")) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        """Close the file."""
        self._f.close()


def append_entry(folder: Path, entry: dict[str, Any]) -> None:
    """Append one entry to a folder's journal (opened and closed for it)."""
    j = Journal(folder)
    try:
        j.append(entry)
    finally:
        j.close()


def read_journal(folder: Path) -> list[dict[str, Any]]:
    """Every whole entry of a folder's journal, in order (a cut-off last line is left out)."""
    path = Path(folder) / JOURNAL
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(entry, dict):
            out.append(entry)
    return out


def last(entries: list[dict[str, Any]], kind: str) -> dict[str, Any] | None:
    """The last entry of ``kind``, or None."""
    return next((e for e in reversed(entries) if e.get("kind") == kind), None)
