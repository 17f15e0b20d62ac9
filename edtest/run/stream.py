"""The run's recording streamed to its folder while it runs, readable after a crash.

A :class:`RunStream` takes the rows of each chunk the run loop recorded and writes them, in a
worker thread, as one Arrow IPC record batch (zstd) appended to ``recording.<k>.arrows`` in the
run folder (``k`` counts the sessions of a run: 0, then one more per ``edtest resume``). A batch
is complete on disk or not at all to a reader: a file cut off mid-write (SIGKILL, power cut)
reads back up to its last whole batch (:func:`unpack_recording`). The file is fsynced at least
every ``flush_s`` of bench time, and before each journal entry that names rows as recorded.

Beside it, ``journal.jsonl`` (:mod:`edtest.run.journal`) holds one JSON object per line: the
run's identity at the start, the state at the end of every cycle (to resume from), the stop.

Nothing the control loop does waits on the disk: :meth:`RunStream.rows` copies the rows into a
queue (a memcpy) and returns; conversion, compression, write and fsync happen in the worker.
The queue is bounded (:data:`MAX_PENDING_BYTES`), so a bench far faster than the disk (the
simulated bench) waits for the writer instead of holding an unbounded backlog in memory.

Storage types (:func:`stream_dtypes`): the time base in float64; every other channel in float32
(relative resolution 6e-8, below any bench sensor's; SOC to 1e-7 %), rounded to the channel's
storage grid (:func:`stored`, :mod:`edtest.signals`), or float64 unrounded with
``full_precision``. A resume takes its state from the journal (float64, bit for bit), never
from these rows.
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from edtest.run import journal as jr
from edtest.signals import CHANNELS, N_CHANNELS, QUANTA
from edtest.table import ChannelFiles, ChannelWriter

#: Default flush and fsync interval, s of bench time.
FLUSH_S = 5.0

#: Bytes of rows the writer may have queued before ``rows`` waits for it (16 MB: 17 minutes of
#: a real-time bench's rows at 100 Hz, one cycle of the simulated bench's; 64 MB cost the
#: simulated depletion run 60 MB more peak memory for no speed).
MAX_PENDING_BYTES = 16 << 20

#: Channels always stored in float64: the time base (float32 would round 50 000 s to 4 ms).
FLOAT64_CHANNELS = ("time_s",)

SEGMENT_GLOB = "recording.*.arrows"


@dataclass(frozen=True)
class StreamOptions:
    """How a run records to its folder.

    Attributes
    ----------
    flush_s
        fsync the recording at least every this much bench time, s (``--flush-s``).
    full_precision
        Every channel in float64, in the stream and in signals.parquet (``--full-precision``).
    """

    flush_s: float = FLUSH_S
    full_precision: bool = False


def stream_dtypes(full_precision: bool = False) -> list[np.dtype]:
    """Storage type per channel (see the module docstring)."""
    return [np.dtype(np.float64) if full_precision or ch.name in FLOAT64_CHANNELS
            else np.dtype(np.float32) for ch in CHANNELS]


def stored(values: np.ndarray, col: int, dtype: np.dtype,
           quanta: tuple[float, ...] = QUANTA) -> np.ndarray:
    """Channel ``col``'s values as a run folder stores them, contiguous, in ``dtype``.

    In float32 a channel with a storage grid (``quanta[col]``, a power of two; the run's
    :func:`edtest.signals.storage_quanta`) is rounded to the nearest multiple of it first
    (exact: scaling by a power of two loses nothing; NaN stays NaN); in float64 (full
    precision) every value is kept as it is.
    """
    q = quanta[col]
    if q and dtype == np.float32:
        scaled = np.asarray(values, dtype=np.float64) * (1.0 / q)
        return (np.round(scaled, out=scaled) * q).astype(np.float32)
    return np.ascontiguousarray(values, dtype=dtype)


def _schema(dtypes: list[np.dtype]) -> Any:
    import pyarrow as pa

    return pa.schema([pa.field(ch.name, pa.from_numpy_dtype(dt), nullable=False,
                               metadata={"unit": ch.unit}) for ch, dt in zip(CHANNELS, dtypes, strict=False)])


def segment_path(folder: Path, index: int) -> Path:
    """``recording.<index>.arrows`` in ``folder``."""
    return Path(folder) / f"recording.{index}.arrows"


class RunStream:
    """Streams a run's rows and journal entries to its folder (one worker thread).

    Parameters
    ----------
    folder
        The run folder (exists).
    dt_s
        Control step, s.
    first_row
        Row index of this segment's first row (0, or where a resumed run continues).
    flush_s
        fsync at least every this much bench time, s.
    full_precision
        Store every channel in float64.
    """

    def __init__(self, folder: Path, dt_s: float, *, first_row: int = 0, flush_s: float = FLUSH_S,
                 full_precision: bool = False) -> None:
        self.folder = Path(folder)
        self.dt_s = dt_s
        self.flush_s = flush_s
        self.dtypes = stream_dtypes(full_precision)
        #: Storage grid per channel (:func:`stored`); the runner sets the bench's before the
        #: first rows (:func:`edtest.signals.storage_quanta`).
        self.quanta: tuple[float, ...] = QUANTA
        self.index = len(list(self.folder.glob(SEGMENT_GLOB)))
        self.path = segment_path(self.folder, self.index)
        self.rows_written = first_row  # rows on disk (all segments), as the worker counts them
        self.error: BaseException | None = None
        self._queue: queue.Queue[tuple[str, Any]] = queue.Queue()
        self._pending = threading.Condition()
        self._pending_bytes = 0
        self._journal = jr.Journal(self.folder)
        self._journal.append({"kind": "segment", "file": self.path.name, "first_row": first_row,
                              "full_precision": full_precision})
        self._thread = threading.Thread(target=self._work, name="edtest-stream", daemon=True)
        self._thread.start()

    # --- called from the run loop --------------------------------------------------------------
    def rows(self, rows: np.ndarray) -> None:
        """Queue rows (float[n, N_CHANNELS]) for writing; a copy is taken, nothing waits on disk."""
        if len(rows):
            with self._pending:
                while self._pending_bytes > MAX_PENDING_BYTES and self._thread.is_alive():
                    self._pending.wait(0.1)
                chunk = np.array(rows, dtype=np.float64, copy=True)
                self._pending_bytes += chunk.nbytes
            self._queue.put(("rows", chunk))

    def note(self, entry: dict[str, Any]) -> None:
        """Queue a journal entry (its values taken now); it is written once every row queued
        before it is on disk."""
        self._queue.put(("note", jr.plain(entry)))

    def close(self) -> None:
        """Write what is queued, fsync, stop the worker; raise what the worker raised, if any.
        Idempotent."""
        if self._thread.is_alive():
            self._queue.put(("close", None))
            self._thread.join()
            self._journal.close()
            if self.error is not None:
                raise self.error

    # --- the worker ----------------------------------------------------------------------------
    def _work(self) -> None:
        import pyarrow as pa

        schema = _schema(self.dtypes)
        options = pa.ipc.IpcWriteOptions(compression="zstd")
        unsynced_s = 0.0
        with open(self.path, "wb") as f:
            writer = pa.ipc.new_stream(f, schema, options=options)
            while True:
                kind, item = self._queue.get()
                try:
                    if kind == "rows":
                        with self._pending:
                            self._pending_bytes -= item.nbytes
                            self._pending.notify_all()
                    if kind == "rows" and self.error is None:
                        arrays = [pa.array(stored(item[:, i], i, dt, self.quanta))
                                  for i, dt in enumerate(self.dtypes)]
                        writer.write_batch(pa.record_batch(arrays, schema=schema))
                        self.rows_written += len(item)
                        unsynced_s += len(item) * self.dt_s
                        if unsynced_s >= self.flush_s:
                            _sync(f)
                            unsynced_s = 0.0
                    elif kind == "note":
                        _sync(f)
                        unsynced_s = 0.0
                        self._journal.append({**item, "rows": self.rows_written})
                    elif kind == "close":
                        writer.close()
                        _sync(f)
                        return
                except BaseException as error:  # noqa: BLE001 - kept for close(); the run goes on
                    self.error = self.error or error
                    if kind == "close":
                        return


def close_stream(stream: RunStream) -> str:
    """Close a run's stream (again: a no-op); "" or, when the writer failed (a full disk), what
    went wrong, for the record's extras: this never raises (a run whose writer failed mid-run
    has stopped already, edtest.run.loop)."""
    try:
        stream.close()
    except Exception as error:  # noqa: BLE001 - reported in the record's extras, never hidden
        return f"the streamed recording of {stream.folder} failed: {type(error).__name__}: {error}"
    return ""


def _sync(f: Any) -> None:
    f.flush()
    os.fsync(f.fileno())


def _segment_batches(path: Path) -> Iterator[Any]:
    """The record batches of one segment, in order; stops at a batch cut off mid-write (a
    SIGKILL) and then raises :class:`_CutOff` after the whole batches before it."""
    import pyarrow as pa

    try:
        with pa.OSFile(str(path), "rb") as f:
            reader = pa.ipc.open_stream(f)
            while True:
                try:
                    batch = reader.read_next_batch()
                except StopIteration:
                    return
                yield batch
    except (pa.ArrowInvalid, OSError, EOFError) as error:
        raise _CutOff from error


class _CutOff(Exception):
    """A segment ends inside a batch."""


def _segments(folder: Path, entries: list[dict[str, Any]] | None) -> list[dict[str, Any]]:
    entries = jr.read_journal(folder) if entries is None else entries
    return [e for e in entries if e.get("kind") == "segment"]


def unpack_recording(folder: Path, entries: list[dict[str, Any]] | None = None
                     ) -> tuple[ChannelFiles, bool]:
    """Every recorded row of a run folder's segments, in order, into one file per channel
    (:mod:`edtest.table`), a batch at a time: the rows never sit in memory together.

    A resumed run's segment starts at the row its ``segment`` journal entry names: the rows of
    the earlier segment from there on (driven after the last completed cycle, then discarded)
    are dropped. A segment cut off mid-batch (a SIGKILL) keeps its whole batches. Returns the
    channels and whether every segment read whole."""
    segments = _segments(folder, entries)
    full = bool(segments and segments[0].get("full_precision", False))
    writer = ChannelWriter(Path(folder), stream_dtypes(full))
    complete = True
    for entry in segments:
        path = Path(folder) / entry["file"]
        if not path.is_file():
            complete = False
            continue
        writer.truncate(int(entry["first_row"]))
        try:
            for batch in _segment_batches(path):
                writer.append_columns([batch.column(i).to_numpy() for i in range(N_CHANNELS)])
        except _CutOff:
            complete = False
    release_unused_memory()
    return writer.finish(), complete


def release_unused_memory() -> None:
    """Give the memory freed by a long run's stream back to the system: Arrow's pool and the C
    heap keep freed blocks for re-use (about 100 MB after a CCBC depletion run) that the metrics
    and the report would otherwise sit on top of."""
    import ctypes
    import ctypes.util

    import pyarrow as pa

    pa.default_memory_pool().release_unused()
    libc = ctypes.util.find_library("c")
    trim = getattr(ctypes.CDLL(libc), "malloc_trim", None) if libc else None
    if trim is not None:  # glibc
        trim(0)
