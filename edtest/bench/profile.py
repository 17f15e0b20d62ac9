"""Bench profiles: which DBC messages and signals carry edtest's logical bench signals.

A lab with its own devices writes a profile (YAML) for its own DBC and runs the same plans without
code changes. :func:`load_profile` reads it (pydantic, strict; every error one line
``profile.yaml:12 commands.DynoCmd.signals.cmd_speed_rpm: ...`` as a
:class:`~edtest.errors.ProfileError`), loads the DBC with cantools, checks every name against
the DBC and returns a :class:`~edtest.bench.profile_model.BenchProfile` of ready
:class:`~edtest.bench.codec.MessageCodec`: the schema is :mod:`~edtest.bench.profile_spec`, the
binding to the DBC :mod:`~edtest.bench.profile_bind`.

The format (see ``default_profile.yaml`` beside this module and ``docs/can.md``)::

    name: edtest reference bench
    dbc: edtest_bench.dbc            # relative to the profile file
    feedback_timeout_s: 0.1          # optional; the stricter of this and the plan's limit applies
    log_format: blf                  # blf | asc (python-can's writers)
    bitrate: 500000                  # passed to python-can (interfaces that set it)
    safe_stop: {dyno_ramp_rate_rpm_per_s: 1000, min_duration_s: 0.1, max_duration_s: 10,
                max_hold_s: 1}
    instruments: {torque_pct_of_full_scale: 0.05, ...}   # optional: the measuring chain's
                                     # accuracy (keys of a characterisation's instruments)
    commands:                        # messages edtest sends, by DBC message name
      DynoCmd:
        cycle_time_s: 0.01           # optional; default the DBC's GenMsgCycleTime
        alive_counter: DynoCmd_AliveCounter        # or {signal: ..., modulo: 16}
        checksum: DynoCmd_Checksum                 # or {signal: ..., algorithm: crc8_sae_j1850|xor8}
        signals:
          cmd_speed_rpm: DynoCmd_SpeedSetpoint     # or {signal: ..., factor: 1, offset: 0}
          dyno_mode: {signal: DynoCmd_Mode, values: {idle: 0, run: 1, ramp_down: 2}}
        constants: {}                # fixed values for the message's other signals
    feedback:                        # messages the devices send
      DynoFb: {...}

``logical = factor * dbc + offset`` converts a DBC value to edtest's unit of the logical signal
(:data:`~edtest.bench.profile_bind.LOGICAL_SIGNALS`).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from edtest.bench.profile_bind import bind_profile
from edtest.bench.profile_model import BenchProfile
from edtest.bench.profile_spec import ProfileSpec, allowed_keys
from edtest.bench.profile_yaml import read_yaml, validation_error
from edtest.errors import ProfileError

DEFAULT_PROFILE_PATH = Path(__file__).with_name("default_profile.yaml")
DEFAULT_DBC_PATH = Path(__file__).with_name("edtest_bench.dbc")


def load_profile(path: str | Path | None = None) -> BenchProfile:
    """Read, validate and bind a bench profile (None: the shipped default profile).

    Raises
    ------
    ProfileError
        With file, line and field, for anything that does not fit the schema or the DBC.
    """
    path = Path(path) if path is not None else DEFAULT_PROFILE_PATH
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ProfileError(f"cannot read the bench profile: {error.strerror}", file=path) from None
    data, lines = read_yaml(text, path)
    if not isinstance(data, dict):
        raise ProfileError("expected a mapping (name, dbc, commands, feedback)", file=path, line=1)
    try:
        spec = ProfileSpec.model_validate(data)
    except ValidationError as error:
        raise validation_error(error, data, lines, path, allowed_keys) from None
    return bind_profile(spec, path, lines)

