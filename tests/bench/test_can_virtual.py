"""Whole runs on ``--bench virtual``: the quick CCBC plan as on ``sim``, and an abort kept as such.

The quick plan (the latency identification, the torque step and one CCBC cycle: 162 k bench
steps) passes every frame through python-can's virtual interface in lock-step: about 80 s on this
machine, about 2,000 steps and 20,000 frames a second (``python benchmarks/virtual_lockstep.py``;
the CAN libraries' per-frame cost, 10 frames a step), against under a second on ``sim``.
"""

from __future__ import annotations

import math
from pathlib import Path

import can
import pytest

from edtest.bench.factory import open_bench, open_virtual_bench
from edtest.checks.registry import run_checks
from edtest.bench.emulator_io import Injection
from edtest.metrics.core import compute_metrics
from edtest.params import TestSetup, Termination
from edtest.plan import load_plan
from edtest.record import StopCode
from edtest.run.runner import run_test

QUICK_PLAN = Path(__file__).resolve().parents[2] / "testplans" / "ccbc_bus_quick.yaml"

# Stated tolerances, virtual against sim. The two run the same plant with the same delays and
# jitter draws; the virtual bench quantises every command and measurement to the DBC resolution
# (0.1 rpm, 0.1 N*m, 0.1 V, 0.1 A, 0.1 mOhm, 0.1 degC), which the closed loop carries on. So peaks
# may differ by about one resolution step, integrals (energy, SOC, distance) by 1e-4 relative.
ABS_TOL = {"km/h": 0.002, "%": 0.01, "degC": 0.1, "A": 0.2, "V": 0.1, "kW": 0.1, "N*m": 0.5,
           "rpm": 0.2, "ms": 0.5}
REL_TOL = 1e-4
# A peak-to-peak is the difference of two extremes, each within the per-sample tolerance of its
# unit: twice that.
PEAK_TO_PEAK = {"torque_fluctuation_pp_nm"}
# Extremes of the measured torque: the realistic plant's flange torque carries the shaft's
# torsional mode (39.5 Hz, 5 % damping) sampled every 10 ms; a command quantised to the DBC
# resolution shifts where the samples fall on it, so the two benches' extremes may differ by the
# flange's accuracy (class 0.05 of its 5 kN*m range: 2.5 N*m, testplans/ccbc_bus_quick.yaml),
# and the peak mechanical power by the same share of the peak torque.
FLANGE_ACCURACY_NM = 0.0005 * 5000.0
TORQUE_EXTREMES = {"max_torque_nm", "min_torque_nm", "torque_fluctuation_pp_nm"}


def _tolerance(name: str, unit: str, value: float, metrics: dict) -> float:
    tol = max(ABS_TOL.get(unit, 0.0), REL_TOL * abs(value))
    if name.startswith("identified_"):  # a latency (and its uncertainty) within its uncertainty
        path = name.split("_")[1]
        tol = max(tol, metrics[f"identified_{path}_latency_uncertainty_s"].value)
    if name in TORQUE_EXTREMES:
        tol = max(tol, FLANGE_ACCURACY_NM)
    if name == "peak_mech_power_kw":
        tol = max(tol, FLANGE_ACCURACY_NM / abs(metrics["max_torque_nm"].value) * abs(value))
    return tol * (2 if name in PEAK_TO_PEAK else 1)


@pytest.fixture(scope="module")
def quick_runs(tmp_path_factory: pytest.TempPathFactory) -> dict:
    plan = load_plan(QUICK_PLAN)
    setup = plan.to_setup()
    log_dir = tmp_path_factory.mktemp("can")
    runs = {}
    for spec in ("sim", "virtual"):
        with open_bench(spec, setup, log_dir=log_dir) as bench:
            record = run_test(setup, bench)
        metrics = compute_metrics(record)
        runs[spec] = (record, metrics, run_checks(plan.checks, record, metrics))
    return runs


@pytest.mark.slow
def test_quick_plan_on_virtual_gives_the_verdicts_of_sim(quick_runs: dict) -> None:
    (sim, _, sim_checks), (virt, _, virt_checks) = quick_runs["sim"], quick_runs["virtual"]
    assert sim.stop.code is virt.stop.code is StopCode.MAX_CYCLES
    assert sim.n_steps == virt.n_steps == 131_300
    assert [(c.name, c.passed) for c in virt_checks] == [(c.name, c.passed) for c in sim_checks]
    assert all(c.passed for c in virt_checks)


@pytest.mark.slow
def test_quick_plan_metrics_agree_within_the_stated_tolerances(quick_runs: dict) -> None:
    sim_m, virt_m = quick_runs["sim"][1], quick_runs["virtual"][1]
    assert set(sim_m) == set(virt_m)
    compared = 0
    for name, metric in sim_m.items():
        a, b = metric.value, virt_m[name].value
        if not isinstance(a, (int, float)) or isinstance(a, bool) or math.isnan(a):
            continue
        tol = _tolerance(name, metric.unit, a, sim_m)
        assert abs(b - a) <= tol, f"{name}: sim {a:.6g}, virtual {b:.6g} {metric.unit} (tolerance {tol:.3g})"
        compared += 1
    assert compared >= 40
    for name in ("dc_energy_net_kwh", "consumption_kwh_per_100km", "torque_t90_ms", "speed_rms_kmh"):
        assert name in sim_m


@pytest.mark.slow
def test_quick_plan_virtual_record_keeps_its_can_traffic(quick_runs: dict) -> None:
    record = quick_runs["virtual"][0]
    assert record.meta["bench_kind"] == "virtual"
    extras = record.extras
    log = Path(extras["can_log"])
    assert log.suffix == ".blf" and log.is_file()
    frames = can.BLFReader(log)
    first = next(iter(frames))
    assert first.arbitration_id == 0x080 and not first.is_rx  # EStop (clear) of the first step
    # each control step: 5 commands out (EStop, DynoCmd, EdsCmd, BsimCmd, BsimLimits), 5 back
    steps = extras["can_frames"]["tx"] // 5
    assert extras["can_frames"]["rx"] == 5 * steps and steps >= record.n_steps
    assert extras["bench_mode"] == "lock-step" and "loop_lateness_s" not in extras


@pytest.mark.slow
def test_a_fault_mid_run_aborts_keeps_the_rows_and_says_why(tmp_path: Path) -> None:
    setup = TestSetup(termination=Termination(max_cycles=1))
    bench = open_virtual_bench(setup, log_dir=tmp_path,
                               injections=[Injection("freeze_counter", 20.0, "EdsFb")])
    with bench:
        record = run_test(setup, bench)
    assert record.stop.code is StopCode.ALIVE_COUNTER and record.stop.aborted
    assert record.stop.message.startswith("alive counter stopped or jumped: fault bits 0x10 at t = ")
    assert "alive counter of EdsFb (0x210) stopped at" in record.stop.message
    # one exchange prepares the bench, so the emulator is a tick ahead: the repeated counter of
    # its t = 20.01 s comes back with step 1999, and step 2000 (t = 20.00 s) sees it and stops
    assert record.n_steps == 2001 and record.stop.time_s == pytest.approx(20.0)
    frames = record.extras["last_frames"]
    sent = [f for f in frames if f["dir"] == "tx" and f["name"] == "EdsCmd"]
    assert sent[-1]["signals"]["EdsCmd_TorqueSetpoint"] == 0.0  # the safe stop's frames
    assert sent[-1]["signals"]["EdsCmd_Mode"] == "Standby"
    assert record.extras["bench_fault"]["code"] == "ALIVE_COUNTER"
    assert Path(record.extras["can_log"]).parent == tmp_path
