"""The fault clauses (D6-D9 of ``docs/can.md``): lost commands, the fault reset, a bad frame, silence."""

from __future__ import annotations

import math

from edtest.conformance.judging import DEVICES, ECHO, FAULT, NO_RESET, Judge, first_time, ms_text, series


def judge_faults(j: Judge) -> None:
    """D6-D9: the watchdog on lost commands, the fault reset, a bad command frame, silence."""
    sp = j.spec
    t_lost = j.t0("lost")
    lost = j.frames("lost")
    for device, flag in FAULT.items():
        name = DEVICES[device]
        if not j.profile.has(flag):
            continue
        t = first_time(series(lost, flag), bool, t_lost)
        j.add(
            "D8",
            "commands lost: fault flag set and held",
            name,
            not math.isnan(t) and sp.watchdog_early_s <= t <= sp.watchdog_s + sp.watchdog_react_s,
            ms_text(t),
            f"{sp.watchdog_early_s * 1e3:.0f}-{(sp.watchdog_s + sp.watchdog_react_s) * 1e3:.0f} ms",
        )
        safe = {
            "dyno": "ramp_down" if "ramp_down" in j.profile.states("dyno_mode_fb") else "idle",
            "eds": "idle",
            "bat": "idle",
        }[device]
        if j.profile.has(ECHO[device]):
            t = first_time(series(lost, ECHO[device]), safe.__eq__, t_lost)
            j.add(
                "D8",
                f"commands lost: safe state ({safe})",
                name,
                not math.isnan(t) and t <= sp.watchdog_s + sp.watchdog_react_s,
                ms_text(t),
                f"<= {(sp.watchdog_s + sp.watchdog_react_s) * 1e3:.0f} ms",
            )
        t = first_time(series(j.frames("reset"), flag), lambda v: not v, j.t0("reset"))
        j.add(
            "D6",
            "latched fault cleared by idle commands (counters restarted at 5)",
            name,
            not math.isnan(t) and sp.reset_s - sp.tester_s <= t <= sp.reset_s + sp.reset_margin_s,
            ms_text(t) if j.resettable(device) else NO_RESET,
            f"{(sp.reset_s - sp.tester_s) * 1e3:.0f}-{(sp.reset_s + sp.reset_margin_s) * 1e3:.0f} ms",
            j.resettable(device),
        )
    # the dynamometer ramps to standstill from its measured speed at the last RampRate
    speeds = series(lost, "meas_speed_rpm")
    n0 = abs(speeds[0][1]) if speeds else math.nan
    limit = sp.watchdog_s + sp.watchdog_react_s + n0 / j.cmd["ramp_rate"] + sp.ramp_margin_s
    t = first_time(speeds, lambda v: abs(v) <= sp.standstill_rpm, t_lost)
    j.add(
        "D8",
        "commands lost: standstill at the last RampRate",
        "DYNO",
        not math.isnan(t) and t <= limit,
        ms_text(t) + f" from {n0:.0f} rpm",
        f"<= {limit * 1e3:.0f} ms",
    )
    # zero torque: the flange also carries the torque that decelerates the rotor, so it is
    # judged once the dynamometer is at standstill (the last 0.2 s of the loss)
    end = [
        abs(v) for _, v in series(j.frames("lost", j.trace.phases["lost"][1] - t_lost - 0.2), "meas_torque_nm")
    ]
    j.add(
        "D8",
        "commands lost: Standby, no torque (at standstill)",
        "EDS",
        bool(end) and max(end) <= sp.standby_torque_nm,
        f"max |T| {max(end, default=math.nan):.1f} N*m",
        f"<= {sp.standby_torque_nm:g} N*m",
    )
    cur = series(j.frames("lost", sp.watchdog_s + sp.watchdog_react_s + 0.05), "dc_current_a")
    j.add(
        "D8",
        "commands lost: output off, no current",
        "BSIM",
        bool(cur) and max(abs(v) for _, v in cur) <= sp.bsim_off_current_a,
        f"max |I| {max((abs(v) for _, v in cur), default=math.nan):.1f} A",
        f"<= {sp.bsim_off_current_a:g} A",
    )
    bad = j.frames("bad_frame")
    for device, flag in FAULT.items():
        if not j.profile.has(flag):
            continue
        t = first_time(series(bad, flag), bool, j.t0("bad_frame"))
        if device == "dyno":
            j.add(
                "D7",
                f"a {j.profile.message_for('cmd_speed_rpm').name} frame with a bad checksum "
                "latches the fault flag",
                "DYNO",
                not math.isnan(t) and t <= sp.bad_frame_react_s,
                ms_text(t),
                f"<= {sp.bad_frame_react_s * 1e3:.0f} ms",
            )
        else:
            j.add(
                "D7",
                "another device's bad frame is not this device's fault",
                DEVICES[device],
                math.isnan(t),
                ("fault flag set" if not math.isnan(t) else "not set") if j.resettable(device) else NO_RESET,
                "not set",
                j.resettable(device),
            )
    for device, flag in FAULT.items():
        if j.profile.has(flag):
            on = [t for t, v in series(j.frames("end"), flag) if v]
            j.add(
                "D9",
                "silence after the end of a run (all idle) is no fault",
                DEVICES[device],
                not on,
                ("fault flag set" if on else "not set") if j.resettable(device) else NO_RESET,
                "not set",
                j.resettable(device),
            )
