"""A plan file run from the command line or pytest: checked, driven system by system, summed up.

``run_plan_file`` is ``edtest run PLAN``: the plan loaded and its demand compared with the
envelopes before any bench opens (``load_checked_plan``), every drive system run by
:func:`edtest.session.execute_plan` with its progress line, and the comparison report of a
comparison plan. ``summary_lines`` is the summary both fronts print.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from edtest.progress import ProgressLine
from edtest.session import BenchOptions, PlanRun, execute_plan, write_comparison_report

if TYPE_CHECKING:
    from edtest.plan import Plan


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


def run_plan_file(path: Path, *, bench: BenchOptions | None = None,
                  report_dir: Path | None = Path("reports"), pdf: bool = True,
                  progress_stream: TextIO = sys.stderr, recording: Any = None) -> SessionOutcome:
    """``edtest run PLAN``: every drive system of the plan on the bench (default ``sim``),
    checked and reported."""
    bench = bench or BenchOptions()
    plan, warnings = load_checked_plan(path)
    for line in warnings:  # once, at the start
        progress_stream.write(f"edtest: {line}\n")
    runs = []
    gone: list[bool] = []  # the progress stream's reader went away: the run goes on unshown
    for system in (plan.system_names if plan.systems else [None]):
        tty = progress_stream.isatty()

        def write(text: str, newline: bool) -> None:
            if gone:
                return
            try:
                progress_stream.write(text + ("\n" if newline else ""))
                progress_stream.flush()
            except (BrokenPipeError, ValueError):  # (a closed pipe, a closed file)
                gone.append(True)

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
