"""The YAML schema of a bench profile (pydantic, strict): what :func:`~edtest.bench.profile.load_profile`
validates before binding the profile to its DBC (:mod:`edtest.bench.profile_bind`).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)  # finite numbers


class SignalSpec(_Model):
    signal: str
    factor: float = 1.0
    offset: float = 0.0
    values: dict[str, int] | None = None


class CounterSpec(_Model):
    signal: str
    modulo: int | None = Field(default=None, ge=2)


class ChecksumSpec(_Model):
    signal: str
    algorithm: Literal["crc8_sae_j1850", "xor8"] = "crc8_sae_j1850"


class MessageSpec(_Model):
    cycle_time_s: float | None = Field(default=None, gt=0, le=10)
    alive_counter: str | CounterSpec | None = None
    checksum: str | ChecksumSpec | None = None
    signals: dict[str, str | SignalSpec] = Field(default_factory=dict)
    constants: dict[str, float] = Field(default_factory=dict)


class SafeStopSpec(_Model):
    dyno_ramp_rate_rpm_per_s: float = Field(default=1000.0, gt=0, le=20_000)
    min_duration_s: float = Field(default=0.1, ge=0, le=10)
    max_duration_s: float = Field(default=10.0, gt=0, le=120)
    max_hold_s: float = Field(default=1.0, gt=0, le=10)
    follow_tolerance_rpm: float = Field(default=150.0, gt=0, le=2_000)
    follow_time_s: float = Field(default=0.3, gt=0, le=5)
    torque_tolerance_nm: float = Field(default=100.0, gt=0, le=5_000)
    current_tolerance_a: float = Field(default=30.0, gt=0, le=1_000)


class StartupSpec(_Model):
    wait_s: float = Field(default=1.0, gt=0)
    bsim_ready_s: float = Field(default=2.0, gt=0)


class ErrorWindowSpec(_Model):
    frames: int = Field(ge=2)
    max_errors: int = Field(ge=1)


class ProfileSpec(_Model):
    name: str
    dbc: str
    feedback_timeout_s: float | None = Field(default=None, gt=0)
    log_format: Literal["blf", "asc"] = "blf"
    bitrate: int | None = 500_000
    safe_stop: SafeStopSpec = Field(default_factory=SafeStopSpec)
    startup: StartupSpec = Field(default_factory=StartupSpec)
    mode_echo_timeout_s: float = Field(default=0.2, gt=0)
    error_window: ErrorWindowSpec | None = None
    instruments: dict[str, float] = Field(default_factory=dict)
    commands: dict[str, MessageSpec]
    feedback: dict[str, MessageSpec]


def allowed_keys(at: tuple) -> str:
    """The keys allowed where ``at`` (a path into the profile) points."""
    model: type[BaseModel] = ProfileSpec
    walk = [p for p in at[:-1]]
    if walk and walk[0] in ("commands", "feedback"):
        model = MessageSpec if len(walk) == 2 else SignalSpec if len(walk) >= 4 else MessageSpec
    elif walk and walk[0] in ("safe_stop", "startup", "error_window"):
        sections: dict[str, type[BaseModel]] = {
            "safe_stop": SafeStopSpec, "startup": StartupSpec, "error_window": ErrorWindowSpec}
        model = sections[walk[0]]
    return ", ".join(model.model_fields)
