"""The ``edtest`` command line (also ``python -m edtest``).

Subcommands, each a thin adapter onto the stage that does the work::

    edtest demand --cycle CCBC --vehicle testplans/vehicles/ccbc_bus.yaml --out demand.csv
    edtest run testplans/ccbc_bus.yaml --bench sim [--report-dir reports]
    edtest plan validate testplans/ccbc_bus.yaml
    edtest plan schema
    edtest cycles            (the built-in cycle library with its statistics)
    edtest conformance --bench can0   (the devices against docs/can.md)
    edtest plans             (the shipped test plans)
    edtest report RUN_DIR    (report any run folder: complete, stopped or killed mid-run)
    edtest resume RUN_DIR    (continue an interrupted run from its last completed cycle)
    edtest sweep testplans/sweeps/bus_payload_ratio.yaml [--scheduler ADDRESS]

Exit codes: 0 success, 1 a check failed or the run was aborted, 2 bad command line (argparse),
4 bad input (plan, vehicle file, cycle, bench spec), with one line naming file, line and field.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from edtest.errors import BenchError, EdtestError, InputError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_INPUT = 4


def _demand(args: argparse.Namespace) -> int:
    from edtest.cycles import load_cycle
    from edtest.plan import load_vehicle_file
    from edtest.vehicle import compute_demand, demand_summary, write_demand_csv

    vehicle, conversion, eds = load_vehicle_file(Path(args.vehicle))
    if args.regen:
        from dataclasses import replace

        conversion = replace(conversion, regen_rule=args.regen)
    cycle = load_cycle(args.cycle, speed_unit=args.speed_unit)
    demand = compute_demand(cycle, vehicle, conversion, eds)
    out = Path(args.out)
    write_demand_csv(demand, out)
    summary = demand_summary(demand, cycle)
    print(f"{out}: {len(demand.time_s)} samples of {cycle.name}, regen rule {conversion.regen_rule}")
    for key, value in summary.items():
        print(f"  {key:32s} {value:12.3f}" if isinstance(value, float) else f"  {key:32s} {value}")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    from edtest.session import BenchOptions, option_errors
    from edtest.session_run import run_plan_file

    bench = BenchOptions(args.bench, None if args.bench_profile is None else Path(args.bench_profile),
                         True if args.realtime else None)
    problems = option_errors(bench, Path(args.report_dir))
    if problems:
        raise InputError("; ".join(problems))
    from edtest.run.stream import StreamOptions
    from edtest.shipped import resolve_plan_path

    outcome = run_plan_file(resolve_plan_path(args.plan), bench=bench, report_dir=Path(args.report_dir),
                            pdf=not args.no_pdf, progress_stream=sys.stderr,
                            recording=StreamOptions(args.flush_s, args.full_precision))
    print(outcome.summary_text())
    return EXIT_OK if outcome.passed else EXIT_FAILED


def _conformance(args: argparse.Namespace) -> int:
    from edtest.conformance import conformance_of_spec
    from edtest.fsutil import writable_dir_problem

    if args.out and (problem := writable_dir_problem(Path(args.out).parent)):
        raise InputError(f"--out {args.out}: {problem}")  # before the 15 s sequence, not after
    report = conformance_of_spec(args.bench, args.bench_profile, speed_rpm=args.speed_rpm,
                                 torque_nm=args.torque_nm)
    print(report.text())
    if args.out:
        report.write_json(Path(args.out))
        print(f"  report: {args.out}")
    return EXIT_OK if report.passed and report.conclusive else EXIT_FAILED


def _plan(args: argparse.Namespace) -> int:
    from edtest.plan.cli import schema_command, validate_command

    if args.plan_command == "validate":
        return validate_command(Path(args.file))
    return schema_command()


def _cycles(args: argparse.Namespace) -> int:
    from edtest.cycles import builtin_names, load_cycle

    print(f"{'cycle':14s} {'samples':>8s} {'duration s':>10s} {'distance km':>11s} "
          f"{'v max km/h':>10s} {'v mean km/h':>11s} {'idle %':>7s}")
    for name in builtin_names():
        cycle = load_cycle(name)
        s = cycle.stats()
        print(f"{cycle.name:14s} {len(cycle.time_s):8d} {s.duration_s:10.0f} {s.distance_km:11.4f} "
              f"{s.max_speed_kmh:10.2f} {s.mean_speed_kmh:11.2f} {100 * s.idle_share:7.1f}")
    return EXIT_OK


def _report(args: argparse.Namespace) -> int:
    from edtest.runfolder import report_folder

    folder, record, results = report_folder(Path(args.run_dir), pdf=not args.no_pdf)
    failed = [r.name for r in results if not r.passed]
    print(f"{folder}: {record.stop.message}")
    if record.meta.get("plan_note"):  # the plan file changed since the run: read as run
        print(f"  note: {record.meta['plan_note']}")
    print(f"  recorded {record.duration_s:.2f} s ({record.n_steps} steps), "
          f"{record.cycles_completed} whole cycle(s); checks: {len(results) - len(failed)} "
          f"passed, {len(failed)} failed" + (f" ({', '.join(failed)})" if failed else ""))
    print(f"  report: {folder / 'report.html'}")
    return EXIT_OK if not record.stop.aborted and not failed else EXIT_FAILED


def _resume(args: argparse.Namespace) -> int:
    from edtest.runfolder import resume_folder
    from edtest.session_run import SessionOutcome

    run = resume_folder(Path(args.run_dir), bench_spec=args.bench, pdf=not args.no_pdf)
    outcome = SessionOutcome([run])
    print(outcome.summary_text())
    return EXIT_OK if outcome.passed else EXIT_FAILED


def _plans(args: argparse.Namespace) -> int:
    from edtest.plan import load_plan
    from edtest.shipped import shipped_plans

    plans = shipped_plans()
    print(f"{'plan':22s} {'title'}")
    for path in plans:
        print(f"{path.name:22s} {load_plan(path).title}")
    if plans:
        print(f"(in {plans[0].parent}; run one: pytest --testplan {plans[0].name} --bench sim)")
    return EXIT_OK


def _number(text: str) -> float:
    """An option's text as a float (NaN for a word: refused as not finite)."""
    try:
        return float(text)
    except ValueError:
        return math.nan


def _finite(text: str) -> float:
    """An option's number: finite (``nan``, ``inf`` and words are refused)."""
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return value


def _positive(text: str) -> float:
    """An option's number: finite and > 0."""
    value = _number(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = argparse.ArgumentParser(prog="edtest", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demand", help="export the motor speed/torque demand of a cycle")
    p.add_argument("--cycle", required=True, help="built-in cycle name (CCBC, C-WTVC, ...) or CSV path")
    p.add_argument("--speed-unit", choices=["kmh", "mps"], default=None,
                   help="speed unit of a CSV cycle (default: from its column name)")
    p.add_argument("--vehicle", required=True, help="vehicle file (YAML), e.g. testplans/vehicles/ccbc_bus.yaml")
    p.add_argument("--regen", choices=["paper", "physical"], help="regeneration rule (default: the file's)")
    p.add_argument("--out", default="demand.csv", help="output CSV (default demand.csv)")
    p.set_defaults(func=_demand)

    p = sub.add_parser("run", help="run a test plan on a bench and write its report")
    p.add_argument("plan", help="test plan YAML")
    p.add_argument("--bench", default="sim",
                   help="sim | virtual | can0 | <interface>:<channel> | NAME:ARGS of a bench plug-in")
    p.add_argument("--bench-profile", default=None,
                   help="CAN benches: bench profile YAML for your own DBC (default: the shipped one)")
    p.add_argument("--realtime", action="store_true",
                   help="--bench virtual: pace on the wall clock instead of lock-step")
    p.add_argument("--report-dir", default="reports", help="where the run folder goes")
    p.add_argument("--no-pdf", action="store_true", help="HTML only (faster)")
    p.add_argument("--flush-s", type=_positive, default=5.0,
                   help="fsync the streamed recording at least every this much bench time, s "
                        "(default 5)")
    p.add_argument("--full-precision", action="store_true",
                   help="record every channel in float64, unrounded (default: float32 on each "
                        "channel's storage grid, edtest/signals.py; the time base in float64)")
    p.set_defaults(func=_run)

    p = sub.add_parser("conformance", help="test a bench's devices against docs/can.md (real time)")
    p.add_argument("--bench", required=True, help="virtual (the shipped emulator) | can0 | <interface>:<channel>")
    p.add_argument("--bench-profile", default=None, help="bench profile YAML (default: the shipped DBC's)")
    p.add_argument("--speed-rpm", type=_finite, default=300.0, help="dynamometer speed of the sequence (300)")
    p.add_argument("--torque-nm", type=_finite, default=50.0, help="EDS torque of the sequence (50)")
    p.add_argument("--out", default=None, help="also write the report as JSON to this file")
    p.set_defaults(func=_conformance)

    p = sub.add_parser("plan", help="validate a plan or print its JSON Schema")
    plan_sub = p.add_subparsers(dest="plan_command", required=True)
    v = plan_sub.add_parser("validate", help="check a plan and print what is wrong")
    v.add_argument("file")
    plan_sub.add_parser("schema", help="print the plan's JSON Schema (for editors)")
    p.set_defaults(func=_plan)

    p = sub.add_parser("cycles", help="list the built-in driving cycles with their statistics")
    p.set_defaults(func=_cycles)

    p = sub.add_parser("plans", help="list the shipped test plans")
    p.set_defaults(func=_plans)

    p = sub.add_parser("report", help="write the report of a run folder, complete or not")
    p.add_argument("run_dir", help="the run folder (reports/<plan>-<timestamp>)")
    p.add_argument("--no-pdf", action="store_true", help="HTML only (faster)")
    p.set_defaults(func=_report)

    p = sub.add_parser("resume", help="continue an interrupted run from its last completed cycle")
    p.add_argument("run_dir", help="the run folder of the interrupted run")
    p.add_argument("--bench", default=None, help="must be the run's bench (default: the run's)")
    p.add_argument("--no-pdf", action="store_true", help="HTML only (faster)")
    p.set_defaults(func=_resume)

    p = sub.add_parser("identify", help="measure the bench's speed and torque latencies and "
                       "print the plan lines (control.speed_latency_s, torque_latency_s)")
    p.add_argument("plan", help="test plan YAML")
    p.add_argument("--bench", default="sim", help="as for 'run'")
    p.add_argument("--bench-profile", default=None, help="as for 'run'")
    p.add_argument("--system", default=None, help="comparison plans: the drive system's name")
    p.set_defaults(func=_identify)

    p = sub.add_parser("plugins", help="list the installed benches, check types and battery models")
    p.set_defaults(func=_plugins)

    p = sub.add_parser("fit-battery", help="R0 and RC pairs per SOC from an HPPC test (CSV)")
    p.add_argument("csv", help="HPPC record: time_s, current_a (+ = discharge), voltage_v")
    p.add_argument("--pairs", type=int, default=2, help="RC pairs, 1..3 (default 2)")
    p.add_argument("--capacity-ah", type=_positive, required=True, help="pack capacity, Ah")
    p.add_argument("--temp-c", type=_finite, default=25.0, help="test temperature, degC (default 25)")
    p.add_argument("--max-pulse-s", type=_positive, default=60.0,
                   help="longest discharge that counts as a pulse, s (default 60)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead")
    p.set_defaults(func=_fit_battery)

    from edtest.sweep.cli import add_parser as add_sweep

    add_sweep(sub)
    return parser


def _fit_battery(args: argparse.Namespace) -> int:
    from edtest.fit.hppc import fit_battery_command

    return fit_battery_command(args.csv, args.pairs, args.capacity_ah, as_json_out=args.json,
                               temp_c=args.temp_c, max_pulse_s=args.max_pulse_s)


def _identify(args: argparse.Namespace) -> int:
    from edtest.identify_cli import identify_command

    return identify_command(Path(args.plan), args.bench, system=args.system,
                            profile=None if args.bench_profile is None else Path(args.bench_profile))


def _plugins(args: argparse.Namespace) -> int:
    from edtest.plugins import plugins_command

    return plugins_command()


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, dispatch, turn edtest's own errors into one line and an exit code."""
    args = build_parser().parse_args(argv)
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # (a reader that went away is seen here, not at the exit)
        return code
    except BrokenPipeError:  # `edtest cycles | head`: the reader has what it wanted
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes at exit
        return 141  # 128 + SIGPIPE, as a shell reports a command a closed pipe ended
    except (InputError, BenchError) as error:
        print(f"edtest: {error}", file=sys.stderr)
        return EXIT_INPUT
    except EdtestError as error:
        print(f"edtest: {error}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("edtest: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
