"""``edtest sweep SWEEP.yaml [--report-dir DIR] [--scheduler ADDRESS] [--workers N]``.

Exit codes as ``edtest run``: 0 every variant ran (whether its checks passed is the sweep's
finding, in the table and report), 1 a variant failed to run, the report failed or the sweep was
interrupted, 4 bad input (the sweep file, its base plan, a variant, ``--bench`` other than sim),
130 interrupted by Ctrl-C (what finished is kept: start again to continue).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from edtest.errors import InputError


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the ``edtest`` subcommands."""
    p = sub.add_parser("sweep", help="run a design-space sweep of a plan on the simulated bench "
                                     "(Dask: this machine or a cluster)")
    p.add_argument("sweep", help="sweep file (YAML): a base plan and the keys to vary")
    p.add_argument("--report-dir", default="reports",
                   help="the sweep's folder goes under it (default reports/)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running distributed scheduler, e.g. tcp://10.0.0.5:8786 (default: "
                        "$EDTEST_SCHEDULER, the file's scheduler:, else a LocalCluster here)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="LocalCluster worker processes (default: one per core; 0: no Dask, "
                        "every variant in this process)")
    p.add_argument("--bench", default="sim", help="sim only: a sweep never runs on a real bench")
    p.add_argument("--no-pdf", action="store_true", help="the sweep report as HTML only")
    p.add_argument("--no-dashboard", action="store_true",
                   help="LocalCluster: no Dask dashboard (it is served on 127.0.0.1 otherwise, "
                        "when bokeh is installed)")
    p.set_defaults(func=sweep_command)


def sweep_command(args: argparse.Namespace) -> int:
    """Run the sweep, print its summary; the exit code."""
    from edtest.sweep.run import run_sweep

    if args.bench.strip() != "sim":
        raise InputError(f"a sweep runs on the simulated bench only (--bench sim), got "
                         f"{args.bench!r}: run a chosen variant's plan on the bench with "
                         "edtest run or pytest --testplan", field="--bench")
    if args.workers is not None and args.workers < 0:
        raise InputError(f"expected a whole number >= 0, got {args.workers}", field="--workers")
    outcome = run_sweep(Path(args.sweep), report_dir=Path(args.report_dir),
                        scheduler=args.scheduler, workers=args.workers,
                        dashboard=not args.no_dashboard,
                        pdf=False if args.no_pdf else None, progress_stream=sys.stderr)
    print(outcome.summary_text())
    if outcome.interrupted:
        return 130
    return 0 if outcome.ok else 1
