"""``edtest identify PLAN --bench B``: identify the bench's latencies and print the plan lines."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TextIO

from edtest.control.identify import yaml_lines


def identify_command(plan_path: Path, bench_spec: str, *, profile: Path | None = None,
                     realtime: bool | None = None, system: str | None = None,
                     out: TextIO | None = None) -> int:
    """Run the identification alone on the bench and print the YAML lines; the exit code.

    Returns 0, or 1 when a limit stopped the excitation (the reason is printed). Bad input
    raises ``InputError`` (the CLI's exit 4).
    """
    from edtest.bench.factory import open_bench
    from edtest.plan.loader import load_plan
    from edtest.run.identify import identify_latency

    out = out or sys.stdout
    plan = load_plan(plan_path)
    setup = plan.to_setup(system)
    with open_bench(bench_spec, setup, profile=profile, realtime=realtime) as bench:
        ident, stop, _ = identify_latency(setup, bench)
    if ident is None:
        print(f"edtest identify: {stop.message if stop else 'stopped'}", file=out)
        return 1
    print(f"# {plan_path} on bench {bench_spec}: {ident.excitation_s:g} s of "
          f"{setup.cycle} without preview ({ident.method})", file=out)
    for name, fit in (("speed", ident.speed), ("torque", ident.torque)):
        unc = "n/a" if math.isnan(fit.uncertainty_s) else f"{fit.uncertainty_s * 1e3:.2f} ms"
        print(f"#   {name}: delay behind the sampled command {fit.delay_s * 1e3:.2f} ms, latency "
              f"{fit.latency_s * 1e3:.2f} ms +/- {unc}, gain {fit.gain:.4f}, residual "
              f"{fit.residual_rms:.3g}, {len(fit.segment_delays_s)} segments", file=out)
    for line in yaml_lines(ident.speed, ident.torque):
        print(line, file=out)
    print("  latency: given              # instead of 'identify'", file=out)
    return 0
