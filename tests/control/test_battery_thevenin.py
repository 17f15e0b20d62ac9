"""The Thevenin battery model in the control step: RC overpotentials, R0, pack temperature."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from edtest.control.preview import N_DEMAND
from edtest.control.system import CS, control_step, make_control
from edtest.errors import ModelError
from edtest.params import PackThermal, TestSetup, TheveninParams
from edtest.plant.battery import ocv_v
from edtest.signals import N_CHANNELS
from edtest.vectors import (
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
)

REPO = Path(__file__).resolve().parents[2]
R0, R1, TAU1, R2, TAU2 = 0.05, 0.02, 5.0, 0.03, 60.0


def thevenin_setup(thermal: PackThermal | None = None, r_ohm=(R1, R2), r0=R0) -> TestSetup:
    th = TheveninParams(soc=(0.0, 1.0), temp_c=(25.0,), r0_ohm=((r0,), (r0,)),
                        r_ohm=(tuple(r_ohm), tuple(r_ohm)), tau_s=((TAU1, TAU2), (TAU1, TAU2)),
                        thermal=thermal)
    base = TestSetup()
    return replace(base, battery=replace(base.battery, model="thevenin", thevenin=th))


def hold_current(setup: TestSetup, current_a: float, steps: int):
    control = make_control(setup)
    demand = np.zeros((steps + 10, N_DEMAND))
    row = np.zeros(N_CHANNELS)
    control.meas[MEAS_DC_VOLTAGE_V] = 600.0
    control.meas[MEAS_DC_CURRENT_A] = current_a
    for k in range(steps):
        assert control_step(k, demand, control.model, control.state, control.meas, control.cmd, row) == 0
    return control


def test_rc_overpotentials_follow_a_current_step():
    """After t at a constant 200 A: U_set = OCV - sum R_i I (1 - exp(-t / tau_i)), R = R0."""
    setup = thevenin_setup()
    control = hold_current(setup, 200.0, 1000)  # 10 s
    t = 1000 * setup.control.dt_s
    expected_rc = 200.0 * (R1 * (1 - math.exp(-t / TAU1)) + R2 * (1 - math.exp(-t / TAU2)))
    b = setup.battery
    ocv = ocv_v(control.soc, np.asarray(b.ocv_soc), np.asarray(b.ocv_v))
    assert control.cmd[CMD_BAT_RESISTANCE_OHM] == R0
    assert control.cmd[CMD_BAT_VOLTAGE_V] == pytest.approx(ocv - expected_rc, abs=1e-9)
    assert expected_rc == pytest.approx(4.38, abs=0.01)  # a real sag, not a rounding


def test_rint_model_sends_ocv_and_r():
    control = hold_current(TestSetup(), 200.0, 1000)
    b = TestSetup().battery
    assert control.cmd[CMD_BAT_RESISTANCE_OHM] == b.resistance_ohm
    assert control.cmd[CMD_BAT_VOLTAGE_V] == ocv_v(control.soc, np.asarray(b.ocv_soc), np.asarray(b.ocv_v))


def test_pack_temperature_rises_with_the_losses():
    """No RC pairs' losses (R_i = 0): heat I^2 R0 = 2 kW; T follows the first-order response."""
    thermal = PackThermal(heat_capacity_j_per_k=2.0e5, thermal_resistance_k_per_w=0.01,
                          ambient_temp_c=25.0, initial_temp_c=30.0)
    setup = thevenin_setup(thermal, r_ohm=(0.0, 0.0))
    control = hold_current(setup, 200.0, 10_000)  # 100 s
    tau = 0.01 * 2.0e5
    target = 25.0 + 200.0 ** 2 * R0 * 0.01
    expected = target + (30.0 - target) * math.exp(-100.0 / tau)
    assert control.state[CS.PACK_TEMP_C] == pytest.approx(expected, rel=1e-9)
    assert control.state[CS.PACK_TEMP_C] > 30.0


def test_thevenin_without_tables_is_a_model_error():
    base = TestSetup()
    with pytest.raises(ModelError, match="Thevenin tables"):
        make_control(replace(base, battery=replace(base.battery, model="thevenin")))


def test_plan_selects_the_model(tmp_path):
    plan = yaml.safe_load((REPO / "testplans" / "ccbc_bus_quick.yaml").read_text())
    plan["vehicle"] = str(REPO / "testplans" / plan["vehicle"])
    battery = plan.setdefault("battery", {})
    battery.update(model="thevenin", thevenin={
        "soc_pct": [0, 100], "temp_c": [25], "r0_ohm": [[0.05], [0.04]],
        "r_ohm": [[0.02, 0.03], [0.02, 0.03]], "tau_s": [[5, 60], [5, 60]],
        "thermal": {"heat_capacity_j_per_k": 2.0e5, "thermal_resistance_k_per_w": 0.01,
                    "ambient_temp_c": 25, "initial_temp_c": 25}})
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(plan))
    from edtest.plan import load_plan

    setup = load_plan(path).to_setup()
    assert setup.battery.model == "thevenin" and setup.battery.thevenin.pairs == 2
    assert setup.battery.thevenin.soc == (0.0, 1.0)
    battery["model"] = "nosuch"
    path.write_text(yaml.safe_dump(plan))
    from edtest.errors import PlanError

    with pytest.raises(PlanError, match="battery model 'nosuch' is not installed"):
        load_plan(path)


def drive(setup: TestSetup, bench_kind: str, steps: int = 3000) -> np.ndarray:
    """``steps`` of CCBC from 15 s on, through ``run_block`` on the sim or the virtual CAN bench."""
    from edtest.bench.factory import open_bench
    from edtest.cycles import load_cycle
    from edtest.run.block import run_block
    from edtest.run.runner import demand_block
    from edtest.vehicle import compute_demand

    d = compute_demand(load_cycle("CCBC").resample(setup.control.dt_s), setup.vehicle,
                       setup.conversion, setup.eds)
    block = np.ascontiguousarray(demand_block(d)[1500:1500 + steps + 20])
    control = make_control(setup)
    out = np.zeros((steps, N_CHANNELS))
    with open_bench(bench_kind, setup) as bench:
        control.meas[:] = bench.exchange(control.prepared_command())
        assert run_block(bench, block, steps, control, out) == (steps, 0)
    return out


@pytest.mark.slow
def test_the_can_bench_command_path_runs_the_same_model():
    """The battery simulator's set-point carries the RC overpotentials on the CAN bench as in sim.

    R0 = the R_int model's R, so the difference is the RC pairs' sag alone. Measured DC voltage,
    R_int minus Thevenin, where the pack is loaded: the same sag on both benches (the CAN bench
    quantises set-points and feedback and the bus adds no delay of its own in lock-step: within
    10 % of the effect).
    """
    from edtest.signals import COL_DC_CURRENT_A, COL_DC_VOLTAGE_V

    th = thevenin_setup(r0=TestSetup().battery.resistance_ohm)
    effect = {}
    for kind in ("sim", "virtual"):
        a, b = drive(th, kind), drive(TestSetup(), kind)
        loaded = b[:, COL_DC_CURRENT_A] > 40.0
        assert loaded.sum() > 300
        effect[kind] = float(np.mean(b[loaded, COL_DC_VOLTAGE_V] - a[loaded, COL_DC_VOLTAGE_V]))
    assert effect["sim"] > 0.5  # volts of RC sag
    assert effect["virtual"] == pytest.approx(effect["sim"], rel=0.10)
