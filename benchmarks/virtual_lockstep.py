"""Lock-step speed of ``--bench virtual``: control steps and CAN frames per second.

The quick plan (``testplans/ccbc_bus_quick.yaml``: latency identification, torque step, CCBC)
with its termination cut to ``--cycle-s`` seconds of the cycle phase, run through ``run_test`` on
``open_bench("virtual", ...)`` without ``--realtime``: every command and measurement is a
cantools-encoded frame on python-can's virtual interface, the in-process bench emulator stepped
after each set of command frames, every frame written to the BLF log. ``steps`` counts every
exchange of the bench (identification and torque step included), ``frames`` both directions.

Figures: ``steps_per_s`` and ``frames_per_s`` of ``run_test``'s wall time (bench opened and
closed outside it), and the same per CPU second of the process (``cpu_steps_per_s``: the
machine may be shared; the wall time grows with the other load, the CPU time less). With
``--repeat N`` the best of N runs is kept. The 1-minute load average is printed before and after.

    python benchmarks/virtual_lockstep.py                 # 50 s of cycle: about 36 k steps
    python benchmarks/virtual_lockstep.py --cycle-s 1 --identify-s 60 --repeat 5   # 6 k steps each

The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from edtest.bench.factory import open_bench
from edtest.plan import load_plan
from edtest.run.runner import run_test

QUICK_PLAN = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus_quick.yaml"


def lockstep_run(cycle_s: float, identify_s: float | None = None) -> dict:
    """One lock-step run of the quick plan, its cycle phase cut to ``cycle_s`` (and its latency
    identification to ``identify_s``)."""
    setup = load_plan(QUICK_PLAN).to_setup()
    setup = replace(setup, termination=replace(setup.termination, max_time_s=cycle_s))
    if identify_s is not None:
        setup = replace(setup, control=replace(setup.control, identify_s=identify_s))
    with tempfile.TemporaryDirectory() as logs:
        with open_bench("virtual", setup, log_dir=Path(logs)) as bench:
            t0, c0 = time.perf_counter(), time.process_time()
            record = run_test(setup, bench)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            steps = bench._tick  # every exchange, the identification and torque step included
    frames = record.extras["can_frames"]
    n = frames["tx"] + frames["rx"]
    return {"steps": steps, "record_steps": record.n_steps, "frames": n, "stop": record.stop.code.name,
            "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
            "steps_per_s": round(steps / wall), "frames_per_s": round(n / wall),
            "cpu_steps_per_s": round(steps / cpu), "cpu_frames_per_s": round(n / cpu)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cycle-s", type=float, default=50.0, help="cycle phase kept, s")
    parser.add_argument("--identify-s", type=float, default=None,
                        help="latency identification, s (default: the plan's 300 s)")
    parser.add_argument("--repeat", type=int, default=1, help="runs; the best is kept")
    args = parser.parse_args()
    load0 = os.getloadavg()[0]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}; load average {load0:.2f}")
    runs = [lockstep_run(args.cycle_s, args.identify_s) for _ in range(max(1, args.repeat))]
    for r in runs:
        print(f"lock-step virtual, quick plan cut to {args.cycle_s:g} s of cycle: {r['steps']} steps, "
              f"{r['frames']} frames in {r['wall_s']} s ({r['cpu_s']} s CPU): {r['steps_per_s']} steps/s, "
              f"{r['frames_per_s']} frames/s ({r['cpu_steps_per_s']} steps/s of CPU time)")
    best = max(runs, key=lambda r: r["steps_per_s"])
    result = {"cycle_s": args.cycle_s, "identify_s": args.identify_s, "runs": len(runs), **best,
              "best_cpu_steps_per_s": max(r["cpu_steps_per_s"] for r in runs),
              "load_before": round(load0, 2), "load_after": round(os.getloadavg()[0], 2)}
    print(f"load average after: {result['load_after']:.2f}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
