"""The control system's one per-step function, shared by every bench.

Each control step k (time t_k = step * dt, exact from the integer step count), with the newest
measurement vector from the bench, ``control_step``:

1. updates the battery model's SOC from the measured DC power over the last step,
   SOC -= U I dt / E_a (edtest.plant.battery.soc_step; a charge raises it);
2. runs the limit monitor (edtest.control.monitor) and the test's end conditions (SOC threshold,
   time limit);
3. runs the controller (edtest.control.preview) for the dyno speed and EDS torque commands;
4. sets the battery simulator's state in the command: OCV(SOC), R, discharge and charge limits
   (the charge limit tapering to 0 as the pack gets full), enable;
5. writes the record row (edtest.signals columns).

It returns a stop code (0: keep going). On a limit or fault the row is written with the safe
command (zero torque and speed, enable 0) and the caller stops the bench. The SOC bookkeeping
is exact: the sum of U I dt over the recorded rows equals E_a (SOC_0 - SOC_last).

The state is plain float arrays (``ControlModel``, ``ControlSystem.state``) so that the same code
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
    STATUS_STOP_REQUEST,
)
from edtest.constants import J_PER_WH, KMH_PER_MPS, M_PER_KM
from edtest.control.monitor import STOP_NONE, limit_vector, monitor_step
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
from edtest.params import TestSetup
from edtest.plant.battery import charge_limit_a, ocv_v, soc_step
from edtest.record import StopCode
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
from edtest.vehicle import vehicle_speed_kmh

__all__ = ["ControlModel", "ControlSystem", "N_DEMAND", "control_step", "make_control"]

#: Control parameters (``ControlModel.p``).
(CP_DT_S, CP_MODE, CP_SPEED_LATENCY_TICKS, CP_TORQUE_LATENCY_TICKS, CP_SPEED_GAIN,
 CP_TORQUE_GAIN, CP_CAPACITY_J, CP_RESISTANCE_OHM, CP_MAX_DISCHARGE_A, CP_MAX_CHARGE_A,
 CP_TAPER_SOC, CP_SOC_THRESHOLD, CP_MAX_TIME_S, CP_KMH_PER_RPM, CP_TRACE_TOL_KMH,
 CP_TRACE_LOST_S, CP_MAX_DISTANCE_M, CP_STOP_ON_REQUEST, N_CP) = range(19)

#: Control state (``ControlSystem.state``): off-trace time in a row, s; distance driven, m.
(CS_STEP, CS_SOC, CS_CYCLE_INDEX, CS_STOP_CODE, CS_STOP_VALUE, CS_STOP_LIMIT, CS_OFF_TRACE_S,
 CS_DISTANCE_M, N_CS) = range(9)

ControlModel = namedtuple("ControlModel", ["p", "limits", "ocv_soc", "ocv_v"])
ControlModel.__doc__ = """Control system parameters: ``p`` float64[N_CP], limits, OCV table."""

STOP_SOC = int(StopCode.SOC_THRESHOLD)
STOP_TIME = int(StopCode.MAX_TIME)
STOP_TRACE = int(StopCode.TRACE_LOST)
STOP_REQUEST = int(StopCode.STOP_REQUESTED)
STOP_DISTANCE = int(StopCode.MAX_DISTANCE)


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

    model: ControlModel
    state: np.ndarray
    meas: np.ndarray
    cmd: np.ndarray

    @property
    def soc(self) -> float:
        """Battery model SOC, 0..1."""
        return float(self.state[CS_SOC])

    @property
    def step(self) -> int:
        """Control steps done since the run started."""
        return int(self.state[CS_STEP])

    @property
    def time_s(self) -> float:
        """Time of the next step, s."""
        return self.step * float(self.model.p[CP_DT_S])

    @property
    def cycle_index(self) -> int:
        """Index of the cycle being driven."""
        return int(self.state[CS_CYCLE_INDEX])

    @cycle_index.setter
    def cycle_index(self, value: int) -> None:
        self.state[CS_CYCLE_INDEX] = value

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
    p = np.zeros(N_CP, dtype=np.float64)
    p[CP_DT_S] = c.dt_s
    p[CP_MODE] = MODES[mode or c.mode]
    p[CP_SPEED_LATENCY_TICKS] = c.speed_latency_s / c.dt_s
    p[CP_TORQUE_LATENCY_TICKS] = c.torque_latency_s / c.dt_s
    p[CP_SPEED_GAIN] = c.speed_feedback_gain
    p[CP_TORQUE_GAIN] = c.torque_feedback_gain
    p[CP_CAPACITY_J] = b.capacity_wh * J_PER_WH
    p[CP_RESISTANCE_OHM] = b.resistance_ohm
    p[CP_MAX_DISCHARGE_A] = b.max_discharge_current_a
    p[CP_MAX_CHARGE_A] = b.max_charge_current_a
    p[CP_TAPER_SOC] = b.charge_taper_start_soc
    p[CP_SOC_THRESHOLD] = term.soc_threshold
    p[CP_MAX_TIME_S] = math.inf if term.max_time_s is None else term.max_time_s
    p[CP_KMH_PER_RPM] = vehicle_speed_kmh(1.0, setup.vehicle)
    p[CP_TRACE_TOL_KMH] = term.trace_tolerance_kmh
    p[CP_TRACE_LOST_S] = math.inf if term.trace_lost_after_s is None else term.trace_lost_after_s
    p[CP_MAX_DISTANCE_M] = (math.inf if term.max_distance_km is None
                            else term.max_distance_km * M_PER_KM)
    p[CP_STOP_ON_REQUEST] = 1.0 if term.stop_on_request else 0.0
    model = ControlModel(p, limit_vector(setup.limits), np.asarray(b.ocv_soc, dtype=np.float64),
                         np.asarray(b.ocv_v, dtype=np.float64))
    state = np.zeros(N_CS, dtype=np.float64)
    state[CS_SOC] = b.initial_soc
    return ControlSystem(model, state, np.zeros(N_MEAS, dtype=np.float64),
                         np.zeros(N_CMD, dtype=np.float64))


@register_jitable
def battery_command(cm: ControlModel, soc: float, cmd: np.ndarray) -> float:
    """Write the battery simulator's state for this SOC into ``cmd``; returns OCV, V."""
    p = cm.p
    ocv = ocv_v(soc, cm.ocv_soc, cm.ocv_v)
    cmd[CMD_BAT_VOLTAGE_V] = ocv
    cmd[CMD_BAT_RESISTANCE_OHM] = p[CP_RESISTANCE_OHM]
    cmd[CMD_BAT_MAX_DISCHARGE_A] = p[CP_MAX_DISCHARGE_A]
    cmd[CMD_BAT_MAX_CHARGE_A] = charge_limit_a(soc, p[CP_MAX_CHARGE_A], p[CP_TAPER_SOC])
    return ocv


@register_jitable
def end_condition(p: np.ndarray, cs: np.ndarray, soc: float, step: float, meas_kmh: float,
                  demand_kmh: float, status_bits: float) -> tuple[int, float, float]:
    """The test's end conditions at one step: ``(stop code, value, limit)``, code 0 to go on.

    In order: the SOC threshold (the paper's criterion), the time limit, then the standard
    break-off criteria of range tests: a stop request of the battery simulator or the EDS
    (status bit ``STATUS_STOP_REQUEST``), the measured speed off the trace by more than
    ``trace_tolerance_kmh`` for ``trace_lost_after_s`` in a row, the distance driven (measured
    speed integrated, m). Updates the off-trace time and the distance in ``cs``.
    """
    dt = p[CP_DT_S]
    if abs(meas_kmh - demand_kmh) > p[CP_TRACE_TOL_KMH]:
        cs[CS_OFF_TRACE_S] += dt
    else:
        cs[CS_OFF_TRACE_S] = 0.0
    cs[CS_DISTANCE_M] += meas_kmh / KMH_PER_MPS * dt
    if soc <= p[CP_SOC_THRESHOLD]:
        return STOP_SOC, soc, p[CP_SOC_THRESHOLD]
    if (step + 1.0) * dt >= p[CP_MAX_TIME_S] * (1.0 - 1e-12):
        return STOP_TIME, (step + 1.0) * dt, p[CP_MAX_TIME_S]
    if p[CP_STOP_ON_REQUEST] != 0.0 and (int(status_bits) & STATUS_STOP_REQUEST) != 0:
        return STOP_REQUEST, status_bits, 0.0
    if cs[CS_OFF_TRACE_S] >= p[CP_TRACE_LOST_S] * (1.0 - 1e-12):
        return STOP_TRACE, cs[CS_OFF_TRACE_S], p[CP_TRACE_LOST_S]
    if cs[CS_DISTANCE_M] >= p[CP_MAX_DISTANCE_M]:
        return STOP_DISTANCE, cs[CS_DISTANCE_M] / M_PER_KM, p[CP_MAX_DISTANCE_M] / M_PER_KM
    return 0, 0.0, 0.0


@register_jitable
def control_step(k: int, demand: np.ndarray, cm: ControlModel, cs: np.ndarray,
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
    dt = p[CP_DT_S]
    step = cs[CS_STEP]
    t = step * dt
    u = meas[MEAS_DC_VOLTAGE_V]
    i = meas[MEAS_DC_CURRENT_A]
    soc = soc_step(cs[CS_SOC], u, i, dt, p[CP_CAPACITY_J])
    cs[CS_SOC] = soc

    code, value, limit = monitor_step(meas, cm.limits)
    limit_stop = code != STOP_NONE
    meas_kmh = meas[MEAS_SPEED_RPM] * p[CP_KMH_PER_RPM]
    if not limit_stop:
        code, value, limit = end_condition(p, cs, soc, step, meas_kmh,
                                           demand[k, D_SPEED_KMH], meas[MEAS_STATUS_BITS])

    speed_cmd, torque_cmd = controller_step(
        int(p[CP_MODE]), k, demand, p[CP_SPEED_LATENCY_TICKS], p[CP_TORQUE_LATENCY_TICKS],
        p[CP_SPEED_GAIN], p[CP_TORQUE_GAIN], meas[MEAS_SPEED_RPM], meas[MEAS_TORQUE_NM])
    ocv = battery_command(cm, soc, cmd)
    cmd[CMD_ENABLE] = 1.0
    if limit_stop:
        speed_cmd = 0.0
        torque_cmd = 0.0
        cmd[CMD_ENABLE] = 0.0
    cmd[CMD_SPEED_RPM] = speed_cmd
    cmd[CMD_TORQUE_NM] = torque_cmd

    row[COL_TIME_S] = t
    row[COL_CYCLE_INDEX] = cs[CS_CYCLE_INDEX]
    row[COL_CYCLE_TIME_S] = demand[k, D_CYCLE_TIME_S]
    row[COL_DEMAND_SPEED_KMH] = demand[k, D_SPEED_KMH]
    row[COL_DEMAND_SPEED_RPM] = demand[k, D_SPEED_RPM]
    row[COL_DEMAND_TORQUE_NM] = demand[k, D_TORQUE_NM]
    row[COL_DEMAND_BRAKE_POWER_W] = demand[k, D_BRAKE_POWER_W]
    row[COL_CMD_SPEED_RPM] = speed_cmd
    row[COL_CMD_TORQUE_NM] = torque_cmd
    row[COL_MEAS_SPEED_RPM] = meas[MEAS_SPEED_RPM]
    row[COL_MEAS_SPEED_KMH] = meas_kmh
    row[COL_MEAS_TORQUE_NM] = meas[MEAS_TORQUE_NM]
    row[COL_DC_VOLTAGE_V] = u
    row[COL_DC_CURRENT_A] = i
    row[COL_DC_POWER_W] = u * i
    row[COL_SOC] = soc
    row[COL_OCV_V] = ocv
    row[COL_WINDING_TEMP_C] = meas[MEAS_WINDING_TEMP_C]
    row[COL_INVERTER_TEMP_C] = meas[MEAS_INVERTER_TEMP_C]
    row[COL_STATUS_BITS] = meas[MEAS_STATUS_BITS]

    cs[CS_STEP] = step + 1.0
    cs[CS_STOP_CODE] = code
    cs[CS_STOP_VALUE] = value
    cs[CS_STOP_LIMIT] = limit
    return code
