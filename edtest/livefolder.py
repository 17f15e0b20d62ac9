"""A run folder while its run goes: created, streamed into, then finished or removed.

``start`` creates the folder of a plan run before its first step and opens the stream
(:mod:`edtest.run.stream`, whose ``close_stream`` closes it without raising) and the journal
(:mod:`edtest.run.journal`) in it; ``finished`` drops the streamed segments once a normally ended
run's final data files are written (they hold the same rows); ``remove_unstarted`` removes the
folder of a run whose bench never opened. The session (:mod:`edtest.session`) and the run folder's
report and resume (:mod:`edtest.runfolder`) both use these; this module knows neither.
"""

from __future__ import annotations

import shutil
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from edtest.record import RunRecord
from edtest.run import journal as jr
from edtest.run.stream import SEGMENT_GLOB, RunStream, StreamOptions


def start(plan: Any, system: str | None, bench: Any, report_root: Path,
          options: StreamOptions | None = None) -> tuple[Path, RunStream]:
    """Create the run folder, journal the run's identity, open the stream.

    Parameters
    ----------
    plan, system
        The loaded plan and the drive system (comparison plans) being run.
    bench
        The :class:`~edtest.session.BenchOptions`.
    report_root
        Parent folder of the run folder.
    options
        Flush interval and precision of the recording (None: the defaults).
    """
    options = options or StreamOptions()
    flush_s, full_precision = options.flush_s, options.full_precision
    from edtest.report.folder import make_folder

    meta = plan.meta(system)
    meta["started_utc"] = datetime.now(UTC).isoformat(timespec="seconds")
    folder = make_folder(Path(report_root), meta["plan_name"], meta, None)
    jr.append_entry(folder, {
        "kind": "start", "plan_path": str(Path(plan.path).resolve()),
        "plan_sha256": plan.sha256, "plan_text": plan.text, "system": system,
        "bench": {"spec": bench.spec, "profile": None if bench.profile is None
                  else str(Path(bench.profile).resolve()), "realtime": bench.realtime},
        "dt_s": plan.to_setup(system).control.dt_s, "started_unix": time.time(),
        "flush_s": flush_s, "full_precision": full_precision,
    })
    stream = RunStream(folder, plan.to_setup(system).control.dt_s, flush_s=flush_s,
                       full_precision=full_precision)
    return folder, stream


def finished(folder: Path, record: RunRecord) -> None:
    """After the final data files are written: drop the streamed segments of a run that ended
    normally (``signals.parquet`` holds the same rows); a stopped run keeps them (resumable)."""
    if record.stop.code.completed and (folder / "signals.parquet").is_file():
        for path in folder.glob(SEGMENT_GLOB):
            path.unlink()


def remove_unstarted(folder: Path) -> None:
    """Remove a run folder whose bench never opened (nothing recorded in it)."""
    shutil.rmtree(folder, ignore_errors=True)
