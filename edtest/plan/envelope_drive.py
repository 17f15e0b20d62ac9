"""The envelope checks of the drive: speeds and torques the bench cannot run, the EDS's torque-limited
parts of the cycle, the efficiency map's range, and a torque step outside the EDS envelope.
"""

from __future__ import annotations

import numpy as np

from edtest.constants import W_PER_KW
from edtest.params import TestSetup
from edtest.plan.findings import Context, Finding, Place, finding, kwh, pct
from edtest.plan.yamlfile import PathKey, dotted


# --- speeds and torques the bench cannot run ------------------------------------------------
def speed_findings(c: Context, eds_at: PathKey, place: Place) -> list[Finding]:
    """Errors: the demand's peak speed above the EDS's, the dyno's or the limit monitor's maximum.

    ``eds_at`` is the plan path of the EDS section (``("eds",)`` or ``("systems", i, "eds")``).
    """
    d, s = c.demand, c.setup
    k = int(np.argmax(d.motor_speed_rpm))
    peak_rpm = float(d.motor_speed_rpm[k])
    demand = f"the cycle demands {peak_rpm:.1f} rpm at {c.at(k)} ({d.speed_kmh[k]:.1f} km/h)"
    out = []
    for path, limit_rpm, what in (
            (eds_at + ("max_speed_rpm",), s.eds.max_speed_rpm, "the EDS gives {} rpm"),
            (("plant", "dyno", "max_speed_rpm"), s.dyno.max_speed_rpm,
             "the dyno gives {} rpm at the motor shaft"),
            (("limits", "max_speed_rpm"), s.limits.max_speed_rpm,
             "the limit monitor stops the run above {} rpm")):
        if peak_rpm > limit_rpm:
            over_s = float(np.sum(c.hold_s[d.motor_speed_rpm > limit_rpm]))
            out.append(finding("error", path, place,
                                f"{demand}, {what.format(f'{limit_rpm:.1f}')} (above it for "
                                f"{over_s:.1f} s of the cycle)"))
    return out


def dyno_torque_nm(c: Context) -> np.ndarray:
    """Torque the dyno must apply at the motor shaft to follow the cycle's speed, N*m.

    T_dm = (J_rotor + J_dyno) d(omega)/dt - T_eds, with T_eds the demand within the EDS envelope
    and d(omega)/dt by forward difference (0 at the last sample).
    """
    w, t = c.omega_radps, c.demand.time_s
    alpha = np.zeros_like(w)
    alpha[:-1] = np.diff(w) / np.diff(t)
    inertia = c.setup.eds.rotor_inertia_kgm2 + c.setup.dyno.inertia_kgm2
    return inertia * alpha - c.delivered_nm


def torque_findings(c: Context, place: Place) -> list[Finding]:
    """Errors: the dyno's torque beyond its rating, the EDS torque beyond the limit monitor's."""
    s = c.setup
    out = []
    t_dm = dyno_torque_nm(c)
    k = int(np.argmax(np.abs(t_dm)))
    if abs(t_dm[k]) > s.dyno.max_torque_nm:
        inertia_nm = t_dm[k] + c.delivered_nm[k]
        over_s = float(np.sum(c.hold_s[np.abs(t_dm) > s.dyno.max_torque_nm]))
        out.append(finding("error", ("plant", "dyno", "max_torque_nm"), place,
                            f"the dyno must apply {abs(t_dm[k]):.1f} N*m at the motor shaft at "
                            f"{c.at(k)} (EDS torque {c.delivered_nm[k]:.1f} N*m, inertia torque "
                            f"(J_rotor + J_dyno) d(omega)/dt {inertia_nm:.1f} N*m), its rating is "
                            f"{s.dyno.max_torque_nm:.1f} N*m "
                            f"(above it for {over_s:.1f} s of the cycle)"))
    k = int(np.argmax(np.abs(c.delivered_nm)))
    if abs(c.delivered_nm[k]) > s.limits.max_torque_nm:
        out.append(finding("error", ("limits", "max_torque_nm"), place,
                            f"the EDS delivers {c.delivered_nm[k]:.1f} N*m at {c.at(k)}, the limit "
                            f"monitor stops the run above {s.limits.max_torque_nm:.1f} N*m"))
    return out


# --- the EDS envelope: torque-limited parts of the cycle ------------------------------------
def eds_findings(c: Context, eds_at: PathKey, place: Place) -> list[Finding]:
    """Warnings: the demand beyond the EDS's torque or power (motoring and regenerating).

    Each names the peak demand, the limit, how long that limit binds and the share of the
    demanded (motoring or regenerated) shaft energy the EDS does not deliver.
    """
    d, eds = c.demand, c.setup.eds
    w, torque = c.omega_radps, d.motor_torque_nm
    power_w = torque * w
    running = d.motor_speed_rpm < eds.max_speed_rpm  # above it: the speed error says it
    drive_base = eds.max_torque_nm * w <= eds.max_power_w
    regen_base = eds.max_regen_torque_nm * w <= eds.max_regen_power_w
    out = []
    for sign, base, limit, kind in ((1.0, drive_base, c.t_max_nm, "motoring"),
                                    (-1.0, regen_base, c.t_min_nm, "regenerated")):
        short = running & (sign * (torque - limit) > 0.0)
        total_kwh = kwh(np.maximum(sign * power_w, 0.0), c.hold_s)
        for torque_bound, key in ((True, "max_torque_nm"), (False, "max_power_kw")):
            if sign < 0:
                key = key.replace("max_", "max_regen_")
            where = short & (base if torque_bound else ~base)
            if not where.any():
                continue
            lost_kwh = kwh(np.where(where, sign * (torque - limit) * w, 0.0), c.hold_s)
            if torque_bound:
                k = int(np.argmax(np.where(where, sign * torque, -np.inf)))
                peak, gives = f"{torque[k]:.1f} N*m", f"{sign * getattr(eds, key):.1f} N*m"
            else:
                k = int(np.argmax(np.where(where, sign * power_w, -np.inf)))
                peak = f"{power_w[k] / W_PER_KW:.1f} kW"
                gives = f"{sign * getattr(eds, key.replace('_kw', '_w')) / W_PER_KW:.1f} kW"
            out.append(finding(
                "warning", eds_at + (key,), place,
                f"the cycle demands {peak} at {c.at(k)}, the EDS gives {gives} (torque-limited "
                f"for {float(np.sum(c.hold_s[where])):.1f} s, "
                f"{pct(lost_kwh, total_kwh):.1f} % of the {kind} energy)"))
    return out


# --- the efficiency map's range --------------------------------------------------------------
def map_findings(c: Context, speed_rpm: np.ndarray, torque_nm: np.ndarray, eds_at: PathKey,
                 place: Place) -> list[Finding]:
    """Warnings: the EDS envelope reaches beyond the map's speeds or torques (clamped there).

    Parameters
    ----------
    speed_rpm, torque_nm
        The map's grid axes, rpm and N*m.
    """
    eds, d = c.setup.eds, c.demand
    path = eds_at + ("efficiency_map_file",)
    out = []
    n_top = float(speed_rpm[-1])
    if eds.max_speed_rpm > n_top:
        beyond = d.motor_speed_rpm > n_top
        out.append(finding("warning", path, place,
                            f"the map covers {speed_rpm[0]:.1f} to {n_top:.1f} rpm, the EDS runs to "
                            f"{eds.max_speed_rpm:.1f} rpm: beyond the map eta is held at its edge "
                            f"(the cycle spends {float(np.sum(c.hold_s[beyond])):.1f} s beyond it; "
                            f"its peak is {float(d.motor_speed_rpm.max()):.1f} rpm)"))
    t_lo, t_hi = float(torque_nm[0]), float(torque_nm[-1])
    if eds.max_torque_nm > t_hi or -eds.max_regen_torque_nm < t_lo:
        beyond = (c.delivered_nm > t_hi) | (c.delivered_nm < t_lo)
        out.append(finding("warning", path, place,
                            f"the map covers {t_lo:.1f} to {t_hi:.1f} N*m, the EDS runs from "
                            f"{-eds.max_regen_torque_nm:.1f} to {eds.max_torque_nm:.1f} N*m: "
                            f"beyond the map eta is held at its edge (the cycle spends "
                            f"{float(np.sum(c.hold_s[beyond])):.1f} s beyond it)"))
    return out


def torque_step_findings(setup: TestSetup, eds_at: PathKey, place: Place) -> list[Finding]:
    """Errors: a torque step the bench cannot run as written.

    The step's speed must be inside the EDS, dyno and limit-monitor speeds, and both its torques
    inside the EDS envelope at that speed (the constant-torque / constant-power curve; a torque
    the EDS cannot give is no step response, it is the envelope's clip) and inside the limit
    monitor's torque.
    """
    from edtest.constants import RPM_PER_RADPS
    from edtest.plant.eds import torque_envelope

    step, eds = setup.torque_step, setup.eds
    if step is None:
        return []
    out = []
    speed_max = min(eds.max_speed_rpm, setup.dyno.max_speed_rpm, setup.limits.max_speed_rpm)
    if abs(step.speed_rpm) >= speed_max:
        out.append(finding("error", ("torque_step", "speed_rpm"), place,
                            f"the torque step runs at {step.speed_rpm:.1f} rpm, the bench allows "
                            f"below {speed_max:.1f} rpm (EDS {eds.max_speed_rpm:.1f}, dyno "
                            f"{setup.dyno.max_speed_rpm:.1f}, limit monitor "
                            f"{setup.limits.max_speed_rpm:.1f} rpm)"))
        return out
    t_max, t_min = torque_envelope(step.speed_rpm / RPM_PER_RADPS, eds.max_torque_nm,
                                   eds.max_power_w, eds.max_speed_rpm / RPM_PER_RADPS,
                                   eds.max_regen_torque_nm, eds.max_regen_power_w)
    for key in ("from_torque_nm", "to_torque_nm"):
        torque = float(getattr(step, key))
        if not t_min <= torque <= t_max:
            out.append(finding("error", ("torque_step", key), place,
                                f"{torque:.1f} N*m at {step.speed_rpm:.1f} rpm is outside the EDS "
                                f"envelope there ({t_min:.1f} ... {t_max:.1f} N*m, "
                                f"{dotted(eds_at)}): the EDS would clip the step"))
        elif abs(torque) > setup.limits.max_torque_nm:
            out.append(finding("error", ("torque_step", key), place,
                                f"{torque:.1f} N*m: the limit monitor stops the run above "
                                f"{setup.limits.max_torque_nm:.1f} N*m"))
    return out
