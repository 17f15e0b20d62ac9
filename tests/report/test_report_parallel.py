"""Run folders claimed by several sessions at once (``pytest -n``): never shared."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from edtest.report.folder import make_folder


def test_parallel_sessions_get_their_own_folders(tmp_path):
    meta = {"started_utc": "2025-01-01T12:00:00+00:00"}  # the same second for all
    with ThreadPoolExecutor(8) as pool:
        folders = list(pool.map(lambda _: make_folder(tmp_path, "bus", meta, None), range(32)))
    assert len(set(folders)) == 32
    assert sorted(f.name for f in folders)[:2] == ["bus-20250101-120000", "bus-20250101-120000-10"]
