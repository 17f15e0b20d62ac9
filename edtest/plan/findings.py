"""What every envelope check of a plan shares: the :class:`Finding`, where it is placed, and the
demand of the cycle with the EDS envelope at each sample (:class:`Context`, SI).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from edtest.constants import J_PER_KWH, PCT_PER_UNIT
from edtest.errors import PlanError
from edtest.params import TestSetup
from edtest.plan.yamlfile import PathKey, dotted
from edtest.plant.eds import torque_envelope_nm
from edtest.vehicle import Demand

Severity = Literal["error", "warning"]
#: ``place(path)`` -> (file, line) of the plan value at ``path`` (line None when unknown).
Place = Callable[[PathKey], tuple[str, int | None]]


@dataclass(frozen=True)
class Finding:
    """One envelope problem of a plan.

    Attributes
    ----------
    severity
        ``"error"`` (the plan cannot be run as written) or ``"warning"``.
    field
        Dotted plan path of the value concerned, e.g. ``eds.max_power_kw``.
    message
        What the cycle demands, where, and what the limit gives, with units.
    file, line
        Where that value was written (the plan, or its vehicle file); line None when unknown.
    """

    severity: Severity
    field: str
    message: str
    file: str
    line: int | None = None

    def error(self) -> PlanError:
        """This finding as a :class:`~edtest.errors.PlanError` (for a refusal)."""
        return PlanError(self.message, file=self.file, line=self.line, field=self.field)

    def format(self) -> str:
        """One line: ``plan.yaml:31 eds.max_power_kw: [warning: ]the cycle demands ...``."""
        where = self.file + (f":{self.line}" if self.line else "")
        prefix = "warning: " if self.severity == "warning" else ""
        return f"{where} {self.field}: {prefix}{self.message}"


@dataclass(frozen=True)
class Context:
    """The demand of one cycle with the envelope values it is compared with (SI)."""

    demand: Demand
    setup: TestSetup
    hold_s: np.ndarray  # how long each sample holds, s (0 for the last)
    omega_radps: np.ndarray
    delivered_nm: np.ndarray  # the demand clipped to the EDS envelope
    t_max_nm: np.ndarray  # motoring limit at each sample (0 above max speed)
    t_min_nm: np.ndarray  # regen limit at each sample (<= 0)

    def at(self, k: int) -> str:
        """``t = 612.0 s`` of sample ``k``."""
        return f"t = {self.demand.time_s[k]:.1f} s"


def context(demand: Demand, setup: TestSetup) -> Context:
    """The demand with its hold times and the EDS envelope at each sample."""
    eds = setup.eds
    t = demand.time_s
    hold = np.append(np.diff(t), 0.0)
    w = demand.motor_speed_radps
    t_max, t_min = torque_envelope_nm(np.maximum(w, 0.0), eds.max_torque_nm, eds.max_power_w,
                                      math.inf, eds.max_regen_torque_nm, eds.max_regen_power_w)
    t_max = np.where(demand.motor_speed_rpm >= eds.max_speed_rpm, 0.0, t_max)
    delivered = np.clip(demand.motor_torque_nm, t_min, t_max)
    return Context(demand, setup, hold, w, delivered, t_max, t_min)


def kwh(power_w: np.ndarray, hold_s: np.ndarray) -> float:
    """Energy of ``power_w`` (W) held ``hold_s`` (s) per sample, kWh."""
    return float(np.sum(power_w * hold_s) / J_PER_KWH)


def pct(part: float, whole: float) -> float:
    """``part`` as a percentage of ``whole`` (0 when ``whole`` is not positive)."""
    return PCT_PER_UNIT * part / whole if whole > 0 else 0.0


def finding(severity: Severity, path: PathKey, place: Place, message: str) -> Finding:
    """A finding about the plan value at ``path``, placed where that value was written."""
    file, line = place(path)
    return Finding(severity, dotted(path), message, file, line)
