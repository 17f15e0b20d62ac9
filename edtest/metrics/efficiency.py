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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from edtest.constants import J_PER_KWH, PCT_PER_UNIT, rpm_to_radps
from edtest.errors import InputError
from edtest.metrics._arrays import BLOCK_ROWS, Columns, block_reader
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
    _check_ranges(speed_range_rpm, torque_range_nm)

    def read(a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return speed_rpm[a:b], torque_nm[a:b], dc_power_w[a:b]

    return region_in_blocks(read, int(speed_rpm.size), dt_s, speed_range_rpm, torque_range_nm,
                            rotor_inertia_kgm2)


def _check_ranges(speed_range_rpm: tuple[float, float],
                  torque_range_nm: tuple[float, float]) -> None:
    """Refuse a reversed range (and, through :func:`_mode_of`, one straddling zero torque)."""
    (n_lo, n_hi), (t_lo, t_hi) = speed_range_rpm, torque_range_nm
    if n_lo > n_hi or t_lo > t_hi:
        raise InputError(
            f"a region's range must be (low, high), got speed {n_lo:g}..{n_hi:g} rpm, "
            f"torque {t_lo:g}..{t_hi:g} N*m",
            field="region",
        )
    _mode_of(torque_range_nm)


def region_in_blocks(read: Callable[[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]],
                     n_rows: int, dt_s: float, speed_range_rpm: tuple[float, float],
                     torque_range_nm: tuple[float, float],
                     rotor_inertia_kgm2: float = 0.0) -> RegionEfficiency:
    """:func:`region_efficiency` of ``n_rows`` rows read ``BLOCK_ROWS`` at a time by
    ``read(a, b)`` (-> speed rpm, torque N*m, DC power W of rows ``a..b``).

    The sums are gathered over the blocks; the rotor's kinetic energy is taken at the first and
    last sample of each stretch in the region, a stretch that crosses a block boundary counted
    once (:class:`_Stretches`).
    """
    (n_lo, n_hi), (t_lo, t_hi) = speed_range_rpm, torque_range_nm
    mode = _mode_of(torque_range_nm)
    n, mech_j, dc_j = 0, 0.0, 0.0
    stretches = _Stretches()
    for a in range(0, n_rows, BLOCK_ROWS):
        speed, torque, dc = read(a, min(a + BLOCK_ROWS, n_rows))
        inside = (speed >= n_lo) & (speed <= n_hi) & (torque >= t_lo) & (torque <= t_hi)
        inside &= (torque > 0.0) if mode == "motoring" else (torque < 0.0)
        n += int(np.count_nonzero(inside))
        mech_j += float(np.dot(torque[inside], rpm_to_radps(speed[inside]))) * dt_s
        dc_j += float(dc[inside].sum())
        if rotor_inertia_kgm2 != 0.0:
            stretches.add(inside, rpm_to_radps(speed))
    mech_j += 0.5 * rotor_inertia_kgm2 * stretches.w2_gain()
    label = f"{n_lo:g}-{n_hi:g} rpm, {t_lo:g}..{t_hi:g} N*m"
    if n == 0:
        return RegionEfficiency(
            math.nan, mode, 0.0, 0.0, 0.0, 0, f"operating region {label} was never visited"
        )
    sign = 1.0 if mode == "motoring" else -1.0
    mech_kwh = sign * mech_j / J_PER_KWH
    dc_kwh = sign * dc_j * dt_s / J_PER_KWH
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


class _Stretches:
    """The stretches of a region mask fed a block at a time: the sum over them of
    omega_last^2 - omega_first^2 (rad/s squared), a stretch across blocks counted once."""

    def __init__(self) -> None:
        self.inside_before = False  # the last sample of the block before was in the region
        self.w_before = 0.0  # its speed, rad/s
        self.total = 0.0

    def add(self, inside: np.ndarray, w_radps: np.ndarray) -> None:
        """One block: its mask and its speeds, rad/s."""
        if not inside.size:
            return
        edges = np.diff(inside.astype(np.int8), prepend=np.int8(self.inside_before))
        first = np.flatnonzero(edges == 1)
        ends = np.flatnonzero(edges == -1)  # the sample after a stretch's last
        w_first = w_radps[first]
        w_last = np.where(ends > 0, w_radps[np.maximum(ends - 1, 0)], self.w_before)
        self.total += float(np.sum(w_last * w_last)) - float(np.sum(w_first * w_first))
        self.inside_before, self.w_before = bool(inside[-1]), float(w_radps[-1])

    def w2_gain(self) -> float:
        """The sum, a stretch still open at the end closed at the last sample."""
        if self.inside_before:
            return self.total + self.w_before * self.w_before
        return self.total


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
    _check_ranges(speed_range_rpm, torque_range_nm)
    read = block_reader(record, (COL_MEAS_SPEED_RPM, COL_MEAS_TORQUE_NM, COL_DC_POWER_W), columns)

    def triple(a: int, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        speed, torque, dc = read(a, b)
        return speed, torque, dc

    return region_in_blocks(triple, record.n_steps, record.dt_s, speed_range_rpm,
                            torque_range_nm, record.setup.eds.rotor_inertia_kgm2)
