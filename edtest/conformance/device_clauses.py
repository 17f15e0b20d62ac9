"""The device clauses in normal operation (D1-D5 of ``docs/can.md``): each device follows its commands."""

from __future__ import annotations

import math

from edtest.conformance.judging import DEVICES, ECHO, FAULT, Judge, first_time, ms_text, series


def echo_latency(j: Judge, device: str, phase: str, state: str, limit_s: float, clause: str = "D4") -> float:
    """Judge the mode echo ``state`` of ``device`` after the command of ``phase`` (within
    ``limit_s``, s); returns the echo's latency, s (nan: never, or no echo in the DBC)."""
    echo = ECHO[device]
    if not j.profile.has(echo):
        return math.nan
    t = first_time(series(j.frames(phase), echo), lambda v: v == state, j.t0(phase))
    j.add(
        clause,
        f"mode echo {state} after the command ({phase})",
        DEVICES[device],
        not math.isnan(t) and t <= limit_s,
        ms_text(t),
        f"<= {limit_s * 1e3:.0f} ms",
    )
    return t


def no_faults(j: Judge, phases: list[str]) -> None:
    """D5: no device sets its fault flag in the normal-operation ``phases``."""
    for device, flag in FAULT.items():
        if not j.profile.has(flag):
            continue
        set_in = [p for p in phases if any(v for _, v in series(j.frames(p), flag))]
        j.add(
            "D5",
            "no fault flag in normal operation",
            DEVICES[device],
            not set_in,
            "set in " + ", ".join(set_in) if set_in else "never set",
            f"not set in {', '.join(phases)}",
        )


def judge_devices(j: Judge) -> None:
    """D1-D5 in normal operation: mode echoes, BSIM Off and BatteryEmulation, SpeedControl,
    TorqueControl, Standby, RampDown, no faults."""
    sp, cmd = j.spec, j.cmd
    for device, state in (("dyno", "idle"), ("eds", "idle"), ("bat", "idle")):
        echo_latency(j, device, "idle", state, sp.echo_s)
    # BSIM: Off, then BatteryEmulation with its output on (D3)
    off_i = [abs(v) for _, v in series(j.frames("idle", 0.2), "dc_current_a")]
    off_u = [v for _, v in series(j.frames("idle", 0.2), "dc_voltage_v")]
    j.add(
        "D3",
        "Off: no current",
        "BSIM",
        bool(off_i) and max(off_i) <= sp.bsim_off_current_a,
        f"max |I| {max(off_i, default=math.nan):.1f} A (voltage reported "
        f"{min(off_u, default=math.nan):.1f}-{max(off_u, default=math.nan):.1f} V)",
        f"<= {sp.bsim_off_current_a:g} A",
    )
    t_on = echo_latency(j, "bat", "bsim_on", "run", sp.bsim_ready_s, "D3")
    after = (0.0 if math.isnan(t_on) else t_on) + 0.2
    for phase in ("bsim_on", "speed", "torque"):
        u = series(j.frames(phase, after if phase == "bsim_on" else 0.2), "dc_voltage_v")
        i = dict(series(j.frames(phase, after if phase == "bsim_on" else 0.2), "dc_current_a"))
        ocv, r = cmd["ocv_v"], cmd["resistance_ohm"]
        dev = [abs(val - (ocv - i.get(t, 0.0) * r)) for t, val in u]
        lim = sp.bsim_voltage_tol * ocv + 1.0
        j.add(
            "D3",
            f"BatteryEmulation: U = OCV - I*R ({phase})",
            "BSIM",
            bool(dev) and max(dev) <= lim,
            f"max |U - (OCV - I*R)| {max(dev, default=math.nan):.2f} V (OCV {ocv:g} V)",
            f"<= {lim:.1f} V",
        )
    # DYNO SpeedControl, EDS TorqueControl (D1, D2)
    echo_latency(j, "dyno", "speed", "run", sp.echo_s)
    echo_latency(j, "eds", "speed", "run", sp.echo_s)
    n_set = cmd["speed_rpm"]
    tol = sp.speed_tol_rpm + 0.02 * abs(n_set)
    t = first_time(series(j.frames("speed"), "meas_speed_rpm"), lambda v: abs(v - n_set) <= tol, j.t0("speed"))
    j.add(
        "D1",
        "SpeedControl: speed at the set-point",
        "DYNO",
        not math.isnan(t) and t <= sp.speed_settle_s,
        ms_text(t),
        f"{n_set:g} ± {tol:g} rpm within {sp.speed_settle_s * 1e3:.0f} ms",
    )
    t_set = cmd["torque_nm"]
    ttol = sp.torque_tol_nm + 0.05 * abs(t_set)
    t = first_time(
        series(j.frames("torque"), "meas_torque_nm"), lambda v: abs(v - t_set) <= ttol, j.t0("torque")
    )
    j.add(
        "D2",
        "TorqueControl: torque at the set-point",
        "EDS",
        not math.isnan(t) and t <= sp.torque_settle_s,
        ms_text(t),
        f"{t_set:g} ± {ttol:g} N*m within {sp.torque_settle_s * 1e3:.0f} ms",
    )
    echo_latency(j, "eds", "standby", "idle", sp.echo_s)
    t = first_time(
        series(j.frames("standby"), "meas_torque_nm"), lambda v: abs(v) <= sp.standby_torque_nm, j.t0("standby")
    )
    j.add(
        "D2",
        "Standby: zero torque whatever the set-point",
        "EDS",
        not math.isnan(t) and t <= sp.echo_s,
        ms_text(t) + f" ({t_set:g} N*m sent)",
        f"|T| <= {sp.standby_torque_nm:g} N*m within {sp.echo_s * 1e3:.0f} ms",
    )
    # DYNO RampDown from the measured speed, set-point ignored (D1)
    if "ramp_down" in j.profile.states("dyno_mode"):
        echo_latency(j, "dyno", "ramp_down", "ramp_down", sp.echo_s)
        speeds = series(j.frames("ramp_down"), "meas_speed_rpm")
        n0 = abs(speeds[0][1]) if speeds else math.nan
        limit = n0 / cmd["ramp_rate"] + sp.ramp_margin_s
        t = first_time(speeds, lambda v: abs(v) <= sp.standstill_rpm, j.t0("ramp_down"))
        rose = max((abs(v) for _, v in speeds), default=math.nan) > n0 + sp.speed_tol_rpm
        j.add(
            "D1",
            f"RampDown: standstill at {cmd['ramp_rate']:g} rpm/s from the measured speed, set-point ignored",
            "DYNO",
            not math.isnan(t) and t <= limit and not rose,
            ms_text(t) + f" from {n0:.0f} rpm" + (", speed rose above its start" if rose else ""),
            f"<= {limit * 1e3:.0f} ms",
        )
    echo_latency(j, "dyno", "off", "idle", sp.echo_s)
    no_faults(j, ["idle", "bsim_on", "speed", "torque", "standby", "ramp_down", "off", "rearm"])
