"""The measured efficiency field over the envelope: interpolation, high-efficiency zone, peak.

Interpolation (:func:`field_at`)
    The measured (settled) points lie on speed lines. At a speed line, eta(T) is linear between
    the measured torques of the same quadrant and constant beyond the outermost ones (towards zero
    torque, where eta is undefined, and towards the envelope). Between two speed lines it is
    linear in speed; below the lowest and above the highest line it is that line's.

High-efficiency zone (:func:`zone_share`)
    The share of the envelope's area in the N-T plane, per quadrant and in total, where the
    interpolated system efficiency is at least the threshold (GB/T 18488: 80 %). The area is
    integrated by the midpoint rule on a uniform raster of ``n_speed`` x ``n_torque`` cells over
    [N_lo, N_hi] x [0, T_peak] of each quadrant (N_lo, N_hi: the lowest and highest measured
    speed lines), a cell counting when its centre lies inside the declared envelope,
    0 < |T| <= |T_lim(N)|. The total is the sum of both quadrants' areas (a torque unit of
    motoring and of generating count alike; a quadrant that was not swept is left out). The
    raster's error is below one cell row along the boundary, ~1 / n of the share (0.1 % for the
    default 1000 x 1000).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from edtest.constants import RPM_PER_RADPS
from edtest.params import EdsParams
from edtest.plant.eds import torque_envelope_nm

QUADRANTS = ("motoring", "generating")


@dataclass(frozen=True)
class SpeedLines:
    """Measured efficiency per speed line and quadrant: speed -> (torques, efficiencies)."""

    speeds_rpm: np.ndarray
    lines: dict[str, list[tuple[np.ndarray, np.ndarray]]]  # quadrant -> per speed (T, eta)


def speed_lines(speed_rpm: np.ndarray, torque_nm: np.ndarray, eta: np.ndarray,
                set_speed_rpm: np.ndarray) -> SpeedLines:
    """Group measured points by their set speed (``set_speed_rpm``) and quadrant.

    ``speed_rpm`` and ``torque_nm`` are the measured means (the interpolation uses them);
    ``set_speed_rpm`` groups the points into lines.
    """
    speeds = np.unique(set_speed_rpm)
    lines: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {q: [] for q in QUADRANTS}
    for s in speeds:
        on = set_speed_rpm == s
        for q, side in (("motoring", torque_nm > 0), ("generating", torque_nm < 0)):
            sel = on & side & np.isfinite(eta)
            order = np.argsort(torque_nm[sel])
            lines[q].append((torque_nm[sel][order], eta[sel][order]))
    return SpeedLines(speeds.astype(float), lines)


def _line_value(line: tuple[np.ndarray, np.ndarray], torque: np.ndarray) -> np.ndarray:
    t, e = line
    if len(t) == 0:
        return np.full(torque.shape, np.nan)
    return np.interp(torque, t, e)  # constant beyond the ends


def field_at(sl: SpeedLines, quadrant: str, speed_rpm: np.ndarray,
             torque_nm: np.ndarray) -> np.ndarray:
    """The interpolated efficiency at (speed, torque) points of one quadrant (NaN: no data)."""
    speed = np.asarray(speed_rpm, dtype=float)
    torque = np.asarray(torque_nm, dtype=float)
    lines = sl.lines[quadrant]
    have = [i for i, ln in enumerate(lines) if len(ln[0])]
    if not have:
        return np.full(np.broadcast(speed, torque).shape, np.nan)
    speeds = sl.speeds_rpm[have]
    speed, torque = np.broadcast_arrays(speed, torque)
    out = np.empty(speed.shape)
    idx = np.clip(np.searchsorted(speeds, speed, side="right") - 1, 0, len(speeds) - 1)
    nxt = np.minimum(idx + 1, len(speeds) - 1)
    for k in range(len(speeds)):
        here = idx == k
        if not here.any():
            continue
        lo = _line_value(lines[have[k]], torque[here])
        if nxt[here][0] == k:
            out[here] = lo
            continue
        hi = _line_value(lines[have[k + 1]], torque[here])
        f = np.clip((speed[here] - speeds[k]) / (speeds[k + 1] - speeds[k]), 0.0, 1.0)
        out[here] = lo + (hi - lo) * f
    return out


def envelope_limit_nm(speed_rpm: np.ndarray, eds: EdsParams, quadrant: str) -> np.ndarray:
    """|T_lim(N)| of the declared envelope, N*m (motoring: 0 at and above the maximum speed).

    Parameters
    ----------
    speed_rpm
        Speeds, rpm.
    eds
        The EDS whose envelope (:func:`edtest.plant.eds.torque_envelope_nm`) is taken.
    quadrant
        ``"motoring"`` (the limit of T > 0) or ``"generating"`` (of -T, T < 0).
    """
    t_max, t_min = torque_envelope_nm(np.asarray(speed_rpm, dtype=float) / RPM_PER_RADPS,
                                      eds.max_torque_nm, eds.max_power_w,
                                      eds.max_speed_rpm / RPM_PER_RADPS, eds.max_regen_torque_nm,
                                      eds.max_regen_power_w)
    return t_max if quadrant == "motoring" else -t_min


@dataclass(frozen=True)
class ZoneShare:
    """High-efficiency-zone shares, %, and the areas behind them (rpm * N*m)."""

    threshold: float
    share_pct: dict[str, float]  # motoring, generating, total
    zone_area: dict[str, float]
    envelope_area: dict[str, float]
    speed_range_rpm: tuple[float, float]


def zone_share(sl: SpeedLines, eds: EdsParams, threshold: float, *, n_speed: int = 1000,
               n_torque: int = 1000) -> ZoneShare:
    """The high-efficiency-zone share of the measured field (see the module docstring)."""
    return zone_share_of(lambda q, n, t: field_at(sl, q, n, t), eds, threshold,
                         (float(sl.speeds_rpm.min()), float(sl.speeds_rpm.max())),
                         n_speed=n_speed, n_torque=n_torque)


def zone_share_of(eta_of: Callable[[str, np.ndarray, np.ndarray], np.ndarray], eds: EdsParams,
                  threshold: float, speed_range_rpm: tuple[float, float], *,
                  n_speed: int = 1000, n_torque: int = 1000) -> ZoneShare:
    """The zone share of any efficiency field ``eta_of(quadrant, speed, signed torque)`` over the
    envelope between the given speeds (the same raster and rule as :func:`zone_share`)."""
    lo, hi = speed_range_rpm
    share, zone, env = {}, {}, {}
    ds = (hi - lo) / n_speed
    n_c = lo + (np.arange(n_speed) + 0.5) * ds
    for q in QUADRANTS:
        peak = eds.max_torque_nm if q == "motoring" else eds.max_regen_torque_nm
        dt = peak / n_torque
        t_c = (np.arange(n_torque) + 0.5) * dt
        limit = envelope_limit_nm(n_c, eds, q)
        inside = t_c[None, :] <= limit[:, None]
        signed = t_c if q == "motoring" else -t_c
        n2, t2 = np.broadcast_arrays(n_c[:, None], signed[None, :])
        eta = eta_of(q, n2, t2)
        good = inside & (eta >= threshold)
        cell = ds * dt
        env[q] = float(inside.sum()) * cell
        zone[q] = float(good.sum()) * cell
        share[q] = 100.0 * zone[q] / env[q] if env[q] > 0 and np.isfinite(eta[inside]).all() \
            else math.nan
    measured = [q for q in QUADRANTS if math.isfinite(share[q])]  # a quadrant not swept is out
    env["total"] = sum(env[q] for q in measured)
    zone["total"] = sum(zone[q] for q in measured)
    share["total"] = 100.0 * zone["total"] / env["total"] if measured else math.nan
    return ZoneShare(threshold, share, zone, env, (lo, hi))
