"""The run folder: ``reports/<plan>-<timestamp>/`` with the report and the data beside it.

::

    reports/ccbc_bus-20250101-120000/
        report.html        the report (self-contained but for the figures)
        report.pdf         the same HTML rendered by WeasyPrint, A4
        signals.mf4        every channel, full rate, ASAM MDF 4.10 (asammdf)
        signals.parquet    every channel, full rate, Parquet (pyarrow), units in the schema
        summary.json       identity, verdict, stop, every check and metric, the set-up
        plan.yaml          the plan exactly as run (byte-identical)
        figures/*.svg      the plots (matplotlib, SVG)
        <can log>          the CAN trace (BLF/ASC) when the bench recorded one
        INCOMPLETE.json    only while the folder is written, or if writing it was interrupted

Every file is written under a temporary name and renamed when complete (:mod:`edtest.fsutil`);
the marker is written first and removed last, so a folder without it is complete.

The data files are written beside the figures by a :class:`~edtest.report.datajob.DataFileJob`
(a forked child process, or worker threads; the session starts it as soon as the run has ended,
so that they are written beside the metrics and checks too); the HTML and the PDF wait for their
hashes only when they need them (the file table).
"""

from __future__ import annotations

import hashlib
import shutil
import time
from pathlib import Path
from typing import Any

from edtest.checks.result import CheckResult
from edtest.fsutil import atomic_path, atomic_write_bytes, run_folder_writing
from edtest.metrics import Metric
from edtest.record import RunRecord
from edtest.report import identity as idn
from edtest.report.context import run_context
from edtest.report.datafiles import recording_entry
from edtest.report.datajob import DataFileJob, start_data_files
from edtest.report.figures import RunPlots
from edtest.report.formatting import safe_filename
from edtest.report.interactive import interactive_figures, plotly_js
from edtest.report.plotstyle import FigureSpec
from edtest.report.render import render_html, render_pdf, render_text, warm_up_pdf
from edtest.report.results import cycle_rows
from edtest.report.safety import safety_record
from edtest.report.summary import build_summary, write_summary
from edtest.table import ChannelFiles

#: What each file of the folder holds (for the report's file table).
CONTENT = {
    "report.html": "this report, HTML, with the interactive figures (opens without a server)",
    "report.pdf": "this report, PDF (A4)",
    "signals.mf4": "all channels, full rate, ASAM MDF 4.10 (compressed)",
    "signals.parquet": "all channels, full rate, Parquet (zstd), units in the schema",
    "summary.json": "identity, verdict, stop, checks, metrics, set-up (machine-readable)",
    "plan.yaml": "the plan as run, byte-identical",
}


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file, read in 1 MiB blocks."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _file_entry(folder: Path, path: Path, content: str, *, hashed: bool = True) -> dict[str, Any]:
    rel = path.relative_to(folder).as_posix()
    return {"name": rel, "content": content, "bytes": path.stat().st_size,
            "sha256": file_sha256(path) if hashed else ""}


def make_folder(out_root: Path, plan_name: str, meta: dict[str, Any], name: str | None) -> Path:
    """Create the run folder: ``name`` exactly if given (reused), else ``<plan>-<timestamp>``.

    A generated name that exists already gets ``-2``, ``-3`` … appended; the name is claimed by
    the ``mkdir`` itself, so parallel sessions (``pytest -n``) never share a folder.
    """
    out_root = Path(out_root)
    if name:
        folder = out_root / safe_filename(name)
        folder.mkdir(parents=True, exist_ok=True)
        return folder
    base = f"{safe_filename(plan_name or 'run')}-{idn.run_timestamp(meta)}"
    out_root.mkdir(parents=True, exist_ok=True)
    folder, k = out_root / base, 2
    while True:
        try:
            folder.mkdir()
            return folder
        except FileExistsError:
            folder = out_root / f"{base}-{k}"
            k += 1


def _move_can_logs(record: RunRecord, folder: Path) -> list[dict[str, Any]]:
    """Move the CAN log(s) named by ``record.extras["can_log"]`` into the folder (the bench wrote
    them beside the run folders, before the folder existed)."""
    value = record.extras.get("can_log")
    if not value:
        return []
    paths = value if isinstance(value, (list, tuple)) else [value]
    out = []
    for p in paths:
        src = Path(p)
        if not src.is_file():
            out.append({"name": src.name, "bytes": None, "missing": str(src)})
            continue
        dst = folder / src.name
        if src.resolve() != dst.resolve():
            with atomic_path(dst) as tmp:  # a copy across file systems is never half a log
                shutil.move(src, tmp)
        out.append({"name": dst.name, "bytes": dst.stat().st_size, "source": str(src)})
    return out


def start_run_data_files(record: RunRecord, folder: Path, *, plan_path: Path | None,
                         plan_text: str | None = None) -> DataFileJob:
    """Start writing the data files of a run that has just ended into its run folder ``folder``
    (:func:`~edtest.report.datajob.start_data_files`, with the identity the report will have);
    hand the job to :func:`write_run_folder` (or close it)."""
    ident = idn.identity(record, idn.resolve_plan(record.meta, plan_path, plan_text))
    return start_data_files(record, folder, ident)


def write_run_folder(
    record: RunRecord,
    metrics: dict[str, Metric],
    results: list[CheckResult],
    *,
    plan_path: Path | None,
    plan_text: str | None = None,
    out_root: Path = Path("reports"),
    name: str | None = None,
    pdf: bool = True,
    data_files: DataFileJob | None = None,
) -> Path:
    """Write the report and the recorded data of one run into a new folder.

    Parameters
    ----------
    record
        The finished (or stopped) run.
    metrics
        ``compute_metrics(record)``: key -> :class:`~edtest.metrics.Metric`.
    results
        The plan's check results.
    plan_path
        The plan file that was run (copied byte-identically to ``plan.yaml``).
    plan_text
        The plan text as the run held it (used when ``plan_path`` is absent or has changed since
        the run: the one matching ``record.meta["plan_sha256"]`` is taken).
    out_root
        Parent of the run folder.
    name
        Folder name to use instead of ``<plan>-<timestamp>`` (reused if it exists).
    pdf
        Also render ``report.pdf``.
    data_files
        The job already writing this run's data files into the folder (started by the
        session when the run ended, :func:`~edtest.report.datajob.start_data_files`; its
        identity is the report's). None: started here. Closed on return, whatever happens.

    Returns
    -------
    Path
        The run folder.
    """
    clock = _Clock()
    try:
        plan = idn.resolve_plan(record.meta, plan_path, plan_text)
        ident = data_files.identity if data_files is not None else idn.identity(record, plan)
        folder = make_folder(Path(out_root), ident["plan_name"], record.meta, name)
        with run_folder_writing(folder, "the run folder"):
            if data_files is None:
                data_files = start_data_files(record, folder, ident)
            elif data_files.folder.resolve() != folder.resolve():
                raise ValueError(f"write_run_folder: the data files go to {data_files.folder}, "
                                 f"the report to {folder}")
            _write_report_files(record, metrics, results, plan, ident, folder, pdf, data_files,
                                clock)
    finally:
        if data_files is not None:
            data_files.close()
    return folder


def _write_report_files(record: RunRecord, metrics: dict[str, Metric], results: list[CheckResult],
                        plan: idn.PlanCopy, ident: dict[str, Any], folder: Path, pdf: bool,
                        data_files: DataFileJob, clock: _Clock) -> None:
    """Everything of the folder but the data files, whose hashes ``data_files`` gives."""
    figdir = folder / "figures"
    if figdir.is_dir():
        for old in figdir.glob("*.svg"):
            old.unlink()
    if plan.content:
        atomic_write_bytes(folder / "plan.yaml", plan.content)
    elif (folder / "plan.yaml").exists():  # a reused folder: no stale plan beside this run
        (folder / "plan.yaml").unlink()
    can_logs = _move_can_logs(record, folder)
    plots = RunPlots(record, folder, results)  # the record reduced once, for all figures
    clock.lap("reduce")
    figures = plots.all()
    clock.lap("figures")
    views = interactive_figures(plots)
    clock.lap("interactive")
    stats = plots.stats
    del plots  # the reduced record: nothing of it is drawn after here
    if isinstance(record.data, ChannelFiles):
        record.data.drop_cache()  # the channel last read, not needed by the HTML/PDF
    if pdf and not data_files.done():  # the PDF waits for their hashes: start it meanwhile
        warm_up_pdf()
        clock.lap("pdf_warm_up")
    hashes = data_files.hashes()
    clock.lap("data_files_wait")
    writer = {"mode": data_files.mode, **data_files.timing()}  # done: s after the job started
    files = _files(folder, hashes, figures, can_logs, bool(plan.content), pdf)
    ctx = run_context(record, metrics, results, ident, plan, figures, files, can_logs)
    ctx["cycle_rows"] = cycle_rows(stats)
    html = render_html("run.html.j2", {**ctx, "interactive": views,
                                       "plotly_js": plotly_js()}, folder / "report.html")
    clock.lap("html")
    # The PDF: the same template and context, without the screen-only interactive part.
    pages = render_pdf(html, folder / "report.pdf", render_text(
        "run.html.j2", {**ctx, "interactive": [], "plotly_js": ""})) if pdf else None
    clock.lap("pdf")
    summary = build_summary(
        identity=ident, verdict=ctx["verdict"], stop=ctx["stop"], results=results,
        metrics=metrics, road_test=ctx["table2_rows"], setup=record.setup,
        timing=ctx["timing"], can_log=can_logs[0] if can_logs else None,
        files=_final_files(folder, files),
        extra={"report": {"pdf_pages": pages, "figures": [f.file for f in figures],
                          "timing_s": clock.laps, "data_files": writer},
               "safety": safety_record(record), "recording": recording_entry(record)},
    )
    write_summary(summary, folder / "summary.json")


class _Clock:
    """Wall time of each step of writing the folder, and the CPU time the calling thread spent
    in it (on a loaded machine the wall time of a step can be several times its CPU time), s;
    ``summary.json`` report.timing_s."""

    def __init__(self) -> None:
        self.t0 = self.last = time.perf_counter()
        self.c0 = self.clast = time.thread_time()
        self.laps: dict[str, float] = {}

    def lap(self, name: str) -> None:
        now, cpu = time.perf_counter(), time.thread_time()
        self.laps[name] = round(now - self.last, 3)
        self.laps[f"{name}_cpu"] = round(cpu - self.clast, 3)
        self.laps["total"] = round(now - self.t0, 3)
        self.laps["total_cpu"] = round(cpu - self.c0, 3)
        self.last, self.clast = now, cpu


def _files(folder: Path, hashes: dict[str, str], figures: list[FigureSpec],
           can_logs: list[dict[str, Any]], has_plan: bool, pdf: bool) -> list[dict[str, Any]]:
    """The file table of the report (the report's own files have no size/hash in it)."""
    own = ["report.html"] + (["report.pdf"] if pdf else []) + ["summary.json"]
    rows: list[dict[str, Any]] = [
        {"name": n, "content": CONTENT[n], "bytes": None, "sha256": ""} for n in own
    ]
    for key, sha in hashes.items():
        rows.append({"name": key, "content": CONTENT[key], "bytes": (folder / key).stat().st_size,
                     "sha256": sha})
    if has_plan:
        rows.append(_file_entry(folder, folder / "plan.yaml", CONTENT["plan.yaml"]))
    for log in can_logs:
        if log.get("bytes") is not None:
            rows.append(_file_entry(folder, folder / log["name"], "CAN trace of the run"))
    for i, spec in enumerate(figures, start=1):
        rows.append(_file_entry(folder, folder / spec.file, f"Figure {i}: {spec.title}",
                                hashed=False))
    return rows


def _final_files(folder: Path, files: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The file list for summary.json, with the report files' sizes and hashes filled in."""
    out = []
    for f in files:
        path = folder / f["name"]
        if f["name"] == "summary.json" or not path.is_file():
            continue
        out.append({"name": f["name"], "content": f["content"], "bytes": path.stat().st_size,
                    "sha256": f["sha256"] or file_sha256(path)})
    return out
