"""The shipped characterisation plan on the simulated bench: bench time against wall time, and the
measured map against the simulated EDS's own map.

Runs ``testplans/bus_eds_map.yaml`` on ``--bench sim`` (no report; the kernel compiled or loaded
from its cache first, outside the timing) and prints the bench time (what the plan takes on a real
bench), the wall time of the sequence, the points, the zone, the peak, the continuous power and
the mean and largest |measured - simulated EDS's map| at the settled points. The last line is one
JSON object.

    python benchmarks/characterisation.py
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from edtest.bench.sim import SimBench, compiled_kernel
from edtest.characterise.analysis import analyse
from edtest.characterise.run import run_characterisation
from edtest.plan import load_plan

PLAN = Path(__file__).resolve().parents[1] / "testplans" / "bus_eds_map.yaml"


def main() -> dict[str, float]:
    compiled_kernel()
    plan = load_plan(PLAN)
    t0 = time.perf_counter()
    with SimBench(plan.to_setup()) as bench:
        record = run_characterisation(plan, bench, meta=plan.meta())
    wall = time.perf_counter() - t0
    m = analyse(record).metrics
    out = {"bench_time_s": record.meta["bench_time_s"], "wall_s": wall,
           "speed_up": record.meta["bench_time_s"] / wall,
           "load_1min": os.getloadavg()[0],
           **{k: m[k].value for k in (
               "points_measured", "points_not_settled", "points_skipped",
               "high_efficiency_zone_pct", "high_efficiency_zone_motoring_pct",
               "high_efficiency_zone_generating_pct", "peak_efficiency_pct",
               "continuous_power_kw", "map_vs_declared_mean_abs_pts",
               "map_vs_declared_max_abs_pts")}}
    print(f"{PLAN.name} on the simulated bench: {out['bench_time_s']:.0f} s of bench time "
          f"({out['bench_time_s'] / 3600:.2f} h) in {wall:.2f} s wall (load {out['load_1min']:.1f})")
    print(f"  zone {out['high_efficiency_zone_pct']:.2f} %, peak {out['peak_efficiency_pct']:.2f} %,"
          f" continuous {out['continuous_power_kw']:.1f} kW; measured - simulated map: mean "
          f"{out['map_vs_declared_mean_abs_pts']:.2e}, largest "
          f"{out['map_vs_declared_max_abs_pts']:.2e} points")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
