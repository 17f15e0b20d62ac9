"""The simulated bench plant: one ``plant_step`` composing delays, EDS, dyno, battery and thermal.

One tick of the plant, given the command vector the control system sent at the tick's start
(``edtest.vectors.CMD_*``) and returning the measurement vector it reads at the tick's end
(``MEAS_*``)::

    command ──► delay line (command delay + jitter) ──► held command over the tick
    EDS: torque command clipped to the envelope, first-order lag (tau = t90 / ln 10)
    dyno: speed loop (first-order, bandwidth f_bw) with shaft-torque feedforward, torque limit
    eta(N, T) map ──► DC power ──► battery simulator (OCV, R, current limits) ──► U, I
    thermal: winding and inverter nodes heated by I^2 R and the map's other losses
    plant outputs ──► delay line (measurement delay + jitter) ──► measurement vector

If the battery simulator cannot deliver the DC power (a current limit or its maximum-power
point), the motor controller derates its torque so that its DC power is what the source
delivered (as an inverter does under a DC-current limit); the status bits report it.

State and parameters are plain float arrays bundled in two namedtuples, so the same
``plant_step`` runs in Python (the bench emulator, tests) and inside a compiled numba kernel
(``edtest.bench.sim``). The bench emulator of the CAN bench calls it once per tick::

    model, state = make_plant(setup, dt_s=tick_s, delays=BenchDelays(0.0, 0.0, 0.0))
    meas = np.zeros(N_MEAS)
    plant_step(model, state, cmd, 0.0, 0.0, tick_s, meas)   # cmd: float64[N_CMD]

(zero plant delays there: the CAN path adds the real ones).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable

from edtest.constants import RPM_PER_RADPS
from edtest.params import BenchDelays, BenchPlantParams, DynoParams, EdsParams
from edtest.plant.battery import source_step
from edtest.plant.delays import new_ring, ring_length, ring_nearest, ring_push, ring_read
from edtest.plant.dyno import dyno_step
from edtest.plant.eds import (
    clip_torque,
    dc_power_w,
    map_arrays,
    map_efficiency,
    torque_envelope,
    torque_time_constant_s,
)
from edtest.plant.realistic import (
    Q_MODEL,
    realistic_outputs,
    realistic_params,
    realistic_state,
    realistic_tick,
)
from edtest.plant.thermal import heat_split_w, node_step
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
    MEAS_FAULT_BITS,
    MEAS_FEEDBACK_AGE_S,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
    N_CMD,
    N_MEAS,
    STATUS_DYNO_LIMITED,
    STATUS_TORQUE_LIMITED,
)


@dataclass(frozen=True)
class PlantDerived:
    """Plant parameters computed from the records (slots of ``PlantConstants.p`` beside theirs)."""

    eds_max_speed_radps: float
    eds_torque_tau_s: float  # first-order lag of the torque loop, tau = t90 / ln 10
    dyno_max_speed_radps: float


@dataclass(frozen=True)
class PlantVars:
    """The plant's state variables (slots of ``PlantState.x``) and their values at rest."""

    tick: float = 0.0
    speed_radps: float = 0.0
    torque_nm: float = 0.0  # air-gap torque of the EDS
    shaft_torque_nm: float = 0.0
    dyno_torque_nm: float = 0.0
    winding_temp_c: float = 0.0
    inverter_temp_c: float = 0.0
    dc_voltage_v: float = 0.0
    dc_current_a: float = 0.0
    mech_power_w: float = 0.0
    status: float = 0.0


#: Parameter vector ``PlantConstants.p``: every float field of EdsParams (EDS_*), DynoParams (DYNO_*),
#: BenchDelays and PlantDerived, in order (``PLANT_PARAMS.table()`` lists names, units, sources).
PLANT_PARAMS = Layout("PlantParams", eds=(EdsParams, "EDS_"), dyno=(DynoParams, "DYNO_"),
                      delays=(BenchDelays, ""), derived=(PlantDerived, ""))
P = PLANT_PARAMS.index
N_P = len(PLANT_PARAMS)

#: State vector ``PlantState.x``.
PLANT_STATE = Layout("PlantStateSlots", x=(PlantVars, ""))
X = PLANT_STATE.index
N_X = len(PLANT_STATE)

PlantConstants = namedtuple("PlantConstants", ["p", "map_speed_rpm", "map_torque_nm", "map_eta",
                                               "q"])
PlantConstants.__doc__ = """Plant parameters: ``p`` float64[N_P], the efficiency map arrays, and
``q`` (the realistic plant's, ``edtest.plant.realistic.Q_*``; Q_MODEL 0: the ideal plant)."""

PlantState = namedtuple("PlantState", ["x", "cmd_buf", "meas_buf", "cmd_now", "out_now", "z",
                                       "ff_ring"])
PlantState.__doc__ = """Plant state: ``x`` float64[N_X], the two delay lines, two scratch rows, and
the realistic plant's state ``z`` and feedforward delay ring."""


def plant_params(eds: EdsParams, dyno: DynoParams, delays: BenchDelays) -> np.ndarray:
    """The parameter vector ``PlantConstants.p`` from the plain parameter records."""
    derived = PlantDerived(eds_max_speed_radps=eds.max_speed_rpm / RPM_PER_RADPS,
                           eds_torque_tau_s=torque_time_constant_s(eds.torque_t90_s),
                           dyno_max_speed_radps=dyno.max_speed_rpm / RPM_PER_RADPS)
    return PLANT_PARAMS.pack(eds=eds, dyno=dyno, delays=delays, derived=derived)


def make_plant(eds: EdsParams, dyno: DynoParams, delays: BenchDelays, dt_s: float,
               prepared_cmd: np.ndarray, bench_plant: BenchPlantParams | None = None,
               ) -> tuple[PlantConstants, PlantState]:
    """A plant at rest (speed 0, torque 0, temperatures at their initial value).

    Parameters
    ----------
    eds, dyno, delays
        The bench's parameters (true values).
    dt_s
        Plant tick, s (the delay lines are sized for it).
    prepared_cmd
        float64[N_CMD]: the command in force before t = 0 (the battery simulator already set to
        its initial state, enable 0), filling the command delay line.
    bench_plant
        Which plant (``model``: ideal or realistic) and the realistic plant's parameters;
        None: the ideal plant.
    """
    speed, torque, eta = map_arrays(eds)
    q = realistic_params(bench_plant or BenchPlantParams(), eds, dyno, dt_s)
    model = PlantConstants(plant_params(eds, dyno, delays), speed, torque, eta, q)
    x = PLANT_STATE.pack(x=PlantVars(winding_temp_c=eds.initial_temp_c,
                                     inverter_temp_c=eds.initial_temp_c,
                                     dc_voltage_v=float(prepared_cmd[CMD_BAT_VOLTAGE_V])))
    z, ff_ring = realistic_state(q, float(prepared_cmd[CMD_BAT_VOLTAGE_V]), delays.seed)
    out = np.zeros(N_MEAS, dtype=np.float64)
    plant_outputs(x, out)
    if q[Q_MODEL] >= 0.5:
        realistic_outputs(z, out)
    state = PlantState(
        x,
        new_ring(ring_length(delays.command_delay_s + delays.jitter_s, dt_s), prepared_cmd),
        new_ring(ring_length(delays.measurement_delay_s + delays.jitter_s, dt_s), out),
        np.zeros(N_CMD, dtype=np.float64),
        out.copy(),
        z,
        ff_ring,
    )
    return model, state


@register_jitable
def plant_outputs(x: np.ndarray, out: np.ndarray) -> None:
    """The plant's undelayed outputs (a measurement vector) from its state."""
    out[MEAS_SPEED_RPM] = x[X.SPEED_RADPS] * RPM_PER_RADPS
    out[MEAS_TORQUE_NM] = x[X.SHAFT_TORQUE_NM]
    out[MEAS_DC_VOLTAGE_V] = x[X.DC_VOLTAGE_V]
    out[MEAS_DC_CURRENT_A] = x[X.DC_CURRENT_A]
    out[MEAS_WINDING_TEMP_C] = x[X.WINDING_TEMP_C]
    out[MEAS_INVERTER_TEMP_C] = x[X.INVERTER_TEMP_C]
    out[MEAS_FAULT_BITS] = 0.0
    out[MEAS_STATUS_BITS] = x[X.STATUS]
    out[MEAS_FEEDBACK_AGE_S] = 0.0


@register_jitable
def plant_step(m: PlantConstants, s: PlantState, cmd: np.ndarray, u_cmd: float, u_meas: float,
               dt_s: float, meas: np.ndarray) -> None:
    """Advance the plant one tick of ``dt_s`` and write the newest measurement into ``meas``.

    Parameters
    ----------
    m, s
        Plant model and state (``make_plant``); ``s`` is updated in place.
    cmd
        float64[N_CMD], the command sent at the start of this tick.
    u_cmd, u_meas
        Jitter draws in [0, 1) for the command and measurement paths of this tick
        (``delays.jitter_units``); 0 for no jitter.
    dt_s
        Tick, s.
    meas
        float64[N_MEAS], overwritten with the measurement the control system reads at the end
        of the tick.
    """
    p = m.p
    x = s.x
    c = s.cmd_now
    tick = int(x[X.TICK])
    ring_push(s.cmd_buf, tick, cmd)
    ring_read(s.cmd_buf, tick, (p[P.COMMAND_DELAY_S] + u_cmd * p[P.JITTER_S]) / dt_s, c)
    enabled = c[CMD_ENABLE] >= 0.5
    realistic = m.q[Q_MODEL] >= 0.5
    if realistic:
        (x[X.SPEED_RADPS], x[X.TORQUE_NM], x[X.SHAFT_TORQUE_NM], x[X.DYNO_TORQUE_NM],
         x[X.DC_VOLTAGE_V], x[X.DC_CURRENT_A], x[X.MECH_POWER_W], x[X.STATUS],
         x[X.WINDING_TEMP_C], x[X.INVERTER_TEMP_C]) = realistic_tick(
            m.q, m.map_speed_rpm, m.map_torque_nm, m.map_eta, x[X.SPEED_RADPS], x[X.TORQUE_NM],
            x[X.WINDING_TEMP_C], x[X.INVERTER_TEMP_C], s.z, s.ff_ring, c, enabled, dt_s)
    else:
        _ideal_tick(m, x, c, enabled, dt_s)
    tick += 1
    x[X.TICK] = tick

    # outputs through the measurement delay line
    y = s.out_now
    plant_outputs(x, y)
    if realistic:
        realistic_outputs(s.z, y)
    ring_push(s.meas_buf, tick, y)
    delay_ticks = (p[P.MEASUREMENT_DELAY_S] + u_meas * p[P.JITTER_S]) / dt_s
    ring_read(s.meas_buf, tick, delay_ticks, meas)
    meas[MEAS_FAULT_BITS] = ring_nearest(s.meas_buf, tick, delay_ticks, MEAS_FAULT_BITS)
    meas[MEAS_STATUS_BITS] = ring_nearest(s.meas_buf, tick, delay_ticks, MEAS_STATUS_BITS)
    meas[MEAS_FEEDBACK_AGE_S] = delay_ticks * dt_s


@register_jitable
def _ideal_tick(m: PlantConstants, x: np.ndarray, c: np.ndarray, enabled: bool,
                dt_s: float) -> None:
    """The ideal plant's tick: exact first-order loops, rigid shaft, exact sensors."""
    p = m.p
    status = 0

    # EDS torque loop: envelope at the current speed, first-order lag
    w0 = x[X.SPEED_RADPS]
    t_max, t_min = torque_envelope(w0, p[P.EDS_MAX_TORQUE_NM], p[P.EDS_MAX_POWER_W],
                                   p[P.EDS_MAX_SPEED_RADPS], p[P.EDS_MAX_REGEN_TORQUE_NM],
                                   p[P.EDS_MAX_REGEN_POWER_W])
    target = 0.0
    if enabled:
        target, clipped = clip_torque(c[CMD_TORQUE_NM], t_max, t_min)
        if clipped:
            status |= STATUS_TORQUE_LIMITED
    tau = p[P.EDS_TORQUE_TAU_S]
    t0 = x[X.TORQUE_NM]
    decay = math.exp(-dt_s / tau) if tau > 0.0 else 0.0
    t1 = target + (t0 - target) * decay
    t_mean = target + (t0 - target) * ((1.0 - decay) * tau / dt_s if tau > 0.0 else 0.0)

    # dynamometer speed loop
    w_cmd = c[CMD_SPEED_RPM] / RPM_PER_RADPS if enabled else 0.0
    w_lim = p[P.DYNO_MAX_SPEED_RADPS]
    w_cmd = min(max(w_cmd, -w_lim), w_lim)
    w1, accel, t_dm, t_dyno, dyno_limited = dyno_step(
        w0, w_cmd, t_mean, dt_s, p[P.DYNO_INERTIA_KGM2], p[P.EDS_ROTOR_INERTIA_KGM2],
        p[P.DYNO_SPEED_BANDWIDTH_HZ], p[P.DYNO_GEARBOX_RATIO], p[P.DYNO_GEARBOX_EFFICIENCY],
        p[P.DYNO_MAX_TORQUE_NM])
    if dyno_limited:
        status |= STATUS_DYNO_LIMITED

    # efficiency map -> DC power -> battery simulator
    p_mech = t1 * w1
    eta = map_efficiency(w1 * RPM_PER_RADPS, t1, m.map_speed_rpm, m.map_torque_nm, m.map_eta)
    p_dc = dc_power_w(p_mech, eta)
    current, voltage, bat_status, scale, p_dc = source_step(
        c[CMD_BAT_VOLTAGE_V], c[CMD_BAT_RESISTANCE_OHM], c[CMD_BAT_MAX_DISCHARGE_A],
        c[CMD_BAT_MAX_CHARGE_A], p_dc)
    if bat_status != 0:
        status |= bat_status
        t1 *= scale  # the inverter derates to the DC power the source delivered
        p_mech *= scale

    # thermal
    q_w, q_i = heat_split_w(t1, p_dc - p_mech, p[P.EDS_TORQUE_CONSTANT_NM_PER_A],
                            p[P.EDS_WINDING_RESISTANCE_OHM], p[P.EDS_INVERTER_LOSS_SHARE])
    x[X.WINDING_TEMP_C] = node_step(x[X.WINDING_TEMP_C], q_w,
                                    p[P.EDS_WINDING_THERMAL_RESISTANCE_K_PER_W],
                                    p[P.EDS_WINDING_HEAT_CAPACITY_J_PER_K], p[P.EDS_COOLANT_TEMP_C],
                                    dt_s)
    x[X.INVERTER_TEMP_C] = node_step(x[X.INVERTER_TEMP_C], q_i,
                                     p[P.EDS_INVERTER_THERMAL_RESISTANCE_K_PER_W],
                                     p[P.EDS_INVERTER_HEAT_CAPACITY_J_PER_K],
                                     p[P.EDS_COOLANT_TEMP_C], dt_s)

    x[X.SPEED_RADPS] = w1
    x[X.TORQUE_NM] = t1
    x[X.SHAFT_TORQUE_NM] = t1 - p[P.EDS_ROTOR_INERTIA_KGM2] * accel
    x[X.DYNO_TORQUE_NM] = t_dyno
    x[X.DC_VOLTAGE_V] = voltage
    x[X.DC_CURRENT_A] = current
    x[X.MECH_POWER_W] = p_mech
    x[X.STATUS] = status
