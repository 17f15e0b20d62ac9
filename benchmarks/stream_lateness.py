"""Loop lateness of a real-time run with and without the streaming writer, in one run.

Run: ``python benchmarks/stream_lateness.py`` (``--seconds 15`` per case, ``--rounds 2``).

Each case is ``run_test`` end to end on ``--bench virtual`` in real time (10 ms step, the CCBC
bus of ``edtest.params`` defaults, preview control, no torque step) for ``--seconds`` of bench
time: once with no stream (``stream=None``), once streaming into a temporary run folder
(``edtest.run.stream.RunStream``: Arrow IPC, zstd, fsync every ``--flush-s``). The cases
alternate (off, on, off, on ...) so that the machine's load drifts over both alike. Lateness of
each tick = wake-up time minus the tick's deadline (``edtest.bench.pacing``), p50/p99/max as the
run record keeps them, over all rounds of a case; plus the control-loop stalls the bench's
keeper bridged. The machine load (``os.getloadavg``) is printed with the figures.

Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from edtest.bench.factory import open_bench
from edtest.params import TestSetup, Termination
from edtest.run.runner import run_test
from edtest.run.stream import RunStream


def one_run(seconds: float, stream_dir: Path | None, flush_s: float) -> dict[str, float]:
    setup = replace(TestSetup(), termination=Termination(max_time_s=seconds), torque_step=None)
    stream = None if stream_dir is None else RunStream(stream_dir, setup.control.dt_s,
                                                       flush_s=flush_s)
    try:
        with open_bench("virtual", setup, realtime=True, log_dir=Path(tempfile.mkdtemp())) as bench:
            record = run_test(setup, bench, stream=stream)
    finally:
        if stream is not None:
            stream.close()
    late = record.extras["loop_lateness_s"]
    stalls = record.extras.get("loop_stalls", {})
    return {"p50": late["p50"], "p99": late["p99"], "max": late["max"], "n": late["n"],
            "overruns": late["overruns"], "stalls": stalls.get("n", 0),
            "stall_max_s": stalls.get("max_s", 0.0), "stop": record.stop.code.name,
            "steps": record.n_steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--flush-s", type=float, default=5.0)
    args = parser.parse_args()
    results: dict[str, list[dict[str, float]]] = {"without_stream": [], "with_stream": []}
    load0 = os.getloadavg()
    for r in range(args.rounds):
        for case in ("without_stream", "with_stream"):
            folder = Path(tempfile.mkdtemp(prefix="edtest-stream-")) if case == "with_stream" else None
            out = one_run(args.seconds, folder, args.flush_s)
            if folder is not None:
                size = sum(p.stat().st_size for p in folder.iterdir())
                out["folder_bytes"] = size
            results[case].append(out)
            print(f"round {r + 1} {case:15s}: lateness p50 {1e3 * out['p50']:.3f} ms, "
                  f"p99 {1e3 * out['p99']:.3f} ms, max {1e3 * out['max']:.3f} ms, "
                  f"{out['overruns']} overruns, {out['stalls']} stalls "
                  f"(max {1e3 * out['stall_max_s']:.1f} ms), {out['steps']} steps, "
                  f"stop {out['stop']}; load {os.getloadavg()[0]:.2f}", flush=True)
    summary = {}
    for case, rows in results.items():
        summary[case] = {
            "p50_ms": float(np.median([1e3 * r["p50"] for r in rows])),
            "p99_ms_worst": float(max(1e3 * r["p99"] for r in rows)),
            "max_ms_worst": float(max(1e3 * r["max"] for r in rows)),
            "overruns": int(sum(r["overruns"] for r in rows)),
            "stalls": int(sum(r["stalls"] for r in rows)),
        }
    load1 = os.getloadavg()
    print(json.dumps({"benchmark": "stream_lateness", "seconds_per_case": args.seconds,
                      "rounds": args.rounds, "flush_s": args.flush_s, **summary,
                      "load_before": load0[0], "load_after": load1[0], "cpus": os.cpu_count()}))


if __name__ == "__main__":
    main()
