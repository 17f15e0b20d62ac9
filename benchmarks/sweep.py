"""Sweep throughput: variants per second with 1 and 2 Dask workers, and the Dask path's overhead.

One-cycle CCBC variants (testplans/ccbc_bus_quick.yaml: the Table 1 bus, the torque step, one
CCBC cycle, its metrics and ten checks, no run folder), the payload varied so that every variant
is a distinct plan. In one process, one after the other:

1. a plain loop in this process (``LoopExecutor``: ``run_variant`` called directly), the
   baseline;
2. a ``LocalCluster`` with 1 worker process, then one with 2 (127.0.0.1, no dashboard), each
   warmed up first (one variant per worker: the numba kernel loaded from its cache), then timed
   from the first submit to the last result.

``parallel_efficiency`` = rate with 2 workers / (2 x rate with 1 worker). The Dask overhead per
variant is (1 / rate with 1 worker) - (loop time per variant): pickling the plan and the row,
scheduling, the result's round trip. Each row's CPU time (the process that ran it) is averaged
per configuration: the wall rates move with the machine's load, the CPU time far less. The machine's load average is printed before and after: on a shared
2-core machine, other processes take cores from the 2-worker run first.

    python benchmarks/sweep.py [--variants 16]

The last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from edtest.sweep.execute import DaskExecutor, LoopExecutor
from edtest.sweep.model import load_sweep
from edtest.sweep.variants import build_variants

REPO = Path(__file__).resolve().parents[1]
PLAN = REPO / "testplans" / "ccbc_bus_quick.yaml"


def variants(n: int, folder: Path, offset: float = 0.0) -> list:
    """``n`` one-cycle CCBC variants, payload 0 .. 7500 kg (+ ``offset`` kg)."""
    payloads = [float(f"{p:.6g}") for p in np.linspace(0, 7500, n) + offset]
    path = folder / f"bench_{n}_{offset:g}.yaml"
    path.write_text(f"plan: {PLAN}\nparameters:\n  vehicle.payload_kg: {payloads}\n"
                    "report: {pdf: false}\n", encoding="utf-8")
    return [(v.plan, v.key) for v in build_variants(load_sweep(path))]


def timed(executor, tasks) -> tuple[float, int, float]:
    """Wall time to run ``tasks``, the rows with status ok, and the mean CPU s per variant."""
    t0 = time.perf_counter()
    rows = [row for _, row in executor.run(tasks, None, False)]
    cpu = float(np.mean([r.get("cpu_s", np.nan) for r in rows]))
    return time.perf_counter() - t0, sum(r.get("status") == "ok" for r in rows), cpu


def dask_rate(workers: int, tasks, warm) -> tuple[float, float, int, float, float]:
    """(variants/s, wall s, ok rows, worker CPU s per variant, this process's CPU s per variant:
    client and scheduler) on a LocalCluster of ``workers``."""
    ex = DaskExecutor(None, workers, processes=True, dashboard=False)
    try:
        addresses = list(ex.client.scheduler_info()["workers"])
        futures = [ex.client.submit(_warm, plan, key, workers=[a], pure=False)
                   for a, (plan, key) in zip(addresses, warm)]
        ex.client.gather(futures)
        cpu0 = time.process_time()
        wall, ok, cpu = timed(ex, tasks)
        here = (time.process_time() - cpu0) / len(tasks)
    finally:
        ex.close()
    return len(tasks) / wall, wall, ok, cpu, here


def _warm(plan, key):
    from edtest.sweep.worker import run_variant

    return run_variant(plan, key)["status"]


def _autogroup() -> str:
    """Linux's session autogroup: when on, a saturated machine gives this whole session one
    share of the CPU, however many worker processes it starts."""
    try:
        return "on" if Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1" \
            else "off"
    except OSError:
        return "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variants", type=int, default=16)
    args = parser.parse_args()
    load_before = os.getloadavg()
    print(f"load average before: {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f} "
          f"({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as tmp:
        tasks = variants(args.variants, Path(tmp))
        warm = variants(2, Path(tmp), offset=1.0)  # other plans than the timed ones

        loop = LoopExecutor()
        timed(loop, warm[:1])  # numba kernel, imports
        loop_wall, loop_ok, loop_cpu = timed(loop, tasks)
        per_loop = loop_wall / len(tasks)
        print(f"plain loop, this process: {len(tasks)} variants in {loop_wall:.2f} s "
              f"({per_loop * 1e3:.0f} ms/variant, CPU {loop_cpu * 1e3:.0f} ms/variant), "
              f"{len(tasks) / loop_wall:.3f} variants/s, {loop_ok} ok")

        rate1, wall1, ok1, cpu1, here1 = dask_rate(1, tasks, warm[:1])
        print(f"Dask LocalCluster, 1 worker: {wall1:.2f} s, {rate1:.3f} variants/s, CPU "
              f"{cpu1 * 1e3:.0f} ms/variant on the worker + {here1 * 1e3:.0f} ms here (client, "
              f"scheduler), {ok1} ok")
        rate2, wall2, ok2, cpu2, here2 = dask_rate(2, tasks, warm)
        print(f"Dask LocalCluster, 2 workers: {wall2:.2f} s, {rate2:.3f} variants/s, CPU "
              f"{cpu2 * 1e3:.0f} ms/variant on the workers + {here2 * 1e3:.0f} ms here, {ok2} ok")
    efficiency = rate2 / (2 * rate1)
    overhead = 1 / rate1 - per_loop
    cpu_overhead = cpu1 + here1 - loop_cpu
    load_after = os.getloadavg()
    print(f"parallel efficiency (rate 2 / (2 x rate 1)): {efficiency:.3f}")
    print(f"Dask overhead per variant (1 worker against the plain loop): {overhead * 1e3:.0f} ms "
          f"({100 * overhead / per_loop:.1f} % of a variant); in CPU time "
          f"{cpu_overhead * 1e3:.0f} ms ({100 * cpu_overhead / loop_cpu:.1f} %)")
    print(f"scheduler autogroup (CPU shared per session, not per process): {_autogroup()}")
    print(f"load average after: {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}")
    print(json.dumps({
        "variants": args.variants, "variants_per_s_loop": round(1 / per_loop, 4),
        "variants_per_s_1": round(rate1, 4), "variants_per_s_2": round(rate2, 4),
        "parallel_efficiency": round(efficiency, 4),
        "dask_overhead_ms_per_variant": round(overhead * 1e3, 1),
        "loop_ms_per_variant": round(per_loop * 1e3, 1),
        "cpu_ms_per_variant": [round(c * 1e3, 1) for c in (loop_cpu, cpu1, cpu2)],
        "dask_cpu_overhead_ms_per_variant": round(cpu_overhead * 1e3, 1),
        "autogroup": _autogroup(),
        "load_before": [round(x, 2) for x in load_before],
        "load_after": [round(x, 2) for x in load_after],
        "ok": [loop_ok, ok1, ok2],
    }))


if __name__ == "__main__":
    main()
