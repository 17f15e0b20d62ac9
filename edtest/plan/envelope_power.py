"""The envelope checks of power and energy: the battery's power at its minimum voltage (with the
efficiency map's eta at each sample) and the energy the paper's regeneration rule recovers.
"""

from __future__ import annotations

import numpy as np

from edtest.constants import KMH_PER_MPS, PCT_PER_UNIT, W_PER_KW
from edtest.plan.findings import Context, Finding, Place, finding, kwh, pct


# --- the battery at its minimum voltage ------------------------------------------------------
def electrical_power_w(c: Context, eta: np.ndarray) -> np.ndarray:
    """DC power the EDS draws for the delivered demand, W (+ = drawn): P / eta motoring,
    P eta regenerating, with ``eta`` the map's efficiency at each sample."""
    mech_w = c.delivered_nm * c.omega_radps
    return np.where(mech_w > 0.0, mech_w / eta, mech_w * eta)


def _cells(grid: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell index and fraction of each ``x`` on ``grid``, clamped to its ends (as
    :func:`edtest.plant.eds.grid_cell`, vectorised)."""
    i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    return i, np.clip((x - grid[i]) / (grid[i + 1] - grid[i]), 0.0, 1.0)


def map_eta(speed_rpm: np.ndarray, torque_nm: np.ndarray, map_speed_rpm: np.ndarray,
            map_torque_nm: np.ndarray, map_eta_grid: np.ndarray) -> np.ndarray:
    """eta(N, T) at each sample: the plant's bilinear map lookup, clamped to the map's edges
    (:func:`edtest.plant.eds.map_efficiency` on arrays; rpm, N*m)."""
    i, fi = _cells(map_speed_rpm, np.abs(speed_rpm))
    j, fj = _cells(map_torque_nm, torque_nm)
    g = map_eta_grid
    return ((1.0 - fi) * ((1.0 - fj) * g[i, j] + fj * g[i, j + 1])
            + fi * ((1.0 - fj) * g[i + 1, j] + fj * g[i + 1, j + 1]))


def battery_findings(c: Context, eta: np.ndarray, place: Place) -> list[Finding]:
    """Warning: the EDS's peak DC power above what the battery gives at its minimum voltage."""
    b = c.setup.battery
    dc_w = electrical_power_w(c, eta)
    available_w = b.min_voltage_v * b.max_discharge_current_a
    k = int(np.argmax(dc_w))
    if dc_w[k] <= available_w:
        return []
    short_s = float(np.sum(c.hold_s[dc_w > available_w]))
    return [finding("warning", ("battery", "max_discharge_current_a"), place,
                     f"the EDS draws up to {dc_w[k] / W_PER_KW:.1f} kW at {c.at(k)} "
                     f"({c.delivered_nm[k] * c.omega_radps[k] / W_PER_KW:.1f} kW at the shaft, "
                     f"eta {eta[k] * PCT_PER_UNIT:.1f} % from the map), the battery gives "
                     f"{b.min_voltage_v:.1f} V x {b.max_discharge_current_a:.1f} A = "
                     f"{available_w / W_PER_KW:.1f} kW at its minimum voltage (short for "
                     f"{short_s:.1f} s of the cycle)")]


# --- the paper's regeneration rule -----------------------------------------------------------
def regen_findings(c: Context, place: Place) -> list[Finding]:
    """Warning: under the paper rule, the cycle recovers more shaft energy than it spends."""
    conv = c.setup.conversion
    if conv.regen_rule != "paper":
        return []
    power_w = c.delivered_nm * c.omega_radps
    spent_kwh = kwh(np.maximum(power_w, 0.0), c.hold_s)
    recovered_kwh = kwh(np.maximum(-power_w, 0.0), c.hold_s)
    if recovered_kwh <= spent_kwh:
        return []
    v_mps = c.demand.speed_kmh / KMH_PER_MPS
    braking_kwh = kwh(np.maximum(-c.demand.force_n, 0.0) * v_mps, c.hold_s)
    return [finding("warning", ("conversion", "regen_torque_nm"), place,
                     f"the paper rule with T_k = {conv.regen_torque_nm:.1f} N*m recovers "
                     f"{recovered_kwh:.2f} kWh at the shaft a cycle, more than the "
                     f"{spent_kwh:.2f} kWh it spends ({pct(recovered_kwh, spent_kwh):.1f} %; "
                     f"braking frees {braking_kwh:.2f} kWh at the wheels): the battery gains "
                     "charge over the cycle")]
