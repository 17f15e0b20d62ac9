"""``edtest sweep``: validate every variant, run the ones not finished, write the table and report.

The sweep's folder is ``<report dir>/<sweep name>/`` (a fixed name, so that starting the sweep
again continues it)::

    journal.jsonl      a line per finished variant, written as it finishes
    results.parquet    a row per variant of this sweep (edtest.sweep.table)
    sweep.html, sweep.pdf, figures/*.svg     the sweep report (edtest.sweep.report)
    sweep.yaml         the sweep file as run
    runs/              each variant's run folder (only with run_folders: true)
"""

from __future__ import annotations

import contextlib
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from edtest.sweep.execute import (
    DaskExecutor,
    LoopExecutor,
    open_executor,
    scheduler_address,
)
from edtest.sweep.model import Parameter, Sweep, load_sweep
from edtest.sweep.progress import SweepProgress
from edtest.sweep.table import TABLE, Journal, results_frame, write_table
from edtest.sweep.variants import Variant, build_variants, describe_values
from edtest.sweep.worker import STATUS_ERROR


@dataclass
class SweepOutcome:
    """What a sweep did."""

    sweep: Sweep
    folder: Path
    variants: int
    ran: int = 0
    skipped: int = 0
    errors: list[str] = field(default_factory=list)  # "v0003 (values): message"
    aborted: int = 0  # stopped early by the plan's limits
    passed: int = 0  # ran to the end and passed every check
    failed_check: int = 0  # ran to the end, a check failed
    table: Path | None = None
    report: Path | None = None
    report_error: str = ""
    interrupted: bool = False
    executor: str = ""
    wall_s: float = 0.0

    def summary_text(self) -> str:
        """The lines ``edtest sweep`` prints at the end."""
        s = self.sweep
        head = (f"sweep {s.name}: {s.path} (sha256 {s.sha256[:12]}), base plan "
                f"{s.plan_path.name}, {self.variants} variant(s), {self.executor}")
        not_run = self.variants - self.passed - self.failed_check - self.aborted - len(self.errors)
        tally = (f"  ran {self.ran}, skipped {self.skipped} finished before; {self.passed} passed "
                 f"every check, {self.failed_check} with a failed check, {self.aborted} stopped "
                 f"early, {len(self.errors)} failed to run"
                 + (f", {not_run} not run" if not_run else "") + f"  ({self.wall_s:.1f} s)")
        lines = [head, tally]
        lines += [f"  FAILED {e}" for e in self.errors[:20]]
        if len(self.errors) > 20:
            lines.append(f"  ... and {len(self.errors) - 20} more (the table's error column)")
        if self.interrupted:
            lines.append("  INTERRUPTED: start the same command again to run the variants left")
        if self.table is not None:
            lines.append(f"  table: {self.table}")
        lines.append(f"  report: {self.report}" if self.report else
                     f"  report: {self.report_error or 'not written'}")
        return "\n".join(lines)

    @property
    def ok(self) -> bool:
        """Every variant ran to a result (checks may fail: that is the sweep's finding)."""
        return not self.errors and not self.interrupted and not self.report_error


def run_sweep(path: str | Path, *, report_dir: Path = Path("reports"), scheduler: str | None = None,
              workers: int | None = None, processes: bool = True, dashboard: bool = True,
              report: bool = True, pdf: bool | None = None,
              progress_stream: TextIO = sys.stderr) -> SweepOutcome:
    """Run a sweep file (see the module docstring for what it writes).

    Parameters
    ----------
    scheduler
        A distributed scheduler's address; None: ``$EDTEST_SCHEDULER``, the file's, else a
        LocalCluster.
    workers
        LocalCluster worker processes (None: the file's, else one per core; 0: no Dask, every
        variant in this process).
    processes, dashboard
        LocalCluster options (threads instead of processes, and no dashboard, in tests).
    report, pdf
        Write the sweep report; its PDF (None: the file's ``report.pdf``).

    Raises
    ------
    PlanError
        The sweep file, its base plan or any variant does not validate (nothing has run).
    """
    t0 = time.perf_counter()
    sweep = load_sweep(path)
    variants = build_variants(sweep)
    folder = Path(report_dir) / sweep.name
    folder.mkdir(parents=True, exist_ok=True)
    _copy_sweep_file(sweep, folder)
    journal = Journal(folder)
    done = journal.finished()
    todo = [v for v in variants if v.key not in done]
    address = scheduler_address(scheduler, sweep.model.scheduler)
    n_workers = workers if workers is not None else sweep.model.workers
    outcome = SweepOutcome(sweep, folder, len(variants), skipped=len(variants) - len(todo))
    rows: dict[str, dict[str, Any]] = {k: e["row"] for k, e in done.items()}
    runs_dir = str((folder / "runs").resolve()) if sweep.model.run_folders else None
    executor: LoopExecutor | DaskExecutor | None = None
    progress = None
    try:
        if todo:
            executor = open_executor(address, n_workers, processes=processes,
                                     dashboard=dashboard)
            outcome.executor = executor.description
            progress = _progress(sweep, len(variants), outcome.skipped, executor, progress_stream)
            progress.show(force=True)
            tasks = [(v.plan, v.key) for v in todo]
            for i, row in executor.run(tasks, runs_dir, bool(sweep.model.report.pdf)):
                v = todo[i]
                rows[v.key] = row
                journal.append(v.key, v.index, v.values, row)
                outcome.ran += 1
                progress.update(failed=row.get("status") == STATUS_ERROR)
        else:
            outcome.executor = "nothing to run (every variant finished before)"
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        if progress is not None:
            progress.close()
        journal.close()
        if executor is not None and _close(executor):
            outcome.interrupted = True
    _tally(outcome, variants, rows)
    frame, units = results_frame(
        [(v.index, v.key, v.values, rows[v.key]) for v in variants if v.key in rows],
        [p.name for p in sweep.parameters])
    outcome.table = write_table(frame, units, folder / TABLE, identity(sweep, outcome))
    if report and sweep.model.report.html:
        _write_report(outcome, frame, units, pdf if pdf is not None else sweep.model.report.pdf)
    outcome.wall_s = time.perf_counter() - t0
    return outcome


def identity(sweep: Sweep, outcome: SweepOutcome) -> dict[str, Any]:
    """The sweep's identity (table metadata and report header)."""
    import edtest

    return {"sweep_name": sweep.name, "sweep_file": str(sweep.path), "sweep_sha256": sweep.sha256,
            "title": sweep.model.title, "notes": sweep.model.notes,
            "base_plan": str(sweep.plan_path), "design": sweep.model.design,
            "samples": sweep.model.samples, "seed": sweep.model.seed,
            "parameters": {p.name: _shown_values(p) for p in sweep.parameters},
            "variants": outcome.variants, "executor": outcome.executor, "bench": "sim",
            "edtest_version": getattr(edtest, "__version__", "")}


def _shown_values(p: Parameter) -> list[Any] | dict[str, float]:
    """A parameter's values, or its interval as ``{"low", "high"}``."""
    if p.interval is not None:
        return {"low": p.interval[0], "high": p.interval[1]}
    return list(p.values)


def _tally(outcome: SweepOutcome, variants: list[Variant], rows: dict[str, dict[str, Any]]) -> None:
    for v in variants:
        row = rows.get(v.key)
        if row is None:
            continue
        if row.get("status") == STATUS_ERROR:
            outcome.errors.append(f"{v.label} ({describe_values(v.values)}): {row.get('error')}")
        elif row.get("status") == "aborted":
            outcome.aborted += 1
        elif row.get("passed"):
            outcome.passed += 1
        else:
            outcome.failed_check += 1


def _close(executor: LoopExecutor | DaskExecutor) -> bool:
    """Close the executor whatever happens on the way; True if Ctrl-C came while closing."""
    try:
        with contextlib.suppress(Exception):  # a cluster failing to close loses no results
            executor.close()
    except KeyboardInterrupt:
        return True
    return False


def _progress(sweep: Sweep, total: int, skipped: int, executor: Any, stream: TextIO
              ) -> SweepProgress:
    def write(text: str, newline: bool) -> None:
        stream.write(text + ("\n" if newline else ""))
        stream.flush()

    return SweepProgress(sweep.name, total, skipped, write, stream.isatty(),
                         executor.dashboard_link)


def _copy_sweep_file(sweep: Sweep, folder: Path) -> None:
    tmp = folder / "sweep.yaml.part"
    shutil.copyfile(sweep.path, tmp)
    tmp.replace(folder / "sweep.yaml")


def _write_report(outcome: SweepOutcome, frame: Any, units: dict[str, str], pdf: bool) -> None:
    from edtest.sweep.report import write_sweep_report

    try:
        outcome.report = write_sweep_report(outcome.sweep, frame, units, outcome.folder,
                                            identity(outcome.sweep, outcome), pdf=pdf)
    except Exception as error:  # noqa: BLE001 - shown in the summary, and the command fails
        outcome.report_error = f"NOT WRITTEN: {type(error).__name__}: {error}"
