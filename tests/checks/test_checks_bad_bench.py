"""A badly tuned bench fails the checks it should, for the right reason (realistic plant).

On the ideal plant (today's ``plant.model: ideal``) a dyno has no PI gains to mistune and an EDS
no ripple, so these faults cannot even be expressed there; the last test shows that the ideal
plant passes the ripple case that fails on the realistic one.
"""

from dataclasses import replace
from pathlib import Path

import pytest

from edtest.bench.sim import SimBench
from edtest.checks.registry import run_checks
from edtest.metrics.core import compute_metrics
from edtest.plan.loader import load_plan
from edtest.run.runner import run_test

PLANS = Path(__file__).resolve().parents[2] / "testplans"


@pytest.fixture(scope="module")
def quick():
    return load_plan(PLANS / "ccbc_bus_quick.yaml")


def verdicts(plan, setup):
    with SimBench(setup) as bench:
        record = run_test(setup, bench)
    results = run_checks(plan, record, compute_metrics(record))
    return {r.name: r for r in results}, record


def with_plant(setup, **parts):
    bp = setup.bench_plant
    return replace(setup, bench_plant=replace(bp, **{k: replace(getattr(bp, k), **v)
                                                      for k, v in parts.items()}))


@pytest.mark.slow
def test_the_shipped_bench_passes_the_checks_a_bad_one_fails(quick):
    res, record = verdicts(quick, quick.to_setup())
    for name in ("cycle_following", "drive_quality", "torque_fluctuation", "demand_fulfilment"):
        assert res[name].passed, res[name].message
    assert record.extras["latency_identification"]["speed"]["latency_s"] > 0.0


@pytest.mark.slow
def test_slow_dyno_speed_loop_fails_cycle_following(quick):
    # PI gains for a 0.2 Hz crossover instead of 4 Hz: a dyno drive left at commissioning gains
    setup = with_plant(quick.to_setup(), drive={"speed_kp_nm_per_radps": 3.14,
                                                "speed_ki_nm_per_rad": 1.0})
    res, _ = verdicts(quick, setup)
    assert not res["cycle_following"].passed, res["cycle_following"].message
    assert res["cycle_following"].details["longest_excursion_s"] > 1.0


@pytest.mark.slow
def test_wrong_latency_fails_drive_quality(quick):
    # a latency estimate of 1 s where the bench has ~0.05 s (another bench's figure, a wrong
    # unit): the speed runs a second ahead of the trace. J2951's ER/DR/EER/ASCR/IWR do not see a
    # time shift; its RMS speed error does (limit 0.8 km/h in the plan).
    base = quick.to_setup()
    setup = replace(base, torque_step=None,
                    control=replace(base.control, latency="given", speed_latency_s=1.0,
                                    torque_latency_s=1.0))
    res, _ = verdicts(quick, setup)
    assert not res["drive_quality"].passed, res["drive_quality"].message
    assert "RMSSE" in res["drive_quality"].message


@pytest.mark.slow
def test_ripply_eds_fails_torque_fluctuation(quick):
    # a current-sensor offset: ripple at the 1st electrical order, 25 % of the torque
    setup = with_plant(quick.to_setup(), eds={"ripple_a_order": 1.0, "ripple_a_pct": 25.0})
    res, _ = verdicts(quick, replace(setup, torque_step=None))
    assert not res["torque_fluctuation"].passed, res["torque_fluctuation"].message
    ideal = replace(setup, bench_plant=replace(setup.bench_plant, model="ideal"))
    res_ideal, _ = verdicts(quick, ideal)
    assert res_ideal["torque_fluctuation"].passed  # today's plant cannot show it


@pytest.mark.slow
def test_an_eds_too_small_for_the_truck_fails_demand_fulfilment():
    plan = load_plan(PLANS / "cwtvc_truck.yaml")
    base = plan.to_setup()
    # 49 t on C-WTVC with 400 kW (the case): the EDS runs into its envelope
    setup = replace(base, vehicle=replace(base.vehicle, curb_mass_kg=15_000.0,
                                          payload_kg=34_000.0),
                    eds=replace(base.eds, max_power_w=400_000.0),
                    termination=replace(base.termination, max_cycles=1))
    res, _ = verdicts(plan, setup)
    f = res["demand_fulfilment"]
    assert not f.passed, f.message
    assert f.details["torque_limited_s"] > 5.0
