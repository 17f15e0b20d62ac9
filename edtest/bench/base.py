"""The bench interface the run loop talks to, and cannot see behind.

Each control step the control system sends one command vector and reads back one measurement
vector. Both are plain float64 arrays indexed by the constants below, so that the same per-step
code runs in a compiled kernel (SimBench), in the real-time CAN loop (CanBench) and in the bench
emulator.

Commands (``CMD_*``)
    dynamometer speed command (motor shaft, rpm), motor-controller torque command (N*m), the
    battery simulator's model state (voltage set-point = OCV(SOC), V; internal resistance, ohm;
    discharge and charge current limits, A) and an enable flag (1 = run, 0 = safe state).

Measurements (``MEAS_*``)
    motor speed (rpm), shaft torque (N*m), DC voltage (V) and current (A, + = discharge),
    winding and inverter temperature (degC), fault bits, status bits, and the age of the newest
    feedback (s), which the limit monitor compares with the feedback timeout.

A backend implements :meth:`Bench.exchange`. :meth:`Bench.run_block` drives many steps at once;
the default runs the shared per-step control function in Python around ``exchange`` (what
CanBench uses, paced in real time); SimBench overrides it with one compiled kernel built from the
same step functions.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from edtest.control.system import ControlSystem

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
#: The battery simulator (BMS) or the EDS asks the test to end (a stop or derating flag): not a
#: fault, the standard end of a range test; the run ends normally (``termination.stop_on_request``).
STATUS_STOP_REQUEST = 16


@dataclass(frozen=True)
class BenchIdentity:
    """What the report prints as the bench under test."""

    kind: str  # "sim", "virtual", "socketcan:can0", ...
    description: str
    details: dict[str, str] = field(default_factory=dict)


def new_command() -> np.ndarray:
    """A zeroed command vector (enable = 0: safe state)."""
    return np.zeros(N_CMD, dtype=np.float64)


def new_measurement() -> np.ndarray:
    """A zeroed measurement vector."""
    return np.zeros(N_MEAS, dtype=np.float64)


class Bench(ABC):
    """A bench: dynamometer system + EDS under test + battery simulator, however reached.

    Use as a context manager; ``close`` always leaves the devices in their safe state.
    """

    identity: BenchIdentity

    @abstractmethod
    def exchange(self, cmd: np.ndarray) -> np.ndarray:
        """Send one command vector, wait for the step to pass, return the newest measurements.

        Parameters
        ----------
        cmd
            Command vector, float64[N_CMD], SI units as in the ``CMD_*`` constants.

        Returns
        -------
        numpy.ndarray
            Measurement vector, float64[N_MEAS].
        """

    def run_block(self, demand: np.ndarray, n_steps: int, control: "ControlSystem",
                  out: np.ndarray) -> tuple[int, int]:
        """Run up to ``n_steps`` control steps: the shared control step, then :meth:`exchange`.

        Parameters
        ----------
        demand
            Demand block, float64[n_steps + look-ahead, N_DEMAND]
            (``edtest.control.preview.D_*`` columns).
        n_steps
            Steps to run (fewer if the control step reports a stop).
        control
            The control system (``edtest.control.system.make_control``); its ``meas`` must hold
            the newest measurement, its state is advanced in place.
        out
            Recording rows, float[>= n_steps, N_CHANNELS]; row k is written at step k.

        Returns
        -------
        (steps, stop_code)
            Rows written and the stop code of the last step (0: none). On Ctrl-C the
            ``KeyboardInterrupt`` propagates; ``control.step`` counts the rows written.
        """
        from edtest.control.system import control_step  # control sits above the bench layer

        model, state, meas, cmd = control.model, control.state, control.meas, control.cmd
        for k in range(n_steps):
            code = control_step(k, demand, model, state, meas, cmd, out[k])
            if code != 0:
                return k + 1, code
            meas[:] = self.exchange(cmd)
        return n_steps, 0

    def extras(self) -> dict[str, Any]:
        """Backend-specific results the run keeps in ``RunRecord.extras`` (default: none)."""
        return {}

    def snapshot(self) -> dict[str, Any] | None:
        """The bench's own state to resume a run from (None: a physical bench, which restarts
        from rest; the run journal keeps what :meth:`restore` takes)."""
        return None

    def restore(self, state: dict[str, Any] | None) -> bool:
        """Put the bench back into a :meth:`snapshot`; False when it has no such state."""
        return False

    def safe_stop(self, reason: str) -> None:
        """Bring the bench to its safe state: zero torque, dyno ramp-down, battery sim safe."""

    def close(self) -> None:
        """Release the bench (after :meth:`safe_stop`)."""

    def __enter__(self) -> "Bench":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
