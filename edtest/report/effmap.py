"""The EDS efficiency map behind the operating-point plot, and where the run operated on it.

The map file is ``setup.eds.efficiency_map_file`` (relative to the ``edtest`` package, or an
absolute path). It is read with the EDS model's loader (``edtest.plant.eds.map_arrays``): the map
exactly as the plant used it, rescaled to the EDS's peak efficiency. A map that cannot be read is
reported, not fatal: the plot then shows the operating points alone and says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import edtest
from edtest.constants import PCT_PER_UNIT, RPM_PER_RADPS, rpm_to_radps
from edtest.errors import EdtestError
from edtest.kernels import cached_kernel
from edtest.params import EdsParams
from edtest.plant.eds import map_arrays, resolve_map_path, torque_envelope_nm
from edtest.record import RunRecord
from edtest.signals import COL_DC_POWER_W, COL_MEAS_SPEED_RPM, COL_MEAS_TORQUE_NM

#: rad/s per rpm (ω = N · 2π/60), a constant for the compiled kernel.
RAD_PER_RPM_S = float(rpm_to_radps(1.0))


@dataclass(frozen=True)
class MapGrid:
    """An efficiency map on a grid: eta[i_speed, j_torque] as a fraction (NaN = not defined)."""

    speed_rpm: np.ndarray
    torque_nm: np.ndarray
    efficiency: np.ndarray
    path: str


def map_path(eds: EdsParams) -> Path:
    """The map file's path, resolved as the EDS model resolves it (``resolve_map_path``)."""
    return resolve_map_path(eds.efficiency_map_file)


def map_display_name(eds: EdsParams) -> str:
    """The map file as a reader should see it, never an absolute path of the machine that ran:
    ``edtest/...`` inside the edtest package, a relative path as the plan gives it, else the
    file's name."""
    path = map_path(eds)
    package = Path(edtest.__file__).resolve().parent
    try:
        return "edtest/" + path.resolve().relative_to(package).as_posix()
    except ValueError:
        given = Path(str(eds.efficiency_map_file))
        return given.name if given.is_absolute() else given.as_posix()


def load_map(eds: EdsParams) -> tuple[MapGrid | None, str]:
    """Read the EDS efficiency map for plotting, with the EDS model's own loader.

    Returns
    -------
    (grid, reason)
        ``grid`` or ``None``; ``reason`` says why there is no grid (``""`` when there is one).
    """
    if not eds.efficiency_map_file:
        return None, "the EDS names no efficiency map file"
    try:
        n, t, eta = map_arrays(eds)
    except EdtestError as exc:
        return None, f"efficiency map not readable: {exc}"
    return MapGrid(n, t, eta, str(map_path(eds))), ""


@dataclass(frozen=True)
class OperatingGrid:
    """Where the run operated: time and energies per (speed, torque) cell.

    Attributes
    ----------
    speed_edges_rpm, torque_edges_nm
        Cell edges, rpm and N*m.
    time_s
        Time spent per cell, s, [n_speed, n_torque].
    mech_j, dc_j
        Shaft energy T·ω·dt and DC energy U·I·dt per cell, J (signed as measured).
    """

    speed_edges_rpm: np.ndarray
    torque_edges_nm: np.ndarray
    time_s: np.ndarray
    mech_j: np.ndarray
    dc_j: np.ndarray


def operating_grid(
    speed_rpm: np.ndarray, torque_nm: np.ndarray, dc_power_w: np.ndarray, dt_s: float,
    eds: EdsParams, n_speed: int = 70, n_torque: int = 60,
) -> OperatingGrid:
    """Bin every sample (full rate) into speed/torque cells over the EDS envelope.

    Cells span 0 … max speed and −peak regen … peak torque of ``eds``; samples outside are
    clipped into the edge cells. One compiled pass; the inputs may be strided columns of the
    record (they are not copied).
    """
    n_edges = np.linspace(0.0, max(eds.max_speed_rpm, 1.0), n_speed + 1)
    t_edges = np.linspace(-max(eds.max_regen_torque_nm, 1.0), max(eds.max_torque_nm, 1.0),
                          n_torque + 1)
    acc = np.zeros((3, n_speed, n_torque))
    _bin_kernel(np.asarray(speed_rpm, dtype=float), np.asarray(torque_nm, dtype=float),
                np.asarray(dc_power_w, dtype=float), float(n_edges[0]),
                n_speed / (n_edges[-1] - n_edges[0]), float(t_edges[0]),
                n_torque / (t_edges[-1] - t_edges[0]), acc)
    return OperatingGrid(n_edges, t_edges, acc[0] * dt_s, acc[1] * dt_s, acc[2] * dt_s)


#: Rows of a record binned per block (a streamed run's record is read a block at a time).
BLOCK_ROWS = 1 << 20


def operating_grid_of(record: RunRecord, n_speed: int = 70, n_torque: int = 60) -> OperatingGrid:
    """:func:`operating_grid` of a record's measured speed, torque and DC power, binned a block
    of rows at a time in order: the same sums, bit for bit, as one pass."""
    eds, d, n = record.setup.eds, record.data, record.n_steps
    grid = operating_grid(np.zeros(0), np.zeros(0), np.zeros(0), 1.0, eds, n_speed, n_torque)
    acc = np.zeros((3, n_speed, n_torque))
    n_edges, t_edges = grid.speed_edges_rpm, grid.torque_edges_nm
    for a in range(0, n, BLOCK_ROWS):
        rows = slice(a, min(a + BLOCK_ROWS, n))
        _bin_kernel(np.asarray(d[rows, COL_MEAS_SPEED_RPM], dtype=float),
                    np.asarray(d[rows, COL_MEAS_TORQUE_NM], dtype=float),
                    np.asarray(d[rows, COL_DC_POWER_W], dtype=float), float(n_edges[0]),
                    n_speed / (n_edges[-1] - n_edges[0]), float(t_edges[0]),
                    n_torque / (t_edges[-1] - t_edges[0]), acc)
    dt = record.dt_s
    return OperatingGrid(n_edges, t_edges, acc[0] * dt, acc[1] * dt, acc[2] * dt)


@cached_kernel()
def _bin_kernel(n: np.ndarray, t: np.ndarray, p: np.ndarray, n0: float, n_scale: float,
                t0: float, t_scale: float, acc: np.ndarray) -> None:  # pragma: no cover
    """Samples per cell, Σ T·ω and Σ P per cell into ``acc[0..2]`` (NaN counts as 0; the
    arrays may be strided columns of the record: no copies)."""
    ns, nt = acc.shape[1], acc.shape[2]
    for k in range(n.shape[0]):
        nk, tk, pk = n[k], t[k], p[k]
        nk = nk if nk == nk else 0.0
        tk = tk if tk == tk else 0.0
        pk = pk if pk == pk else 0.0
        i = min(max(int((nk - n0) * n_scale), 0), ns - 1)
        j = min(max(int((tk - t0) * t_scale), 0), nt - 1)
        acc[0, i, j] += 1.0
        acc[1, i, j] += tk * nk * RAD_PER_RPM_S
        acc[2, i, j] += pk


def peak_measured_efficiency_pct(grid: OperatingGrid, min_energy_share: float = 0.01) -> float:
    """Highest energy-weighted motoring efficiency of any cell that carries real energy, %.

    Per cell with positive torque: eta = sum(T·ω·dt) / sum(U·I·dt). Only cells holding at least
    ``min_energy_share`` of the run's motoring DC energy count, so a cell visited for a few
    samples cannot set the figure. NaN when no cell qualifies.
    """
    centres = 0.5 * (grid.torque_edges_nm[1:] + grid.torque_edges_nm[:-1])
    motoring = (centres > 0.0)[None, :] & (grid.dc_j > 0.0) & (grid.mech_j > 0.0)
    total = float(grid.dc_j[motoring].sum())
    if total <= 0.0:
        return math.nan
    ok = motoring & (grid.dc_j >= min_energy_share * total)
    if not ok.any():
        return math.nan
    return float((grid.mech_j[ok] / grid.dc_j[ok]).max() * PCT_PER_UNIT)


def peak_map_efficiency_pct(mapgrid: MapGrid, grid: OperatingGrid) -> float:
    """Highest map efficiency at the map points inside cells the run operated in, %."""
    n_idx = np.searchsorted(grid.speed_edges_rpm, mapgrid.speed_rpm, side="right") - 1
    t_idx = np.searchsorted(grid.torque_edges_nm, mapgrid.torque_nm, side="right") - 1
    n_ok = (n_idx >= 0) & (n_idx < grid.time_s.shape[0])
    t_ok = (t_idx >= 0) & (t_idx < grid.time_s.shape[1])
    visited = np.zeros(mapgrid.efficiency.shape, bool)
    ii, jj = np.nonzero(n_ok[:, None] & t_ok[None, :])
    visited[ii, jj] = grid.time_s[n_idx[ii], t_idx[jj]] > 0.0
    values = np.where(visited, mapgrid.efficiency, np.nan)
    return float(np.nanmax(values) * PCT_PER_UNIT) if np.isfinite(values).any() else math.nan


def torque_envelope(eds: EdsParams, n_points: int = 200) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Motoring and regen torque limits over speed: (speed_rpm, max_nm, min_nm)."""
    n = np.linspace(0.0, eds.max_speed_rpm, n_points)
    return (n, *_torque_limits(eds, n))


def envelope_outline(eds: EdsParams,
                     n_points: int = 48) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The torque envelope to draw: (speed_rpm, max_nm, min_nm) at few, well-placed speeds.

    The speeds are 0, both corner speeds (constant torque meets constant power, motoring and
    regen), the maximum speed and ``n_points`` geometrically spaced speeds from the lower
    corner up: the polyline has the envelope's corners exactly and follows the constant-power
    hyperbolas with the same small relative chord error on every segment (0.02 % of the torque
    for the CCBC bus's EDS, 0.03 pt on the map figure), where 200 evenly spaced speeds cut the
    corner by 0.5 pt and spend a quarter of their points on the straight constant-torque
    stretch. The map figure uses it as the map's clip path too, which WeasyPrint draws again
    for every contour line and label.
    """
    top = max(float(eds.max_speed_rpm), 1.0)
    corners = [float(RPM_PER_RADPS * p / t)
               for p, t in ((eds.max_power_w, eds.max_torque_nm),
                            (eds.max_regen_power_w, eds.max_regen_torque_nm)) if p > 0 and t > 0]
    corners = [c for c in corners if 0.0 < c < top]
    above = np.geomspace(min(corners), top, n_points) if corners else np.zeros(0)
    n = np.unique(np.concatenate([[0.0, top], corners, above]))
    return (n, *_torque_limits(eds, n))


def _torque_limits(eds: EdsParams, speed_rpm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(max_nm, min_nm) of the EDS at ``speed_rpm``: peak torque, then constant power.

    The drawn outline keeps its motoring limit up to and at the maximum speed (the figure's
    right edge), so the envelope is taken without the drop to 0 there (``max_speed = inf``).
    """
    return torque_envelope_nm(rpm_to_radps(speed_rpm), eds.max_torque_nm, eds.max_power_w,
                              math.inf, eds.max_regen_torque_nm, eds.max_regen_power_w)
