"""Settling, measuring windows and the uncertainty of one steady-state point.

Settle criterion (per point, over the last ``window_s`` of recorded rows)
    max - min of speed, of torque and of DC power U*I, and |last - first| of the winding
    temperature, each below the plan's limit. A point that does not settle within the time-out is
    reported as not settled; it is never used for the map, the zone or the peak.

Measuring window (``measure_s`` after settling)
    Means of U, I, U*I (DC power, + = drawn), T, N and T*omega (mechanical power, + = delivered);
    system efficiency eta = P_mech / P_dc motoring, P_dc / P_mech generating. Motor and
    controller efficiencies need the AC-side power between them, which the bench's signals do
    not carry; only the system efficiency is reported.

Uncertainty (GUM, first order)
    Each instrument bound a (from the plan's ``instruments``) is a rectangular distribution,
    u = a / sqrt 3: torque a_T = r_T |T| + f_T T_fs, speed a_N, voltage r_U U, current
    r_I |I| + a_I0. Type A: the standard error of each mean over the window (samples taken as
    independent). Relative combined standard uncertainty of eta::

        (u_eta / eta)^2 = (u_T / T)^2 + (u_N / N)^2 + (u_U / U)^2 + (u_I / I)^2

    and the expanded uncertainty U = k u_eta (k from the plan, 2 for ~95 %), in percentage points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from edtest.constants import PCT_PER_UNIT, RPM_PER_RADPS, W_PER_KW
from edtest.signals import CHANNEL_INDEX

SQRT3 = math.sqrt(3.0)
_N = CHANNEL_INDEX["meas_speed_rpm"]
_T = CHANNEL_INDEX["meas_torque_nm"]
_U = CHANNEL_INDEX["dc_voltage_v"]
_I = CHANNEL_INDEX["dc_current_a"]
_P = CHANNEL_INDEX["dc_power_w"]
_TW = CHANNEL_INDEX["winding_temp_c"]
_TI = CHANNEL_INDEX["inverter_temp_c"]


@dataclass(frozen=True)
class SettleLimits:
    """The plan's settle criterion in SI: window, s; drifts in rpm, N*m, W, K; time-out, s."""

    window_s: float
    speed_rpm: float
    torque_nm: float
    dc_power_w: float
    winding_k: float
    timeout_s: float

    @classmethod
    def from_model(cls, m: Any) -> SettleLimits:
        return cls(m.window_s, m.max_speed_change_rpm, m.max_torque_change_nm,
                   m.max_dc_power_change_kw * W_PER_KW, m.max_winding_temp_change_k, m.timeout_s)


@dataclass(frozen=True)
class Drift:
    """The drifts over a window, and which exceed their limit (``""``: settled)."""

    speed_rpm: float
    torque_nm: float
    dc_power_w: float
    winding_k: float
    unsettled: str


def window_drift(rows: np.ndarray, limits: SettleLimits) -> Drift:
    """Drifts over ``rows`` (the last window) against ``limits``."""
    if len(rows) < 2:
        return Drift(math.nan, math.nan, math.nan, math.nan, "window not filled")
    spans = [float(np.ptp(rows[:, c])) for c in (_N, _T, _P)]
    winding = float(abs(rows[-1, _TW] - rows[0, _TW]))
    names = ("speed", "torque", "DC power", "winding temperature")
    over = [name for name, v, lim in zip(names, spans + [winding],
                                         (limits.speed_rpm, limits.torque_nm, limits.dc_power_w,
                                          limits.winding_k))
            if not v <= lim]  # NaN is never settled
    return Drift(spans[0], spans[1], spans[2], winding, ", ".join(over))


@dataclass(frozen=True)
class Instruments:
    """Instrument bounds in SI (fractions of reading, absolute values)."""

    torque_rel: float
    torque_fs_nm: float
    speed_rpm: float
    voltage_rel: float
    current_rel: float
    current_a: float
    k: float

    @classmethod
    def from_model(cls, m: Any) -> Instruments:
        return cls(m.torque_pct_of_reading / PCT_PER_UNIT,
                   m.torque_pct_of_full_scale / PCT_PER_UNIT * m.torque_full_scale_nm,
                   m.speed_rpm, m.voltage_pct_of_reading / PCT_PER_UNIT,
                   m.current_pct_of_reading / PCT_PER_UNIT, m.current_offset_a, m.coverage_factor)


@dataclass(frozen=True)
class Measurement:
    """The means over a measuring window and the system efficiency with its uncertainty.

    Attributes
    ----------
    speed_rpm, torque_nm, dc_voltage_v, dc_current_a
        Means over the window.
    dc_power_w, mech_power_w
        Means of U*I and T*omega, W.
    efficiency
        System efficiency (0..1; NaN when the signs of the powers do not make one).
    u_efficiency
        Its expanded uncertainty (coverage factor k), as a fraction.
    winding_c, inverter_c
        Mean temperatures, degC.
    samples
        Rows in the window.
    """

    speed_rpm: float
    torque_nm: float
    dc_voltage_v: float
    dc_current_a: float
    dc_power_w: float
    mech_power_w: float
    efficiency: float
    u_efficiency: float
    winding_c: float
    inverter_c: float
    samples: int

    @property
    def efficiency_pct(self) -> float:
        return self.efficiency * PCT_PER_UNIT

    @property
    def u_efficiency_pct(self) -> float:
        return self.u_efficiency * PCT_PER_UNIT


def system_efficiency(mech_power_w: float, dc_power_w: float) -> float:
    """eta = P_mech / P_dc motoring (both > 0), P_dc / P_mech generating (both < 0); else NaN."""
    if mech_power_w > 0.0 and dc_power_w > 0.0:
        return mech_power_w / dc_power_w
    if mech_power_w < 0.0 and dc_power_w < 0.0:
        return dc_power_w / mech_power_w
    return math.nan


def _sem(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(x) > 1 else 0.0


def measure_window(rows: np.ndarray, inst: Instruments) -> Measurement:
    """The means of a measuring window, the system efficiency and its expanded uncertainty."""
    n, t, u, i = rows[:, _N], rows[:, _T], rows[:, _U], rows[:, _I]
    mech = t * n / RPM_PER_RADPS
    n_m, t_m, u_m, i_m = (float(np.mean(x)) for x in (n, t, u, i))
    p_dc, p_mech = float(np.mean(rows[:, _P])), float(np.mean(mech))
    eta = system_efficiency(p_mech, p_dc)
    rel2 = 0.0
    for mean, bound, series in ((t_m, inst.torque_rel * abs(t_m) + inst.torque_fs_nm, t),
                                (n_m, inst.speed_rpm, n),
                                (u_m, inst.voltage_rel * abs(u_m), u),
                                (i_m, inst.current_rel * abs(i_m) + inst.current_a, i)):
        if mean == 0.0:
            rel2 = math.inf
            continue
        rel2 += ((bound / SQRT3) ** 2 + _sem(series) ** 2) / (mean * mean)
    u_eta = inst.k * abs(eta) * math.sqrt(rel2) if math.isfinite(eta) else math.nan
    return Measurement(n_m, t_m, u_m, i_m, p_dc, p_mech, eta, u_eta,
                       float(np.mean(rows[:, _TW])), float(np.mean(rows[:, _TI])), len(rows))
