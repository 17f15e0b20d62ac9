"""One characterisation session: plan -> bench -> sequence -> analysis -> checks -> report.

The ``kind: characterisation`` counterpart of :func:`edtest.session.execute_plan` (which hands a
characterisation plan here): the same :class:`~edtest.session.PlanRun`, the same check registry,
the same run-folder conventions, the same one-paragraph summary format.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from edtest.checks.registry import run_checks
from edtest.errors import BenchConnectionError
from edtest.report.formatting import hms


def _progress(label: str, line: Any) -> Callable[[str], None] | None:
    """Lines ``edtest <plan>: map point 12 of 189  bench 0:10:00  elapsed 0:00:02`` through the
    session's progress line writer, at most every 5 s (a real-bench characterisation takes hours)."""
    write = getattr(line, "write", None)
    if write is None:
        return None
    t0, last = time.monotonic(), [-math.inf]

    def show(text: str) -> None:
        now = time.monotonic()
        if now - last[0] >= 5.0:
            last[0] = now
            write(f"edtest {label}: {text}  elapsed {hms(now - t0)}", True)
    return show


def execute_characterisation(run: Any, *, report_root: Path | None, pdf: bool,
                             progress: Any = None) -> Any:
    """Run ``run.plan`` (a characterisation) on ``run.bench``; fill and return ``run``.

    ``progress``: the session's :class:`~edtest.progress.ProgressLine` (its writer is used).
    """
    from edtest.bench.factory import open_bench
    from edtest.characterise.analysis import analyse
    from edtest.characterise.run import run_characterisation

    plan, opts = run.plan, run.bench
    setup = plan.to_setup()
    instruments, source = plan.characterisation.instruments, "plan"
    if opts.profile is not None:
        from edtest.bench.profile import load_profile
        from edtest.characterise.run import bench_instruments

        instruments, source = bench_instruments(plan, load_profile(opts.profile))
    try:
        with open_bench(opts.spec, setup, log_dir=None if report_root is None
                        else report_root / "can-logs", profile=opts.profile,
                        realtime=opts.realtime) as bench:
            run.record = run_characterisation(plan, bench, meta=plan.meta(),
                                              progress=_progress(plan.name, progress),
                                              instruments=instruments,
                                              instruments_source=source)
    except BenchConnectionError:
        raise
    except Exception as error:  # noqa: BLE001 - kept, so that the plan's checks fail
        run.error = error
        return run
    analysis = analyse(run.record)
    run.metrics = analysis.metrics
    run.results = run_checks(plan, run.record, run.metrics)
    if report_root is None:
        run.report_error = "not written (--no-report)"
        return run
    try:
        from edtest.report.characterisation import write_characterisation_folder

        run.report = write_characterisation_folder(run.record, analysis, run.results,
                                                   plan_path=plan.path, plan_text=plan.text,
                                                   out_root=report_root, pdf=pdf)
    except Exception as error:  # noqa: BLE001 - a report failure is shown, never hidden
        run.report_error = f"NOT WRITTEN: {type(error).__name__}: {error}"
        run.report_failed = True
    try:
        (report_root / "can-logs").rmdir()
    except OSError:
        pass
    return run


def characterisation_summary(run: Any) -> list[str]:
    """The summary paragraph of a characterisation run (the plugin's and ``edtest run``'s)."""
    plan, rec, m = run.plan, run.record, run.metrics
    head = f"{plan.name}: {plan.path} (sha256 {plan.sha256[:12]}) on bench {run.bench_spec}"
    if run.error is not None:
        return [head, f"  run failed: {run.error}"]

    def val(key: str, spec: str) -> str:
        v = m[key].value if key in m else math.nan
        return "n/a" if not math.isfinite(v) else format(v, spec)

    failed = [r.name for r in run.results if not r.passed]
    stop = rec.stop
    lines = [
        head,
        f"  stop: {'ABORTED: ' if stop.aborted else ''}{stop.message}; bench time "
        f"{val('bench_time_s', '.0f')} s, wall {rec.meta.get('wall_s', math.nan):.1f} s",
        f"  points: {val('points_measured', '.0f')} measured, {val('points_not_settled', '.0f')} "
        f"not settled, {val('points_skipped', '.0f')} skipped",
        f"  high-efficiency zone {val('high_efficiency_zone_pct', '.2f')} % (motoring "
        f"{val('high_efficiency_zone_motoring_pct', '.2f')} %, generating "
        f"{val('high_efficiency_zone_generating_pct', '.2f')} %; declared map "
        f"{val('declared_map_zone_pct', '.2f')} %), peak efficiency "
        f"{val('peak_efficiency_pct', '.2f')} % at {val('peak_efficiency_speed_rpm', '.0f')} rpm "
        f"/ {val('peak_efficiency_torque_nm', '.0f')} N*m",
        f"  continuous power {val('continuous_power_kw', '.1f')} kW; measured vs declared map: "
        f"mean {val('map_vs_declared_mean_abs_pts', '.3f')}, largest "
        f"{val('map_vs_declared_max_abs_pts', '.3f')} efficiency points",
        f"  checks: {len(run.results) - len(failed)} passed, {len(failed)} failed"
        + (f" ({', '.join(failed)})" if failed else ""),
    ]
    if run.report is not None:
        lines.append(f"  report: {run.report / 'report.html'}")
    elif run.report_error:
        lines.append(f"  report: {run.report_error}")
    return lines
