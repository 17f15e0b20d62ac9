"""The run folder's data files (``signals.parquet``, ``signals.mf4``), written beside the rest.

Writing them is most of the CPU a depletion run's folder costs (the CCBC bus: about 0.8 s for
the Parquet file, 5 s for the MDF4 file, nearly all inside asammdf: interleaving, its lz4
temporary file, byte transposition, deflate). A :class:`DataFileJob` writes them while the
caller goes on: the session starts one as soon as the run has ended, so that they are written
beside the metrics, the checks and the figures, and :func:`edtest.report.write_run_folder`
takes their SHA-256 when the report's file table needs them.

Two ways, chosen once when the job starts (:func:`start_data_files`):

- ``process`` (POSIX, and only while the process has no other thread): a child forked from the
  caller writes both files and reports their hashes through a pipe. Forking copies nothing (the
  record, on disk or in memory, is shared copy-on-write), and the child's interpreter lock is its
  own: asammdf's many short calls no longer queue behind the figures' pure-Python work (the
  "GIL convoy" that made the MDF4 file take 6.4 s of wall time for 4.8 s of CPU in a thread).
  The child ignores SIGINT (Ctrl-C goes to the whole process group; the parent decides), ends
  on SIGTERM removing its temporary files (:func:`edtest.fsutil.atomic_path`), and receives
  SIGTERM when its parent dies (Linux ``PR_SET_PDEATHSIG``).
- ``thread``: two worker threads of the caller's process (asammdf's deflate and pyarrow release
  the interpreter lock). Used where there is no ``fork``, or where other Python threads run (a
  fork copies only the calling thread; a lock another thread holds would stay locked in the
  child). The libraries' own native thread pools (OpenBLAS, Arrow) re-create themselves in a
  forked child (their ``pthread_atfork`` handlers), so they do not count; Python 3.12's
  warning about forking a process with any OS thread is silenced for this one fork.

Either way a file appears under its final name only when complete, and :meth:`DataFileJob.close`
(also on an error or Ctrl-C of the caller) ends the job and leaves no temporary file behind.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from edtest.errors import EdtestError
from edtest.record import RunRecord
from edtest.report.datafiles import write_mdf4, write_parquet

#: The data files of a run folder, in the order the job writes them, with their writers.
WRITERS: dict[str, Callable[..., Path]] = {"signals.parquet": write_parquet,
                                           "signals.mf4": write_mdf4}

#: How long :meth:`DataFileJob.close` waits for a child it ended before it kills it, s.
TERM_WAIT_S = 2.0


class DataFileError(EdtestError):
    """A data file could not be written (the message says which and why)."""


@dataclass
class DataFileJob:
    """The data files of one run folder being written (see the module docstring).

    Attributes
    ----------
    folder
        The run folder the files go into.
    identity
        The run identity the files' headers carry (:func:`edtest.report.identity.identity`).
    mode
        ``"process"`` or ``"thread"``.
    started
        ``time.perf_counter()`` when the job started.
    """

    folder: Path
    identity: dict[str, Any]
    mode: str
    started: float
    _futures: dict[str, Future[dict[str, Any]]] = field(default_factory=dict)
    _pool: ThreadPoolExecutor | None = None
    _pid: int = 0
    _pipe: int = -1
    _result: dict[str, Any] | None = None

    def done(self) -> bool:
        """True when the files are written (or failed): :meth:`hashes` returns at once."""
        if self._result is not None:
            return True
        if self.mode == "thread":
            return all(f.done() for f in self._futures.values())
        import select

        return bool(select.select([self._pipe], [], [], 0)[0])  # the result or the child's end

    def hashes(self) -> dict[str, str]:
        """Wait for the files; their SHA-256 by name (``signals.parquet``, ``signals.mf4``).

        Raises
        ------
        DataFileError
            A file could not be written.
        """
        result = self._wait()
        if result.get("error"):
            raise DataFileError(result["error"])
        return {name: result["files"][name]["sha256"] for name in WRITERS}

    def timing(self) -> dict[str, float]:
        """When each file was done, s after the job started (``<file>_done``), and, for a child
        process, its peak resident set (``child_peak_rss_mb``, counting the pages it shares with
        its parent) and what it added to the resident set it started with (``child_added_mb``:
        its own allocations and the shared pages it wrote to); for summary.json."""
        result = self._wait()
        out = {f"{name}_done": f["done_s"] for name, f in result.get("files", {}).items()}
        for key in ("peak_rss_mb", "added_mb"):
            if result.get(key) is not None:
                out[f"child_{key}"] = result[key]
        return out

    def _wait(self) -> dict[str, Any]:
        if self._result is None:
            self._result = self._collect()
        return self._result

    def _collect(self) -> dict[str, Any]:
        if self.mode == "thread":
            files: dict[str, Any] = {}
            try:
                for name, future in self._futures.items():
                    files[name] = future.result()
            except Exception as error:  # noqa: BLE001 - reported as the file's error
                return {"error": f"{name}: {type(error).__name__}: {error}", "files": files}
            finally:
                assert self._pool is not None
                self._pool.shutdown(wait=True)
            return {"files": files}
        chunks = []
        while True:
            block = os.read(self._pipe, 1 << 16)
            if not block:
                break
            chunks.append(block)
        os.close(self._pipe)
        _, status = os.waitpid(self._pid, 0)
        self._pid = 0
        _reaped()
        try:
            result: dict[str, Any] = json.loads(b"".join(chunks) or b"{}")
        except ValueError:
            result = {}
        if not result.get("files") and not result.get("error"):
            result["error"] = (f"the data file writer (child process) ended without a result "
                               f"(wait status {status})")
        return result

    def close(self) -> None:
        """End the job: wait for threads, or end a child process that is still writing
        (SIGTERM, then SIGKILL after :data:`TERM_WAIT_S`) and remove what it left half-written."""
        if self._result is not None:
            return
        if self.mode == "thread":
            assert self._pool is not None
            for future in self._futures.values():
                future.cancel()
            self._pool.shutdown(wait=True)
            self._result = {"error": "closed before it was done"}
            return
        _end_child(self._pid)
        os.close(self._pipe)
        self._pid = 0
        _reaped()
        for name in WRITERS:  # a child killed mid-write leaves its temporary name behind
            stem, suffix = name.rsplit(".", 1)
            for stale in self.folder.glob(f".{stem}.part-*.{suffix}"):
                stale.unlink(missing_ok=True)
        self._result = {"error": "closed before it was done"}


def fork_allowed() -> bool:
    """True where a child can be forked safely: ``os.fork`` exists and no other Python thread
    runs (see the module docstring)."""
    return hasattr(os, "fork") and threading.active_count() == 1


def start_data_files(record: RunRecord, folder: Path, identity: dict[str, Any], *,
                     mode: str | None = None) -> DataFileJob:
    """Start writing ``signals.parquet`` and ``signals.mf4`` of ``record`` into ``folder``.

    Parameters
    ----------
    record
        The finished run (its data on disk, :class:`edtest.table.ChannelFiles`, or in memory).
    folder
        The run folder (it exists).
    identity
        The run identity for the files' headers.
    mode
        ``"process"`` or ``"thread"``; None: a process where possible (module docstring).
    """
    if mode is None:
        mode = "process" if fork_allowed() else "thread"
    job = DataFileJob(Path(folder), identity, mode, time.perf_counter())
    if mode == "thread":
        job._pool = ThreadPoolExecutor(max_workers=2, thread_name_prefix="edtest-data")
        job._futures = {name: job._pool.submit(_write_one, name, record, job)
                        for name in WRITERS}
        return job
    if mode != "process":
        raise ValueError(f"mode: expected 'process' or 'thread', got {mode!r}")
    read_end, write_end = os.pipe()
    parent = os.getpid()
    _share_less()
    try:
        with warnings.catch_warnings():  # Python >= 3.12 warns of any OS thread (see above)
            warnings.filterwarnings("ignore", category=DeprecationWarning, message=".*fork")
            pid = os.fork()
    except OSError:  # no memory or no process left for a child: the threads do it
        _reaped()
        os.close(read_end)
        os.close(write_end)
        return start_data_files(record, folder, identity, mode="thread")
    if pid == 0:  # the child: write, report, leave without running the parent's exit code
        os.close(read_end)
        code = 1
        try:
            _child(record, job, write_end, parent)
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    job._pid, job._pipe = pid, read_end
    return job


def _share_less() -> None:
    """Before the fork: what the parent changes afterwards is copied for it (the child keeps
    the page it shared). So free the garbage first, freeze the survivors (the parent's
    collections then no longer write to their headers; :func:`_reaped` unfreezes them, nested
    with a real-time loop's freeze, :mod:`edtest.bench.pacing`) and give free heap pages back
    to the system (glibc ``malloc_trim``)."""
    import gc

    from edtest.bench.pacing import freeze_heap

    gc.collect()
    freeze_heap()
    try:
        import ctypes

        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _write_one(name: str, record: RunRecord, job: DataFileJob) -> dict[str, Any]:
    """Write data file ``name``: its SHA-256 and when it was done (s after the job started)."""
    from edtest.report.folder import file_sha256

    path = job.folder / name
    WRITERS[name](record, path, identity=job.identity)
    return {"sha256": file_sha256(path), "done_s": round(time.perf_counter() - job.started, 3)}


def _child(record: RunRecord, job: DataFileJob, out: int, parent: int) -> None:
    """The child process's whole life: write the files in turn, send the result as JSON."""
    import gc

    gc.disable()  # short-lived: a collection would touch (and so copy) every shared object
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):  # end as asked, removing the temporary file (atomic_path)
            signal.signal(getattr(signal, name), _raise_exit)
    _die_with_parent(parent)
    at_start = _status_mb("VmRSS")  # the parent's pages, shared: not new memory
    result: dict[str, Any] = {"files": {}}
    try:
        for name in WRITERS:
            result["files"][name] = _write_one(name, record, job)
    except BaseException as error:  # noqa: BLE001 - every failure goes back to the parent
        result["error"] = f"{name}: {type(error).__name__}: {error}"
    result["peak_rss_mb"] = _status_mb("VmHWM")
    result["added_mb"] = round(result["peak_rss_mb"] - at_start, 1) \
        if result["peak_rss_mb"] is not None and at_start is not None else None
    data = json.dumps(result).encode("utf-8")
    while data:
        data = data[os.write(out, data):]
    os.close(out)


def _reaped() -> None:
    """After the child: the parent's objects are collectable again (:func:`_share_less`)."""
    from edtest.bench.pacing import unfreeze_heap

    unfreeze_heap()


def _raise_exit(signum: int, frame: Any) -> None:
    raise SystemExit(128 + signum)


def _die_with_parent(parent: int) -> None:
    """Linux: have the kernel send SIGTERM to this process when its parent dies (and end now
    if it died before that was asked)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        raise SystemExit(1)


def _status_mb(key: str) -> float | None:
    """``VmRSS`` (resident set) or ``VmHWM`` (its peak) of this process, MB (Linux), or None."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(key):
                return round(float(line.split()[1]) / 1024.0, 1)
    except OSError:
        pass
    return None


def _end_child(pid: int) -> None:
    """SIGTERM the child, wait up to :data:`TERM_WAIT_S`, then SIGKILL it; reap it."""
    if not pid:
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    deadline = time.monotonic() + TERM_WAIT_S
    while time.monotonic() < deadline:
        done, _ = os.waitpid(pid, os.WNOHANG)
        if done:
            return
        time.sleep(0.01)
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    os.waitpid(pid, 0)
