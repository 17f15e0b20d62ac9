"""A characterisation plan -> the plain :class:`~edtest.params.TestSetup` the bench is opened with.

The bench is commanded as in the paper: dyno in speed control, EDS in torque control, battery
simulator in voltage mode. The control system's battery model becomes a constant-voltage
source: a flat OCV table at the sweep's DC voltage, no internal resistance, and a capacity so
large that the SOC bookkeeping stays at its start (the source never runs empty); the SOC stop is
off. Everything else (EDS, dyno, delays, the simulated plant's model, limits) is the plan's, converted by
:mod:`edtest.plan.setup`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from edtest.params import BatteryParams, ControlParams, Termination, TestSetup
from edtest.plan.setup import (
    bench_plant_params,
    delay_params,
    dyno_params,
    eds_params,
    limit_params,
)

#: Battery model capacity of the constant-voltage source, Wh (1 TWh: no SOC drift).
SOURCE_CAPACITY_WH = 1e12


def voltage_source(setup: TestSetup, voltage_v: float, max_discharge_a: float,
                   max_charge_a: float) -> TestSetup:
    """``setup`` with the battery simulator held at ``voltage_v`` (flat OCV, R = 0)."""
    battery = BatteryParams(
        capacity_wh=SOURCE_CAPACITY_WH, ocv_soc=(0.0, 1.0), ocv_v=(voltage_v, voltage_v),
        resistance_ohm=0.0, max_discharge_current_a=max_discharge_a,
        max_charge_current_a=max_charge_a, charge_taper_start_soc=1.0, initial_soc=0.5,
        min_voltage_v=voltage_v, max_voltage_v=voltage_v)
    return replace(setup, battery=battery)


def characterisation_setup(plan: Any, voltage_v: float | None = None) -> TestSetup:
    """The bench set-up of a :class:`~edtest.plan.characterisation.CharacterisationPlan`.

    Parameters
    ----------
    voltage_v
        DC voltage of the battery simulator (default: the map's first voltage).
    """
    c = plan.characterisation
    setup = TestSetup(
        cycle="characterisation",
        eds=eds_params(plan.eds),
        dyno=dyno_params(plan.plant), delays=delay_params(plan.plant),
        bench_plant=bench_plant_params(plan.plant),  # plant.model: realistic (default) or ideal
        control=ControlParams(mode="none", dt_s=plan.control.step_s, speed_latency_s=0.0,
                              torque_latency_s=0.0, speed_feedback_gain=0.0,
                              torque_feedback_gain=0.0),
        limits=limit_params(plan.limits),
        termination=Termination(soc_threshold=-math.inf),
    )
    v = voltage_v if voltage_v is not None else c.map.dc_voltages_v[0]
    return voltage_source(setup, v, c.bsim.max_discharge_current_a, c.bsim.max_charge_current_a)
