"""The bound bench profile: the codecs of every command and feedback message, and the profile's settings.

:class:`BenchProfile` is what :func:`~edtest.bench.profile.load_profile` returns, checked against its
DBC; :class:`SafeStop`, :class:`Startup` and :class:`ErrorWindow` are its settings for the CAN bench.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from edtest.bench.codec import MessageCodec
from edtest.signals import DBC_STEP

#: The logical signals whose values are recorded (as the channel of the same name, or the battery
#: model's voltage for the set-point): their DBC steps set the run folder's storage grid.
RECORDED_LOGICALS = ("cmd_speed_rpm", "cmd_torque_nm", "cmd_bat_voltage_v", "meas_speed_rpm",
                     "meas_torque_nm", "dc_voltage_v", "dc_current_a", "winding_temp_c",
                     "inverter_temp_c")


@dataclass(frozen=True)
class SafeStop:
    """How CanBench brings the bench to its safe state (see :meth:`CanBench.safe_stop`)."""

    dyno_ramp_rate_rpm_per_s: float
    min_duration_s: float
    max_duration_s: float
    max_hold_s: float  # real time: a control-loop stall is bridged at most this long
    follow_tolerance_rpm: float = 150.0  # measured speed may lag the ramp by this much ...
    follow_time_s: float = 0.3  # ... for this long, before the emergency stop
    torque_tolerance_nm: float = 100.0  # residual torque after follow_time_s
    current_tolerance_a: float = 30.0  # residual DC current after follow_time_s


@dataclass(frozen=True)
class Startup:
    """How long CanBench waits at the start (docs/can.md G2, E3)."""

    wait_s: float  # every feedback message heard once, with the devices idle
    bsim_ready_s: float  # the battery simulator echoes BatteryEmulation (its output is on)


@dataclass(frozen=True)
class ErrorWindow:
    """Isolated checksum/counter errors tolerated (docs/can.md E7): at most ``max_errors`` in
    the last ``frames`` frames of one message; off (None) by default."""

    frames: int
    max_errors: int


@dataclass(frozen=True)
class BenchProfile:
    """A profile checked against its DBC: the codecs of every command and feedback message."""

    name: str
    path: Path | None
    dbc_path: Path
    dbc_sha256: str
    commands: tuple[MessageCodec, ...]
    feedback: tuple[MessageCodec, ...]
    feedback_timeout_s: float | None
    log_format: Literal["blf", "asc"]
    bitrate: int | None
    safe_stop: SafeStop
    startup: Startup = Startup(1.0, 2.0)
    mode_echo_timeout_s: float = 0.2
    error_window: ErrorWindow | None = None
    #: Accuracy bounds of the bench's measuring chain (a characterisation's ``instruments`` keys,
    #: e.g. ``torque_pct_of_full_scale``); they replace the plan's values key by key.
    instruments: dict[str, float] = field(default_factory=dict)

    def recorded_step(self) -> float:
        """The finest step, in edtest's units, of the recorded quantities' DBC signals
        (:data:`RECORDED_LOGICALS`: |profile factor x DBC scale|)."""
        steps = [abs(m.factor * codec.message.get_signal_by_name(m.signal).scale)
                 for codec in self.commands + self.feedback for m in codec.maps
                 if m.logical in RECORDED_LOGICALS]
        return min((s for s in steps if s > 0.0), default=DBC_STEP)

    def message_for(self, logical: str) -> MessageCodec:
        """The codec of the message carrying ``logical``."""
        for codec in self.commands + self.feedback:
            if logical in codec.logical_names:
                return codec
        raise KeyError(logical)

    def states(self, logical: str) -> tuple[str, ...]:
        """The states a mapped mode signal can take (empty when it is not mapped)."""
        for codec in self.commands + self.feedback:
            for m in codec.maps:
                if m.logical == logical:
                    return tuple(state for state, _ in m.states)
        return ()

    def has(self, logical: str) -> bool:
        """True when the profile maps ``logical``."""
        return any(logical in c.logical_names for c in self.commands + self.feedback)
