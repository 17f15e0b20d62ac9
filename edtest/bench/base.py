"""The bench interface the run loop talks to, and cannot see behind.

Each control step the control system sends one command vector and reads back one measurement
vector (:mod:`edtest.vectors`: ``CMD_*``, ``MEAS_*``, fault and status bits).

A backend implements :meth:`Bench.exchange`. The run loop (:func:`edtest.run.block.run_block`)
drives many steps at once: by default it runs the shared per-step control function in Python
around ``exchange`` (what CanBench uses, paced in real time); a backend that can do better
(SimBench: one compiled kernel built from the same step functions) overrides
:meth:`Bench.run_block`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from edtest.signals import DBC_STEP

if TYPE_CHECKING:
    from edtest.control.system import ControlSystem


@dataclass(frozen=True)
class BenchIdentity:
    """What the report prints as the bench under test."""

    kind: str  # "sim", "virtual", "socketcan:can0", ...
    description: str
    details: dict[str, str] = field(default_factory=dict)
    #: The finest step (edtest's units) of the quantities the bench reports and is commanded
    #: in (rpm, N*m, V, A, degC): the run folder's storage grid follows it
    #: (:func:`edtest.signals.storage_quanta`). A simulated bench reports as its CAN twin, the
    #: shipped DBC, does.
    signal_step: float = DBC_STEP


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

    def run_block(self, demand: np.ndarray, n_steps: int, control: ControlSystem,
                  out: np.ndarray) -> tuple[int, int] | None:
        """Run up to ``n_steps`` control steps in the backend's own way, or ``None``.

        The default returns ``None``: the backend has no block runner of its own, and
        :func:`edtest.run.block.run_block` runs the shared control step in Python around
        :meth:`exchange`. Parameters and result as there.
        """
        return None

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

    def begin_phase(self, name: str) -> None:
        """A run phase (``"torque_step"``, ``"cycles"``) starts with the next step; a bench that
        writes times into its messages writes them on that phase's clock (default: nothing)."""

    def safe_stop(self, reason: str) -> None:
        """Bring the bench to its safe state: zero torque, dyno ramp-down, battery sim safe."""

    def close(self) -> None:
        """Release the bench (after :meth:`safe_stop`)."""

    def __enter__(self) -> Bench:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
