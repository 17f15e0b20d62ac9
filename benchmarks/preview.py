"""What preview control buys on the realistic simulated bench, with the latency it measured itself.

The CCBC bus plan (``testplans/ccbc_bus.yaml``: the realistic plant, ``plant.model: realistic``)
on one CCBC cycle:

1. identify the speed and torque latencies on the bench (``edtest.run.identify``: the cycle's
   first 300 s without preview, least-squares delay fit, with its uncertainty);
2. drive one cycle with controller ``none``;
3. drive one cycle with ``preview`` at the identified latencies, and at estimates 30 % below and
   30 % above them (a lab whose estimate is that far off);
4. drive one cycle with the speed latency 10 % below and 10 % above the identified one (the torque
   latency as identified): is the identified one where the speed error is least?
5. drive one cycle with the speed command advanced by its identified latency and the torque
   command not advanced (torque latency 0), to show what the torque lead costs the speed;
6. on the realistic plant, drive the none and preview cycles again with a quiet speed sensor (no
   noise, a 2^20-pulse encoder) and nothing else changed (the noise generator draws the same
   numbers): what the controller achieves on the shaft, against what the plan's sensor lets the
   tracking error show. The measured speed reaches the shaft only through the controller's speed
   feedback term (``control.speed_feedback_gain``; the dynamometer's loop runs on its own shaft
   speed), so the shaft moves almost as before (speed commands within 0.6 rpm) and the difference
   of the two measured speeds is, but for that, the speed sensor's own error
   (``speed_sensor_rms_kmh``), which no controller removes from the measured tracking error.

The tracking error is the RMS of the measured vehicle speed minus the cycle trace at the same
instant, km/h, over the whole cycle; the torque tracking error the RMS of the measured torque
minus the torque demand at the same instant, N*m (the torque lead is for it). For comparison
the same is done on the ideal plant (``plant.model: ideal``) in the same run. Each run starts
on a fresh bench. The last line is one JSON object.

    python benchmarks/preview.py
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from edtest.bench.sim import SimBench
from edtest.params import Termination, TestSetup
from edtest.plan.loader import load_plan
from edtest.record import RunRecord
from edtest.run.identify import identify_latency
from edtest.run.runner import run_test

PLAN = Path(__file__).resolve().parent.parent / "testplans" / "ccbc_bus.yaml"


def speed_rms_kmh(record: RunRecord) -> float:
    """RMS of measured vehicle speed minus the cycle trace, km/h."""
    err = record["meas_speed_kmh"] - record["demand_speed_kmh"]
    return float(np.sqrt(np.mean(err * err)))


def torque_rms_nm(record: RunRecord) -> float:
    """RMS of the measured torque minus the torque demand, N*m."""
    err = record["meas_torque_nm"] - record["demand_torque_nm"]
    return float(np.sqrt(np.mean(err * err)))


def cycle_record(base: TestSetup, mode: str, speed_latency_s: float,
                 torque_latency_s: float) -> RunRecord:
    """One CCBC cycle with controller ``mode`` at the given latency estimates, fresh bench."""
    control = replace(base.control, mode=mode, latency="given", speed_latency_s=speed_latency_s,
                      torque_latency_s=torque_latency_s)
    setup = replace(base, control=control, termination=Termination(max_cycles=1), torque_step=None)
    with SimBench(setup) as bench:
        return run_test(setup, bench)


def one_cycle(base: TestSetup, mode: str, speed_latency_s: float, torque_latency_s: float) -> float:
    """Speed tracking RMS of :func:`cycle_record`, km/h."""
    return speed_rms_kmh(cycle_record(base, mode, speed_latency_s, torque_latency_s))


def figures(base: TestSetup) -> dict[str, float]:
    with SimBench(base) as bench:
        ident, stop, _ = identify_latency(base, bench)
    assert ident is not None, stop
    ls, lt = ident.speed.latency_s, ident.torque.latency_s
    none, identified = cycle_record(base, "none", ls, lt), cycle_record(base, "preview", ls, lt)
    rms_none, rms_id = speed_rms_kmh(none), speed_rms_kmh(identified)
    tq_none, tq_id = torque_rms_nm(none), torque_rms_nm(identified)
    identified_speed_kmh = identified["meas_speed_kmh"].copy()
    del none, identified
    rms_no_torque_lead = one_cycle(base, "preview", ls, 0.0)
    rms_speed_short = one_cycle(base, "preview", 0.9 * ls, lt)
    rms_speed_long = one_cycle(base, "preview", 1.1 * ls, lt)
    rms_short = one_cycle(base, "preview", 0.7 * ls, 0.7 * lt)
    rms_long = one_cycle(base, "preview", 1.3 * ls, 1.3 * lt)

    def red(x: float) -> float:
        return 100.0 * (1.0 - x / rms_none)

    quiet = quiet_sensor_figures(base, ls, lt, identified_speed_kmh) if base.bench_plant.model == \
        "realistic" else {}

    print(f"plant {base.bench_plant.model}: identified latency speed {ls * 1e3:.1f} +/- "
          f"{ident.speed.uncertainty_s * 1e3:.1f} ms, torque {lt * 1e3:.1f} +/- "
          f"{ident.torque.uncertainty_s * 1e3:.1f} ms")
    print("  speed tracking RMS over one CCBC cycle (km/h of vehicle speed)")
    print(f"    none                           {rms_none:.4f}")
    print(f"    preview, identified latency    {rms_id:.4f}  ({red(rms_id):.1f} % less)")
    print(f"    preview, estimate -30 %        {rms_short:.4f}  ({red(rms_short):.1f} % less)")
    print(f"    preview, estimate +30 %        {rms_long:.4f}  ({red(rms_long):.1f} % less)")
    print(f"    preview, speed latency -10 %   {rms_speed_short:.4f}  ({red(rms_speed_short):.1f} % less)")
    print(f"    preview, speed latency +10 %   {rms_speed_long:.4f}  ({red(rms_speed_long):.1f} % less)")
    print(f"    preview, torque not advanced   {rms_no_torque_lead:.4f}  "
          f"({red(rms_no_torque_lead):.1f} % less)")
    print(f"  torque tracking RMS (N*m): none {tq_none:.2f}, preview {tq_id:.2f} "
          f"({100.0 * (1.0 - tq_id / tq_none):.1f} % less)")
    if quiet:
        print(f"  the speed sensor's own error (encoder steps and noise): RMS "
              f"{quiet['speed_sensor_rms_kmh']:.4f} km/h; with a quiet speed sensor: none "
              f"{quiet['rms_none_quiet_sensor_kmh']:.4f}, preview "
              f"{quiet['rms_preview_quiet_sensor_kmh']:.4f} km/h "
              f"({quiet['reduction_identified_quiet_sensor_pct']:.1f} % less)")
    return {**quiet,
        "rms_none_kmh": rms_none,
        "rms_preview_identified_kmh": rms_id,
        "rms_preview_minus30_kmh": rms_short,
        "rms_preview_plus30_kmh": rms_long,
        "reduction_identified_pct": red(rms_id),
        "reduction_minus30_pct": red(rms_short),
        "reduction_plus30_pct": red(rms_long),
        "reduction_speed_minus10_pct": red(rms_speed_short),
        "reduction_speed_plus10_pct": red(rms_speed_long),
        "rms_preview_no_torque_lead_kmh": rms_no_torque_lead,
        "reduction_no_torque_lead_pct": red(rms_no_torque_lead),
        "torque_rms_none_nm": tq_none,
        "torque_rms_preview_identified_nm": tq_id,
        "torque_reduction_identified_pct": 100.0 * (1.0 - tq_id / tq_none),
        "identified_speed_latency_s": ls,
        "identified_torque_latency_s": lt,
        "identified_speed_latency_uncertainty_s": ident.speed.uncertainty_s,
        "identified_torque_latency_uncertainty_s": ident.torque.uncertainty_s,
    }


def quiet_sensor_figures(base: TestSetup, ls: float, lt: float,
                         measured_kmh: np.ndarray) -> dict[str, float]:
    """Step 6 of the module docstring: the none and preview cycles with a quiet speed sensor;
    ``measured_kmh`` is the preview cycle's measured speed with the plan's sensor."""
    sensors = replace(base.bench_plant.sensors, speed_noise_rpm=0.0, encoder_ppr=1 << 20)
    quiet = replace(base, bench_plant=replace(base.bench_plant, sensors=sensors))
    none, preview = cycle_record(quiet, "none", ls, lt), cycle_record(quiet, "preview", ls, lt)
    rms_none, rms_preview = speed_rms_kmh(none), speed_rms_kmh(preview)
    sensor = measured_kmh - preview["meas_speed_kmh"]
    return {
        "speed_sensor_rms_kmh": float(np.sqrt(np.mean(sensor * sensor))),
        "rms_none_quiet_sensor_kmh": rms_none,
        "rms_preview_quiet_sensor_kmh": rms_preview,
        "reduction_identified_quiet_sensor_pct": 100.0 * (1.0 - rms_preview / rms_none),
    }


def main() -> dict[str, float]:
    base = load_plan(PLAN).to_setup()
    ideal = figures(replace(base, bench_plant=replace(base.bench_plant, model="ideal")))
    result: dict[str, float | str] = {"plant_model": base.bench_plant.model}
    result.update(figures(base))
    result.update({f"ideal_{k}": v for k, v in ideal.items()})
    result["load_avg_1min"] = os.getloadavg()[0]
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
