"""An independent reader of a run folder's streamed recording, for the tests.

It reads the Arrow IPC segments (``recording.<k>.arrows``) and the journal with pyarrow and json
directly, none of :mod:`edtest.run.stream`'s own reading code, so that the tests compare the
package's record (``unpack_recording``, ``edtest report``) with a second reading of the same
bytes. Whole rows in memory: for test-sized runs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa

from edtest.signals import N_CHANNELS


def read_segment(path: Path) -> tuple[np.ndarray, bool]:
    """The rows of one segment as float64[n, N_CHANNELS], and whether it was read to its end
    (False: cut off mid-batch, e.g. by a SIGKILL; the whole batches before the cut are kept)."""
    parts: list[np.ndarray] = []
    complete = True
    try:
        with pa.OSFile(str(path), "rb") as f:
            reader = pa.ipc.open_stream(f)
            while True:
                try:
                    batch = reader.read_next_batch()
                except StopIteration:
                    break
                parts.append(np.column_stack([batch.column(i).to_numpy().astype(np.float64)
                                              for i in range(N_CHANNELS)]))
    except (pa.ArrowInvalid, OSError, EOFError):
        complete = False
    data = np.concatenate(parts) if parts else np.zeros((0, N_CHANNELS), dtype=np.float64)
    return data, complete


def read_recording(folder: Path) -> tuple[np.ndarray, bool]:
    """Every recorded row of a run folder's segments, in order, and whether all read whole.

    A resumed run's segment starts at the row its ``segment`` journal entry names: the rows of
    the earlier segment from there on (driven after the last completed cycle) are dropped.
    """
    entries = []
    for line in (Path(folder) / "journal.jsonl").read_text(encoding="utf-8").splitlines():
        try:
            entries.append(json.loads(line))
        except json.JSONDecodeError:  # a line cut off by a kill
            continue
    data = np.zeros((0, N_CHANNELS), dtype=np.float64)
    complete = True
    for entry in (e for e in entries if isinstance(e, dict) and e.get("kind") == "segment"):
        path = Path(folder) / entry["file"]
        if not path.is_file():
            complete = False
            continue
        rows, whole = read_segment(path)
        complete = complete and whole
        data = np.concatenate([data[: int(entry["first_row"])], rows])
    return data, complete
