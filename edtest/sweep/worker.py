"""One variant on the simulated bench, as a row of the results table (runs on a Dask worker).

:func:`run_variant` is the task a worker executes: the variant's plan through
:func:`edtest.session.execute_plan` on ``--bench sim`` (its metrics and checks, and its run
folder only when asked), reduced to one flat row. It never raises for the variant's own failure:
an exception in the run is the row's ``status`` ``error`` with its message, so one bad variant
does not stop the sweep.
"""

from __future__ import annotations

import math
import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any

#: Row columns that are not parameters, metrics or checks.
STATUS_OK, STATUS_ABORTED, STATUS_ERROR = "ok", "aborted", "error"
#: The row's entry with the unit of each metric and measured-value column (not a column).
UNITS = "_units"


def check_columns(name: str) -> tuple[str, str]:
    """The verdict and measured-value columns of check ``name``."""
    return f"check.{name}.verdict", f"check.{name}.measured"


def run_variant(plan: Any, key: str, runs_dir: str | None = None, pdf: bool = False
                ) -> dict[str, Any]:
    """Run one variant's plan on the simulated bench and return its row.

    Parameters
    ----------
    plan
        The variant's validated :class:`~edtest.plan.Plan`.
    key
        The variant's key (its plan hash), returned in the row.
    runs_dir
        Write the variant's run folder (report, data files) under this folder; None: none.
    pdf
        With ``runs_dir``: the PDF report too.

    Returns
    -------
    dict
        ``key``, ``status`` (``ok``, ``aborted``: stopped early by the plan's limits,
        ``error``: the run raised), ``error``, ``stop``, ``passed``, ``checks_failed``,
        ``wall_s`` and ``cpu_s`` (s), ``worker``, ``run_folder``, every metric by its key (units in
        :func:`metric_units`), and per check ``check.<name>.verdict`` (PASS/FAIL) and
        ``check.<name>.measured``; under :data:`UNITS` the unit of each of those columns.
    """
    from edtest.session import BenchOptions, execute_plan

    t0, cpu0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"key": key, "status": STATUS_ERROR, "error": "", "stop": "",
                           "passed": False, "checks_failed": 0, "wall_s": math.nan, "cpu_s": math.nan,
                           "worker": f"{socket.gethostname()}:{os.getpid()}", "run_folder": ""}
    try:
        run = execute_plan(plan, None, bench=BenchOptions("sim"),
                           report_root=None if runs_dir is None else Path(runs_dir), pdf=pdf)
    except Exception as error:  # noqa: BLE001 - the row says what went wrong; the sweep goes on
        row["error"] = _one_line(error)
        return _timed(row, t0, cpu0)
    if run.error is not None:
        row["error"] = _one_line(run.error)
        return _timed(row, t0, cpu0)
    stop = run.record.stop
    row["status"] = STATUS_ABORTED if stop.aborted else STATUS_OK
    row["stop"] = stop.message
    row["passed"] = bool(run.passed)
    row["checks_failed"] = sum(1 for r in run.results if not r.passed)
    units: dict[str, str] = {}
    for name, metric in run.metrics.items():
        row[name] = _float(metric.value)
        units[name] = metric.unit
    for result in run.results:
        verdict, measured = check_columns(result.name)
        row[verdict] = "PASS" if result.passed else "FAIL"
        row[measured] = _float(result.measured)
        units[measured] = result.unit
    row[UNITS] = units
    if run.report is not None:
        row["run_folder"] = str(run.report)
    elif run.report_failed:
        row["error"] = f"run folder {run.report_error}"
    return _timed(row, t0, cpu0)


def _timed(row: dict[str, Any], t0: float, cpu0: float) -> dict[str, Any]:
    """The row with ``wall_s`` and ``cpu_s`` (CPU time of the worker process) since the start."""
    row["wall_s"] = time.perf_counter() - t0
    row["cpu_s"] = time.process_time() - cpu0
    return row


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _one_line(error: BaseException) -> str:
    """``ValueError: ...`` and where it was raised (the last frame), on one line."""
    frames = traceback.extract_tb(error.__traceback__)
    where = f" ({Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}{where}"
