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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from edtest.checks.registry import run_checks
from edtest.checks.result import CheckResult
from edtest.errors import BenchConnectionError

#: ``progress(cycle_index, soc, elapsed_s, eta_s)``, called between chunks of the run.
ProgressFn = Callable[[int, float, float, float], None]


@dataclass
class PlanRun:
    """A plan's bench run (for one drive system) with its metrics, check results and report."""

    plan: Any
    system: str | None
    bench: BenchOptions
    record: Any = None
    metrics: dict[str, Any] = field(default_factory=dict)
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


def run_on_bench(bench: BenchOptions, setup: Any, *, meta: dict[str, Any],
                 progress: ProgressFn | None, log_dir: Path | None = None) -> Any:
    """Open the bench for ``setup`` and run the test on it; returns the RunRecord.

    A CAN bench logs its traffic into ``log_dir`` (the report then moves the log into the run
    folder); ``None``: a temporary folder.
    """
    from edtest.bench.factory import open_bench
    from edtest.run.runner import run_test

    with open_bench(bench.spec, setup, log_dir=log_dir, profile=bench.profile,
                    realtime=bench.realtime) as bench:
        return run_test(setup, bench, meta=meta, progress=progress)


def execute_plan(plan: Any, system: str | None, *, bench: BenchOptions, report_root: Path | None,
                 pdf: bool = True, progress: ProgressFn | None = None) -> PlanRun:
    """Run ``plan`` (drive system ``system`` of a comparison plan) on a bench, check, report.

    Parameters
    ----------
    report_root
        Folder under which the run folder is written; ``None``: no report.

    Raises
    ------
    BenchConnectionError
        The bench could not be opened (the caller turns it into one line and exit code 4).
    """
    from edtest.interrupts import stop_signals_handled

    with stop_signals_handled():  # SIGINT/SIGTERM/SIGHUP: the safe stop, the record kept
        return _execute_plan(plan, system, bench=bench, report_root=report_root, pdf=pdf,
                             progress=progress)


def _execute_plan(plan: Any, system: str | None, *, bench: BenchOptions, report_root: Path | None,
                  pdf: bool, progress: ProgressFn | None) -> PlanRun:
    from edtest.metrics.core import compute_metrics

    run = PlanRun(plan, system, bench)
    if plan.kind == "characterisation":
        from edtest.session_characterisation import execute_characterisation

        return execute_characterisation(run, report_root=report_root, pdf=pdf,
                                        progress=progress)
    pdf = pdf and plan.report.pdf  # the plan's report: {pdf: false} as --no-pdf
    setup = plan.to_setup(system)
    # one staging folder per process: parallel sessions (pytest -n) never remove another's
    staging = None if report_root is None else report_root / f"can-logs-{os.getpid()}"
    try:
        run.record = run_on_bench(bench, setup, meta=plan.meta(system), progress=progress,
                                  log_dir=staging)
    except BenchConnectionError:
        raise
    except (Exception, KeyboardInterrupt) as error:  # noqa: BLE001 - kept, so the checks fail
        run.error = error if isinstance(error, Exception) else RunAborted(_signal_text(error))
        return run
    try:
        run.metrics = compute_metrics(run.record, **_segment_weighting(setup.cycle,
                                                                       plan.cycle.vehicle_class))
        if plan.control.compare_without_preview and not run.record.stop.aborted:
            _baseline_without_preview(run, setup, progress)
        run.results = run_checks(plan, run.record, run.metrics)
    except KeyboardInterrupt as interrupt:  # after the run: keep the record, say so, no checks
        run.error = RunAborted(f"{_signal_text(interrupt)} while computing the metrics and checks "
                               f"(the run itself ended: {run.record.stop.message})")
        _mark_aborted(run, interrupt, "metrics")
        return run
    if report_root is None:
        run.report_error = "not written (--no-report)"
    else:
        _write_report(run, report_root, pdf)
        try:  # the CAN log was moved into the run folder: drop the emptied staging folder
            if staging is not None:
                staging.rmdir()
        except OSError:
            pass
    return run


def _baseline_without_preview(run: PlanRun, setup: Any, progress: ProgressFn | None) -> None:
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
        run.record.extras["baseline_none_error"] = f"{type(error).__name__}: {error}"
        return
    run.record.extras["baseline_none"] = base
    rms_none = tracking_error(base["meas_speed_kmh"], base["demand_speed_kmh"]).rms
    rms_preview = run.metrics["speed_rms_kmh"].value
    run.metrics["speed_rms_no_preview_kmh"] = Metric(
        rms_none, "km/h", "speed tracking error RMS of one cycle with controller 'none' "
        "(same bench, same plan)")
    run.metrics["preview_reduction_pct"] = Metric(
        100.0 * (1.0 - rms_preview / rms_none) if rms_none > 0 else float("nan"), "%",
        "speed tracking RMS reduction of preview against no preview")


def _segment_weighting(cycle: str, vehicle_class: str | None) -> dict[str, Any]:
    """``segments=`` and ``segment_weights=`` for the metrics, when the plan weights its cycle
    (C-WTVC with a vehicle class); nothing otherwise."""
    from edtest.cycles import cycle_segments, find_builtin, segment_weights

    builtin = find_builtin(cycle)
    segments = cycle_segments(builtin.name) if builtin is not None else None
    if not segments or vehicle_class is None:
        return {}
    return {"segments": segments, "segment_weights": segment_weights(builtin.name, vehicle_class)}


def _write_report(run: PlanRun, report_root: Path, pdf: bool) -> None:
    from edtest.report import write_run_folder

    try:
        run.report = write_run_folder(run.record, run.metrics, run.results, plan_path=run.plan.path,
                                      plan_text=run.plan.text, out_root=report_root, pdf=pdf)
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

    stop = run.record.stop
    if not stop.aborted:
        run.record.stop = replace(stop, code=StopCode.INTERRUPTED,
                                  message=f"{_signal_text(interrupt)} during the {phase} "
                                          f"(the run had ended: {stop.message})")


def write_comparison_report(runs: list[PlanRun], report_root: Path, pdf: bool = True) -> str:
    """The comparison report of a plan's drive systems; returns the summary line for it."""
    from edtest.report import write_comparison

    plan = runs[0].plan
    order = plan.system_names
    runs = sorted(runs, key=lambda r: order.index(r.system))
    entries = [(r.system, r.record, r.metrics, r.results) for r in runs]
    try:
        folder = write_comparison(entries, out_root=report_root, plan_path=plan.path,
                                  plan_text=plan.text, pdf=pdf)
    except Exception as error:  # noqa: BLE001 - shown in the summary, and the session fails
        runs[0].report_failed = True
        return f"comparison report: NOT WRITTEN: {type(error).__name__}: {error}"
    return f"comparison report: {folder / 'comparison.html'}"


def summary_lines(run: PlanRun) -> list[str]:
    """The summary of one run (format documented in :mod:`edtest.pytest_plugin`)."""
    if run.plan.kind == "characterisation":
        from edtest.session_characterisation import characterisation_summary

        return characterisation_summary(run)
    plan, rec, m = run.plan, run.record, run.metrics
    label = plan.name + (f" [{run.system}]" if run.system else "")
    head = f"{label}: {plan.path} (sha256 {plan.sha256[:12]}) on bench {run.bench_spec}"
    if run.error is not None:
        return [head, f"  run failed: {run.error}"]

    def val(key: str, spec: str, scale: float = 1.0) -> str:
        v = m[key].value if key in m else math.nan
        return "n/a" if not math.isfinite(v) else format(v * scale, spec)

    failed = [r.name for r in run.results if not r.passed]
    passed = len(run.results) - len(failed)
    stop = rec.stop
    lines = [
        head,
        f"  stop: {'ABORTED: ' if stop.aborted else ''}{stop.message} after {rec.cycles_completed} "
        f"cycle(s), {val('distance_km', '.1f')} km, {val('duration_s', '.0f')} s",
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
    if run.report is not None:
        lines.append(f"  report: {run.report / 'report.html'}")
    elif run.report_error:
        lines.append(f"  report: {run.report_error}")
    return lines


class ProgressLine:
    """The live line: ``ccbc_bus: cycle 3 of ~27  SOC 91.2 %  elapsed 0:00:02  ETA 0:00:19``.

    ``write(text, newline)`` puts it out: on a terminal it overwrites itself (at most 5 times a
    second); otherwise a new line at most every 5 s. ``n`` is the plan's cycle count, or estimated
    from the SOC drop per finished cycle.
    """

    TTY_EVERY_S = 0.2  # redraw period on a terminal, s
    LINE_EVERY_S = 5.0  # period of a new line otherwise (CI logs), s

    def __init__(self, label: str, setup: Any, write: Callable[[str, bool], None],
                 tty: bool) -> None:
        self.label, self.setup, self.write, self.tty = label, setup, write, tty
        self.every_s = self.TTY_EVERY_S if tty else self.LINE_EVERY_S
        self.last_shown = -math.inf
        self.soc0: float | None = None
        self.cycle_start: dict[int, float] = {}
        self.shown = False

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


def hms(seconds: float | None) -> str:
    """``h:mm:ss`` of a duration in s (``--:--:--`` when unknown)."""
    if seconds is None or not math.isfinite(seconds):
        return "--:--:--"
    s = int(round(max(0.0, seconds)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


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


def run_plan_file(path: Path, *, bench: BenchOptions = BenchOptions(),
                  report_dir: Path | None = Path("reports"), pdf: bool = True,
                  progress_stream: TextIO = sys.stderr) -> SessionOutcome:
    """``edtest run PLAN``: every drive system of the plan on the bench, checked and reported."""
    from edtest.plan import load_plan

    plan = load_plan(path)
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
                                     pdf=pdf, progress=progress))
        finally:
            progress.close()
    comparison = ""
    if plan.systems and report_dir is not None and all(r.record is not None for r in runs):
        comparison = write_comparison_report(runs, report_dir, pdf and plan.report.pdf)
    return SessionOutcome(runs, comparison)
