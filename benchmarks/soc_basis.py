"""Range of the CCBC bus (testplans/ccbc_bus.yaml, sim bench) on each battery.soc_basis.

    python benchmarks/soc_basis.py

Prints one line per basis, the last line one JSON object: range_km and cycles per basis and
internal_vs_terminal_pct (how much shorter the range is when the pack's I^2 R loss counts).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from edtest.bench.sim import SimBench
from edtest.plan import load_plan
from edtest.run.runner import run_test, summary

PLAN = Path(__file__).resolve().parents[1] / "testplans" / "ccbc_bus.yaml"


def main() -> None:
    base = load_plan(PLAN).to_setup()
    out: dict[str, object] = {}
    ranges: dict[str, float] = {}
    for basis in ("terminal", "internal", "coulomb"):
        setup = dataclasses.replace(base, battery=dataclasses.replace(base.battery, soc_basis=basis))
        with SimBench(setup) as bench:
            record = run_test(setup, bench)
        s = summary(record)
        ranges[basis] = s["trace_km"]
        out[basis] = {"range_km": round(s["trace_km"], 2), "cycles": round(s["cycles"], 3)}
        print(basis, out[basis], flush=True)
    out["internal_vs_terminal_pct"] = round(100.0 * (ranges["internal"] / ranges["terminal"] - 1.0), 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
