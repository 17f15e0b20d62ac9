"""The ``edtest`` command line (also ``python -m edtest``).

Subcommands, each a thin adapter onto the stage that does the work::

    edtest demand --cycle CCBC --vehicle testplans/vehicles/ccbc_bus.yaml --out demand.csv
    edtest run testplans/ccbc_bus.yaml --bench sim [--report-dir reports]
    edtest plan validate testplans/ccbc_bus.yaml
    edtest plan schema
    edtest cycles            (the built-in cycle library with its statistics)
    edtest sweep testplans/sweeps/bus_payload_ratio.yaml [--scheduler ADDRESS]

Exit codes: 0 success, 1 a check failed or the run was aborted, 2 bad command line (argparse),
4 bad input (plan, vehicle file, cycle, bench spec), with one line naming file, line and field.
"""

from __future__ import annotations

import argparse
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
    from edtest.session import BenchOptions, option_errors, run_plan_file

    bench = BenchOptions(args.bench, None if args.bench_profile is None else Path(args.bench_profile),
                         True if args.realtime else None)
    problems = option_errors(bench, Path(args.report_dir))
    if problems:
        raise InputError("; ".join(problems))
    outcome = run_plan_file(Path(args.plan), bench=bench, report_dir=Path(args.report_dir),
                            pdf=not args.no_pdf, progress_stream=sys.stderr)
    print(outcome.summary_text())
    return EXIT_OK if outcome.passed else EXIT_FAILED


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
    p.set_defaults(func=_run)

    p = sub.add_parser("plan", help="validate a plan or print its JSON Schema")
    plan_sub = p.add_subparsers(dest="plan_command", required=True)
    v = plan_sub.add_parser("validate", help="check a plan and print what is wrong")
    v.add_argument("file")
    plan_sub.add_parser("schema", help="print the plan's JSON Schema (for editors)")
    p.set_defaults(func=_plan)

    p = sub.add_parser("cycles", help="list the built-in driving cycles with their statistics")
    p.set_defaults(func=_cycles)

    p = sub.add_parser("identify", help="measure the bench's speed and torque latencies and "
                       "print the plan lines (control.speed_latency_s, torque_latency_s)")
    p.add_argument("plan", help="test plan YAML")
    p.add_argument("--bench", default="sim", help="as for 'run'")
    p.add_argument("--bench-profile", default=None, help="as for 'run'")
    p.add_argument("--system", default=None, help="comparison plans: the drive system's name")
    p.set_defaults(func=_identify)

    p = sub.add_parser("plugins", help="list the installed benches, check types and battery models")
    p.set_defaults(func=_plugins)

    from edtest.sweep.cli import add_parser as add_sweep

    add_sweep(sub)
    return parser


def _identify(args: argparse.Namespace) -> int:
    from edtest.run.identify_cli import identify_command

    return identify_command(Path(args.plan), args.bench, system=args.system,
                            profile=None if args.bench_profile is None else Path(args.bench_profile))


def _plugins(args: argparse.Namespace) -> int:
    from edtest.plugins import plugins_command

    return plugins_command()


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, dispatch, turn edtest's own errors into one line and an exit code."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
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
