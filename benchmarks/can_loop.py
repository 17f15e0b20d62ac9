"""The CAN bench loop: real-time lateness at 10 ms and 1 ms steps, lock-step wall time.

Run: ``python benchmarks/can_loop.py`` (``--seconds 20`` per real-time case by default,
``--quick`` for 3 s each and no lock-step plan run, ``--lockstep-only`` for part 3 alone;
``benchmarks/virtual_lockstep.py`` gives lock-step steps/s and frames/s on a shorter run).

1. Real time on ``--bench virtual``, the control loop itself: the CCBC bus test (``edtest.params``
   defaults, preview control) driven through ``edtest.run.block.run_block`` (the generic loop: the shared
   control step, then ``CanBench.exchange``) for ``--seconds`` of wall clock, its recording
   allocated before the bench goes live; the bench emulator runs in its own thread on its own
   clock; every command and measurement is a CAN frame on python-can's virtual interface.
   Lateness of each tick = wake-up time minus the tick's deadline (``edtest.bench.pacing``);
   p50/p99/max as the run record keeps them. Cases: 10 ms step with the DBC's 10 ms frames; 1 ms
   step with the DBC's 10 ms frames (commands every 10th tick); 1 ms step with 1 ms frames (a
   profile setting every message's ``cycle_time_s`` to 0.001).
2. The same through ``run_test`` end to end (10 ms and 1 ms), which adds the runner's own pauses
   (the recording's allocation after the bench's first exchange): how it ended, its lateness and
   the control-loop stalls the bench's keeper bridged.
3. Lock-step on ``--bench virtual``, as fast as the frames go: the quick plan
   (``testplans/ccbc_bus_quick.yaml``: torque step + one CCBC cycle), wall time and steps, beside
   the same plan on ``--bench sim``.

Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from edtest.bench.factory import open_bench
from edtest.bench.profile import DEFAULT_DBC_PATH, DEFAULT_PROFILE_PATH, load_profile
from edtest.control.system import make_control
from edtest.cycles import load_cycle
from edtest.params import TestSetup, Termination
from edtest.plan import load_plan
from edtest.record import StopCode
from edtest.run.block import run_block
from edtest.run.runner import demand_block, run_test
from edtest.signals import N_CHANNELS
from edtest.vehicle import compute_demand

QUICK_PLAN = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus_quick.yaml"


def fast_frames_profile(cycle_s: float, folder: Path):
    """The default profile with every message's cycle time set to ``cycle_s``."""
    text = DEFAULT_PROFILE_PATH.read_text().replace("dbc: edtest_bench.dbc", f"dbc: {DEFAULT_DBC_PATH}")
    text = re.sub(r"^(  [A-Za-z]\w*:)\n", rf"\1\n    cycle_time_s: {cycle_s}\n", text, flags=re.M)
    path = folder / "profile_fast.yaml"
    path.write_text(text)
    return load_profile(path)


def _setup(dt_s: float, seconds: float) -> TestSetup:
    base = TestSetup()
    return replace(base, control=replace(base.control, dt_s=dt_s),
                   termination=Termination(max_time_s=seconds))


def _figures(extras: dict, dt_s: float, profile, stop: str, wall_s: float, steps: int) -> dict:
    late, frames = extras["loop_lateness_s"], extras["can_frames"]
    return {
        "dt_ms": dt_s * 1e3,
        "frame_cycle_ms": (profile.commands[0].cycle_time_s if profile else 0.010) * 1e3,
        "steps": steps, "wall_s": round(wall_s, 2), "ticks": late["n"],
        "p50_us": round(late["p50"] * 1e6, 1), "p99_us": round(late["p99"] * 1e6, 1),
        "max_us": round(late["max"] * 1e6, 1), "overruns": late["overruns"],
        "stalls": extras["loop_stalls"]["n"], "stall_max_ms": round(extras["loop_stalls"]["max_s"] * 1e3, 1),
        "frames_tx": frames["tx"], "frames_rx": frames["rx"], "stop": stop,
    }


def loop_case(dt_s: float, seconds: float, profile=None) -> dict:
    """The real-time control loop alone: ``run_block`` over CCBC for ``seconds``."""
    setup = _setup(dt_s, seconds)
    demand = compute_demand(load_cycle(setup.cycle).resample(dt_s), setup.vehicle, setup.conversion,
                            setup.eds)
    n = int(round(seconds / dt_s))
    block = np.ascontiguousarray(demand_block(demand)[: n + 100])
    out = np.zeros((n, N_CHANNELS))  # allocated before the bench goes live
    control = make_control(setup)
    with tempfile.TemporaryDirectory() as logs:
        with open_bench("virtual", setup, log_dir=Path(logs), realtime=True, profile=profile) as bench:
            control.meas[:] = bench.exchange(control.prepared_command())
            t0 = time.perf_counter()
            steps, code = run_block(bench, block, n, control, out)
            wall = time.perf_counter() - t0
            extras = bench.extras()
    return _figures(extras, dt_s, profile, StopCode(code).name if code else "none", wall, steps)


def run_test_case(dt_s: float, seconds: float) -> dict:
    """The same through ``run_test``, end to end."""
    setup = _setup(dt_s, seconds)
    with tempfile.TemporaryDirectory() as logs:
        t0 = time.perf_counter()
        with open_bench("virtual", setup, log_dir=Path(logs), realtime=True) as bench:
            record = run_test(setup, bench)
        wall = time.perf_counter() - t0
    out = _figures(record.extras, dt_s, None, record.stop.code.name, wall, record.n_steps)
    out["stop_message"] = record.stop.message
    return out


def lockstep_quick_plan() -> dict:
    plan = load_plan(QUICK_PLAN)
    setup = plan.to_setup()
    out = {}
    for spec in ("sim", "virtual"):
        with tempfile.TemporaryDirectory() as logs:
            t0 = time.perf_counter()
            with open_bench(spec, setup, log_dir=Path(logs)) as bench:
                record = run_test(setup, bench)
                ticks = getattr(bench, "_tick", record.n_steps)  # CAN: every exchange (identification too)
            wall = time.perf_counter() - t0
        out[spec] = {"wall_s": round(wall, 2), "steps": record.n_steps, "stop": record.stop.code.name,
                     "us_per_step": round(wall / record.n_steps * 1e6, 1)}
        if spec == "virtual":
            frames = record.extras["can_frames"]
            out[spec]["frames"] = frames
            out[spec]["bench_steps"] = ticks
            out[spec]["steps_per_s"] = round(ticks / wall)
            out[spec]["frames_per_s"] = round((frames["tx"] + frames["rx"]) / wall)
    return out


def _realtime_cases(seconds: float, result: dict) -> None:
    """Parts 1 and 2: the real-time control loop and run_test end to end."""
    with tempfile.TemporaryDirectory() as folder:
        cases = [("rt_10ms", 0.010, None), ("rt_1ms", 0.001, None),
                 ("rt_1ms_1ms_frames", 0.001, fast_frames_profile(0.001, Path(folder)))]
        for key, dt, profile in cases:
            r = loop_case(dt, seconds, profile)
            result[key] = r
            print(f"real time, control loop, step {r['dt_ms']:g} ms, frames every {r['frame_cycle_ms']:g} ms: "
                  f"{r['ticks']} ticks in {r['wall_s']} s, lateness p50 {r['p50_us']} us, "
                  f"p99 {r['p99_us']} us, max {r['max_us']} us, {r['overruns']} overruns, "
                  f"{r['frames_tx']} frames out / {r['frames_rx']} in, stop {r['stop']}")
    for key, dt in (("run_test_10ms", 0.010), ("run_test_1ms", 0.001)):
        r = run_test_case(dt, seconds)
        result[key] = r
        print(f"real time, run_test end to end, step {r['dt_ms']:g} ms: {r['steps']} steps, "
              f"{r['stop_message']}; lateness p50 {r['p50_us']} us, p99 {r['p99_us']} us, "
              f"max {r['max_us']} us; {r['stalls']} stalls bridged, longest {r['stall_max_ms']} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="wall time per real-time case")
    parser.add_argument("--quick", action="store_true", help="3 s cases, no lock-step plan run")
    parser.add_argument("--lockstep-only", action="store_true", help="only the lock-step plan run (part 3)")
    args = parser.parse_args()
    seconds = 3.0 if args.quick else args.seconds
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}; load average {os.getloadavg()[0]:.2f}")
    result: dict = {"realtime_seconds": seconds}
    if not args.lockstep_only:
        _realtime_cases(seconds, result)
    if not args.quick or args.lockstep_only:
        q = lockstep_quick_plan()
        result["lockstep_quick_plan"] = q
        v = q["virtual"]
        print(f"quick plan (torque step + 1 CCBC): sim {q['sim']['wall_s']} s, virtual lock-step "
              f"{v['wall_s']} s for {v['steps']} steps ({v['us_per_step']} us/step; {v['bench_steps']} bench "
              f"steps, {v['steps_per_s']} steps/s, {v['frames_per_s']} frames/s; {v['frames']['tx']} frames out, {v['frames']['rx']} in)")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
