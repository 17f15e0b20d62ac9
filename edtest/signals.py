"""The recorded channels of a run: name, unit, description, storage grid.

One list, used by the run loop (column order of the recording), the metrics, the MDF4/Parquet
writers (channel names and units) and the report. Every channel is recorded at every control step.

Storage grid: a run folder stores each channel rounded to a multiple of its quantum, a power of
two in the channel's unit, then as float32 (:func:`edtest.run.stream.stored`). The quantities a
bench reports through its DBC (rpm, N*m, V, A, degC: ``grid="dbc"``) are kept on the largest power
of two below the finest step of those signals (:func:`grid_below`): 2**-4 = 0.0625 for the 0.1 of
the shipped DBC (:data:`DBC_STEP`), 2**-7 for a lab DBC whose finest step is 0.01. A value read
from CAN then moves by less than half a DBC step, so rounding the stored value to the DBC's step
gives back exactly the value the device sent: nothing the bench reported is lost. The simulated
benches take the shipped DBC's step, as their CAN twin reports them; their sensors resolve far
less (the 1.46 rpm encoder step, 0.5 rpm of noise). Vehicle speeds are kept on 1/64 of that grid
in km/h (2**-10 km/h, 1 m/h: the speed of one grid step of the motor is 0.0018 km/h for the
bus), powers to 1 W. The bits below the grid carry only noise and cost most of the disk (a
sample's low mantissa bits are then zero, which the files' byte-split compression stores in
almost nothing). A quantum of 0 keeps the channel's float32 as it is: the time bases (float64
for the time), the counters and the SOC, a model state the stop rules compare.
``--full-precision`` stores every channel in float64, unrounded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Channel:
    """One recorded signal."""

    name: str
    unit: str
    description: str
    #: storage grid family (module docstring): "dbc", "kmh", "watt"; "": unrounded
    grid: str = ""


#: The step of the shipped DBC's physical signals (``edtest_bench.dbc``: rpm, N*m, V, A, degC).
DBC_STEP = 0.1
#: Vehicle-speed grid (km/h) per unit of the DBC quantities' grid.
KMH_PER_DBC_GRID = 2.0**-6
#: Power grid, W.
WATT_Q = 1.0
DBC, KMH, WATT = "dbc", "kmh", "watt"  # the grid families of the channel list below


def grid_below(step: float) -> float:
    """The largest power of two below ``step`` (> 0): a storage grid from which every value on
    ``step``'s grid comes back by rounding to it (the error is under half a step)."""
    return 2.0 ** (math.ceil(math.log2(step)) - 1)


CHANNELS: tuple[Channel, ...] = (
    Channel("time_s", "s", "time since the run started"),
    Channel("cycle_index", "1", "index of the driving cycle being driven (0-based)"),
    Channel("cycle_time_s", "s", "time within the current cycle"),
    Channel("demand_speed_kmh", "km/h", "vehicle speed of the driving cycle at this instant", KMH),
    Channel("demand_speed_rpm", "rpm", "motor speed demand N_t from the vehicle model", DBC),
    Channel("demand_torque_nm", "N*m", "motor torque demand T_t from the vehicle model", DBC),
    Channel("demand_brake_power_w", "W", "friction-brake power of the vehicle model (physical rule)",
            WATT),
    Channel("cmd_speed_rpm", "rpm", "speed command sent to the dynamometer (motor shaft)", DBC),
    Channel("cmd_torque_nm", "N*m", "torque command sent to the motor controller", DBC),
    Channel("meas_speed_rpm", "rpm", "measured motor speed", DBC),
    Channel("meas_speed_kmh", "km/h", "measured motor speed as vehicle speed", KMH),
    Channel("meas_torque_nm", "N*m", "measured motor shaft torque", DBC),
    Channel("dc_voltage_v", "V", "measured DC-link voltage at the battery simulator", DBC),
    Channel("dc_current_a", "A", "measured DC current (positive = discharge)", DBC),
    Channel("dc_power_w", "W", "DC power U*I (positive = discharge)", WATT),
    Channel("soc", "1", "battery model state of charge (0..1), on the plan's battery.soc_basis"),
    Channel("ocv_v", "V", "battery model open-circuit voltage OCV; the battery simulator's voltage "
            "set-point for R_int, for Thevenin the set-point is OCV less the RC overpotentials",
            DBC),
    Channel("winding_temp_c", "degC", "measured motor winding temperature", DBC),
    Channel("inverter_temp_c", "degC", "measured motor-controller (inverter) temperature", DBC),
    Channel("status_bits", "1", "bench status bits (see edtest.vectors.STATUS_*)"),
)

CHANNEL_NAMES: tuple[str, ...] = tuple(c.name for c in CHANNELS)
CHANNEL_INDEX: dict[str, int] = {c.name: i for i, c in enumerate(CHANNELS)}
UNITS: dict[str, str] = {c.name: c.unit for c in CHANNELS}
N_CHANNELS = len(CHANNELS)


def storage_quanta(step: float = DBC_STEP) -> tuple[float, ...]:
    """Storage grid of every channel (its unit; 0: unrounded) for a bench whose finest DBC step
    of the recorded quantities is ``step`` (the shipped DBC's by default)."""
    q = grid_below(step)
    family = {DBC: q, KMH: q * KMH_PER_DBC_GRID, WATT: WATT_Q, "": 0.0}
    return tuple(family[c.grid] for c in CHANNELS)


#: The storage grid of a run on the shipped DBC or a simulated bench.
QUANTA: tuple[float, ...] = storage_quanta()


def quanta_of(meta: dict[str, Any]) -> tuple[float, ...]:
    """The storage grid a run recorded with (its meta ``storage_grid``: name -> quantum, the
    unrounded channels left out), or :data:`QUANTA` for a record that does not say."""
    grid = meta.get("storage_grid")
    if not isinstance(grid, dict):
        return QUANTA
    return tuple(float(grid.get(c.name, 0.0)) for c in CHANNELS)


def grid_meta(quanta: tuple[float, ...]) -> dict[str, float]:
    """``quanta`` as a run's meta ``storage_grid`` (the rounded channels only)."""
    return {c.name: q for c, q in zip(CHANNELS, quanta, strict=True) if q}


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
