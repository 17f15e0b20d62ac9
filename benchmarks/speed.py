"""Speed of the simulated closed loop, and the wall time of a whole depletion run.

All on the realistic plant (``plant.model: realistic``, the shipped plans' plant, 10 sub-steps
of 1 ms per control step), with the ideal plant's kernel speed beside it in the same run.

1. Steps per second of the whole closed loop (control step + plant step + recording) in the
   compiled kernel, over whole CCBC cycles through ``run_test`` (chunking, recording included).
2. A whole depletion run: Table 1 bus, CCBC, 10 ms steps, to 20 % SOC, ``run_test`` wall time
   (cycle load, demand, loop; the kernel already loaded) and its CPU time (the wall time
   grows when other processes share the two cores), and the cold start of the kernel (numba
   compile or cache load) measured separately, first.
3. The same loop uncompiled, in the same process: ``build_kernel(identity)`` runs the identical
   ``_sim_loop`` code as plain Python, on 20 000 steps; ``ratio_vs_python`` = compiled steps/s
   over Python steps/s, both on the same CCBC demand block.
4. The floor the realistic plant's equations set: its EDS torque ripple takes 4 libm ``cos``
   per 1 ms sub-step (two orders, the mean over the sub-step: cos at its start and its end),
   40 per control step, on the loop-carried path (rotor angle -> ripple -> torque -> shaft ->
   speed -> angle). ``cos_ns`` is one libm cos here, for small arguments and for arguments past
   glibc's fast reduction (|x| > 1.05e8 rad: the order-12 ripple's argument 48 phi once the
   rotor has turned 2.2e6 rad, the last third of a depletion run); ``cos_floor_steps_per_s`` =
   1 / (40 cos_ns): what the kernel could reach if nothing but those calls cost time.

The machine is shared: besides the wall times, ``kernel_cpu_steps_per_s`` is the kernel call's
steps per second of the thread's CPU time (the best of a few calls), and the 1-minute load
average is printed before and after.

    python benchmarks/speed.py

The last line is one JSON object.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace

import numba
import numpy as np

from edtest.bench.sim import SimBench, build_kernel, compiled_kernel
from edtest.control.system import make_control
from edtest.cycles import load_cycle
from edtest.params import REALISTIC_PLANT, Termination, TestSetup
from edtest.plant.delays import PATH_COMMAND, PATH_MEASUREMENT, jitter_units
from edtest.run.runner import demand_block, run_test
from edtest.signals import N_CHANNELS
from edtest.vehicle import compute_demand

PYTHON_STEPS = 20_000
COS_PER_STEP = 40  # 4 per sub-step (realistic_tick: ripple_mean), 10 sub-steps


@numba.njit(cache=True)
def _cos_loop(n: int, x0: float) -> float:  # pragma: no cover - timing only
    s = 0.0
    for i in range(n):
        s += np.cos(x0 + i * 1e-3)
    return s


def cos_ns(x0: float, n: int = 2_000_000) -> float:
    """One libm cos from compiled code at arguments near ``x0``, ns (thread CPU time)."""
    _cos_loop(10, x0)
    t0 = time.thread_time()
    _cos_loop(n, x0)
    return (time.thread_time() - t0) / n * 1e9


def kernel_steps_per_s(setup: TestSetup, kernel, n_steps: int) -> float:
    """Steps/s of one kernel call over ``n_steps`` of the CCBC demand (fresh bench, fresh rows)."""
    demand = compute_demand(load_cycle(setup.cycle).resample(setup.control.dt_s), setup.vehicle,
                            setup.conversion, setup.eds)
    block = demand_block(demand)
    reps = n_steps // block.shape[0] + 2
    ext = np.ascontiguousarray(np.concatenate([block] * reps))
    bench = SimBench(setup)
    control = make_control(setup)
    control.meas[:] = bench.exchange(control.prepared_command())
    out = np.zeros((n_steps, N_CHANNELS))
    u_c = jitter_units(setup.delays.seed, PATH_COMMAND, bench.tick, n_steps)
    u_m = jitter_units(setup.delays.seed, PATH_MEASUREMENT, bench.tick, n_steps)
    t0, c0 = time.perf_counter(), time.thread_time()
    steps, code = kernel(ext, n_steps, control.model, control.state, control.meas, control.cmd,
                         out, bench.model, bench.state, u_c, u_m, setup.control.dt_s)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    assert steps == n_steps and code == 0, (steps, code)
    LAST_CPU_S[0] = cpu
    return n_steps / wall


LAST_CPU_S = [0.0]  # thread CPU time of the last kernel_steps_per_s call, s


def main() -> dict[str, float]:
    load0 = os.getloadavg()[0]
    print(f"load average (1 min) at start: {load0:.2f} on {os.cpu_count()} CPUs")
    base = replace(TestSetup(), bench_plant=REALISTIC_PLANT)  # the plans' plant
    t0 = time.perf_counter()
    kernel = compiled_kernel()
    kernel_steps_per_s(base, kernel, 1000)  # compile or load from the numba cache
    cold_s = time.perf_counter() - t0
    print(f"kernel cold start (compile or cache load): {cold_s:.2f} s")

    five = replace(base, termination=Termination(max_cycles=5))
    with SimBench(five) as bench:
        rec = run_test(five, bench)
    loop_sps = rec.n_steps / rec.meta["wall_s"]
    print(f"closed loop through run_test, 5 CCBC cycles: {rec.n_steps} steps in "
          f"{rec.meta['wall_s']:.3f} s = {loop_sps:,.0f} steps/s")

    t0, c0 = time.perf_counter(), time.process_time()
    with SimBench(base) as bench:
        dep = run_test(base, bench)
    dep_wall, dep_cpu = time.perf_counter() - t0, time.process_time() - c0
    soc_stop = dep["soc"][-1]
    frac = (dep["cycle_time_s"][-1] + dep.dt_s) / dep.meta["cycle_duration_s"]
    cycles = dep.cycles_completed + (frac if dep.stop.code.name == "SOC_THRESHOLD" else 0.0)
    print(f"depletion run to {base.termination.soc_threshold:.0%} SOC: {dep.stop.message}; "
          f"{dep.n_steps} steps, {cycles:.2f} cycles ({dep.cycles_completed} whole), "
          f"SOC {soc_stop:.4f}, wall {dep_wall:.2f} s (loop {dep.meta['wall_s']:.2f} s), "
          f"CPU {dep_cpu:.2f} s")

    compiled_sps, cpu_sps = 0.0, 0.0
    for _ in range(3):
        compiled_sps = max(compiled_sps, kernel_steps_per_s(base, kernel, 131_300))
        cpu_sps = max(cpu_sps, 131_300 / LAST_CPU_S[0])
    print(f"realistic plant, one kernel call, one CCBC cycle (best of 3): {compiled_sps:,.0f} "
          f"steps/s wall, {cpu_sps:,.0f} steps/s of thread CPU time")
    ideal_sps = kernel_steps_per_s(TestSetup(), kernel, 131_300)
    print(f"the same kernel on the ideal plant (plant.model: ideal): {ideal_sps:,.0f} steps/s")
    python_sps = kernel_steps_per_s(base, build_kernel(lambda f: f), PYTHON_STEPS)
    print(f"one kernel call, one CCBC cycle: {compiled_sps:,.0f} steps/s compiled; same code "
          f"uncompiled, {PYTHON_STEPS} steps: {python_sps:,.0f} steps/s; "
          f"ratio {compiled_sps / python_sps:.0f}")
    cos_small, cos_large = cos_ns(1.0e5), cos_ns(3.0e8)
    floor_sps = 1e9 / (COS_PER_STEP * cos_small)
    print(f"libm cos here: {cos_small:.1f} ns (|x| < 1.05e8), {cos_large:.1f} ns (beyond); "
          f"{COS_PER_STEP} per step: at most {floor_sps:,.0f} steps/s if nothing else cost time")
    load1 = os.getloadavg()[0]
    print(f"load average (1 min) at end: {load1:.2f}")
    result = {
        "steps_per_s": loop_sps,
        "kernel_steps_per_s": compiled_sps,
        "python_steps_per_s": python_sps,
        "ratio_vs_python": compiled_sps / python_sps,
        "depletion_wall_s": dep_wall,
        "depletion_loop_wall_s": float(dep.meta["wall_s"]),
        "depletion_cpu_s": dep_cpu,
        "depletion_steps": dep.n_steps,
        "depletion_cycles": cycles,
        "depletion_whole_cycles": dep.cycles_completed,
        "kernel_cold_start_s": cold_s,
        "plant_model": base.bench_plant.model,
        "ideal_kernel_steps_per_s": ideal_sps,
        "kernel_cpu_steps_per_s": cpu_sps,
        "cos_ns": cos_small,
        "cos_large_arg_ns": cos_large,
        "cos_floor_steps_per_s": floor_sps,
        "load_avg_1min_start": load0,
        "load_avg_1min": load1,
    }
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
