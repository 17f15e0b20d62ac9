"""The EDS under test (motor controller + motor): torque envelope, torque lag, efficiency map.

Torque loop
    The motor controller follows its torque command with a first-order lag whose step response
    reaches 90 % after ``t90``: T(t) = T_cmd (1 - exp(-t / tau)) with tau = t90 / ln 10. Stepped
    exactly for a command held over the step (zero-order hold): T_k+1 = T* + (T_k - T*) e^(-dt/tau).

Envelope (motoring, T > 0)
    T_max(omega) = min(T_peak, P_peak / omega) up to the maximum speed (constant torque, then
    constant power), 0 beyond it. Regenerating (T < 0): |T| <= min(T_regen, P_regen / omega).
    A command outside is clipped to the envelope and reported with ``STATUS_TORQUE_LIMITED``.

Efficiency and DC power
    eta(N, T) is a bilinear lookup in a map read from a CSV file (``load_efficiency_map``);
    P_dc = P_mech / eta when motoring (P_mech = T omega > 0), P_mech * eta when generating.

Functions are plain scalar code (:func:`numba.extending.register_jitable`), shared by the compiled
kernel of the simulated bench and the Python bench emulator.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
from numba.extending import register_jitable

from edtest.constants import RPM_PER_RADPS
from edtest.errors import InputError
from edtest.fsutil import regular_file_problem
from edtest.params import EdsParams, EfficiencyMap
from edtest.plant.numerics import bracket

LN_10 = math.log(10.0)

#: Package folder that relative map paths (``EdsParams.efficiency_map_file``) refer to.
PACKAGE_DIR = Path(__file__).resolve().parent.parent


def torque_time_constant_s(t90_s: float) -> float:
    """First-order time constant tau = t90 / ln 10 of a torque loop with the given t90, s."""
    return t90_s / LN_10


@register_jitable
def torque_envelope(speed_radps: float, max_torque_nm: float, max_power_w: float,
                    max_speed_radps: float, max_regen_torque_nm: float,
                    max_regen_power_w: float) -> tuple[float, float]:
    """Largest motoring torque and most negative regen torque at a speed, N*m.

    Returns
    -------
    (t_max_nm, t_min_nm)
        ``t_max_nm >= 0`` (0 above the maximum speed), ``t_min_nm <= 0``.
    """
    w = abs(speed_radps)
    if w >= max_speed_radps:
        t_max = 0.0
    elif w * max_torque_nm > max_power_w:
        t_max = max_power_w / w
    else:
        t_max = max_torque_nm
    if w * max_regen_torque_nm > max_regen_power_w:
        t_min = -max_regen_power_w / w
    else:
        t_min = -max_regen_torque_nm
    return t_max, t_min


def torque_envelope_nm(speed_radps: np.ndarray | float, max_torque_nm: float,
                       max_power_w: float, max_speed_radps: float, max_regen_torque_nm: float,
                       max_regen_power_w: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`torque_envelope` element-wise over an array of speeds, N*m (the same values).

    Parameters
    ----------
    speed_radps
        Motor speeds, rad/s (their magnitude is used).
    max_torque_nm, max_power_w, max_speed_radps, max_regen_torque_nm, max_regen_power_w
        The envelope, as for :func:`torque_envelope` (N*m, W, rad/s); ``max_speed_radps = inf``
        keeps the motoring limit above zero at every speed.

    Returns
    -------
    (t_max_nm, t_min_nm)
        Float64 arrays of the speeds' shape: ``t_max_nm >= 0`` (0 at and above the maximum
        speed), ``t_min_nm <= 0``; each element equals the scalar function's at that speed.
    """
    w = np.abs(np.asarray(speed_radps, dtype=np.float64))
    with np.errstate(divide="ignore", invalid="ignore"):  # w = 0 takes the torque branch
        t_max = np.where(w * max_torque_nm > max_power_w, max_power_w / w, max_torque_nm)
        t_min = np.where(w * max_regen_torque_nm > max_regen_power_w, -max_regen_power_w / w,
                         -max_regen_torque_nm)
    t_max = np.where(w >= max_speed_radps, 0.0, t_max)
    return t_max.astype(np.float64, copy=False), t_min.astype(np.float64, copy=False)


@register_jitable
def clip_torque(cmd_nm: float, t_max_nm: float, t_min_nm: float) -> tuple[float, bool]:
    """Clip a torque command to the envelope; the flag says it was clipped."""
    if cmd_nm > t_max_nm:
        return t_max_nm, True
    if cmd_nm < t_min_nm:
        return t_min_nm, True
    return cmd_nm, False


@register_jitable
def grid_cell(grid: np.ndarray, x: float) -> tuple[int, float]:
    """Cell index i and fraction f in [0, 1] with x = grid[i] + f (grid[i+1] - grid[i]), clamped."""
    n = grid.shape[0]
    if n < 2 or x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = bracket(grid, x)
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@register_jitable
def map_efficiency(speed_rpm: float, torque_nm: float, map_speed_rpm: np.ndarray,
                   map_torque_nm: np.ndarray, map_eta: np.ndarray) -> float:
    """eta(N, T) by bilinear interpolation on the map grid (clamped to its edges).

    Parameters
    ----------
    speed_rpm
        Motor speed, rpm (its magnitude is looked up).
    torque_nm
        Motor torque, N*m (negative = generating).
    map_speed_rpm, map_torque_nm, map_eta
        Grid axes and eta[i_speed, j_torque].
    """
    i, fi = grid_cell(map_speed_rpm, abs(speed_rpm))
    j, fj = grid_cell(map_torque_nm, torque_nm)
    e00 = map_eta[i, j]
    e01 = map_eta[i, j + 1]
    e10 = map_eta[i + 1, j]
    e11 = map_eta[i + 1, j + 1]
    return (1.0 - fi) * ((1.0 - fj) * e00 + fj * e01) + fi * ((1.0 - fj) * e10 + fj * e11)


@register_jitable
def dc_power_w(mech_power_w: float, eta: float) -> float:
    """DC power for a shaft power: P / eta motoring, P * eta generating, W (+ = drawn)."""
    if mech_power_w > 0.0:
        return mech_power_w / eta
    return mech_power_w * eta


# --- the map file (Python only) ---------------------------------------------------------------


def resolve_map_path(path: str | Path) -> Path:
    """A map path as given: absolute, or relative to the edtest package, or to the cwd."""
    p = Path(path)
    if p.is_absolute():
        return p
    in_package = PACKAGE_DIR / p
    return in_package if in_package.exists() else p


def _number(text: str, file: Path, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"expected a number, got {text!r}", file=file, line=line,
                         field=column) from None
    if not math.isfinite(value):
        raise InputError(f"expected a finite number, got {text!r}", file=file, line=line,
                         field=column)
    return value


def load_efficiency_map(path: str | Path) -> EfficiencyMap:
    """Read an efficiency map CSV (``speed_rpm,torque_nm,efficiency``, ``#`` comments).

    The rows must cover a full rectangular grid of increasing speeds (>= 0) and torques, with
    0 < efficiency <= 1. See ``edtest/data/eds/README.md`` for the format.

    Raises
    ------
    InputError
        Missing file, bad header, a bad value (file, line, column named), or an incomplete grid.
    """
    file = resolve_map_path(path)
    problem = regular_file_problem(file, 50_000_000)
    if problem is not None:
        raise InputError(f"efficiency map file {problem}: {file}", field="eds.efficiency_map_file")
    try:
        text = file.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise InputError(f"expected UTF-8 text (CSV), got byte 0x{error.object[error.start]:02x} "
                         f"at offset {error.start}", file=file) from None
    except OSError as error:
        raise InputError(f"cannot read the efficiency map: {error.strerror or error}",
                         file=file) from None
    points: dict[tuple[float, float], float] = {}
    header_seen = False
    for line_no, row in enumerate(csv.reader(io.StringIO(text, newline="")), start=1):
        if not row or row[0].lstrip().startswith("#"):
            continue
        cells = [c.strip() for c in row]
        if not header_seen:
            if cells[:3] != ["speed_rpm", "torque_nm", "efficiency"]:
                raise InputError(
                    f"expected header 'speed_rpm,torque_nm,efficiency', got {','.join(cells)!r}",
                    file=file, line=line_no, field="header")
            header_seen = True
            continue
        if len(cells) < 3:
            raise InputError(f"expected 3 columns, got {len(cells)}", file=file,
                             line=line_no, field="row")
        n = _number(cells[0], file, line_no, "speed_rpm")
        t = _number(cells[1], file, line_no, "torque_nm")
        eta = _number(cells[2], file, line_no, "efficiency")
        if n < 0.0:
            raise InputError(f"expected a speed >= 0, got {n:g}", file=file, line=line_no,
                             field="speed_rpm")
        if not 0.0 < eta <= 1.0:
            raise InputError(f"expected 0 < efficiency <= 1, got {eta:g}", file=file,
                             line=line_no, field="efficiency")
        if (n, t) in points:
            raise InputError(f"duplicate grid point ({n:g} rpm, {t:g} N*m)", file=file,
                             line=line_no, field="row")
        points[(n, t)] = eta
    speeds = sorted({k[0] for k in points})
    torques = sorted({k[1] for k in points})
    if len(speeds) < 2 or len(torques) < 2:
        raise InputError("expected at least 2 speeds and 2 torques", file=file, field="grid")
    missing = [(n, t) for n in speeds for t in torques if (n, t) not in points]
    if missing:
        n, t = missing[0]
        raise InputError(f"incomplete grid: {len(missing)} point(s) missing, first "
                         f"({n:g} rpm, {t:g} N*m)", file=file, field="grid")
    eta_grid = tuple(tuple(points[(n, t)] for t in torques) for n in speeds)
    return EfficiencyMap(tuple(speeds), tuple(torques), eta_grid, source=str(file))


def peak_in_envelope(emap: EfficiencyMap, eds: EdsParams) -> float:
    """Highest eta at motoring grid points inside the EDS envelope (T > 0, T <= T_max, P <= P_max)."""
    n = np.asarray(emap.speed_rpm, dtype=np.float64)[:, None]
    t = np.asarray(emap.torque_nm, dtype=np.float64)[None, :]
    eta = np.asarray(emap.efficiency, dtype=np.float64)
    inside = ((t > 0.0) & (t <= eds.max_torque_nm) & (n <= eds.max_speed_rpm)
              & (t * n / RPM_PER_RADPS <= eds.max_power_w))
    if not inside.any():
        return float(eta.max())
    return float(eta[inside].max())


def map_arrays(eds: EdsParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The EDS map as (speed_rpm, torque_nm, eta[i, j]) arrays, rescaled to ``peak_efficiency``.

    With ``eds.peak_efficiency`` set, every eta is multiplied by peak / (the map's peak inside the
    motoring envelope), so that the drive's best point becomes that value.
    """
    emap = load_efficiency_map(eds.efficiency_map_file)
    speed = np.asarray(emap.speed_rpm, dtype=np.float64)
    torque = np.asarray(emap.torque_nm, dtype=np.float64)
    eta = np.asarray(emap.efficiency, dtype=np.float64).copy()
    if eds.peak_efficiency is not None:
        if not 0.0 < eds.peak_efficiency <= 1.0:
            raise InputError(f"expected 0 < peak efficiency <= 1, got {eds.peak_efficiency:g}",
                             field="eds.peak_efficiency")
        eta *= eds.peak_efficiency / peak_in_envelope(emap, eds)
        np.minimum(eta, 1.0, out=eta)
    return speed, torque, np.ascontiguousarray(eta)
