"""The recorded signals at full rate, in the formats test labs use: MDF4 and Parquet.

- ``signals.mf4``: ASAM MDF 4.10 written with asammdf, one channel group with a common time base
  (the time master channel ``time_s``, s), one channel per recorded signal with its name, unit
  and description as the channel comment, compressed (transposed deflate, data blocks <= 4 MB as
  CANape requires). The header carries the plan, lab, operator and EDS as common properties.
- ``signals.parquet`` (zstd, byte-stream-split floats): one column per channel (names as in
  :mod:`edtest.signals`), each field's metadata holding ``unit`` and ``description``, and the
  schema metadata ``edtest.units`` (JSON name -> unit) plus the run identity.

Counters and bit fields (``cycle_index``, ``status_bits``) are stored as unsigned integers when
every value is a whole number in range. Both files keep the time base in float64 and store every
other channel as float32 (24-bit mantissa: relative resolution 6e-8, 1e-7 % SOC), rounded to
the run's storage grid (the record's meta ``storage_grid``; for the shipped DBC and the
simulated benches 2**-4 rpm, N*m, V, A, degC: below the DBC's 0.1 step, so every value read
from CAN comes back by rounding to it; 2**-10 km/h; 1 W; :mod:`edtest.signals`): half the disk
and half the write time of float64, and the grid halves it again, since the noise bits below it
are gone (about 5 M samples x 20 channels for a depletion run). Each Parquet field's metadata
names its grid (``quantum``). A run with ``--full-precision`` stores every channel in
float64, bit for bit (:func:`stored_dtypes`).

Both files are written in row chunks (:data:`CHUNK_ROWS`, :data:`MDF4_CHUNK_ROWS`), each
converted to its storage types on its own: the two writers run side by side, so a chunk is what
each holds beyond the record.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from edtest.fsutil import atomic_path
from edtest.record import RunRecord
from edtest.report.identity import parse_utc
from edtest.run.stream import stored, stream_dtypes
from edtest.signals import CHANNELS, COL_TIME_S, grid_meta, quanta_of
from edtest.table import ChannelFiles

#: Channels stored as unsigned integers when their values allow it.
INTEGER_CHANNELS: dict[str, type] = {"cycle_index": np.uint32, "status_bits": np.uint32}

#: Rows per chunk (and Parquet row group) when writing the Parquet file (64 Ki rows x 20
#: channels x 4 B = 5 MB per chunk; 256 Ki rows cost the writer 30 MB more peak memory for a
#: file 0.3 % smaller).
CHUNK_ROWS = 1 << 16

#: Rows per chunk handed to asammdf (64 Ki rows: 5.5 MB of 84-byte records). asammdf interleaves
#: each chunk into records and lz4-packs it into its temporary file, then unpacks it again to
#: cut the 4 MB data blocks of the file; chunks that stay in the CPU caches make both about
#: twice as fast (write_mdf4 of the CCBC depletion run: about 6.5 -> 5 s CPU). The file's data
#: blocks do not depend on it.
MDF4_CHUNK_ROWS = 1 << 16


def channel_dtypes(record: RunRecord, float_dtype: type) -> list[np.dtype]:
    """Storage type per channel: uint32 for whole-number counters/bits, else ``float_dtype``."""
    out = []
    for i, ch in enumerate(CHANNELS):
        dtype = INTEGER_CHANNELS.get(ch.name)
        if dtype is not None and record.n_steps and _whole_numbers_in(record, i, np.iinfo(dtype)):
            out.append(np.dtype(dtype))
            continue
        out.append(np.dtype(np.float64 if i == COL_TIME_S else float_dtype))
    return out


def _whole_numbers_in(record: RunRecord, col: int, info: np.iinfo) -> bool:
    """True when every value of channel ``col`` is a whole number within ``info``'s range (read
    ``CHUNK_ROWS`` rows at a time; a NaN is not a whole number)."""
    for a in range(0, record.n_steps, CHUNK_ROWS):
        x = record.data[a:a + CHUNK_ROWS, col]
        lo, hi = float(np.min(x)), float(np.max(x))  # NaN propagates: not whole
        if not (info.min <= lo and hi <= info.max and np.array_equal(x, np.floor(x))):
            return False
    return True


def stored_dtypes(record: RunRecord) -> list[np.dtype]:
    """Storage type per channel of both files: whole-number counters/bits as uint32, the time
    base in float64, the other channels in float32 (on their storage grids,
    :func:`edtest.run.stream.stored`), or all in float64 when the run asked for full precision
    (``record.meta["full_precision"]``, ``--full-precision``)."""
    floats = stream_dtypes(bool(record.meta.get("full_precision", False)))
    return [dt if dt.kind == "u" else floats[i]
            for i, dt in enumerate(channel_dtypes(record, np.float64))]


def recording_entry(record: RunRecord) -> dict[str, Any]:
    """summary.json's ``recording``: the storage types of the data files and the grid of their
    float32 channels (name -> quantum in the channel's unit; empty at full precision)."""
    full = bool(record.meta.get("full_precision", False))
    return {"full_precision": full, "storage_grid": {} if full else grid_meta(quanta_of(record.meta))}


def column_chunks(record: RunRecord, dtypes: list[np.dtype],
                  rows: int) -> Iterator[list[np.ndarray]]:
    """The record in chunks of ``rows`` rows, each as a list of contiguous per-channel arrays
    in their storage types ``dtypes``."""
    n, data = record.n_steps, record.data
    quanta = quanta_of(record.meta)  # the grid the run recorded with
    for start in range(0, max(n, 1), rows):
        if isinstance(data, ChannelFiles):  # a streamed run: each channel read in its own type
            yield [data.raw(i, start, start + rows).astype(dt, copy=False)
                   for i, dt in enumerate(dtypes)]
            continue
        block = data[start:start + rows].T  # (channels, rows) view
        yield [stored(block[i], i, dt, quanta) for i, dt in enumerate(dtypes)]


def _mdf_header(mdf: Any, record: RunRecord, ident: dict[str, Any]) -> None:
    header = mdf.header
    header.description = (
        f"edtest run: {ident.get('title') or ident.get('plan_name') or 'run'}; "
        f"plan {ident.get('plan_file', '')} SHA-256 {ident.get('plan_sha256', '')}; "
        f"cycle {ident.get('cycle_name', '')}; stop: {record.stop.message}")
    header.author = str(ident.get("operator") or "")
    header.department = str(ident.get("lab") or "")
    header.project = str(ident.get("plan_name") or "")
    header.subject = str(ident.get("eds_name") or record.setup.eds.name)
    started = parse_utc(str(record.meta.get("started_utc") or ""))
    if started is not None:
        header.start_time = started


def write_mdf4(record: RunRecord, path: Path, *, identity: dict[str, Any] | None = None) -> Path:
    """Write every recorded channel to an MDF 4.10 file with asammdf.

    Parameters
    ----------
    record
        The run record.
    path
        Output file (``.mf4``).
    identity
        Page-one identity (plan name, SHA-256, lab, operator …) for the file header.

    Returns
    -------
    Path
        ``path``.
    """
    from asammdf import MDF, Signal

    dtypes = stored_dtypes(record)
    others = [i for i in range(len(CHANNELS)) if i != COL_TIME_S]
    mdf = MDF(version="4.10")
    try:
        _mdf_header(mdf, record, identity or {})
        for k, cols in enumerate(column_chunks(record, dtypes, MDF4_CHUNK_ROWS)):
            time_s = cols[COL_TIME_S]
            if k == 0:
                mdf.append(
                    [Signal(cols[i], time_s, name=CHANNELS[i].name, unit=CHANNELS[i].unit,
                            comment=CHANNELS[i].description,
                            master_metadata=(CHANNELS[COL_TIME_S].name, 1))  # 1: time master
                     for i in others],
                    acq_name="edtest run",
                    comment="edtest bench recording, one sample per control step",
                    common_timebase=True)
            else:
                mdf.extend(0, [(time_s, None)] + [(cols[i], None) for i in others])
        with atomic_path(path) as tmp:  # complete or absent (edtest.fsutil)
            mdf.save(tmp, overwrite=True, compression=2)
    finally:
        mdf.close()
    return path


def write_parquet(record: RunRecord, path: Path, *, identity: dict[str, Any] | None = None) -> Path:
    """Write every recorded channel to a Parquet file (pyarrow, zstd), units in the schema.

    Parameters
    ----------
    record
        The run record.
    path
        Output file (``.parquet``).
    identity
        Page-one identity, stored as schema metadata ``edtest.identity`` (JSON).

    Returns
    -------
    Path
        ``path``.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    dtypes = stored_dtypes(record)
    quanta = quanta_of(record.meta)
    fields = [pa.field(ch.name, pa.from_numpy_dtype(dt), nullable=False,
                       metadata={"unit": ch.unit, "description": ch.description,
                                 **({"quantum": repr(q)} if q and dt == np.float32 else {})})
              for ch, dt, q in zip(CHANNELS, dtypes, quanta, strict=False)]
    meta = {
        "edtest.units": json.dumps({ch.name: ch.unit for ch in CHANNELS}),
        "edtest.dt_s": repr(float(record.dt_s)),
        "edtest.stop": record.stop.message,
        "edtest.identity": json.dumps(identity or {}, default=str),
    }
    schema = pa.schema(fields, metadata=meta)
    floats = [f.name for f in fields if pa.types.is_floating(f.type)]
    # Byte-stream split + zstd: float columns compress about twice as well, and faster.
    with atomic_path(path) as tmp, pq.ParquetWriter(
            tmp, schema, compression="zstd", compression_level=1, use_dictionary=False,
            use_byte_stream_split=floats) as writer:
        for cols in column_chunks(record, dtypes, CHUNK_ROWS):
            writer.write_table(pa.Table.from_arrays([pa.array(c) for c in cols], schema=schema))
    return path
