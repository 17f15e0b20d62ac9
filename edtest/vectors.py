"""The contract between the control system and every bench: the command and measurement vectors.

Each control step the control system sends one command vector and reads back one measurement
vector. Both are plain float64 arrays indexed by the constants below (plain ints, so that numba
freezes them as compile-time constants), so that the same per-step code runs in a compiled kernel
(SimBench), in the real-time CAN loop (CanBench) and in the bench emulator. This module imports
nothing from edtest: control, plant, bench and run all stand on it.

Commands (``CMD_*``)
    dynamometer speed command (motor shaft, rpm), motor-controller torque command (N*m), the
    battery simulator's model state (voltage set-point = OCV(SOC), V; internal resistance, ohm;
    discharge and charge current limits, A) and an enable flag (1 = run, 0 = safe state).

Measurements (``MEAS_*``)
    motor speed (rpm), shaft torque (N*m), DC voltage (V) and current (A, + = discharge),
    winding and inverter temperature (degC), fault bits, status bits, and the age of the newest
    feedback (s), which the limit monitor compares with the feedback timeout.
"""

from __future__ import annotations

import numpy as np

# --- command vector -------------------------------------------------------------------------
CMD_SPEED_RPM = 0
CMD_TORQUE_NM = 1
CMD_BAT_VOLTAGE_V = 2
CMD_BAT_RESISTANCE_OHM = 3
CMD_BAT_MAX_DISCHARGE_A = 4
CMD_BAT_MAX_CHARGE_A = 5
CMD_ENABLE = 6
N_CMD = 7

# --- measurement vector ---------------------------------------------------------------------
MEAS_SPEED_RPM = 0
MEAS_TORQUE_NM = 1
MEAS_DC_VOLTAGE_V = 2
MEAS_DC_CURRENT_A = 3
MEAS_WINDING_TEMP_C = 4
MEAS_INVERTER_TEMP_C = 5
MEAS_FAULT_BITS = 6
MEAS_STATUS_BITS = 7
MEAS_FEEDBACK_AGE_S = 8
N_MEAS = 9

# --- fault bits (MEAS_FAULT_BITS): set by the device or the bench, any one stops the run ------
FAULT_EDS = 1  # motor controller reports a fault
FAULT_DYNO = 2  # dynamometer / frequency converter fault
FAULT_BATTERY_SIM = 4  # battery simulator fault
FAULT_COMM_TIMEOUT = 8  # feedback missing for longer than the timeout
FAULT_ALIVE_COUNTER = 16  # an alive counter stopped or jumped
FAULT_CHECKSUM = 32  # a frame with a bad checksum

# --- status bits (MEAS_STATUS_BITS): informative, recorded, never stop the run ---------------
STATUS_CURRENT_LIMITED = 1  # battery simulator clipped the current at a limit
STATUS_TORQUE_LIMITED = 2  # EDS clipped the torque command at its envelope
STATUS_POWER_LIMITED = 4  # battery could not supply the requested power (max-power point)
STATUS_DYNO_LIMITED = 8  # dynamometer at its torque limit


def new_command() -> np.ndarray:
    """A zeroed command vector (enable = 0: safe state)."""
    return np.zeros(N_CMD, dtype=np.float64)


def new_measurement() -> np.ndarray:
    """A zeroed measurement vector."""
    return np.zeros(N_MEAS, dtype=np.float64)
