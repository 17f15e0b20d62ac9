"""The recorded channels of a run: name, unit, description, storage grid.

One list, used by the run loop (column order of the recording), the metrics, the MDF4/Parquet
writers (channel names and units) and the report. Every channel is recorded at every control step.

Storage grid (``quantum``): a run folder stores each channel rounded to a multiple of its
quantum, a power of two in the channel's unit, then as float32 (:func:`edtest.run.stream.stored`).
For the quantities the bench's DBC carries at 0.1 (rpm, N*m, V, A, degC) the quantum is
2**-7 = 0.0078, the largest power of two finer than a tenth of that step: a value decoded from
CAN moves by at most 0.0039 (4 % of one DBC step), the simulated sensors' noise (0.5 rpm, ...)
spans about 64 quanta, so nothing a sensor resolves is lost. Vehicle speeds are kept to
2**-12 km/h (0.24 m/h), powers to 1 W. The bits below the grid carry only noise and cost about
half the disk (a sample's low mantissa bits are then zero, which the files' byte-split
compression stores in almost nothing). A quantum of 0 keeps the channel's float32 as it is:
the time bases (float64 for the time), the counters and the SOC, a model state the stop rules
compare. ``--full-precision`` stores every channel in float64, unrounded.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Channel:
    """One recorded signal."""

    name: str
    unit: str
    description: str
    quantum: float = 0.0  # storage grid in ``unit`` (a power of two), 0: unrounded


#: Storage grids (see the module docstring): a tenth of the DBC's 0.1 step and finer; vehicle
#: speed; power.
DBC_Q = 2.0**-7
KMH_Q = 2.0**-12
WATT_Q = 1.0

CHANNELS: tuple[Channel, ...] = (
    Channel("time_s", "s", "time since the run started"),
    Channel("cycle_index", "1", "index of the driving cycle being driven (0-based)"),
    Channel("cycle_time_s", "s", "time within the current cycle"),
    Channel("demand_speed_kmh", "km/h", "vehicle speed of the driving cycle at this instant", KMH_Q),
    Channel("demand_speed_rpm", "rpm", "motor speed demand N_t from the vehicle model", DBC_Q),
    Channel("demand_torque_nm", "N*m", "motor torque demand T_t from the vehicle model", DBC_Q),
    Channel("demand_brake_power_w", "W", "friction-brake power of the vehicle model (physical rule)",
            WATT_Q),
    Channel("cmd_speed_rpm", "rpm", "speed command sent to the dynamometer (motor shaft)", DBC_Q),
    Channel("cmd_torque_nm", "N*m", "torque command sent to the motor controller", DBC_Q),
    Channel("meas_speed_rpm", "rpm", "measured motor speed", DBC_Q),
    Channel("meas_speed_kmh", "km/h", "measured motor speed as vehicle speed", KMH_Q),
    Channel("meas_torque_nm", "N*m", "measured motor shaft torque", DBC_Q),
    Channel("dc_voltage_v", "V", "measured DC-link voltage at the battery simulator", DBC_Q),
    Channel("dc_current_a", "A", "measured DC current (positive = discharge)", DBC_Q),
    Channel("dc_power_w", "W", "DC power U*I (positive = discharge)", WATT_Q),
    Channel("soc", "1", "battery model state of charge (0..1), on the plan's battery.soc_basis"),
    Channel("ocv_v", "V", "battery model open-circuit voltage OCV; the battery simulator's voltage "
            "set-point for R_int, for Thevenin the set-point is OCV less the RC overpotentials",
            DBC_Q),
    Channel("winding_temp_c", "degC", "measured motor winding temperature", DBC_Q),
    Channel("inverter_temp_c", "degC", "measured motor-controller (inverter) temperature", DBC_Q),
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
