"""MDF4 and Parquet files: every channel, full rate, names, units and descriptions."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from report_synth import assert_as_stored, synthetic_record

from edtest.report.datafiles import write_mdf4, write_parquet
from edtest.run.stream import FLOAT64_CHANNELS
from edtest.signals import CHANNELS, COL_CYCLE_INDEX, COL_STATUS_BITS, COL_TIME_S


@pytest.fixture(scope="module")
def record():
    rec = synthetic_record(1, 0.05)
    rec.data[::97, COL_STATUS_BITS] = 5.0  # some bits set
    return rec


def test_mdf4_opens_with_asammdf_names_units_comments_values(record, tmp_path: Path) -> None:
    from asammdf import MDF

    path = write_mdf4(record, tmp_path / "signals.mf4",
                      identity={"title": "A & <B>", "operator": "Zoë", "lab": "L3",
                                "plan_name": "p", "plan_sha256": "ab" * 32})
    with MDF(path) as mdf:
        assert mdf.version == "4.10"
        assert mdf.header.author == "Zoë"
        assert mdf.header.department == "L3"
        assert "A & <B>" in mdf.header.description
        t = record.data[:, COL_TIME_S]
        master = mdf.get("time_s")  # the time master carries the record's own channel name
        assert master.unit == "s"
        np.testing.assert_array_equal(master.samples, t)
        for i, ch in enumerate(CHANNELS):
            if i == COL_TIME_S:
                continue
            sig = mdf.get(ch.name)
            assert sig.unit == ch.unit
            assert sig.comment == ch.description
            np.testing.assert_array_equal(sig.timestamps, t)
            if ch.name in ("cycle_index", "status_bits"):
                np.testing.assert_array_equal(sig.samples, record.data[:, i])
            elif ch.name in FLOAT64_CHANNELS:  # float64, bit for bit
                assert sig.samples.dtype == np.float64
                np.testing.assert_array_equal(sig.samples, record.data[:, i])
            else:  # float32 in the MDF file: equal to 24-bit mantissa precision
                assert sig.samples.dtype == np.float32
                assert_as_stored(sig.samples, record.data[:, i], ch.name)
        assert mdf.get("cycle_index").samples.dtype == np.uint32
        assert mdf.get("status_bits").samples[97] == 5
        # compressed: deflate data blocks (DZ) in the file
        assert b"##DZ" in path.read_bytes()[:2_000_000]


def test_mdf4_keeps_fractional_counters_as_float(record, tmp_path: Path) -> None:
    from asammdf import MDF

    rec = synthetic_record(1, 0.5)
    rec.data[3, COL_CYCLE_INDEX] = 0.5  # not a whole number: stored exactly as float
    with MDF(write_mdf4(rec, tmp_path / "x.mf4")) as mdf:
        assert mdf.get("cycle_index").samples[3] == 0.5


def test_parquet_columns_and_units(record, tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    path = write_parquet(record, tmp_path / "signals.parquet", identity={"plan_name": "p"})
    table = pq.read_table(path)
    assert table.column_names == [c.name for c in CHANNELS]
    schema = table.schema
    units = json.loads(schema.metadata[b"edtest.units"])
    assert units["meas_torque_nm"] == "N*m" and units["soc"] == "1"
    field = schema.field("dc_voltage_v")
    assert field.metadata[b"unit"] == b"V"
    assert field.metadata[b"description"].startswith(b"measured DC-link voltage")
    assert field.metadata[b"quantum"] == b"0.0625"  # its storage grid, V
    assert b"quantum" not in schema.field("soc").metadata  # stored unrounded
    assert json.loads(schema.metadata[b"edtest.identity"]) == {"plan_name": "p"}
    for i, ch in enumerate(CHANNELS):
        col = table.column(ch.name).to_numpy()
        if ch.name in FLOAT64_CHANNELS or ch.name in ("cycle_index", "status_bits"):
            np.testing.assert_array_equal(col, record.data[:, i])
        else:  # float32 on the channel's storage grid by default
            assert_as_stored(col, record.data[:, i], ch.name)
    df = pq.read_table(path).to_pandas()
    assert len(df) == record.n_steps


def test_full_precision_keeps_every_channel_bit_for_bit(record, tmp_path: Path) -> None:
    import pyarrow.parquet as pq
    from asammdf import MDF

    rec = synthetic_record(1, 0.05)
    rec.meta["full_precision"] = True
    table = pq.read_table(write_parquet(rec, tmp_path / "full.parquet"))
    small = tmp_path / "small.parquet"
    write_parquet(record, small)
    assert (tmp_path / "full.parquet").stat().st_size > small.stat().st_size
    with MDF(write_mdf4(rec, tmp_path / "full.mf4")) as mdf:
        for i, ch in enumerate(CHANNELS):
            np.testing.assert_array_equal(table.column(ch.name).to_numpy(), rec.data[:, i])
            if i:
                np.testing.assert_array_equal(mdf.get(ch.name).samples, rec.data[:, i])


def test_chunked_writing_joins_the_chunks(tmp_path: Path, monkeypatch) -> None:
    import pyarrow.parquet as pq
    from asammdf import MDF

    import edtest.report.datafiles as df

    monkeypatch.setattr(df, "CHUNK_ROWS", 1000)  # 13 131 rows -> 14 chunks
    monkeypatch.setattr(df, "MDF4_CHUNK_ROWS", 1000)
    rec = synthetic_record(1, 0.1)
    assert rec.n_steps == 13131
    with MDF(df.write_mdf4(rec, tmp_path / "c.mf4")) as mdf:
        np.testing.assert_array_equal(mdf.get("demand_speed_kmh").timestamps, rec.data[:, 0])
        assert_as_stored(mdf.get("soc").samples, rec["soc"], "soc")
    table = pq.read_table(df.write_parquet(rec, tmp_path / "c.parquet"))
    np.testing.assert_array_equal(table.column("time_s").to_numpy(), rec["time_s"])
    assert_as_stored(table.column("dc_power_w").to_numpy(), rec["dc_power_w"], "dc_power_w")


@pytest.mark.parametrize("bad", [0.5, np.nan, -1.0])
def test_a_counter_is_whole_only_if_every_chunk_is(bad, monkeypatch) -> None:
    """The counters' storage type is judged a chunk at a time: a fraction, a NaN or a value
    below uint32's range in the last chunk makes the channel float."""
    import edtest.report.datafiles as datafiles

    rec = synthetic_record(1, 0.5)
    monkeypatch.setattr(datafiles, "CHUNK_ROWS", 7)
    dtypes = datafiles.channel_dtypes(rec, np.float32)
    assert dtypes[COL_CYCLE_INDEX] == np.uint32 and dtypes[COL_STATUS_BITS] == np.uint32
    rec.data[-1, COL_STATUS_BITS] = bad
    dtypes = datafiles.channel_dtypes(rec, np.float32)
    assert dtypes[COL_STATUS_BITS] == np.float32 and dtypes[COL_CYCLE_INDEX] == np.uint32
