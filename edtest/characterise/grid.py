"""The operating-point grid of an efficiency-map sweep: which points, which are skipped, in what order.

Points are speeds x torques (absolute N*m, or fractions of the declared envelope at each speed:
+1 the peak motoring torque, -1 the peak generating torque), at each DC voltage. A point is
skipped, and listed with the reason, when it lies beyond the declared envelope (torque above
T_max(N) or below T_min(N), speed above the maximum), beyond the dynamometer (torque or speed),
or where efficiency is undefined (zero torque). The order is by speed, serpentine in torque:
up the torques at the first speed, down at the next, so that consecutive points are neighbours
and the dyno and the EDS move little.
"""

from __future__ import annotations

from dataclasses import dataclass

from edtest.constants import RPM_PER_RADPS
from edtest.params import DynoParams, EdsParams
from edtest.plant.eds import torque_envelope

#: Relative margin inside which a point on the envelope counts as on it (rounding of fractions).
ENVELOPE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class GridPoint:
    """One operating point to measure.

    Attributes
    ----------
    index
        Position in the measuring order (0-based, over all voltages).
    dc_voltage_v, speed_rpm, torque_nm
        The set-points (torque negative: generating).
    fraction
        The torque as a fraction of the envelope at this speed (+1 / -1 on the envelope).
    """

    index: int
    dc_voltage_v: float
    speed_rpm: float
    torque_nm: float
    fraction: float

    @property
    def quadrant(self) -> str:
        """``motoring`` (T > 0) or ``generating`` (T < 0)."""
        return "motoring" if self.torque_nm > 0.0 else "generating"


@dataclass(frozen=True)
class SkippedPoint:
    """A grid point that is not measured, and why."""

    dc_voltage_v: float
    speed_rpm: float
    torque_nm: float
    reason: str


def envelope_nm(speed_rpm: float, eds: EdsParams) -> tuple[float, float]:
    """The declared envelope at a speed: (peak motoring torque >= 0, peak generating <= 0), N*m."""
    return torque_envelope(speed_rpm / RPM_PER_RADPS, eds.max_torque_nm, eds.max_power_w,
                           eds.max_speed_rpm / RPM_PER_RADPS, eds.max_regen_torque_nm,
                           eds.max_regen_power_w)


def _why_skipped(speed: float, torque: float, eds: EdsParams, dyno: DynoParams) -> str:
    t_max, t_min = envelope_nm(speed, eds)
    if torque == 0.0:
        return "zero torque: no shaft power, efficiency undefined"
    if speed > eds.max_speed_rpm:
        return f"above the EDS's maximum speed {eds.max_speed_rpm:g} rpm"
    if torque > t_max * (1.0 + ENVELOPE_TOLERANCE):
        return f"beyond the motoring envelope ({t_max:.1f} N*m at {speed:g} rpm)"
    if torque < t_min * (1.0 + ENVELOPE_TOLERANCE):
        return f"beyond the generating envelope ({t_min:.1f} N*m at {speed:g} rpm)"
    if speed > dyno.max_speed_rpm / dyno.gearbox_ratio:
        return f"above the dynamometer's maximum speed {dyno.max_speed_rpm:g} rpm"
    if abs(torque) > dyno.max_torque_nm:
        return f"beyond the dynamometer's torque {dyno.max_torque_nm:g} N*m"
    return ""


def build_grid(voltages_v: list[float], speeds_rpm: list[float], *,
               torques_nm: list[float] | None = None, fractions: list[float] | None = None,
               eds: EdsParams, dyno: DynoParams) -> tuple[list[GridPoint], list[SkippedPoint]]:
    """The points to measure, in measuring order, and the points skipped.

    Parameters
    ----------
    voltages_v, speeds_rpm
        DC voltages and (increasing) speeds of the grid.
    torques_nm, fractions
        Exactly one: absolute torques, N*m, or fractions of the envelope in [-1, 1].
    eds, dyno
        The declared EDS (its envelope) and the dynamometer's limits.
    """
    if (torques_nm is None) == (fractions is None):
        raise ValueError("give exactly one of torques_nm or fractions")
    points: list[GridPoint] = []
    skipped: list[SkippedPoint] = []
    line = 0
    for voltage in voltages_v:
        for speed in sorted(speeds_rpm):
            t_max, t_min = envelope_nm(speed, eds)
            if torques_nm is not None:
                wanted = [(t, t / t_max if t > 0 and t_max > 0 else
                           (-t / t_min if t < 0 and t_min < 0 else 0.0)) for t in torques_nm]
            else:
                assert fractions is not None
                wanted = [(f * t_max if f >= 0 else -f * t_min, f) for f in fractions]
            wanted.sort(key=lambda tf: tf[0])
            if line % 2 == 1:
                wanted.reverse()  # serpentine: every other speed line runs down the torques
            measured_here = 0
            for torque, fraction in wanted:
                reason = _why_skipped(speed, torque, eds, dyno)
                if reason:
                    skipped.append(SkippedPoint(voltage, speed, torque, reason))
                    continue
                points.append(GridPoint(len(points), voltage, speed, torque, fraction))
                measured_here += 1
            if measured_here:
                line += 1
    return points, skipped
