"""Load a driving cycle from the built-in library or a user's CSV file, and check it.

A cycle CSV has a header line naming a time column ``time_s`` and one speed column:
``speed_kmh`` (km/h), ``speed_mps`` (m/s) or ``speed`` (unit given by ``speed_unit``); extra
columns are ignored, blank lines and lines starting with ``#`` are skipped. Speeds are converted
to km/h on load. Anything wrong raises one :class:`~edtest.errors.CycleError` naming the file,
the 1-based line of the file and the value, e.g.::

    mycycle.csv:17 speed_kmh: expected a finite speed >= 0, got -3.2
"""

from __future__ import annotations

import csv
import difflib
import hashlib
import io
import math
from pathlib import Path

from edtest.constants import KMH_PER_MPS
from edtest.cycles.cycle import Cycle
from edtest.cycles.library import BUILTINS, CYCLES_DIR_ENV, builtin_keys, cycles_dir, find_builtin
from edtest.errors import CycleError

_SPEED_COLUMNS = {"speed_kmh": "kmh", "speed_mps": "mps", "speed": None}
_UNITS = ("kmh", "mps")


def _library_text() -> str:
    names = ", ".join(f"{c.name} ({', '.join(c.aliases)})" if c.aliases else c.name for c in BUILTINS)
    return f"built-in cycles: {names}"


def _looks_like_path(text: str) -> bool:
    return "/" in text or "\\" in text or text.lower().endswith(".csv") or Path(text).is_file()


def _resolve(name_or_path: str | Path) -> tuple[Path, str | None]:
    """(file, canonical built-in name or None) for a cycle name or a CSV path."""
    if isinstance(name_or_path, Path):
        return name_or_path, None
    text = str(name_or_path).strip()
    builtin = find_builtin(text)
    if builtin is not None:
        return cycles_dir() / builtin.file, builtin.name
    if _looks_like_path(text):
        return Path(text), None
    keys = builtin_keys()
    close = difflib.get_close_matches(text.upper(), [k.upper() for k in keys], n=1, cutoff=0.5)
    hint = ""
    if close:
        hint = f" (did you mean {next(k for k in keys if k.upper() == close[0])}?)"
    raise CycleError(
        f"unknown cycle {text!r}{hint}; {_library_text()}; or give the path of a CSV file with "
        "columns time_s,speed_kmh",
        field="cycle",
    )


def _parse_number(text: str, file: Path, line: int, column: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CycleError(f"expected a number, got {text!r}", file=file, line=line,
                         field=column) from None


def _read_rows(text: str, file: Path, speed_unit: str | None) -> tuple[list[float], list[float], str]:
    """Parse and check the CSV text; returns (time_s, speed in the file's unit, that unit)."""
    reader = csv.reader(io.StringIO(text))
    header: list[str] | None = None
    time_col = speed_col = -1
    speed_name = ""
    unit = ""
    times: list[float] = []
    speeds: list[float] = []
    for row in reader:
        line = reader.line_num
        if not row or all(not cell.strip() for cell in row) or row[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = [cell.strip().lower() for cell in row]
            found = [name for name in _SPEED_COLUMNS if name in header]
            if "time_s" not in header or len(found) != 1:
                raise CycleError(
                    "expected a header with the columns time_s and one of speed_kmh, speed_mps, "
                    f"speed; got {','.join(cell.strip() for cell in row)!r}",
                    file=file, line=line, field="header",
                )
            speed_name = found[0]
            time_col, speed_col = header.index("time_s"), header.index(speed_name)
            column_unit = _SPEED_COLUMNS[speed_name]
            if column_unit and speed_unit and column_unit != speed_unit:
                raise CycleError(
                    f"column {speed_name} is in {column_unit}, but the speed unit was declared "
                    f"{speed_unit}; rename the column or declare {column_unit}",
                    file=file, line=line, field="header",
                )
            unit = column_unit or speed_unit or ""
            if not unit:
                raise CycleError("the column 'speed' has no unit: declare the speed unit kmh or mps",
                                 file=file, line=line, field="header")
            continue
        if len(row) <= max(time_col, speed_col):
            raise CycleError(f"expected {len(header)} columns ({','.join(header)}), got {len(row)}",
                             file=file, line=line, field="row")
        time_text, speed_text = row[time_col].strip(), row[speed_col].strip()
        time_s = _parse_number(time_text, file, line, "time_s")
        speed = _parse_number(speed_text, file, line, speed_name)
        if not math.isfinite(time_s):
            raise CycleError(f"expected a finite time, got {time_text}", file=file, line=line,
                             field="time_s")
        if not times and time_s != 0.0:
            raise CycleError(f"expected the first time to be 0, got {time_text}", file=file,
                             line=line, field="time_s")
        if times and time_s <= times[-1]:
            raise CycleError(
                f"expected a time > {times[-1]:g} (the previous row's; time must strictly "
                f"increase), got {time_text}",
                file=file, line=line, field="time_s",
            )
        if not (math.isfinite(speed) and speed >= 0.0):
            raise CycleError(f"expected a finite speed >= 0, got {speed_text}", file=file,
                             line=line, field=speed_name)
        times.append(time_s)
        speeds.append(speed)
    if header is None:
        raise CycleError("expected a header line time_s,speed_kmh, got an empty file", file=file)
    if len(times) < 2:
        raise CycleError(f"expected at least two samples, got {len(times)}", file=file,
                         field="rows")
    return times, speeds, unit


def load_cycle(name_or_path: str | Path, speed_unit: str | None = None) -> Cycle:
    """Load a built-in cycle by name, or a user's CSV cycle by path, and validate it.

    Parameters
    ----------
    name_or_path
        A built-in name, case-insensitive: CCBC, C-WTVC (or CWTVC), NEDC, WLTC_class3b (or
        WLTC), UDDS, HWFET; or the path of a CSV file (a :class:`~pathlib.Path`, or a string that
        contains a path separator, ends in ``.csv`` or names an existing file).
    speed_unit
        ``"kmh"`` or ``"mps"``: the unit of the file's speed column. Needed only for a column
        called ``speed``; a ``speed_kmh`` / ``speed_mps`` column declares its own unit, and a
        different declaration is an error. None (default): take the unit from the column.

    Returns
    -------
    Cycle
        Time in s from 0, speed in km/h, with the file's SHA-256 and a provenance text.

    Raises
    ------
    CycleError
        Unknown name (with a did-you-mean and the built-in names), missing file, bad header, or
        the first bad row: file, 1-based line, column and the value as written.
    """
    if speed_unit is not None and speed_unit not in _UNITS:
        raise CycleError(f"expected a speed unit kmh or mps, got {speed_unit!r}", field="speed_unit")
    path, builtin_name = _resolve(name_or_path)
    if not path.is_file():
        where = f" (built-in cycle {builtin_name}; set {CYCLES_DIR_ENV} to its folder)" if builtin_name else ""
        raise CycleError(f"cycle file not found{where}; {_library_text()}", file=path)
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise CycleError(f"cannot read the cycle file: {error.strerror}", file=path) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise CycleError("expected a UTF-8 text (CSV) file", file=path) from None
    times, speeds, unit = _read_rows(text, path, speed_unit)
    factor = KMH_PER_MPS if unit == "mps" else 1.0
    builtin = find_builtin(builtin_name) if builtin_name else None
    if builtin is not None:
        source = f"{builtin.standard}. Source: {builtin.source}"
    else:
        source = f"user file {path} (speed in {unit})"
    return Cycle(
        name=builtin.name if builtin else path.stem,
        time_s=times,
        speed_kmh=[s * factor for s in speeds],
        source=source,
        path=path.resolve(),
        sha256=hashlib.sha256(raw).hexdigest(),
        builtin=builtin is not None,
    )
