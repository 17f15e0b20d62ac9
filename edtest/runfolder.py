"""A run folder's life after its run: reported from disk, resumed after a stop.

While the run goes, :mod:`edtest.livefolder` creates the folder, streams into it and finishes
it. ``record_from_folder`` rebuilds the :class:`~edtest.record.RunRecord` of any run
folder (complete, stopped, or killed mid-run) from the journal and the recording;
``report_folder`` (``edtest report RUN_DIR``) checks and reports it; ``resume_folder``
(``edtest resume RUN_DIR``) continues an interrupted run from its last completed cycle.
"""

from __future__ import annotations

import math
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from edtest.errors import EdtestError, InputError
from edtest.livefolder import finished
from edtest.record import STOP_TEXT, RunRecord, StopCode, StopReason
from edtest.run import journal as jr
from edtest.run.stream import (
    FLUSH_S,
    SEGMENT_GLOB,
    RunStream,
    close_stream,
    stream_dtypes,
    unpack_recording,
)
from edtest.table import ChannelFiles, ChannelWriter


def _utc(unix_s: float) -> str:
    return datetime.fromtimestamp(unix_s, UTC).isoformat(timespec="seconds")


def _read_parquet(path: Path, full_precision: bool) -> ChannelFiles:
    """signals.parquet into channel files (:mod:`edtest.table`), one row group at a time."""
    import pyarrow.parquet as pq

    from edtest.signals import CHANNEL_NAMES

    writer = ChannelWriter(path.parent, stream_dtypes(full_precision))
    with pq.ParquetFile(path) as f:
        for group in range(f.num_row_groups):
            table = f.read_row_group(group, columns=list(CHANNEL_NAMES))
            writer.append_columns([table.column(name).to_numpy() for name in CHANNEL_NAMES])
    return writer.finish()


def _start_entry(folder: Path, entries: list[dict[str, Any]]) -> dict[str, Any]:
    head = jr.last(entries, "start")
    if head is None and not folder.is_dir():
        what = "a file, not a folder" if folder.exists() else "no such folder"
        raise InputError(f"{folder}: {what} (expected a run folder, reports/<plan>-<timestamp>/)")
    if head is None:
        raise InputError(f"{folder}: not a run folder of a streamed run (no '{jr.JOURNAL}' with "
                         "a start entry)")
    return head


def load_run_plan(folder: Path, head: dict[str, Any], *,
                  as_run: bool = False) -> tuple[Any, str | None]:
    """The plan of a run folder, loaded from where it was run and matched to its SHA-256.

    Parameters
    ----------
    folder, head
        The run folder and its journal's start entry.
    as_run
        When the plan file is gone or has changed since the run, load the plan's text as the
        run held it (the journal's, matched to the run's SHA-256) in place of the file, its
        file paths resolved from the plan's folder as in the run, and say so (a report of the
        run as it was run). False: refuse (a resume runs the plan file as it is now).

    Returns
    -------
    (plan, note)
        ``note`` says why the text as run was used (None: the file is unchanged).
    """
    import hashlib

    from edtest.plan import load_plan

    path = Path(head["plan_path"])
    plan = load_plan(path) if path.is_file() else None
    if plan is not None and plan.sha256 == head["plan_sha256"]:
        return plan, None
    why = (f"the plan {path} is not there any more" if plan is None else
           f"the plan changed since the run (SHA-256 {plan.sha256[:12]}, the run's "
           f"{head['plan_sha256'][:12]})")
    text = head.get("plan_text")
    if not as_run or not isinstance(text, str) or \
            hashlib.sha256(text.encode("utf-8")).hexdigest() != head["plan_sha256"]:
        raise InputError(f"{path if plan is not None else folder}: {why}; its run as recorded is "
                         f"{folder / 'plan.yaml'}")
    return load_plan(path, as_run=text), (
        f"Reported from the run folder with the plan as run (SHA-256 {head['plan_sha256'][:12]}, "
        f"kept in the run's journal): {why}. The files it names (vehicle file, map, cycle) were "
        "read as they are now.")


def record_from_folder(folder: Path, *, as_run: bool = False) -> tuple[Any, RunRecord]:
    """The plan and the run record of a run folder, whatever state the run ended in.

    ``as_run``: a plan file changed or removed since the run is read as the run held it
    (:func:`load_run_plan`); the record's stop notes say so.

    A folder without a stop entry (the process was killed, the power lost) gives a record with
    stop :attr:`StopCode.INCOMPLETE`, holding every row up to the last whole batch on disk.
    """
    folder = Path(folder)
    entries = jr.read_journal(folder)
    head = _start_entry(folder, entries)
    plan, plan_note = load_run_plan(folder, head, as_run=as_run)
    setup = plan.to_setup(head.get("system"))
    dt = float(head["dt_s"])
    segments = list(folder.glob(SEGMENT_GLOB))
    data: ChannelFiles
    if segments:
        data, whole = unpack_recording(folder, entries)
    elif (folder / "signals.parquet").is_file():
        data = _read_parquet(folder / "signals.parquet", bool(head.get("full_precision", False)))
        whole = True
    else:
        raise InputError(f"{folder}: no recording (neither {SEGMENT_GLOB} nor signals.parquet)")
    meta_entry = jr.last(entries, "meta")
    meta = dict(meta_entry["meta"]) if meta_entry else plan.meta(head.get("system"))
    end = jr.last(entries, "end")
    resumes = [e for e in entries if e.get("kind") == "resume"]
    ends_after_resume = end is not None and (not resumes or
                                             entries.index(end) > entries.index(resumes[-1]))
    cycles = [e for e in entries if e.get("kind") == "cycle"]
    if ends_after_resume:
        assert end is not None
        stop = StopReason(StopCode[end["code"]], end["message"], float(end["time_s"]),
                          int(end["cycle_index"]))
        done = int(end["cycles_completed"])
        meta["wall_s"] = float(end.get("wall_s", math.nan))
    else:
        t_end = data.shape[0] * dt
        cycle = int(data[-1, 1]) if data.shape[0] else 0
        missing = "" if whole else "; the last batch was cut off mid-write and is left out"
        stop = StopReason(StopCode.INCOMPLETE,
                          f"{STOP_TEXT[StopCode.INCOMPLETE]}: recorded up to t = {t_end:.2f} s "
                          f"({data.shape[0]} rows, to the last flush); nothing after that is "
                          f"known{missing}", t_end, cycle)
        done = int(cycles[-1]["cycle_index"]) if cycles else 0
    meta["stop_notes"] = _stop_notes(stop, resumes) + ([plan_note] if plan_note else [])
    if plan_note:
        meta["plan_note"] = plan_note
    meta["full_precision"] = bool(head.get("full_precision", False))
    extras: dict[str, Any] = {}
    ident = jr.last(entries, "latency_identification")
    if ident is not None:  # the run's controller used the identified latencies
        from edtest.run.identify import with_identified

        extras["latency_identification"] = jr.unplain(ident["extras"])
        setup = with_identified(setup, extras["latency_identification"])
    ts = jr.last(entries, "torque_step")
    if ts is not None:
        extras["torque_step"] = {k: np.asarray(v) if isinstance(v, list) else v
                                 for k, v in ts["extras"].items()}
    if not ends_after_resume:
        extras["incomplete"] = {"rows": int(data.shape[0]), "last_batch_whole": whole}
    elif end is not None and end.get("unmeasured"):  # quantities the bench never sent (NaN)
        extras["unmeasured"] = end["unmeasured"]
    return plan, RunRecord(setup=setup, data=data, dt_s=dt, stop=stop, cycles_completed=done,
                           meta=meta, extras=extras)


def _stop_notes(stop: StopReason, resumes: list[dict[str, Any]]) -> list[str]:
    notes = []
    for r in resumes:
        notes.append(
            f"Interrupted and resumed: the run stopped at {_utc(r['interrupted_unix'])} and was "
            f"resumed at {_utc(r['resumed_unix'])} ({(r['resumed_unix'] - r['interrupted_unix']) / 60:.1f} "
            f"min later) from the end of cycle {r['from_cycle']} (t = {r['from_time_s']:.2f} s, "
            f"SOC {100 * r['from_soc']:.2f} %); {r['discarded_s']:.2f} s driven after that were "
            "discarded. NON-STANDARD: a test standard that allows no interruption does not "
            "accept this run.")
    return notes


def report_folder(folder: Path, *, pdf: bool = True) -> tuple[Path, RunRecord, list[Any]]:
    """``edtest report RUN_DIR``: metrics, checks, report and summary.json of a run folder."""
    from edtest.checks.registry import run_checks
    from edtest.malloc import return_large_frees
    from edtest.metrics.core import compute_metrics
    from edtest.report import write_run_folder
    from edtest.report.folder import start_run_data_files
    from edtest.session import _segment_weighting

    return_large_frees()  # as a run's session: freed arrays leave the resident set
    folder = Path(folder)
    plan, record = record_from_folder(folder, as_run=True)
    head = _start_entry(folder, jr.read_journal(folder))
    # as the session does: the data files are written beside the metrics, checks and figures
    data_files = start_run_data_files(record, folder, plan_path=plan.path,
                                      plan_text=head["plan_text"])
    try:
        metrics = compute_metrics(record, **_segment_weighting(record.setup.cycle,
                                                               plan.cycle.vehicle_class))
        results = run_checks(plan, record, metrics)
    except BaseException:
        data_files.close()
        raise
    write_run_folder(record, metrics, results, plan_path=plan.path, plan_text=head["plan_text"],
                     out_root=folder.parent, name=folder.name, pdf=pdf, data_files=data_files)
    finished(folder, record)
    return folder, record, results


def resume_folder(folder: Path, *, bench_spec: str | None = None, pdf: bool = True,
                  progress: Any = None) -> Any:
    """``edtest resume RUN_DIR``: continue an interrupted run from its last completed cycle.

    The plan must be the one run (same SHA-256) and the bench the same (``bench_spec``, if
    given, must equal the run's). The resumed rows append to the folder's recording (a new
    segment), the journal gets a ``resume`` entry, and the report is written into the folder.

    Returns
    -------
    edtest.session.PlanRun
    """
    from edtest.run.recorder import resume_point
    from edtest.session import BenchOptions, PlanRun, _write_report, check_and_measure, run_on_bench

    folder = Path(folder)
    entries = jr.read_journal(folder)
    head = _start_entry(folder, entries)
    b = head["bench"]
    if bench_spec is not None and bench_spec != b["spec"]:
        raise InputError(f"{folder}: the run was on bench '{b['spec']}', not '{bench_spec}': a "
                         "run resumes on its own bench only")
    end = jr.last(entries, "end")
    if end is not None and StopCode[end["code"]].completed and \
            entries.index(end) > max((i for i, e in enumerate(entries) if e.get("kind") == "resume"),
                                     default=-1):
        raise EdtestError(f"{folder}: the run ended normally ({end['message']}): nothing to resume")
    plan, _ = load_run_plan(folder, head)
    system = head.get("system")
    point = resume_point(folder, entries)
    bench = BenchOptions(b["spec"], None if b["profile"] is None else Path(b["profile"]),
                         b["realtime"])
    meta_entry = jr.last(entries, "meta")
    meta = dict(meta_entry["meta"]) if meta_entry else plan.meta(system)
    rows_total = max(int(entries[-1].get("rows", 0)), max(
        (int(e.get("rows", 0)) for e in entries), default=0))
    recorded = point.recorded_rows
    dt = float(head["dt_s"])
    stream = RunStream(folder, dt, first_row=point.rows.shape[0],
                       flush_s=float(head.get("flush_s", FLUSH_S)),
                       full_precision=bool(head.get("full_precision", False)))
    stream.note({"kind": "resume", "from_cycle": point.next_cycle,
                 "from_time_s": float(point.cycle["time_s"]), "from_soc": float(point.cycle["soc"]),
                 "interrupted_unix": _last_write_unix(folder), "resumed_unix": time.time(),
                 "discarded_s": max(recorded, rows_total) * dt - point.rows.shape[0] * dt})
    run = PlanRun(plan, system, bench)
    setup = plan.to_setup(system)
    try:
        run.record = run_on_bench(bench, setup, meta=meta, progress=progress, stream=stream,
                                  resume=point)
    except Exception as error:  # noqa: BLE001 - the folder keeps what was recorded
        run.error = error
        close_stream(stream)
        return run
    stream_error = close_stream(stream)
    _, record = record_from_folder(folder)  # the resumed run as its folder now holds it
    record.extras.update({k: v for k, v in run.record.extras.items() if k != "incomplete"})
    if stream_error:
        record.extras["stream_error"] = stream_error
    run.record = record
    check_and_measure(run, setup)
    _write_report(run, folder.parent, pdf, folder)
    if run.report is not None:
        finished(folder, run.record)
    return run


def _last_write_unix(folder: Path) -> float:
    """When the interrupted session last wrote to the folder (its journal or recording), s."""
    paths = [folder / jr.JOURNAL, *folder.glob(SEGMENT_GLOB)]
    return max(p.stat().st_mtime for p in paths if p.exists())
