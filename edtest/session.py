"""One test session: plan -> bench -> run -> metrics -> checks -> report.

The one place that joins the stages for a plan file, used alike by the pytest plugin (one item per
check) and by ``edtest run`` (no pytest). Everything here is plain Python; the plugin adds only
pytest's collection, items, exit codes and terminal output.
"""

from __future__ import annotations

import gc
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

from edtest.checks.registry import run_checks
from edtest.checks.result import CheckResult
from edtest.errors import BenchConnectionError

if TYPE_CHECKING:
    from edtest.metrics import Metric
    from edtest.params import TestSetup
    from edtest.plan import Plan
    from edtest.record import RunRecord
    from edtest.run.recorder import ResumePoint
    from edtest.run.stream import RunStream, StreamOptions

#: ``progress(cycle_index, soc, elapsed_s, eta_s)``, called between chunks of the run.
ProgressFn = Callable[[int, float, float, float], None]


@dataclass
class PlanRun:
    """A plan's bench run (for one drive system) with its metrics, check results and report."""

    plan: Plan
    system: str | None
    bench: BenchOptions
    record: RunRecord | None = None
    metrics: dict[str, Metric] = field(default_factory=dict)
    results: list[CheckResult] = field(default_factory=list)
    report: Path | None = None
    report_error: str = ""  # why there is no report
    report_failed: bool = False  # the report writer raised: the session fails
    error: BaseException | None = None  # the run itself raised (kept, so its checks fail)

    @property
    def bench_spec(self) -> str:
        """The bench as the user named it (``sim``, ``can0``, ...)."""
        return self.bench.spec

    def result(self, name: str) -> CheckResult:
        """The result of the check called ``name``."""
        return next(r for r in self.results if r.name == name)

    @property
    def passed(self) -> bool:
        """Every check passed, the run ended normally and the report was written if asked."""
        return (self.error is None and not self.report_failed and self.record is not None
                and not self.record.stop.aborted and all(r.passed for r in self.results))


@dataclass(frozen=True)
class BenchOptions:
    """How to reach the bench: the spec, and for CAN benches the profile and the pacing.

    Attributes
    ----------
    spec
        ``sim``, ``virtual``, ``can0`` or ``<python-can interface>:<channel>``.
    profile
        Bench profile YAML mapping the bench's signals to the lab's own DBC; None: the
        shipped profile of ``edtest_bench.dbc``.
    realtime
        CAN benches: pace on the wall clock (True) or lock-step as fast as the frames go
        (False); None: real time on real interfaces, lock-step on ``virtual``.
    """

    spec: str = "sim"
    profile: Path | None = None
    realtime: bool | None = None


def option_errors(bench: BenchOptions, report_dir: Path | None, *,
                  report_dir_given: bool = False) -> list[str]:
    """Options that would be ignored, fail the run or lose its data at its end, checked before
    anything runs (one line each): ``--realtime`` on the simulated bench, a bench profile that
    does not load, ``--report-dir`` with ``--no-report``, a report folder that is a file,
    read-only or cannot be created."""
    from edtest.errors import EdtestError
    from edtest.fsutil import writable_dir_problem

    errors = []
    if bench.profile is not None:  # a bad profile is bad input, like a bad plan: not a failed run
        from edtest.bench.profile import load_profile

        try:
            load_profile(bench.profile)
        except (EdtestError, OSError) as error:
            errors.append(str(error))
    if bench.realtime and bench.spec.strip() == "sim":
        errors.append("--realtime: applies to CAN benches (virtual, can0, <interface>:<channel>); "
                      "--bench sim runs its compiled plant as fast as it can")
    if report_dir is None and report_dir_given:
        errors.append("--report-dir is ignored with --no-report: give one of them")
    if report_dir is not None and (problem := writable_dir_problem(report_dir)):
        errors.append(f"--report-dir: {problem}")
    return errors


def run_on_bench(bench: BenchOptions, setup: TestSetup, *, meta: dict[str, Any],
                 progress: ProgressFn | None, log_dir: Path | None = None,
                 stream: RunStream | None = None, resume: ResumePoint | None = None) -> RunRecord:
    """Open the bench for ``setup`` and run the test on it; returns the RunRecord.

    A CAN bench logs its traffic into ``log_dir`` (the report then moves the log into the run
    folder); ``None``: a temporary folder. ``stream``: the run folder's streamed recording;
    ``resume``: continue an interrupted run (:func:`edtest.runfolder.resume_run`).
    """
    from edtest.bench.factory import open_bench
    from edtest.run.runner import run_test

    with open_bench(bench.spec, setup, log_dir=log_dir, profile=bench.profile,
                    realtime=bench.realtime) as opened:
        return run_test(setup, opened, meta=meta, progress=progress, stream=stream, resume=resume)


def execute_plan(plan: Plan, system: str | None, *, bench: BenchOptions, report_root: Path | None,
                 pdf: bool = True, progress: ProgressFn | None = None,
                 recording: StreamOptions | None = None) -> PlanRun:
    """Run ``plan`` (drive system ``system`` of a comparison plan) on a bench, check, report.

    Parameters
    ----------
    report_root
        Folder under which the run folder is written; ``None``: no report.
    recording
        :class:`edtest.run.stream.StreamOptions` (flush interval, precision); None: defaults.

    Raises
    ------
    BenchConnectionError
        The bench could not be opened (the caller turns it into one line and exit code 4).
    """
    from edtest.interrupts import stop_signals_handled

    with stop_signals_handled():  # SIGINT/SIGTERM/SIGHUP: the safe stop, the record kept
        return _execute_plan(plan, system, bench=bench, report_root=report_root, pdf=pdf,
                             progress=progress, recording=recording)


def _execute_plan(plan: Plan, system: str | None, *, bench: BenchOptions, report_root: Path | None,
                  pdf: bool, progress: ProgressFn | None,
                  recording: StreamOptions | None) -> PlanRun:
    from edtest import livefolder
    from edtest.malloc import return_large_frees
    from edtest.run.stream import StreamOptions, close_stream

    return_large_frees()  # the post-run passes' arrays leave the resident set when freed
    recording = recording or StreamOptions()
    run = PlanRun(plan, system, bench)
    if plan.kind == "characterisation":
        from edtest.session_characterisation import execute_characterisation

        return execute_characterisation(run, report_root=report_root, pdf=pdf,
                                        progress=progress)
    pdf = pdf and plan.report.pdf  # the plan's report: {pdf: false} as --no-pdf
    setup = plan.to_setup(system)
    # one staging folder per process: parallel sessions (pytest -n) never remove another's
    staging = None if report_root is None else report_root / f"can-logs-{os.getpid()}"
    # The run folder first: the run streams its data into it, and its record is read back from
    # there (edtest.table), never the whole run in memory. Without a report (--no-report) the
    # folder is a scratch one, dropped once the run has ended (the record keeps its own file).
    scratch = None if report_root is not None else Path(tempfile.mkdtemp(prefix="edtest-run-"))
    root = report_root if report_root is not None else scratch
    assert root is not None
    folder, stream = livefolder.start(plan, system, bench, root, recording)
    stream_error = ""
    try:
        record = run_on_bench(bench, setup, meta=plan.meta(system), progress=progress,
                              log_dir=staging, stream=stream)
        run.record = record
    except BenchConnectionError:
        close_stream(stream)
        livefolder.remove_unstarted(folder)
        raise
    except (Exception, KeyboardInterrupt) as error:  # noqa: BLE001 - kept, so the checks fail
        run.error = error if isinstance(error, Exception) else RunAborted(_signal_text(error))
        return run
    finally:
        stream_error = close_stream(stream)  # closing twice is a no-op
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    if stream_error:  # the run's own record is whole: the report says what the stream lost
        record.extras["stream_error"] = stream_error
    record.meta["full_precision"] = recording.full_precision
    # The data files are written from here on, beside the metrics, checks and figures.
    data_files = None if scratch is not None else _start_data_files(run, record, folder)
    measured = False
    try:
        check_and_measure(run, setup, progress)
        measured = True
    except KeyboardInterrupt as interrupt:  # after the run: keep the record, say so, no checks
        run.error = RunAborted(f"{_signal_text(interrupt)} while computing the metrics and checks "
                               f"(the run itself ended: {record.stop.message})")
        _mark_aborted(run, interrupt, "metrics")
        return run
    finally:  # an interrupted or failed session leaves no data file half-written
        if data_files is not None and not measured:
            data_files.close()
    if scratch is not None:
        run.report_error = "not written (--no-report)"
    else:
        with _phase(progress, "report"):
            _write_report(run, folder.parent, pdf, folder, data_files)
        if run.report is not None:
            livefolder.finished(folder, record)
        try:  # the CAN log was moved into the run folder: drop the emptied staging folder
            if staging is not None:
                staging.rmdir()
        except OSError:
            pass
    return run


def check_and_measure(run: PlanRun, setup: TestSetup, progress: ProgressFn | None = None) -> None:
    """The metrics (with the no-preview baseline when the plan asks) and checks of a run."""
    from edtest.metrics.core import compute_metrics
    from edtest.report.identity import cycles_text

    plan, record = run.plan, run.record
    assert record is not None
    with _phase(progress, "metrics", done=cycles_text(record, soc=True)):
        run.metrics = compute_metrics(record, **_segment_weighting(setup.cycle,
                                                                   plan.cycle.vehicle_class))
    if plan.control.compare_without_preview and not record.stop.aborted:
        with _phase(progress, "comparison cycle without preview"):
            _baseline_without_preview(run, record, setup, progress)
    with _phase(progress, "checks"):
        run.results = run_checks(plan, record, run.metrics)


def _baseline_without_preview(run: PlanRun, record: RunRecord, setup: TestSetup,
                              progress: ProgressFn | None) -> None:
    """Drive one cycle with controller ``none`` on the same bench, beside the plan's run.

    The record goes to ``extras["baseline_none"]`` (the report's preview-against-no-preview
    figure); its speed tracking RMS and the reduction preview gives go into the metrics.
    """
    from dataclasses import replace

    from edtest.metrics import Metric
    from edtest.metrics.tracking import tracking_error

    if setup.control.mode == "none":
        return
    base_setup = replace(setup, control=replace(setup.control, mode="none", latency="given"),
                         torque_step=None,
                         termination=replace(setup.termination, max_cycles=1))
    try:
        base = run_on_bench(run.bench, base_setup, meta=run.plan.meta(run.system),
                            progress=progress)
    except Exception as error:  # noqa: BLE001 - the plan's own run stands; say why it is missing
        record.extras["baseline_none_error"] = f"{type(error).__name__}: {error}"
        return
    record.extras["baseline_none"] = base
    rms_none = tracking_error(base["meas_speed_kmh"], base["demand_speed_kmh"]).rms
    rms_preview = run.metrics["speed_rms_kmh"].value
    run.metrics["speed_rms_no_preview_kmh"] = Metric(
        rms_none, "km/h", "speed tracking error RMS of one cycle with controller 'none' "
        "(same bench, same plan)")
    run.metrics["preview_reduction_pct"] = Metric(
        100.0 * (1.0 - rms_preview / rms_none) if rms_none > 0 else float("nan"), "%",
        "speed tracking RMS reduction of preview against no preview")


class SegmentWeighting(TypedDict, total=False):
    """Keyword arguments of :func:`~edtest.metrics.core.compute_metrics` for a weighted cycle."""

    segments: Sequence[Any]  # (name, start_s, end_s) per segment
    segment_weights: Mapping[str, float]


def _segment_weighting(cycle: str, vehicle_class: str | None) -> SegmentWeighting:
    """``segments=`` and ``segment_weights=`` for the metrics, when the plan weights its cycle
    (C-WTVC with a vehicle class); nothing otherwise."""
    from edtest.cycles import cycle_segments, find_builtin, segment_weights

    builtin = find_builtin(cycle)
    segments = cycle_segments(builtin.name) if builtin is not None else None
    if not segments or vehicle_class is None or builtin is None:
        return {}
    return {"segments": segments, "segment_weights": segment_weights(builtin.name, vehicle_class)}


def _start_data_files(run: PlanRun, record: RunRecord, folder: Path) -> Any:
    """The run folder's data files started as soon as the run has ended (None if that fails:
    the report then writes them itself, and says why if it cannot)."""
    from edtest.report.folder import start_run_data_files

    try:
        return start_run_data_files(record, folder, plan_path=run.plan.path,
                                    plan_text=run.plan.text)
    except Exception:  # noqa: BLE001 - write_run_folder tries again and reports the error
        return None


def _write_report(run: PlanRun, report_root: Path, pdf: bool, folder: Path | None = None,
                  data_files: Any = None) -> None:
    from edtest.report import write_run_folder

    assert run.record is not None

    try:
        run.report = write_run_folder(run.record, run.metrics, run.results, plan_path=run.plan.path,
                                      plan_text=run.plan.text,
                                      out_root=report_root if folder is None else folder.parent,
                                      name=None if folder is None else folder.name, pdf=pdf,
                                      data_files=data_files)
    except Exception as error:  # noqa: BLE001 - a report failure is shown, never hidden
        run.report_error = f"NOT WRITTEN: {type(error).__name__}: {error}"
        run.report_failed = True
    except KeyboardInterrupt as interrupt:  # the folder keeps its INCOMPLETE marker
        run.report_error = (f"NOT WRITTEN: {_signal_text(interrupt)} while writing the report "
                            "(the run folder is marked INCOMPLETE)")
        run.report_failed = True
        _mark_aborted(run, interrupt, "report")
    finally:  # write_run_folder closes it; here too, whatever happened before it took it
        if data_files is not None:
            data_files.close()


class RunAborted(Exception):
    """A stop signal ended the session outside the bench run (the run's checks fail with it)."""


def _signal_text(interrupt: BaseException) -> str:
    return f"interrupted by the operator ({getattr(interrupt, 'name', 'SIGINT')})"


def _mark_aborted(run: PlanRun, interrupt: BaseException, phase: str) -> None:
    """A run whose session was interrupted after the bench run is ABORTED: its stop says so."""
    from dataclasses import replace

    from edtest.record import StopCode

    record = run.record
    if record is None:  # nothing was recorded: the error itself says why
        return
    stop = record.stop
    if not stop.aborted:
        record.stop = replace(stop, code=StopCode.INTERRUPTED,
                                  message=f"{_signal_text(interrupt)} during the {phase} "
                                          f"(the run had ended: {stop.message})")


def write_comparison_report(runs: list[PlanRun], report_root: Path, pdf: bool = True) -> str:
    """The comparison report of a plan's drive systems; returns the summary line for it."""
    from edtest.report import write_comparison

    plan = runs[0].plan
    order = plan.system_names
    runs = sorted(runs, key=lambda r: order.index(str(r.system)))
    try:
        entries = [(str(r.system), _record_of(r), r.metrics, r.results) for r in runs]
        folder = write_comparison(entries, out_root=report_root, plan_path=plan.path,
                                  plan_text=plan.text, pdf=pdf)
    except Exception as error:  # noqa: BLE001 - shown in the summary, and the session fails
        runs[0].report_failed = True
        return f"comparison report: NOT WRITTEN: {type(error).__name__}: {error}"
    return f"comparison report: {folder / 'comparison.html'}"


def _record_of(run: PlanRun) -> RunRecord:
    if run.record is None:
        raise ValueError(f"drive system {run.system} has no run record ({run.error})")
    return run.record


def _phase(progress: ProgressFn | None, name: str,
           done: str | None = None) -> AbstractContextManager[Any]:
    """``progress.phase(name, done)`` when the progress shows phases, else a no-op context.

    Each phase starts with a full garbage collection: what the phase before left in reference
    cycles (the run's, the figures') is freed before the next allocates its arrays.
    """
    gc.collect()
    phase = getattr(progress, "phase", None)
    return phase(name, done) if phase is not None else nullcontext()



