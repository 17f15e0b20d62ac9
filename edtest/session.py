"""One test session: plan -> bench -> run -> metrics -> checks -> report.

The one place that joins the stages for a plan file, used alike by the pytest plugin (one item per
check) and by ``edtest run`` (no pytest). Everything here is plain Python; the plugin adds only
pytest's collection, items, exit codes and terminal output.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from edtest.checks.registry import run_checks
from edtest.checks.result import CheckResult
from edtest.errors import BenchConnectionError
from edtest.report.formatting import hms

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
    """Options that would be ignored or would lose the run's data at its end, checked before
    anything runs (one line each): ``--realtime`` on the simulated bench, ``--report-dir`` with
    ``--no-report``, a report folder that is a file, read-only or cannot be created."""
    from edtest.fsutil import writable_dir_problem

    errors = []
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


def _execute_plan(plan: Any, system: str | None, *, bench: BenchOptions, report_root: Path | None,
                  pdf: bool, progress: ProgressFn | None,
                  recording: StreamOptions | None) -> PlanRun:
    from edtest import livefolder
    from edtest.run.stream import StreamOptions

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
    folder = stream = None
    if report_root is not None:  # the run folder first: the run streams its data into it
        folder, stream = livefolder.start(plan, system, bench, report_root, recording)
    stream_error = ""
    try:
        record = run_on_bench(bench, setup, meta=plan.meta(system), progress=progress,
                              log_dir=staging, stream=stream)
        run.record = record
    except BenchConnectionError:
        if folder is not None and stream is not None:
            livefolder.close_stream(stream)
            livefolder.remove_unstarted(folder)
            stream = None
        raise
    except (Exception, KeyboardInterrupt) as error:  # noqa: BLE001 - kept, so the checks fail
        run.error = error if isinstance(error, Exception) else RunAborted(_signal_text(error))
        return run
    finally:
        if stream is not None:
            stream_error = livefolder.close_stream(stream)
    if stream_error:  # the run's own record is whole: the report says what the stream lost
        record.extras["stream_error"] = stream_error
    record.meta["full_precision"] = recording.full_precision
    try:
        check_and_measure(run, setup, progress)
    except KeyboardInterrupt as interrupt:  # after the run: keep the record, say so, no checks
        run.error = RunAborted(f"{_signal_text(interrupt)} while computing the metrics and checks "
                               f"(the run itself ended: {record.stop.message})")
        _mark_aborted(run, interrupt, "metrics")
        return run
    if folder is None:
        run.report_error = "not written (--no-report)"
    else:
        with _phase(progress, "report"):
            _write_report(run, folder.parent, pdf, folder)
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


def _segment_weighting(cycle: str, vehicle_class: str | None) -> dict[str, Any]:  # kwargs
    """``segments=`` and ``segment_weights=`` for the metrics, when the plan weights its cycle
    (C-WTVC with a vehicle class); nothing otherwise."""
    from edtest.cycles import cycle_segments, find_builtin, segment_weights

    builtin = find_builtin(cycle)
    segments = cycle_segments(builtin.name) if builtin is not None else None
    if not segments or vehicle_class is None or builtin is None:
        return {}
    return {"segments": segments, "segment_weights": segment_weights(builtin.name, vehicle_class)}


def _write_report(run: PlanRun, report_root: Path, pdf: bool, folder: Path | None = None) -> None:
    from edtest.report import write_run_folder

    assert run.record is not None

    try:
        run.report = write_run_folder(run.record, run.metrics, run.results, plan_path=run.plan.path,
                                      plan_text=run.plan.text,
                                      out_root=report_root if folder is None else folder.parent,
                                      name=None if folder is None else folder.name, pdf=pdf)
    except Exception as error:  # noqa: BLE001 - a report failure is shown, never hidden
        run.report_error = f"NOT WRITTEN: {type(error).__name__}: {error}"
        run.report_failed = True
    except KeyboardInterrupt as interrupt:  # the folder keeps its INCOMPLETE marker
        run.report_error = (f"NOT WRITTEN: {_signal_text(interrupt)} while writing the report "
                            "(the run folder is marked INCOMPLETE)")
        run.report_failed = True
        _mark_aborted(run, interrupt, "report")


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


def summary_lines(run: PlanRun) -> list[str]:
    """The summary of one run (format documented in :mod:`edtest.pytest_plugin`)."""
    if run.plan.kind == "characterisation":
        from edtest.session_characterisation import characterisation_summary

        return characterisation_summary(run)
    plan, rec, m = run.plan, run.record, run.metrics
    label = plan.name + (f" [{run.system}]" if run.system else "")
    head = f"{label}: {plan.path} (sha256 {plan.sha256[:12]}) on bench {run.bench_spec}"
    if run.error is not None or rec is None:
        return [head, f"  run failed: {run.error}"]

    def val(key: str, spec: str, scale: float = 1.0) -> str:
        v = m[key].value if key in m else math.nan
        return "n/a" if not math.isfinite(v) else format(v * scale, spec)

    from edtest.report.identity import cycles_text

    failed = [r.name for r in run.results if not r.passed]
    passed = len(run.results) - len(failed)
    stop = rec.stop
    lines = [
        head,
        f"  stop: {'ABORTED: ' if stop.aborted else ''}{stop.message}; {cycles_text(rec)}, "
        f"{val('distance_km', '.1f')} km, {val('duration_s', '.0f')} s",
        f"  energy {val('consumption_kwh_per_100km', '.1f')} kWh/100 km (DC side), regen "
        f"{val('regen_share_pct', '.1f')} %, final SOC {val('soc_final', '.1f', 100.0)} %",
        f"  speed tracking RMS {val('speed_rms_kmh', '.4g')} km/h, in band "
        f"{val('band_share_pct', '.2f')} %",
        f"  checks: {passed} passed, {len(failed)} failed"
        + (f" ({', '.join(failed)})" if failed else ""),
    ]
    lateness = rec.extras.get("loop_lateness_s")
    if lateness:
        lines.append("  loop lateness " + ", ".join(
            f"{k} {1e3 * v:.3f} ms" for k, v in lateness.items() if isinstance(v, float)))
    from edtest.bench.contract import contract_lines  # docs/can.md E5, E7, G2

    lines += contract_lines(rec.extras)
    if run.report is not None:
        lines.append(f"  report: {run.report / 'report.html'}")
    elif run.report_error:
        lines.append(f"  report: {run.report_error}")
    return lines


def _phase(progress: ProgressFn | None, name: str, done: str | None = None) -> Any:
    """``progress.phase(name, done)`` when the progress shows phases, else a no-op context."""
    phase = getattr(progress, "phase", None)
    return phase(name, done) if phase is not None else nullcontext()



class ProgressLine:
    """The live line: ``ccbc_bus: cycle 3 of ~27  SOC 91.2 %  elapsed 0:00:02  ETA 0:00:19``.

    ``write(text, newline)`` puts it out: on a terminal it overwrites itself (at most 5 times a
    second); otherwise a new line at most every 5 s. ``n`` is the plan's cycle count, or estimated
    from the SOC drop per finished cycle. After the cycles, :meth:`phase` shows each phase
    (metrics, comparison cycle, report) while it runs and ends it with its elapsed time, so the
    last line on the terminal is never stale.
    """

    TTY_EVERY_S = 0.2  # redraw period on a terminal, s
    LINE_EVERY_S = 5.0  # period of a new line otherwise (CI logs), s

    def __init__(self, label: str, setup: TestSetup, write: Callable[[str, bool], None],
                 tty: bool) -> None:
        self.label, self.setup, self.write, self.tty = label, setup, write, tty
        self.every_s = self.TTY_EVERY_S if tty else self.LINE_EVERY_S
        self.last_shown = -math.inf
        self.soc0: float | None = None
        self.cycle_start: dict[int, float] = {}
        self.shown = False
        self.current: str | None = None  # the phase running, if any
        self.last: tuple[int, float, float] | None = None  # last (cycle, SOC, elapsed) shown

    def phase(self, name: str, done: str | None = None) -> Any:
        """Context: ``edtest bus: <name> …`` while it runs, ``<name> done in 1.2 s`` after;
        the first phase first ends the cycle line (``done``: what the run drove)."""
        @contextmanager
        def running() -> Any:
            if self.current is None and self.last is not None:  # the cycles are over
                k, soc, elapsed = self.last
                what = done or f"{k + 1} driven, SOC {100 * soc:.1f} %"
                self._put(f"edtest {self.label}: cycles done: {what}, {hms(elapsed)}",
                          final=True)
            self.current, t0 = name, time.monotonic()
            if self.tty:
                self._put(f"edtest {self.label}: {name} …", final=False)
            try:
                yield
            finally:
                self.current = None
                self._put(f"edtest {self.label}: {name} done in {time.monotonic() - t0:.1f} s",
                          final=True)
                self.last = None
        return running()

    def _put(self, line: str, final: bool) -> None:
        """Show ``line``: overwriting the live line on a terminal; ``final`` ends it."""
        if self.tty:
            self.write("\r" + line.ljust(78), final)
            self.shown = not final
        else:
            self.write(line, True)

    def estimate_cycles(self, cycle_index: int, soc: float) -> str:
        """The cycle count to the end, as text: exact, ``~n`` estimated, or ``?``."""
        term = self.setup.termination
        if term.max_cycles:
            return str(term.max_cycles)
        self.cycle_start.setdefault(cycle_index, soc)
        if self.soc0 is None or cycle_index < 1:
            return "?"
        drop = (self.soc0 - self.cycle_start[cycle_index]) / cycle_index
        if not drop > 0:
            return "?"
        left = (self.cycle_start[cycle_index] - term.soc_threshold) / drop  # this one included
        return f"~{cycle_index + max(1, math.ceil(left - 1e-9))}"

    def __call__(self, cycle_index: int, soc: float, elapsed_s: float, eta_s: float) -> None:
        if self.current is not None:  # a run inside a phase (the comparison cycle)
            return
        self.last = (int(cycle_index), soc, elapsed_s)
        if self.soc0 is None:
            self.soc0 = soc
        n = self.estimate_cycles(int(cycle_index), soc)
        now = time.monotonic()
        if now - self.last_shown < self.every_s:
            return
        self.last_shown = now
        line = (f"edtest {self.label}: cycle {int(cycle_index) + 1} of {n}  SOC {100 * soc:.1f} %  "
                f"elapsed {hms(elapsed_s)}  ETA {hms(eta_s)}")
        self.write(("\r" + line.ljust(78)) if self.tty else line, not self.tty)
        self.shown = True

    def close(self) -> None:
        """Clear the overwritten line on a terminal."""
        if self.shown and self.tty:
            self.write("\r" + " " * 80 + "\r", False)


@dataclass
class SessionOutcome:
    """What ``edtest run`` did: every run of the plan, and the comparison line if any."""

    runs: list[PlanRun]
    comparison: str = ""

    @property
    def passed(self) -> bool:
        """Every run passed (checks, normal stop, report)."""
        return all(r.passed for r in self.runs)

    def summary_text(self) -> str:
        """The summary of every run, then the checks that failed with their messages."""
        lines: list[str] = []
        for run in self.runs:
            lines += summary_lines(run)
            lines += [f"  FAILED {r.message}" for r in run.results if not r.passed]
        if self.comparison:
            lines.append(self.comparison)
        return "\n".join(lines)


def load_checked_plan(path: Path) -> tuple[Plan, list[str]]:
    """Load a plan and compare its cycle's demand with the envelopes, before any bench opens.

    Returns
    -------
    plan, warnings
        The plan and its envelope warnings, one line each (:mod:`edtest.plan.envelope`).

    Raises
    ------
    PlanError
        The plan does not validate, or the demand is beyond what the bench can run.
    """
    from edtest.plan import load_plan
    from edtest.plan.envelope import plan_findings, refuse_errors

    plan = load_plan(path)
    return plan, [f.format() for f in refuse_errors(plan_findings(plan))]


def run_plan_file(path: Path, *, bench: BenchOptions = BenchOptions(),
                  report_dir: Path | None = Path("reports"), pdf: bool = True,
                  progress_stream: TextIO = sys.stderr, recording: Any = None) -> SessionOutcome:
    """``edtest run PLAN``: every drive system of the plan on the bench, checked and reported."""
    plan, warnings = load_checked_plan(path)
    for line in warnings:  # once, at the start
        progress_stream.write(f"edtest: {line}\n")
    runs = []
    for system in (plan.system_names if plan.systems else [None]):
        tty = progress_stream.isatty()

        def write(text: str, newline: bool) -> None:
            progress_stream.write(text + ("\n" if newline else ""))
            progress_stream.flush()

        progress = ProgressLine(plan.name + (f"[{system}]" if system else ""),
                                plan.to_setup(system), write, tty)
        try:
            runs.append(execute_plan(plan, system, bench=bench, report_root=report_dir,
                                     recording=recording,
                                     pdf=pdf, progress=progress))
        finally:
            progress.close()
    comparison = ""
    if plan.systems and report_dir is not None and all(r.record is not None for r in runs):
        comparison = write_comparison_report(runs, report_dir, pdf and plan.report.pdf)
    return SessionOutcome(runs, comparison)
