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

if TYPE_CHECKING:
    from edtest.control.system import ControlSystem


@dataclass(frozen=True)
class BenchIdentity:
    """What the report prints as the bench under test."""

    kind: str  # "sim", "virtual", "socketcan:can0", ...
    description: str
    details: dict[str, str] = field(default_factory=dict)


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

    def safe_stop(self, reason: str) -> None:
        """Bring the bench to its safe state: zero torque, dyno ramp-down, battery sim safe."""

    def close(self) -> None:
        """Release the bench (after :meth:`safe_stop`)."""

    def __enter__(self) -> "Bench":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
