"""EDS efficiency over a region of the operating plane (the paper's Table 2 points).

A region is a speed range (rpm) and a torque range (N*m) of the measured operating point. Over the
samples inside it the efficiency is energy-weighted:

- motoring (torque > 0): eta = sum(mechanical energy) / sum(DC energy);
- regeneration (torque < 0): eta = sum(DC energy) / sum(mechanical energy) (inverted: the
  shaft drives, the battery receives).

Mechanical energy is the flange's, ``meas_torque_nm * meas_speed`` (rad/s) summed, plus the
change of the rotor's kinetic energy over each stretch spent in the region (below). DC power is
``dc_power_w`` = U*I. The simulated plant's DC power carries every loss of the EDS (motor and
inverter), so this is the system efficiency, the figure a road test's DC-side logging gives.

The rotor's kinetic energy
    GB/T 18488 measures efficiency at steady operating points, where the flange carries all of the
    motor's mechanical power. On a driving cycle the rotor (inertia J, the EDS's
    ``rotor_inertia_kgm2``) speeds up and slows down between the air gap and the flange: when the
    bus pulls away, part of the converted power goes into the rotor and never reaches the flange
    (the flange under-reads the EDS's efficiency); when it brakes, the rotor's kinetic energy is
    converted on top of what the flange delivers (regeneration over-reads it: +1.5 points on the
    CCBC bus). The metric adds the rotor's kinetic energy change back, exactly, stretch by stretch:
    over samples i0..i1 inside the region, sum(J omega alpha dt) = J (omega_i1^2 - omega_i0^2) / 2
    (no derivative of a noisy, quantised speed is needed; each end point's speed error costs
    J omega d_omega, joules). So every sample counts, transients included, and the figure is the
    one the steady-state method gives at the same points.

A region that was never visited gives NaN with a reason (the check fails with that message).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from edtest.constants import J_PER_KWH, PCT_PER_UNIT, rpm_to_radps
from edtest.errors import InputError
from edtest.metrics._arrays import Columns, column
from edtest.record import RunRecord
from edtest.signals import COL_DC_POWER_W, COL_MEAS_SPEED_RPM, COL_MEAS_TORQUE_NM

Mode = Literal["motoring", "regeneration"]


@dataclass(frozen=True)
class RegionEfficiency:
    """Energy-weighted efficiency in one operating region.

    Attributes
    ----------
    efficiency_pct
        The efficiency, % (NaN when it cannot be computed; see ``reason``).
    mode
        ``"motoring"`` or ``"regeneration"``.
    mech_energy_kwh
        Mechanical energy through the shaft in the region, kWh (positive: out of the shaft when
        motoring, into it when regenerating).
    dc_energy_kwh
        DC energy in the region, kWh (positive: drawn when motoring, returned when regenerating).
    time_s
        Time spent in the region, s.
    n_samples
        Samples in the region.
    reason
        Why the efficiency is NaN, else "".
    """

    efficiency_pct: float
    mode: Mode
    mech_energy_kwh: float
    dc_energy_kwh: float
    time_s: float
    n_samples: int
    reason: str = ""

    @property
    def ok(self) -> bool:
        """True when the efficiency is a number."""
        return not math.isnan(self.efficiency_pct)


def _mode_of(torque_nm: tuple[float, float]) -> Mode:
    lo, hi = torque_nm
    if lo >= 0.0 and hi > 0.0:
        return "motoring"
    if hi <= 0.0 and lo < 0.0:
        return "regeneration"
    raise InputError(
        f"an operating region lies on one side of zero torque, got {lo:g}..{hi:g} N*m",
        field="torque_nm",
    )


def region_efficiency(
    speed_rpm: np.ndarray,
    torque_nm: np.ndarray,
    dc_power_w: np.ndarray,
    dt_s: float,
    speed_range_rpm: tuple[float, float],
    torque_range_nm: tuple[float, float],
    rotor_inertia_kgm2: float = 0.0,
) -> RegionEfficiency:
    """Energy-weighted EDS efficiency over the samples inside an operating region.

    Parameters
    ----------
    speed_rpm
        Measured motor speed, rpm.
    torque_nm
        Measured motor torque, N*m (negative = generating).
    dc_power_w
        DC power U*I, W (positive = discharge).
    dt_s
        Sample step, s.
    speed_range_rpm
        (low, high) speed of the region, rpm, inclusive.
    torque_range_nm
        (low, high) torque of the region, N*m, inclusive; both >= 0 (motoring, with torque > 0)
        or both <= 0 (regeneration, with torque < 0).
    rotor_inertia_kgm2
        The EDS rotor's inertia, kg*m^2: its kinetic energy change over each stretch in the
        region is added to the flange's energy (module docstring); 0 takes the flange alone.

    Returns
    -------
    RegionEfficiency

    Raises
    ------
    InputError
        When the torque range straddles zero or a range is reversed.
    """
    (n_lo, n_hi), (t_lo, t_hi) = speed_range_rpm, torque_range_nm
    if n_lo > n_hi or t_lo > t_hi:
        raise InputError(
            f"a region's range must be (low, high), got speed {n_lo:g}..{n_hi:g} rpm, "
            f"torque {t_lo:g}..{t_hi:g} N*m",
            field="region",
        )
    mode = _mode_of(torque_range_nm)
    inside = (speed_rpm >= n_lo) & (speed_rpm <= n_hi) & (torque_nm >= t_lo) & (torque_nm <= t_hi)
    inside &= (torque_nm > 0.0) if mode == "motoring" else (torque_nm < 0.0)
    n = int(np.count_nonzero(inside))
    label = f"{n_lo:g}-{n_hi:g} rpm, {t_lo:g}..{t_hi:g} N*m"
    if n == 0:
        return RegionEfficiency(
            math.nan, mode, 0.0, 0.0, 0.0, 0, f"operating region {label} was never visited"
        )
    sign = 1.0 if mode == "motoring" else -1.0
    mech_j = float(np.dot(torque_nm[inside], rpm_to_radps(speed_rpm[inside]))) * dt_s
    mech_j += rotor_kinetic_change_j(speed_rpm, inside, rotor_inertia_kgm2)
    mech_kwh = sign * mech_j / J_PER_KWH
    dc_kwh = sign * float(dc_power_w[inside].sum()) * dt_s / J_PER_KWH
    num, den = (mech_kwh, dc_kwh) if mode == "motoring" else (dc_kwh, mech_kwh)
    reason = ""
    if den <= 0.0:
        eff = math.nan
        reason = (
            f"operating region {label}: no {'DC' if mode == 'motoring' else 'mechanical'} "
            f"energy to divide by ({den:.3g} kWh over {n} samples)"
        )
    else:
        eff = PCT_PER_UNIT * num / den
    return RegionEfficiency(eff, mode, mech_kwh, dc_kwh, n * dt_s, n, reason)


def rotor_kinetic_change_j(speed_rpm: np.ndarray, inside: np.ndarray,
                           rotor_inertia_kgm2: float) -> float:
    """The rotor's kinetic energy gained over the stretches where ``inside`` holds, J.

    Over a stretch of samples i0..i1 the energy is J (omega_i1^2 - omega_i0^2) / 2, the exact
    sum of J omega alpha dt; the stretches' energies are added.

    Parameters
    ----------
    speed_rpm
        Measured motor speed, rpm.
    inside
        Boolean mask of the samples in the region.
    rotor_inertia_kgm2
        Rotor inertia, kg*m^2.
    """
    if rotor_inertia_kgm2 == 0.0 or not inside.any():
        return 0.0
    edges = np.diff(inside.astype(np.int8), prepend=np.int8(0), append=np.int8(0))
    first = np.flatnonzero(edges == 1)
    last = np.flatnonzero(edges == -1) - 1
    w_first, w_last = rpm_to_radps(speed_rpm[first]), rpm_to_radps(speed_rpm[last])
    return 0.5 * rotor_inertia_kgm2 * float(np.sum(w_last * w_last - w_first * w_first))


def region_columns(record: RunRecord) -> Columns:
    """The channels :func:`region_efficiency_of` reads, copied once for several regions."""
    return Columns(record, (COL_MEAS_SPEED_RPM, COL_MEAS_TORQUE_NM, COL_DC_POWER_W))


def region_efficiency_of(
    record: RunRecord,
    speed_range_rpm: tuple[float, float],
    torque_range_nm: tuple[float, float],
    columns: Columns | None = None,
) -> RegionEfficiency:
    """:func:`region_efficiency` of a record (measured speed and torque, ``dc_power_w``), the
    rotor's kinetic energy taken out with the EDS's ``rotor_inertia_kgm2`` of the record's setup.

    Pass one :class:`~edtest.metrics._arrays.Columns` of the record (``region_columns(record)``)
    when evaluating several regions, so the channels are copied once.
    """
    return region_efficiency(
        column(record, COL_MEAS_SPEED_RPM, columns),
        column(record, COL_MEAS_TORQUE_NM, columns),
        column(record, COL_DC_POWER_W, columns),
        record.dt_s,
        speed_range_rpm,
        torque_range_nm,
        record.setup.eds.rotor_inertia_kgm2,
    )
