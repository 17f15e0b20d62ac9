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
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable

from edtest.constants import J_PER_WH, KMH_PER_MPS, M_PER_KM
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
from edtest.errors import ModelError
from edtest.params import BatteryParams, ControlParams, Termination, TestSetup
from edtest.plant.battery import (
    SOC_BASES,
    charge_capacity_as,
    charge_limit_a,
    interp_table,
    ocv_v,
    soc_step_basis,
)
from edtest.plant.battery_models import MODEL_THEVENIN, battery_model
from edtest.plant.thevenin import MAX_PAIRS, interp_2d, pack_temp_step, rc_step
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
        battery_command(self.model, self.state, self.soc, cmd)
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
        kmh_per_rpm=float(vehicle_speed_kmh(1.0, setup.vehicle)),
        trace_lost_s=math.inf if term.trace_lost_after_s is None else term.trace_lost_after_s,
        max_distance_m=math.inf if term.max_distance_km is None else term.max_distance_km * M_PER_KM,
        stop_on_request=1.0 if term.stop_on_request else 0.0,
        soc_basis=float(_soc_basis(b.soc_basis)),
        capacity_as=charge_capacity_as(b.capacity_wh * J_PER_WH, b.ocv_soc, b.ocv_v),
        **_thevenin_slots(b))
    p = CONTROL_PARAMS.pack(control=c, battery=b, termination=term, derived=derived)
    model = ControlConstants(p, limit_vector(setup.limits), np.asarray(b.ocv_soc, dtype=np.float64),
                             np.asarray(b.ocv_v, dtype=np.float64), *_thevenin_tables(b))
    th = b.thevenin
    pack_temp = (th.thermal.initial_temp_c if th is not None and th.thermal is not None
                 else th.temp_c[0] if th is not None else ControlVars.pack_temp_c)
    state = CONTROL_STATE.pack(state=ControlVars(soc=b.initial_soc, pack_temp_c=pack_temp))
    return ControlSystem(model, state, np.zeros(N_MEAS, dtype=np.float64),
                         np.zeros(N_CMD, dtype=np.float64))


def _soc_basis(name: str) -> int:
    try:
        return SOC_BASES[name]
    except KeyError:
        raise ModelError(f"battery.soc_basis {name!r}: expected one of "
                         f"{', '.join(SOC_BASES)}") from None


def _thevenin_slots(b: BatteryParams) -> dict[str, float]:
    """The battery model's slots of ``ControlDerived``."""
    th = b.thevenin
    model = battery_model(b.model)
    if model.code == MODEL_THEVENIN and th is None:
        raise ModelError(f"battery.model {b.model}: the Thevenin tables (battery.thevenin) are missing")
    thermal = th.thermal if th is not None else None
    return dict(battery_model=float(model.code),
                rc_pairs=float(th.pairs) if th is not None and model.code == MODEL_THEVENIN else 0.0,
                ocv_table_2d=1.0 if th is not None and th.ocv_v is not None else 0.0,
                pack_thermal=1.0 if thermal is not None else 0.0,
                pack_heat_capacity_j_per_k=thermal.heat_capacity_j_per_k if thermal else 1.0,
                pack_thermal_resistance_k_per_w=thermal.thermal_resistance_k_per_w if thermal else 1.0,
                pack_ambient_temp_c=thermal.ambient_temp_c if thermal else 25.0)


def _thevenin_tables(b: BatteryParams) -> tuple[np.ndarray, ...]:
    """(soc, temp, ocv[soc, temp], r0[soc, temp], r[soc, 3], tau[soc, 3]) for ControlConstants."""
    th = b.thevenin
    if th is None:
        one = np.zeros(1)
        return one, one.copy(), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, MAX_PAIRS)), \
            np.ones((1, MAX_PAIRS))
    n = len(th.soc)
    r = np.zeros((n, MAX_PAIRS))
    tau = np.ones((n, MAX_PAIRS))
    r[:, :th.pairs] = np.asarray(th.r_ohm, dtype=np.float64)
    tau[:, :th.pairs] = np.asarray(th.tau_s, dtype=np.float64)
    ocv = (np.asarray(th.ocv_v, dtype=np.float64) if th.ocv_v is not None
           else np.zeros((n, len(th.temp_c))))
    return (np.asarray(th.soc, dtype=np.float64), np.asarray(th.temp_c, dtype=np.float64), ocv,
            np.asarray(th.r0_ohm, dtype=np.float64), r, tau)


@register_jitable(inline="always")  # into control_step when compiled (ControlConstants: 10 arrays)
def battery_command(cm: ControlConstants, cs: np.ndarray, soc: float, cmd: np.ndarray) -> float:
    """Write the battery simulator's state for this SOC into ``cmd``; returns OCV, V.

    R_int: voltage set-point OCV(SOC), resistance R. Thevenin: set-point OCV(SOC, T) minus the RC
    overpotentials, resistance R0(SOC, T) (the simulator adds the ohmic drop).
    """
    p = cm.p
    if p[CP.BATTERY_MODEL] == MODEL_THEVENIN:
        temp = cs[CS.PACK_TEMP_C]
        if p[CP.OCV_TABLE_2D] > 0.5:
            ocv = interp_2d(soc, temp, cm.th_soc, cm.th_temp, cm.th_ocv)
        else:
            ocv = ocv_v(soc, cm.ocv_soc, cm.ocv_v)
        cmd[CMD_BAT_VOLTAGE_V] = ocv - (cs[CS.V_RC1_V] + cs[CS.V_RC2_V] + cs[CS.V_RC3_V])
        cmd[CMD_BAT_RESISTANCE_OHM] = interp_2d(soc, temp, cm.th_soc, cm.th_temp, cm.th_r0)
    else:
        ocv = ocv_v(soc, cm.ocv_soc, cm.ocv_v)
        cmd[CMD_BAT_VOLTAGE_V] = ocv
        cmd[CMD_BAT_RESISTANCE_OHM] = p[CP.BAT_RESISTANCE_OHM]
    cs[CS.OCV_V] = ocv
    cmd[CMD_BAT_MAX_DISCHARGE_A] = p[CP.BAT_MAX_DISCHARGE_CURRENT_A]
    cmd[CMD_BAT_MAX_CHARGE_A] = charge_limit_a(soc, p[CP.BAT_MAX_CHARGE_CURRENT_A],
                                               p[CP.BAT_CHARGE_TAPER_START_SOC])
    return ocv


@register_jitable
def thevenin_update(cm: ControlConstants, cs: np.ndarray, soc: float, current_a: float,
                    dt_s: float) -> None:
    """Advance the RC pairs and the pack temperature over the last step at the measured current."""
    p = cm.p
    temp = cs[CS.PACK_TEMP_C]
    r0 = interp_2d(soc, temp, cm.th_soc, cm.th_temp, cm.th_r0)
    heat = current_a * current_a * r0
    for k in range(int(p[CP.RC_PAIRS])):
        r = interp_table(soc, cm.th_soc, cm.th_r[:, k])
        tau = interp_table(soc, cm.th_soc, cm.th_tau[:, k])
        v = rc_step(cs[CS.V_RC1_V + k], current_a, r, tau, dt_s)
        cs[CS.V_RC1_V + k] = v
        if r > 0.0:
            heat += v * v / r
    if p[CP.PACK_THERMAL] > 0.5:
        cs[CS.PACK_TEMP_C] = pack_temp_step(temp, heat, p[CP.PACK_AMBIENT_TEMP_C],
                                            p[CP.PACK_THERMAL_RESISTANCE_K_PER_W],
                                            p[CP.PACK_HEAT_CAPACITY_J_PER_K], dt_s)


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
