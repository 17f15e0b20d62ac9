"""What preview control buys: speed tracking on the simulated bench, controller none vs preview.

The Table 1 bus on one CCBC cycle, with the default (nominal) plant delays of
``edtest.params.BenchDelays`` / ``DynoParams`` / ``EdsParams``: controller ``none``, then
``preview`` with its latency estimates matched to what the plant implies
(``edtest.control.preview.implied_latency_s``) and 30 % too short and too long. The tracking
error is the RMS of the measured vehicle speed minus the cycle trace at the same instant, km/h,
over the whole cycle. The last line is one JSON object.

    python benchmarks/preview.py
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from edtest.bench.sim import SimBench
from edtest.control.preview import implied_latency_s
from edtest.params import TestSetup, Termination
from edtest.record import RunRecord
from edtest.run.runner import run_test


def speed_rms_kmh(record: RunRecord) -> float:
    """RMS of measured vehicle speed minus the cycle trace, km/h."""
    err = record["meas_speed_kmh"] - record["demand_speed_kmh"]
    return float(np.sqrt(np.mean(err * err)))


def one_cycle(base: TestSetup, mode: str, speed_latency_s: float, torque_latency_s: float) -> float:
    control = replace(base.control, mode=mode, speed_latency_s=speed_latency_s,
                      torque_latency_s=torque_latency_s)
    setup = replace(base, control=control, termination=Termination(max_cycles=1))
    with SimBench(setup) as bench:
        return speed_rms_kmh(run_test(setup, bench))


def main() -> dict[str, float]:
    base = TestSetup()
    d = base.delays
    speed_l, torque_l = implied_latency_s(base.eds, base.dyno, d)
    print(f"plant: command delay {d.command_delay_s * 1e3:g} ms, measurement delay "
          f"{d.measurement_delay_s * 1e3:g} ms, jitter 0..{d.jitter_s * 1e3:g} ms per path, dyno "
          f"speed loop {base.dyno.speed_bandwidth_hz:g} Hz, EDS t90 {base.eds.torque_t90_s * 1e3:g} ms")
    print(f"implied loop latency: speed {speed_l * 1e3:.1f} ms, torque {torque_l * 1e3:.1f} ms "
          f"(controller defaults {base.control.speed_latency_s * 1e3:g} / "
          f"{base.control.torque_latency_s * 1e3:g} ms)")
    rms_none = one_cycle(base, "none", speed_l, torque_l)
    rms_matched = one_cycle(base, "preview", speed_l, torque_l)
    rms_short = one_cycle(base, "preview", 0.7 * speed_l, 0.7 * torque_l)
    rms_long = one_cycle(base, "preview", 1.3 * speed_l, 1.3 * torque_l)
    rms_mismatch = max(rms_short, rms_long)

    def red(x: float) -> float:
        return 100.0 * (1.0 - x / rms_none)

    print(f"CCBC, Table 1 bus, one cycle: speed tracking RMS (km/h of vehicle speed)")
    print(f"  none                     {rms_none:.4f}")
    print(f"  preview, matched         {rms_matched:.4f}  ({red(rms_matched):.1f} % less)")
    print(f"  preview, estimate -30 %  {rms_short:.4f}  ({red(rms_short):.1f} % less)")
    print(f"  preview, estimate +30 %  {rms_long:.4f}  ({red(rms_long):.1f} % less)")
    result = {
        "rms_kmh_none": rms_none,
        "rms_kmh_preview": rms_matched,
        "reduction_pct": red(rms_matched),
        "rms_kmh_preview_mismatch": rms_mismatch,
        "reduction_pct_mismatch": red(rms_mismatch),
        "reduction_pct_minus30": red(rms_short),
        "reduction_pct_plus30": red(rms_long),
        "speed_latency_s": speed_l,
        "torque_latency_s": torque_l,
    }
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
