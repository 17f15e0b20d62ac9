"""battery.soc_basis: what one unit of SOC counts (terminal energy, cell energy, charge)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from edtest.bench.sim import SimBench
from edtest.errors import ModelError
from edtest.plan import load_plan
from edtest.plant.battery import (
    SOC_BASIS_COULOMB,
    SOC_BASIS_INTERNAL,
    SOC_BASIS_TERMINAL,
    charge_capacity_as,
    soc_step_basis,
)
from edtest.run.runner import run_test

REPO = Path(__file__).resolve().parents[2]
E_J = 200e3 * 3600.0  # 200 kWh


def test_one_step_on_each_basis() -> None:
    # 600 V at the terminals, 620 V open-circuit, 300 A for 1 s (discharge)
    args = (600.0, 620.0, 300.0, 1.0, E_J, 1.2e6)
    terminal = soc_step_basis(0.8, SOC_BASIS_TERMINAL, *args)
    internal = soc_step_basis(0.8, SOC_BASIS_INTERNAL, *args)
    coulomb = soc_step_basis(0.8, SOC_BASIS_COULOMB, *args)
    assert 0.8 - terminal == pytest.approx(600.0 * 300.0 / E_J, rel=1e-12)
    assert 0.8 - internal == pytest.approx(620.0 * 300.0 / E_J, rel=1e-12)
    assert 0.8 - coulomb == pytest.approx(300.0 / 1.2e6, rel=1e-12)
    # the cells gave OCV*I, of which R*I^2 = (620 - 600) * 300 W heated the pack
    assert (terminal - internal) * E_J == pytest.approx(20.0 * 300.0, rel=1e-9)
    # a charge raises every basis
    assert soc_step_basis(0.5, SOC_BASIS_INTERNAL, 640.0, 620.0, -100.0, 1.0, E_J, 1.2e6) > 0.5


def test_the_charge_capacity_is_the_energy_over_the_mean_ocv() -> None:
    q = charge_capacity_as(E_J, np.array([0.0, 1.0]), np.array([500.0, 700.0]))
    assert q == pytest.approx(E_J / 600.0, rel=1e-9)


def _one_cycle(basis: str):
    plan = load_plan(REPO / "testplans" / "ccbc_bus_quick.yaml")
    setup = plan.to_setup()
    setup = dataclasses.replace(
        setup, battery=dataclasses.replace(setup.battery, soc_basis=basis, initial_soc=0.8),
        control=dataclasses.replace(setup.control, latency="given", speed_latency_s=0.047,
                                    torque_latency_s=0.060),
        torque_step=None)
    with SimBench(setup) as bench:
        record = run_test(setup, bench)
    assert record.stop.code.name == "MAX_CYCLES", record.stop.message
    return setup, record


@pytest.mark.slow
def test_each_basis_counts_what_it_says_over_a_cycle() -> None:
    setup, terminal = _one_cycle("terminal")
    _, internal = _one_cycle("internal")
    _, coulomb = _one_cycle("coulomb")
    e_j = setup.battery.capacity_wh * 3600.0
    dt = terminal.dt_s

    def drop(record) -> float:
        return 0.8 - float(record["soc"][-1])

    # each record's SOC drop is its own integral (the SOC is recorded after the step's update)
    u, i, ocv = terminal["dc_voltage_v"], terminal["dc_current_a"], terminal["ocv_v"]
    assert drop(terminal) * e_j == pytest.approx(float(np.sum(u * i)) * dt, rel=1e-6)
    u, i, ocv = internal["dc_voltage_v"], internal["dc_current_a"], internal["ocv_v"]
    ocv_before = np.concatenate([[ocv[0]], ocv[:-1]])  # the OCV the step's current flowed under
    assert drop(internal) * e_j == pytest.approx(float(np.sum(ocv_before * i)) * dt, rel=1e-6)
    q_as = charge_capacity_as(e_j, np.asarray(setup.battery.ocv_soc), np.asarray(setup.battery.ocv_v))
    assert drop(coulomb) * q_as == pytest.approx(float(np.sum(coulomb["dc_current_a"])) * dt,
                                                 rel=1e-6)
    # the internal basis takes the pack's loss (OCV - U) I = R I^2 >= 0 off the SOC as well
    loss_j = float(np.sum((ocv_before - u) * i)) * dt
    assert loss_j > 0.0
    assert (drop(internal) - drop(terminal)) * e_j == pytest.approx(loss_j, rel=0.02)


def test_an_unknown_basis_is_refused() -> None:
    from edtest.control.system import make_control
    from edtest.params import TestSetup

    setup = TestSetup()
    with pytest.raises(ModelError, match="soc_basis 'energy'"):
        make_control(dataclasses.replace(setup, battery=dataclasses.replace(
            setup.battery, soc_basis="energy")))
