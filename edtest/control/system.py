"""The control system's one per-step function, shared by every bench.

Each control step k (time t_k = step * dt, exact from the integer step count), with the newest
measurement vector from the bench, ``control_step``:

1. updates the battery model's SOC from the measured DC current over the last step on the plan's
   ``battery.soc_basis``: SOC -= U I dt / E_a (terminal, the paper), OCV I dt / E_a (internal) or
   I dt / Q (coulomb) (edtest.plant.battery.soc_step_basis; a charge raises it);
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

The control system's state and how a setup makes it are :mod:`edtest.control.state`, its float
layouts :mod:`edtest.control.layout`, the battery simulator's state :mod:`edtest.control.battery_state`.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from edtest.constants import KMH_PER_MPS
from edtest.control.battery_state import battery_command, thevenin_update
from edtest.control.layout import CP, CS, ControlConstants
from edtest.control.monitor import is_limit_stop, stop_rule
from edtest.control.preview import (
    D_BRAKE_POWER_W,
    D_CYCLE_TIME_S,
    D_SPEED_KMH,
    D_SPEED_RPM,
    D_TORQUE_NM,
    N_DEMAND,
    controller_step,
)
from edtest.control.state import ControlSystem, make_control
from edtest.plant.battery import soc_step_basis
from edtest.plant.battery_models import MODEL_THEVENIN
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
from edtest.vectors import (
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
)

__all__ = ["ControlConstants", "ControlSystem", "N_DEMAND", "control_step", "make_control"]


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
    soc = soc_step_basis(cs[CS.SOC], p[CP.SOC_BASIS], u, cs[CS.OCV_V], i, dt, p[CP.CAPACITY_J],
                         p[CP.CAPACITY_AS])
    cs[CS.SOC] = soc

    meas_kmh = meas[MEAS_SPEED_RPM] * p[CP.KMH_PER_RPM]
    if abs(meas_kmh - demand[k, D_SPEED_KMH]) > p[CP.TRACE_TOLERANCE_KMH]:
        cs[CS.OFF_TRACE_S] += dt
    else:
        cs[CS.OFF_TRACE_S] = 0.0
    cs[CS.DISTANCE_M] += meas_kmh / KMH_PER_MPS * dt
    code, value, limit = stop_rule(meas, cm.limits, soc, p[CP.SOC_THRESHOLD], t, dt,
                                   p[CP.MAX_TIME_S], step + 1.0, cs[CS.CYCLES_END_STEP],
                                   p[CP.STOP_ON_REQUEST], cs[CS.OFF_TRACE_S], p[CP.TRACE_LOST_S],
                                   cs[CS.DISTANCE_M], p[CP.MAX_DISTANCE_M])
    limit_stop = is_limit_stop(code)

    speed_cmd, torque_cmd = controller_step(
        int(p[CP.MODE]), k, demand, p[CP.SPEED_LATENCY_TICKS], p[CP.TORQUE_LATENCY_TICKS],
        p[CP.SPEED_FEEDBACK_GAIN], p[CP.TORQUE_FEEDBACK_GAIN], meas[MEAS_SPEED_RPM], meas[MEAS_TORQUE_NM])
    if p[CP.BATTERY_MODEL] == MODEL_THEVENIN:
        thevenin_update(cm, cs, soc, i, dt)
    ocv = battery_command(cm, cs, soc, cmd)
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

    cs[CS.STEP] = step + 1.0
    cs[CS.STOP_CODE] = code
    cs[CS.STOP_VALUE] = value
    cs[CS.STOP_LIMIT] = limit
    return code

