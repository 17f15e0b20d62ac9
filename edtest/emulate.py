"""``python -m edtest.emulate``: the bench emulator on a CAN channel, for dry runs.

The emulator itself is :class:`edtest.bench.emulator.BenchEmulator`; this command joins it with
a plan's bench parameters and a python-can bus (Ctrl-C to stop)::

    python -m edtest.emulate --bench vcan0
    python -m edtest.emulate --bench virtual:lab --plan testplans/ccbc_bus.yaml --lockstep
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from edtest.bench.emulator import BenchEmulator
from edtest.bench.profile import load_profile
from edtest.errors import EdtestError, InputError
from edtest.params import TestSetup
from edtest.plan.ranges import PLAUSIBLE


def main(argv: list[str] | None = None) -> int:
    """``python -m edtest.emulate --bench vcan0``: the emulated bench until Ctrl-C."""
    parser = argparse.ArgumentParser(prog="python -m edtest.emulate", description=__doc__.split("\n")[0].strip("`"))
    parser.add_argument("--bench", required=True, help="python-can channel: vcan0, socketcan:can1, virtual:lab, ...")
    parser.add_argument("--profile", help="bench profile YAML (default: the shipped DBC's)")
    parser.add_argument("--plan", help="test plan whose bench parameters to emulate (default: edtest's defaults)")
    parser.add_argument("--dt", type=float, help="plant tick, s (default: the plan's control step)")
    parser.add_argument("--lockstep", action="store_true", help="tick once per complete command set")
    args = parser.parse_args(argv)
    from dataclasses import replace

    from edtest.bench.factory import open_bus

    try:
        setup = TestSetup()
        if args.plan:
            from edtest.plan import load_plan

            setup = load_plan(Path(args.plan)).to_setup()
        if args.dt is not None:
            lo, hi, _ = PLAUSIBLE["step_s"]  # the range a plan's control.step_s has
            if not lo <= args.dt <= hi:  # (NaN is in no range)
                raise InputError(f"--dt: expected a plant tick {lo:g} .. {hi:g} s, got {args.dt:g}")
            setup = replace(setup, control=replace(setup.control, dt_s=args.dt))
        profile = load_profile(args.profile)
        emulator = BenchEmulator(setup, open_bus(args.bench, bitrate=profile.bitrate), profile)
    except EdtestError as error:
        print(f"edtest.emulate: {error}", file=sys.stderr)
        return 4
    mode = "lock-step" if args.lockstep else f"real time, tick {emulator.dt_s * 1000:g} ms"
    print(f"edtest.emulate: {profile.name} on {args.bench} ({mode}); Ctrl-C to stop", file=sys.stderr)
    try:
        if args.lockstep:
            while True:
                emulator.step_lockstep(wait_s=0.5)
        else:
            emulator.run()
    except KeyboardInterrupt:
        pass
    finally:
        emulator.close()
    print(f"edtest.emulate: stopped after {emulator.tick} ticks ({emulator.time_s:.2f} s plant time), "
          f"{emulator.frames_rx} frames in, {emulator.frames_tx} out; faults: {emulator.faults or 'none'}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
