"""The characterisation's battery simulator: a constant-voltage source in the TestSetup.

A characterisation plan becomes its :class:`~edtest.params.TestSetup` in
:func:`edtest.plan.characterisation.characterisation_setup`. The bench is commanded as in the
paper: dyno in speed control, EDS in torque control, battery
simulator in voltage mode. The control system's battery model becomes a constant-voltage
source: a flat OCV table at the sweep's DC voltage, no internal resistance, and a capacity so
large that the SOC bookkeeping stays at its start (the source never runs empty); the SOC stop is
off (:func:`voltage_source`, for each voltage of the sweep).
"""

from __future__ import annotations

from dataclasses import replace

from edtest.params import BatteryParams, TestSetup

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
