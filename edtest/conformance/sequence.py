"""The conformance sequence: the numbers of the specification and the phases the tester plays.

:func:`sequence` is the list of command phases the tester plays (listen, idle, battery simulator
on, speed, torque, Standby, RampDown, Off, commands lost, reset, a bad frame, reset, silence);
the limits the clauses are judged by are the specification's (``docs/can.md``), written once here
as :data:`SPEC`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from edtest.bench.profile import BenchProfile
from edtest.conformance.tester import Phase


@dataclass(frozen=True)
class Spec:
    """The numbers of the specification the conformance test judges by (docs/can.md)."""

    period_mean_tol: float = 0.05  # F2: mean period within +-5 % of the cycle time
    period_p99_factor: float = 2.0  # F2: 99 % of intervals at most 2 cycle times
    period_max_factor: float = 5.0  # F2: no interval above 5 cycle times (half the timeout)
    listen_s: float = 1.0  # F3: every feedback message within 1 s, without any command
    echo_s: float = 0.2  # D4: a mode echo follows its command within 0.2 s
    bsim_ready_s: float = 2.0  # D3: BatteryEmulation's output on within 2 s
    speed_tol_rpm: float = 10.0  # D1: speed within +-(10 rpm + 2 %) of the set-point
    speed_settle_s: float = 1.0  # D1: ... within 1 s of a 300 rpm step
    torque_tol_nm: float = 5.0  # D2: torque within +-(5 N*m + 5 %) of the set-point
    torque_settle_s: float = 0.5  # D2: ... within 0.5 s
    standby_torque_nm: float = 5.0  # D2: Standby: |torque| at most 5 N*m, within 0.2 s
    standstill_rpm: float = 10.0  # D1: standstill
    ramp_margin_s: float = 0.3  # D1: RampDown reaches standstill within |n0| / rate + 0.3 s
    bsim_off_current_a: float = 1.0  # D3: Off: |current| at most 1 A
    bsim_voltage_tol: float = 0.01  # D3: BatteryEmulation: |U - (OCV - I*R)| <= 1 % OCV + 1 V
    watchdog_s: float = 0.1  # D8: commands lost longer than 0.1 s in a non-idle mode
    watchdog_react_s: float = 0.05  # D8: ... the safe state and the fault flag within 50 ms more
    watchdog_early_s: float = 0.06  # D8: not before (a device that trips on 1-3 lost frames)
    tester_s: float = 0.1  # how early the tester's receive times may make a device look (D6)
    reset_s: float = 1.0  # D6: idle commanded in valid frames for 1 s clears a latched fault
    reset_margin_s: float = 0.2  # D6: ... reported within 0.2 s after that
    bad_frame_react_s: float = 0.1  # D7: a bad command frame sets the fault flag within 0.1 s
    host_lateness_p99_s: float = 0.002  # jitter is judged only on a host that keeps time itself


SPEC = Spec()
SEQUENCE_SPEED_RPM = 300.0  # the dynamometer speed and EDS torque of the sequence (defaults)
SEQUENCE_TORQUE_NM = 50.0


def sequence(
    ocv_v: float,
    resistance_ohm: float,
    current_a: float,
    *,
    speed_rpm: float,
    torque_nm: float,
    ramp_rate_rpm_per_s: float,
    dyno_command: str = "DynoCmd",
    ramp_down: bool = True,
    spec: Spec = SPEC,
) -> list[Phase]:
    """The phases the tester plays, with the command values of each (logical units).

    ``dyno_command``: the message carrying the dynamometer's set-point (its first frame of the
    bad-frame phase goes out corrupted); ``ramp_down``: the profile has a RampDown state (without
    it the ramp phase commands SpeedControl at 0 rpm and D1's RampDown clause is not judged).
    """
    base = {
        "cmd_speed_rpm": 0.0,
        "dyno_ramp_rate_rpm_per_s": ramp_rate_rpm_per_s,
        "dyno_mode": "idle",
        "cmd_torque_nm": 0.0,
        "eds_mode": "idle",
        "cmd_bat_voltage_v": ocv_v,
        "cmd_bat_resistance_ohm": resistance_ohm,
        "cmd_bat_max_discharge_a": current_a,
        "cmd_bat_max_charge_a": current_a,
        "bat_mode": "idle",
    }

    def v(**kw: Any) -> dict[str, Any]:
        return {**base, **kw}

    bat, spd = {"bat_mode": "run"}, {"dyno_mode": "run", "cmd_speed_rpm": speed_rpm}
    return [
        Phase("listen", spec.listen_s, None),
        Phase("idle", 1.0, v()),
        Phase("bsim_on", spec.bsim_ready_s + 0.5, v(**bat)),
        Phase("speed", spec.speed_settle_s + 0.5, v(**bat, **spd, eds_mode="run")),
        Phase("torque", spec.torque_settle_s + 0.5, v(**bat, **spd, eds_mode="run", cmd_torque_nm=torque_nm)),
        Phase("standby", 0.5, v(**bat, **spd, eds_mode="idle", cmd_torque_nm=torque_nm)),
        Phase(
            "ramp_down",
            abs(speed_rpm) / ramp_rate_rpm_per_s + spec.ramp_margin_s + 0.4,
            v(**bat, dyno_mode="ramp_down", cmd_speed_rpm=speed_rpm)
            if ramp_down
            else v(**bat, dyno_mode="run", cmd_speed_rpm=0.0),
        ),
        Phase("off", 0.5, v(**bat)),
        Phase("rearm", 1.0, v(**bat, **spd, eds_mode="run")),
        Phase("lost", 1.0, None),
        Phase("reset", spec.reset_s + spec.reset_margin_s + 0.3, v(), counter_start=5),
        Phase("bad_frame", 0.3, v(), corrupt=dyno_command),
        Phase("reset_again", spec.reset_s + spec.reset_margin_s + 0.3, v()),
        Phase("end", 0.5, None),
    ]


def sequence_for(
    profile: BenchProfile,
    ocv_v: float,
    resistance_ohm: float,
    current_a: float,
    *,
    speed_rpm: float,
    torque_nm: float,
    spec: Spec = SPEC,
) -> list[Phase]:
    """:func:`sequence` for a profile: its dynamometer message, ramp rate and RampDown state."""
    return sequence(
        ocv_v,
        resistance_ohm,
        current_a,
        speed_rpm=speed_rpm,
        torque_nm=torque_nm,
        ramp_rate_rpm_per_s=profile.safe_stop.dyno_ramp_rate_rpm_per_s,
        dyno_command=profile.message_for("cmd_speed_rpm").name,
        ramp_down="ramp_down" in profile.states("dyno_mode"),
        spec=spec,
    )

