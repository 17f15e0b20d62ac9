"""Table 2 efficiencies on a driven cycle agree with the EDS's own map (issue 10).

The ideal plant's EDS converts power exactly as its efficiency map says (at the torque on its
shaft side: the flange's plus J alpha of the rotor), so the bench figure of each operating
region can be compared with the map evaluated at the same samples. The flange alone misreads
the transients (regeneration over-read by 1.5 points); with the rotor's kinetic energy taken
out the two agree within 0.1 points.

The run starts at 90 % SOC: above 95 % the pack's charge taper derates regeneration, and a
derated EDS converts at the efficiency of the torque it was asked for, not of the one it delivers
(the map at the measured torque is then not the truth).
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from edtest.bench.sim import SimBench
from edtest.constants import rpm_to_radps
from edtest.metrics.efficiency import region_efficiency, region_efficiency_of
from edtest.plan.loader import load_plan
from edtest.plant.eds import dc_power_w, map_arrays, map_efficiency
from edtest.run.runner import run_test

PLANS = Path(__file__).resolve().parents[2] / "testplans"
REGIONS = {  # the CCBC plan's Table 2 regions
    "low_speed_high_torque": ((100.0, 950.0), (1000.0, 2500.0)),
    "medium_speed_medium_torque": ((1000.0, 1600.0), (400.0, 1000.0)),
    "regenerative_braking": ((300.0, 2400.0), (-2000.0, -100.0)),
}


@pytest.fixture(scope="module")
def ideal_record():
    setup = load_plan(PLANS / "ccbc_bus_quick.yaml").to_setup()
    setup = replace(setup, bench_plant=replace(setup.bench_plant, model="ideal"),
                    battery=replace(setup.battery, initial_soc=0.9))
    with SimBench(setup) as bench:
        return run_test(setup, bench)


def map_truth_pct(record, speed_range, torque_range) -> float:
    """The map's efficiency over the region's samples, at the rotor's shaft-side torque."""
    n = np.asarray(record["meas_speed_rpm"], dtype=float)
    t = np.asarray(record["meas_torque_nm"], dtype=float)
    w = rpm_to_radps(n)
    t_shaft = t + record.setup.eds.rotor_inertia_kgm2 * np.gradient(w, record.dt_s)
    inside = ((n >= speed_range[0]) & (n <= speed_range[1])
              & (t >= torque_range[0]) & (t <= torque_range[1]))
    grid = map_arrays(record.setup.eds)
    mech = t_shaft[inside] * w[inside]
    dc = np.array([dc_power_w(p, map_efficiency(s, q, *grid))
                   for p, s, q in zip(mech, n[inside], t_shaft[inside], strict=True)])
    ratio = mech.sum() / dc.sum() if torque_range[0] >= 0.0 else dc.sum() / mech.sum()
    return 100.0 * float(ratio)


@pytest.mark.slow
@pytest.mark.parametrize("region", sorted(REGIONS))
def test_region_efficiency_is_the_maps(ideal_record, region):
    speed_range, torque_range = REGIONS[region]
    truth = map_truth_pct(ideal_record, speed_range, torque_range)
    bench = region_efficiency_of(ideal_record, speed_range, torque_range)
    assert bench.efficiency_pct == pytest.approx(truth, abs=0.1)


@pytest.mark.slow
def test_the_flange_alone_over_reads_regeneration(ideal_record):
    speed_range, torque_range = REGIONS["regenerative_braking"]
    r = ideal_record
    flange = region_efficiency(np.asarray(r["meas_speed_rpm"]), np.asarray(r["meas_torque_nm"]),
                               np.asarray(r["dc_power_w"]), r.dt_s, speed_range, torque_range)
    assert flange.efficiency_pct - map_truth_pct(r, speed_range, torque_range) > 1.0
