"""What the bench emulator's devices receive and answer: the device of each command signal, the
fault injections of tests and dry runs, and the feedback values from the plant's measurement.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from edtest.bench.codec import MessageCodec
from edtest.vectors import (
    FAULT_BATTERY_SIM,
    FAULT_DYNO,
    FAULT_EDS,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_STATUS_BITS,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
    STATUS_CURRENT_LIMITED,
    STATUS_DYNO_LIMITED,
    STATUS_POWER_LIMITED,
    STATUS_TORQUE_LIMITED,
)

Device = Literal["dyno", "eds", "bat", "estop"]
#: The device that receives each logical command signal.
DEVICE_OF: dict[str, Device] = {
    "cmd_speed_rpm": "dyno", "dyno_ramp_rate_rpm_per_s": "dyno", "dyno_mode": "dyno",
    "cmd_torque_nm": "eds", "eds_mode": "eds",
    "cmd_bat_voltage_v": "bat", "cmd_bat_resistance_ohm": "bat", "cmd_bat_max_discharge_a": "bat",
    "cmd_bat_max_charge_a": "bat", "bat_mode": "bat", "emergency_stop": "estop",
}
MODE_OF: dict[Device, str] = {"dyno": "dyno_mode", "eds": "eds_mode", "bat": "bat_mode"}


def device_of(codec: MessageCodec) -> Device:
    """The device that receives the command message of ``codec`` (by its first signal)."""
    return DEVICE_OF.get(codec.logical_names[0], "eds") if codec.logical_names else "eds"


@dataclass
class Injection:
    """A fault the emulator plays from plant time ``at_s`` on (for tests and dry runs).

    ``kind``: ``stop_feedback`` (send nothing more; ``target`` a message name or "" for all),
    ``freeze_counter`` / ``jump_counter`` / ``bad_checksum`` (on message ``target``),
    ``device_fault`` (``target`` = dyno | eds | bat), ``runaway`` (the dynamometer stops
    following its set-point and modes and accelerates at ``value`` rpm/s, 0: holds its speed,
    until the emergency stop trips it; the e-stop chain is hard-wired, separate from the
    converter's control).
    """

    kind: Literal["stop_feedback", "freeze_counter", "jump_counter", "bad_checksum", "device_fault",
                  "runaway"]
    at_s: float
    target: str = ""
    value: float = 0.0


def feedback_values(meas: np.ndarray, values: dict[str, Any], faults_latched: dict[Device, str], *,
                    estopped: bool, ramping: bool) -> dict[str, Any]:
    """The values of the feedback signals (logical units) from the plant's measurement vector.

    Parameters
    ----------
    meas
        The plant's measurement vector (``MEAS_*`` indices and units).
    values
        The command signals received so far (logical names; the modes decide what is echoed).
    faults_latched
        The devices with a latched fault (their fault flag is set; the battery simulator's
        output is off: 0 V, 0 A, D3).
    estopped
        The emergency stop has tripped: every mode echo is idle.
    ramping
        The dynamometer ramps to standstill: its mode echo is RampDown.
    """
    m = meas
    status, faults = int(m[MEAS_STATUS_BITS]), int(m[MEAS_FAULT_BITS])
    v = values
    bat_on = v.get("bat_mode", "run") == "run" and "bat" not in faults_latched
    volts, amps = (m[MEAS_DC_VOLTAGE_V], m[MEAS_DC_CURRENT_A]) if bat_on else (0.0, 0.0)  # D3
    return {
        "meas_speed_rpm": m[MEAS_SPEED_RPM], "meas_torque_nm": m[MEAS_TORQUE_NM],
        "eds_speed_rpm": m[MEAS_SPEED_RPM], "eds_torque_nm": m[MEAS_TORQUE_NM],
        "dc_voltage_v": volts, "dc_current_a": amps,
        "eds_dc_voltage_v": volts, "eds_dc_current_a": amps,
        "winding_temp_c": m[MEAS_WINDING_TEMP_C], "inverter_temp_c": m[MEAS_INVERTER_TEMP_C],
        "dyno_fault": float("dyno" in faults_latched or bool(faults & FAULT_DYNO)),
        "eds_fault": float("eds" in faults_latched or bool(faults & FAULT_EDS)),
        "bat_fault": float("bat" in faults_latched or bool(faults & FAULT_BATTERY_SIM)),
        "dyno_limited": float(bool(status & STATUS_DYNO_LIMITED)),
        "torque_limited": float(bool(status & STATUS_TORQUE_LIMITED)),
        "current_limited": float(bool(status & STATUS_CURRENT_LIMITED)),
        "power_limited": float(bool(status & STATUS_POWER_LIMITED)),
        "dyno_mode_fb": "idle" if estopped else (
            "ramp_down" if ramping else v.get("dyno_mode", "idle")),
        "eds_mode_fb": "idle" if estopped else v.get("eds_mode", "idle"),
        "bat_mode_fb": "idle" if estopped else ("run" if bat_on else "idle"),
    }
