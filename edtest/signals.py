"""The recorded channels of a run: name, unit, description.

One list, used by the run loop (column order of the recording), the metrics, the MDF4/Parquet
writers (channel names and units) and the report. Every channel is recorded at every control step.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Channel:
    """One recorded signal."""

    name: str
    unit: str
    description: str


CHANNELS: tuple[Channel, ...] = (
    Channel("time_s", "s", "time since the run started"),
    Channel("cycle_index", "1", "index of the driving cycle being driven (0-based)"),
    Channel("cycle_time_s", "s", "time within the current cycle"),
    Channel("demand_speed_kmh", "km/h", "vehicle speed of the driving cycle at this instant"),
    Channel("demand_speed_rpm", "rpm", "motor speed demand N_t from the vehicle model"),
    Channel("demand_torque_nm", "N*m", "motor torque demand T_t from the vehicle model"),
    Channel("demand_brake_power_w", "W", "friction-brake power of the vehicle model (physical rule)"),
    Channel("cmd_speed_rpm", "rpm", "speed command sent to the dynamometer (motor shaft)"),
    Channel("cmd_torque_nm", "N*m", "torque command sent to the motor controller"),
    Channel("meas_speed_rpm", "rpm", "measured motor speed"),
    Channel("meas_speed_kmh", "km/h", "measured motor speed as vehicle speed"),
    Channel("meas_torque_nm", "N*m", "measured motor shaft torque"),
    Channel("dc_voltage_v", "V", "measured DC-link voltage at the battery simulator"),
    Channel("dc_current_a", "A", "measured DC current (positive = discharge)"),
    Channel("dc_power_w", "W", "DC power U*I (positive = discharge)"),
    Channel("soc", "1", "battery model state of charge (0..1), on the plan's battery.soc_basis"),
    Channel("ocv_v", "V", "battery model open-circuit voltage sent to the battery simulator"),
    Channel("winding_temp_c", "degC", "measured motor winding temperature"),
    Channel("inverter_temp_c", "degC", "measured motor-controller (inverter) temperature"),
    Channel("status_bits", "1", "bench status bits (see edtest.vectors.STATUS_*)"),
)

CHANNEL_NAMES: tuple[str, ...] = tuple(c.name for c in CHANNELS)
CHANNEL_INDEX: dict[str, int] = {c.name: i for i, c in enumerate(CHANNELS)}
UNITS: dict[str, str] = {c.name: c.unit for c in CHANNELS}
N_CHANNELS = len(CHANNELS)

# Column indices, as plain ints, for compiled per-step code (numba freezes module globals).
COL_TIME_S = 0
COL_CYCLE_INDEX = 1
COL_CYCLE_TIME_S = 2
COL_DEMAND_SPEED_KMH = 3
COL_DEMAND_SPEED_RPM = 4
COL_DEMAND_TORQUE_NM = 5
COL_DEMAND_BRAKE_POWER_W = 6
COL_CMD_SPEED_RPM = 7
COL_CMD_TORQUE_NM = 8
COL_MEAS_SPEED_RPM = 9
COL_MEAS_SPEED_KMH = 10
COL_MEAS_TORQUE_NM = 11
COL_DC_VOLTAGE_V = 12
COL_DC_CURRENT_A = 13
COL_DC_POWER_W = 14
COL_SOC = 15
COL_OCV_V = 16
COL_WINDING_TEMP_C = 17
COL_INVERTER_TEMP_C = 18
COL_STATUS_BITS = 19

assert CHANNEL_INDEX["status_bits"] == COL_STATUS_BITS == N_CHANNELS - 1
