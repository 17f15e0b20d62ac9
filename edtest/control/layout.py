"""The control system's float layouts: its parameter slots, its state slots, its constants.

``ControlConstants.p`` holds the float fields of ControlParams, BatteryParams (``BAT_*``),
Termination and :class:`ControlDerived` (:data:`CONTROL_PARAMS`, indices :data:`CP`);
``ControlSystem.state`` holds :class:`ControlVars` (:data:`CONTROL_STATE`, indices :data:`CS`).
Plain float arrays, so that the same code runs compiled (SimBench) and in Python.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

from edtest.params import BatteryParams, ControlParams, Termination
from edtest.slots import Layout


@dataclass(frozen=True)
class ControlDerived:
    """Control parameters computed from the records (slots of ``ControlConstants.p`` beside theirs)."""

    mode: float  # edtest.control.preview.MODES
    speed_latency_ticks: float
    torque_latency_ticks: float
    capacity_j: float  # E_a
    max_time_s: float  # inf: no time limit
    kmh_per_rpm: float  # vehicle speed per motor speed
    battery_model: float  # edtest.plant.battery_models.MODEL_*
    rc_pairs: float  # Thevenin RC pairs (0 for R_int)
    ocv_table_2d: float  # 1: OCV(SOC, T) from the Thevenin tables, 0: the OCV(SOC) table
    pack_thermal: float  # 1: the pack temperature is modelled
    pack_heat_capacity_j_per_k: float
    pack_thermal_resistance_k_per_w: float
    pack_ambient_temp_c: float
    trace_lost_s: float  # off the trace this long in a row ends the test (inf: never)
    max_distance_m: float  # the plan's distance (inf: none)
    stop_on_request: float  # 1: a stop request of the battery simulator / EDS ends the test
    soc_basis: float  # edtest.plant.battery.SOC_BASIS_*
    capacity_as: float  # Q = E_a / mean OCV, A*s (the coulomb basis)


@dataclass(frozen=True)
class ControlVars:
    """The control system's state variables (slots of ``ControlSystem.state``)."""

    step: float = 0.0
    soc: float = 0.0
    cycle_index: float = 0.0
    stop_code: float = 0.0
    stop_value: float = 0.0
    stop_limit: float = 0.0
    v_rc1_v: float = 0.0  # Thevenin RC overpotentials (consecutive slots), V
    v_rc2_v: float = 0.0
    v_rc3_v: float = 0.0
    pack_temp_c: float = 25.0  # Thevenin pack temperature, degC
    # The step count at which the plan's cycle count is driven (inf: none); set by the run loop.
    cycles_end_step: float = math.inf
    off_trace_s: float = 0.0  # measured speed off the trace's tolerance band, in a row, s
    distance_m: float = 0.0  # measured speed integrated, m
    ocv_v: float = 0.0  # OCV the battery simulator was last set to, V (the internal SOC basis)


#: Parameter vector ``ControlConstants.p``: the float fields of ControlParams, BatteryParams (BAT_*),
#: Termination and ControlDerived, in order (``CONTROL_PARAMS.table()``: names, units, sources).
CONTROL_PARAMS = Layout("ControlParamSlots", control=(ControlParams, ""),
                        battery=(BatteryParams, "BAT_"), termination=(Termination, ""),
                        derived=(ControlDerived, ""))
CP = CONTROL_PARAMS.index
N_CP = len(CONTROL_PARAMS)

#: State vector ``ControlSystem.state``.
CONTROL_STATE = Layout("ControlStateSlots", state=(ControlVars, ""))
CS = CONTROL_STATE.index
N_CS = len(CONTROL_STATE)

ControlConstants = namedtuple("ControlConstants", ["p", "limits", "ocv_soc", "ocv_v", "th_soc",
                                                   "th_temp", "th_ocv", "th_r0", "th_r", "th_tau"])
ControlConstants.__doc__ = """Control system parameters: ``p`` float64[N_CP], limits, OCV table,
and the Thevenin tables (SOC and temperature grids, OCV and R0 [soc, temp], R and tau
[soc, pair]; one-point dummies for the R_int model)."""
