"""Files that are either complete or absent: atomic writes and the incomplete-run marker.

Every file of a run folder is written under a temporary name in the same folder (so the rename
never crosses a file system), flushed and ``fsync``-ed, then renamed over its final name with
:func:`os.replace` (atomic on POSIX and Windows) and the folder entry synced. A process killed
half-way leaves at most a ``.<name>.part-<token><suffix>`` file, never a truncated file under the
final name. The temporary name keeps the final suffix, because some writers (asammdf) choose
the format from it.

A run folder that is being written, or whose writing was interrupted, holds the marker file
:data:`INCOMPLETE_MARKER` (JSON: why, since when); the report tools read it with
:func:`incomplete_reason`. It is written first and removed last (:func:`run_folder_writing`).

Usage::

    with atomic_path(folder / "signals.mf4") as tmp:
        mdf.save(tmp)                   # the writer sees a temporary name
    atomic_write_text(folder / "summary.json", text)
    with atomic_open(folder / "data.csv", "w") as f:
        f.write(...)
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

#: Name of the marker file of a run folder that is not (yet) complete.
INCOMPLETE_MARKER = "INCOMPLETE.json"


def temporary_name(path: Path) -> Path:
    """The temporary sibling of ``path``: hidden, unique, same suffix (``.x.part-1a2b3c.mf4``)."""
    path = Path(path)
    return path.with_name(f".{path.stem}.part-{secrets.token_hex(4)}{path.suffix}")


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Make a rename durable (POSIX); a no-op where folders cannot be opened (Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: Path | str, *, durable: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it becomes ``path`` atomically.

    Parameters
    ----------
    path
        The final name.
    durable
        ``fsync`` the file before and the folder after the rename (default). Off only for
        scratch files nobody needs after a power cut.

    The block must create the file at the yielded path. If it raises (or is interrupted, e.g.
    ``KeyboardInterrupt``), the temporary file is removed and ``path`` is left as it was.
    """
    final = Path(path)
    tmp = temporary_name(final)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"{final}: the writer created no file at {tmp.name}")
        if durable:
            _fsync_file(tmp)
        os.replace(tmp, final)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    if durable:
        _fsync_dir(final.parent)


@contextmanager
def atomic_open(path: Path | str, mode: str = "w", *, encoding: str | None = "utf-8",
                newline: str | None = None) -> Iterator[IO[Any]]:
    """``open`` for writing, atomically: the file appears under ``path`` only when complete."""
    if not any(c in mode for c in "wx"):
        raise ValueError(f"atomic_open: mode {mode!r} is not a write mode")
    binary = "b" in mode
    with atomic_path(path) as tmp:
        with open(tmp, mode, encoding=None if binary else encoding,
                  newline=None if binary else newline) as f:
            yield f
            f.flush()


def atomic_write_bytes(path: Path | str, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_open(path, "wb") as f:
        f.write(data)
    return Path(path)


def atomic_write_text(path: Path | str, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8 by default); returns ``path``."""
    return atomic_write_bytes(path, text.encode(encoding))


def mark_incomplete(folder: Path | str, reason: str) -> Path:
    """Write (or replace) the incomplete-run marker of ``folder`` with ``reason``."""
    doc = {"incomplete": True, "reason": reason,
           "since_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
           "pid": os.getpid()}
    return atomic_write_text(Path(folder) / INCOMPLETE_MARKER,
                             json.dumps(doc, indent=2, ensure_ascii=True) + "\n")


def mark_complete(folder: Path | str) -> None:
    """Remove the incomplete-run marker of ``folder`` (the folder is now complete)."""
    try:
        (Path(folder) / INCOMPLETE_MARKER).unlink()
    except FileNotFoundError:
        return
    _fsync_dir(Path(folder))


def incomplete_reason(folder: Path | str) -> str | None:
    """Why ``folder`` is incomplete (the marker's reason), or None when it is complete."""
    marker = Path(folder) / INCOMPLETE_MARKER
    try:
        text = marker.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except OSError as error:
        return f"incomplete (marker unreadable: {error})"
    try:
        return str(json.loads(text).get("reason", "incomplete"))
    except (ValueError, AttributeError):
        return "incomplete (marker unreadable)"


@contextmanager
def run_folder_writing(folder: Path | str, what: str = "the run folder") -> Iterator[Path]:
    """Mark ``folder`` incomplete while the block writes it; unmark it only on success.

    On an exception (or Ctrl-C) the marker stays, saying what was interrupted.
    """
    folder = Path(folder)
    mark_incomplete(folder, f"writing {what} (started, not finished)")
    try:
        yield folder
    except BaseException as error:
        try:
            mark_incomplete(folder, f"writing {what} was interrupted: "
                                    f"{type(error).__name__}: {error}".rstrip(": "))
        except OSError:
            pass
        raise
    mark_complete(folder)


def writable_dir_problem(folder: Path | str) -> str | None:
    """Why run folders cannot be written under ``folder`` (None: they can). Creates ``folder``
    (and its parents) if missing, and writes and removes one small probe file in it."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        return f"{folder} exists and is not a folder"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        return f"{folder} cannot be created ({error.strerror or error})"
    probe = temporary_name(folder / "write-probe.tmp")
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        return f"{folder} is not writable ({error.strerror or error})"
    return None


def regular_file_problem(path: Path | str, max_bytes: int | None = None) -> str | None:
    """Why ``path`` is not an input file edtest reads (None: it is one): missing, not a regular
    file (a FIFO, a device such as ``/proc/kmsg``, a folder — reading those can hang), or larger
    than ``max_bytes``."""
    import stat

    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "not found"
    except OSError as error:
        return f"cannot be read ({error.strerror or error})"
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        return f"is {kind}, not a regular file"
    if max_bytes is not None and st.st_size > max_bytes:
        return (f"is {st.st_size / 1e6:.1f} MB; the limit for this file is "
                f"{max_bytes / 1e6:g} MB")
    top = Path(path).resolve().parts[1:2]
    if top and top[0] in ("proc", "sys", "dev"):  # kernel files look regular and can block
        return f"is a /{top[0]} file, not a regular file"
    return None

