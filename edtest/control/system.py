"""The control system's one per-step function, shared by every bench.

Each control step k (time t_k = step * dt, exact from the integer step count), with the newest
measurement vector from the bench, ``control_step``:

1. updates the battery model's SOC from the measured DC power over the last step,
   SOC -= U I dt / E_a (edtest.plant.battery.soc_step; a charge raises it);
2. decides every stop rule in one function (edtest.control.monitor.stop_rule): limits and
   faults, SOC threshold, time limit, cycle count;
3. runs the controller (edtest.control.preview) for the dyno speed and EDS torque commands;
4. sets the battery simulator's state in the command: OCV(SOC), R, discharge and charge limits
   (the charge limit tapering to 0 as the pack gets full), enable;
5. writes the record row (edtest.signals columns).

It returns a stop code (0: keep going). On a limit or fault the row is written with the safe
command (zero torque and speed, enable 0) and the caller stops the bench. The SOC bookkeeping
is exact: the sum of U I dt over the recorded rows equals E_a (SOC_0 - SOC_last).

The state is plain float arrays (``ControlConstants``, ``ControlSystem.state``) so that the same code
runs in the compiled kernel of SimBench and in the Python loop of ``edtest.run.block``.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable

from edtest.vectors import (
    CMD_BAT_MAX_CHARGE_A,
    CMD_BAT_MAX_DISCHARGE_A,
    CMD_BAT_RESISTANCE_OHM,
    CMD_BAT_VOLTAGE_V,
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
    N_CMD,
    N_MEAS,
)
from edtest.constants import J_PER_WH
from edtest.control.monitor import is_limit_stop, limit_vector, stop_rule
from edtest.control.preview import (
    D_BRAKE_POWER_W,
    D_CYCLE_TIME_S,
    D_SPEED_KMH,
    D_SPEED_RPM,
    D_TORQUE_NM,
    MODES,
    N_DEMAND,
    controller_step,
)
from edtest.params import BatteryParams, ControlParams, Termination, TestSetup
from edtest.plant.battery import charge_limit_a, ocv_v, soc_step
from edtest.signals import (
    COL_CMD_SPEED_RPM,
    COL_CMD_TORQUE_NM,
    COL_CYCLE_INDEX,
    COL_CYCLE_TIME_S,
    COL_DC_CURRENT_A,
    COL_DC_POWER_W,
    COL_DC_VOLTAGE_V,
    COL_DEMAND_BRAKE_POWER_W,
    COL_DEMAND_SPEED_KMH,
    COL_DEMAND_SPEED_RPM,
    COL_DEMAND_TORQUE_NM,
    COL_INVERTER_TEMP_C,
    COL_MEAS_SPEED_KMH,
    COL_MEAS_SPEED_RPM,
    COL_MEAS_TORQUE_NM,
    COL_OCV_V,
    COL_SOC,
    COL_STATUS_BITS,
    COL_TIME_S,
    COL_WINDING_TEMP_C,
)
from edtest.slots import Layout
from edtest.vehicle import vehicle_speed_kmh

__all__ = ["ControlConstants", "ControlSystem", "N_DEMAND", "control_step", "make_control"]

@dataclass(frozen=True)
class ControlDerived:
    """Control parameters computed from the records (slots of ``ControlConstants.p`` beside theirs)."""

    mode: float  # edtest.control.preview.MODES
    speed_latency_ticks: float
    torque_latency_ticks: float
    capacity_j: float  # E_a
    max_time_s: float  # inf: no time limit
    kmh_per_rpm: float  # vehicle speed per motor speed


@dataclass(frozen=True)
class ControlVars:
    """The control system's state variables (slots of ``ControlSystem.state``)."""

    step: float = 0.0
    soc: float = 0.0
    cycle_index: float = 0.0
    stop_code: float = 0.0
    stop_value: float = 0.0
    stop_limit: float = 0.0
    # The step count at which the plan's cycle count is driven (inf: none); set by the run loop.
    cycles_end_step: float = math.inf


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

ControlConstants = namedtuple("ControlConstants", ["p", "limits", "ocv_soc", "ocv_v"])
ControlConstants.__doc__ = """Control system parameters: ``p`` float64[N_CP], limits, OCV table."""

@dataclass
class ControlSystem:
    """The control system's plain state between steps.

    Attributes
    ----------
    model
        Parameters (constant during a run).
    state
        float64[N_CS]: step count, SOC, cycle index, last stop code, its value and limit.
    meas
        float64[N_MEAS]: the newest measurement from the bench.
    cmd
        float64[N_CMD]: the command of the current step.
    """

    model: ControlConstants
    state: np.ndarray
    meas: np.ndarray
    cmd: np.ndarray

    @property
    def soc(self) -> float:
        """Battery model SOC, 0..1."""
        return float(self.state[CS.SOC])

    @property
    def step(self) -> int:
        """Control steps done since the run started."""
        return int(self.state[CS.STEP])

    @property
    def time_s(self) -> float:
        """Time of the next step, s."""
        return self.step * float(self.model.p[CP.DT_S])

    @property
    def cycle_index(self) -> int:
        """Index of the cycle being driven."""
        return int(self.state[CS.CYCLE_INDEX])

    @cycle_index.setter
    def cycle_index(self, value: int) -> None:
        self.state[CS.CYCLE_INDEX] = value

    def prepared_command(self) -> np.ndarray:
        """The command before the test starts: battery simulator set for the SOC, enable 0."""
        cmd = np.zeros(N_CMD, dtype=np.float64)
        battery_command(self.model, self.soc, cmd)
        cmd[CMD_ENABLE] = 0.0
        return cmd


def make_control(setup: TestSetup, *, mode: str | None = None) -> ControlSystem:
    """The control system for a setup, at SOC = ``battery.initial_soc`` and step 0.

    Parameters
    ----------
    setup
        The test setup (control, battery, limits, termination, vehicle).
    mode
        Override of ``setup.control.mode`` (``"none"`` or ``"preview"``), e.g. for a torque step.
    """
    c, b, term = setup.control, setup.battery, setup.termination
    derived = ControlDerived(
        mode=MODES[mode or c.mode],
        speed_latency_ticks=c.speed_latency_s / c.dt_s,
        torque_latency_ticks=c.torque_latency_s / c.dt_s,
        capacity_j=b.capacity_wh * J_PER_WH,
        max_time_s=math.inf if term.max_time_s is None else term.max_time_s,
        kmh_per_rpm=vehicle_speed_kmh(1.0, setup.vehicle))
    p = CONTROL_PARAMS.pack(control=c, battery=b, termination=term, derived=derived)
    model = ControlConstants(p, limit_vector(setup.limits), np.asarray(b.ocv_soc, dtype=np.float64),
                         np.asarray(b.ocv_v, dtype=np.float64))
    state = CONTROL_STATE.pack(state=ControlVars(soc=b.initial_soc))
    return ControlSystem(model, state, np.zeros(N_MEAS, dtype=np.float64),
                         np.zeros(N_CMD, dtype=np.float64))


@register_jitable
def battery_command(cm: ControlConstants, soc: float, cmd: np.ndarray) -> float:
    """Write the battery simulator's state for this SOC into ``cmd``; returns OCV, V."""
    p = cm.p
    ocv = ocv_v(soc, cm.ocv_soc, cm.ocv_v)
    cmd[CMD_BAT_VOLTAGE_V] = ocv
    cmd[CMD_BAT_RESISTANCE_OHM] = p[CP.BAT_RESISTANCE_OHM]
    cmd[CMD_BAT_MAX_DISCHARGE_A] = p[CP.BAT_MAX_DISCHARGE_CURRENT_A]
    cmd[CMD_BAT_MAX_CHARGE_A] = charge_limit_a(soc, p[CP.BAT_MAX_CHARGE_CURRENT_A], p[CP.BAT_CHARGE_TAPER_START_SOC])
    return ocv


@register_jitable
def control_step(k: int, demand: np.ndarray, cm: ControlConstants, cs: np.ndarray,
                 meas: np.ndarray, cmd: np.ndarray, row: np.ndarray) -> int:
    """One control step: battery model, monitor, controller, battery state, record row.

    Parameters
    ----------
    k
        Row of the demand block for this step.
    demand
        Demand block, float64[n, N_DEMAND] (``edtest.control.preview.D_*`` columns), with
        look-ahead rows past the last step to be run.
    cm
        Control model (``make_control(setup).model``).
    cs
        Control state, float64[N_CS], updated in place.
    meas
        The newest measurement vector (``MEAS_*``).
    cmd
        Command vector (``CMD_*``), overwritten: send it to the bench.
    row
        Record row, float64[N_CHANNELS], overwritten.

    Returns
    -------
    int
        0 to go on, else the ``StopCode`` of why the test stops here (the row is recorded).
    """
    p = cm.p
    dt = p[CP.DT_S]
    step = cs[CS.STEP]
    t = step * dt
    u = meas[MEAS_DC_VOLTAGE_V]
    i = meas[MEAS_DC_CURRENT_A]
    soc = soc_step(cs[CS.SOC], u, i, dt, p[CP.CAPACITY_J])
    cs[CS.SOC] = soc

    code, value, limit = stop_rule(meas, cm.limits, soc, p[CP.SOC_THRESHOLD], t, dt,
                                   p[CP.MAX_TIME_S], step + 1.0, cs[CS.CYCLES_END_STEP])
    limit_stop = is_limit_stop(code)

    speed_cmd, torque_cmd = controller_step(
        int(p[CP.MODE]), k, demand, p[CP.SPEED_LATENCY_TICKS], p[CP.TORQUE_LATENCY_TICKS],
        p[CP.SPEED_FEEDBACK_GAIN], p[CP.TORQUE_FEEDBACK_GAIN], meas[MEAS_SPEED_RPM], meas[MEAS_TORQUE_NM])
    ocv = battery_command(cm, soc, cmd)
    cmd[CMD_ENABLE] = 1.0
    if limit_stop:
        speed_cmd = 0.0
        torque_cmd = 0.0
        cmd[CMD_ENABLE] = 0.0
    cmd[CMD_SPEED_RPM] = speed_cmd
    cmd[CMD_TORQUE_NM] = torque_cmd

    row[COL_TIME_S] = t
    row[COL_CYCLE_INDEX] = cs[CS.CYCLE_INDEX]
    row[COL_CYCLE_TIME_S] = demand[k, D_CYCLE_TIME_S]
    row[COL_DEMAND_SPEED_KMH] = demand[k, D_SPEED_KMH]
    row[COL_DEMAND_SPEED_RPM] = demand[k, D_SPEED_RPM]
    row[COL_DEMAND_TORQUE_NM] = demand[k, D_TORQUE_NM]
    row[COL_DEMAND_BRAKE_POWER_W] = demand[k, D_BRAKE_POWER_W]
    row[COL_CMD_SPEED_RPM] = speed_cmd
    row[COL_CMD_TORQUE_NM] = torque_cmd
    row[COL_MEAS_SPEED_RPM] = meas[MEAS_SPEED_RPM]
    row[COL_MEAS_SPEED_KMH] = meas[MEAS_SPEED_RPM] * p[CP.KMH_PER_RPM]
    row[COL_MEAS_TORQUE_NM] = meas[MEAS_TORQUE_NM]
    row[COL_DC_VOLTAGE_V] = u
    row[COL_DC_CURRENT_A] = i
    row[COL_DC_POWER_W] = u * i
    row[COL_SOC] = soc
    row[COL_OCV_V] = ocv
    row[COL_WINDING_TEMP_C] = meas[MEAS_WINDING_TEMP_C]
    row[COL_INVERTER_TEMP_C] = meas[MEAS_INVERTER_TEMP_C]
    row[COL_STATUS_BITS] = meas[MEAS_STATUS_BITS]

    cs[CS.STEP] = step + 1.0
    cs[CS.STOP_CODE] = code
    cs[CS.STOP_VALUE] = value
    cs[CS.STOP_LIMIT] = limit
    return code
