"""Bench profiles: the shipped default, a lab's own DBC, and one-line errors with file:line."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from edtest import vectors
from edtest.bench.can_link import CanLink
from edtest.bench.emulator import prepared_command
from edtest.bench.factory import open_virtual_bench
from edtest.bench.profile import DEFAULT_DBC_PATH, DEFAULT_PROFILE_PATH, load_profile
from edtest.bench.profile_bind import LOGICAL_SIGNALS, RENAMED
from edtest.bench.supervisor import MEAS_OF
from edtest.errors import ProfileError
from edtest.params import TestSetup
from edtest.signals import CHANNEL_NAMES
from edtest.vectors import (
    CMD_ENABLE,
    CMD_SPEED_RPM,
    CMD_TORQUE_NM,
    MEAS_DC_CURRENT_A,
    MEAS_DC_VOLTAGE_V,
    MEAS_FAULT_BITS,
    MEAS_INVERTER_TEMP_C,
    MEAS_SPEED_RPM,
    MEAS_TORQUE_NM,
    MEAS_WINDING_TEMP_C,
)

DATA = Path(__file__).parent / "data"
LAB_PROFILE = DATA / "lab_profile.yaml"
DEFAULT_TEXT = DEFAULT_PROFILE_PATH.read_text()


def _variant(tmp_path: Path, old: str, new: str, text: str = DEFAULT_TEXT) -> Path:
    assert old in text, old
    text = text.replace("dbc: edtest_bench.dbc", f"dbc: {DEFAULT_DBC_PATH}").replace(old, new, 1)
    path = tmp_path / "bench.yaml"
    path.write_text(text)
    return path


def _line_of(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)


def test_default_profile_binds_every_message() -> None:
    p = load_profile()
    assert [c.name for c in p.commands] == ["EStop", "DynoCmd", "EdsCmd", "BsimCmd", "BsimLimits"]
    assert [c.name for c in p.feedback] == ["DynoFb", "EdsFb", "EdsDcLink", "EdsTemp", "BsimFb"]
    assert [c.frame_id for c in p.commands] == [0x080, 0x100, 0x110, 0x120, 0x121]
    assert all(c.cycle_time_s == pytest.approx(0.010) for c in p.commands + p.feedback)
    assert all(c.alive_modulo == 16 and c.checksum_algorithm == "crc8_sae_j1850"
               for c in p.commands + p.feedback)
    assert p.feedback_timeout_s == 0.1 and p.log_format == "blf"
    assert p.states("dyno_mode") == ("idle", "run", "ramp_down")
    assert p.message_for("dc_current_a").name == "BsimFb"
    assert len(p.dbc_sha256) == 64


def test_lab_profile_binds_its_own_names_units_and_rules() -> None:
    p = load_profile(LAB_PROFILE)
    assert [c.name for c in p.commands] == ["LB_DYN_SET", "LB_INV_SET", "LB_BAT_SET"]
    assert all(c.is_extended_id for c in p.commands + p.feedback)
    assert [c.cycle_time_s for c in p.feedback] == [0.02, 0.02, 0.02]  # GenMsgCycleTime 20 ms
    dyn = p.commands[0]
    assert dyn.alive_modulo == 256 and dyn.checksum_algorithm == "xor8"
    assert p.states("dyno_mode") == ("idle", "run")
    # 1000 rpm = 104.72 rad/s -> 5236 raw at 0.02 rad/s; the Spare byte is the profile constant
    signals = dyn.decode_dbc(dyn.encode({"cmd_speed_rpm": 1000.0, "dyno_mode": "run"}, 200))
    assert signals["Dyn_nSet"] == pytest.approx(104.72)
    assert signals["Dyn_Spare"] == 165 and signals["Dyn_MsgCnt"] == 200
    inv = p.feedback[1]
    decoded = inv.decode(inv.encode({"winding_temp_c": 86.85, "inverter_temp_c": 26.85}))
    assert inv.decode_dbc(inv.encode({"winding_temp_c": 86.85}))["Inv_TWdg"] == pytest.approx(360.0)
    assert decoded.values["winding_temp_c"] == pytest.approx(86.85)
    bat = p.feedback[2]
    assert bat.decode_dbc(bat.encode({"dc_current_a": 250.0}))["Bat_IAct"] == pytest.approx(-250.0)


def _run_exchange(profile, log_dir: Path, steps: int = 300) -> np.ndarray:
    setup = TestSetup()
    bench = open_virtual_bench(setup, profile=profile, log_dir=log_dir)
    cmd = prepared_command(setup)
    cmd[CMD_ENABLE] = 1.0
    out = []
    try:
        for k in range(steps):
            cmd[CMD_SPEED_RPM] = 4.0 * k  # a speed ramp to 1196 rpm
            cmd[CMD_TORQUE_NM] = 800.0 if k > 50 else 0.0
            out.append(bench.exchange(cmd))
    finally:
        bench.close()
    return np.array(out)


def test_lab_dbc_runs_the_same_exchange_as_the_shipped_dbc(tmp_path: Path) -> None:
    shipped = _run_exchange(load_profile(), tmp_path)
    lab = _run_exchange(load_profile(LAB_PROFILE), tmp_path)
    assert shipped[-1, MEAS_SPEED_RPM] > 1000.0 and shipped[-1, MEAS_TORQUE_NM] > 700.0
    assert not shipped[:, MEAS_FAULT_BITS].any() and not lab[:, MEAS_FAULT_BITS].any()
    # The lab DBC's feedback comes every 20 ms (its GenMsgCycleTime, docs/can.md F2), so on the
    # 10 ms steps a lab frame is fresh on every other step (the emulator's ticks 1, 3, ...: steps
    # 0, 2, ...) and held on the next; the fresh ones are the same plant as the shipped DBC's, the
    # differences its coarser resolutions (0.02 rad/s = 0.19 rpm, 0.5 N*m, 5 A current limits,
    # 10 mOhm/1000 resistance).
    assert np.array_equal(lab[1::2, MEAS_SPEED_RPM], lab[0:-1:2, MEAS_SPEED_RPM])
    fresh_lab, fresh = lab[0::2], shipped[0::2]
    assert np.abs(fresh_lab[:, MEAS_SPEED_RPM] - fresh[:, MEAS_SPEED_RPM]).max() < 0.3
    assert np.abs(fresh_lab[:, MEAS_TORQUE_NM] - fresh[:, MEAS_TORQUE_NM]).max() < 0.6
    assert np.abs(fresh_lab[:, MEAS_DC_VOLTAGE_V] - fresh[:, MEAS_DC_VOLTAGE_V]).max() < 0.2
    assert np.abs(fresh_lab[:, MEAS_DC_CURRENT_A] - fresh[:, MEAS_DC_CURRENT_A]).max() < 0.5
    for col in (MEAS_WINDING_TEMP_C, MEAS_INVERTER_TEMP_C):
        assert np.abs(fresh_lab[:, col] - fresh[:, col]).max() < 0.11


@pytest.mark.parametrize("old,new,line_needle,expected", [
    ("  DynoCmd:\n", "  DynoCommand:\n", "DynoCommand:",
     "commands.DynoCommand: no message 'DynoCommand' in edtest_bench.dbc (did you mean 'DynoCmd'?)"),
    ("cmd_torque_nm: EdsCmd_TorqueSetpoint", "cmd_torque_nm: EdsCmd_Torque", "cmd_torque_nm:",
     "commands.EdsCmd.signals.cmd_torque_nm: no signal 'EdsCmd_Torque' in message EdsCmd "
     "(did you mean 'EdsCmd_TorqueSetpoint'?)"),
    ("cmd_torque_nm: EdsCmd_TorqueSetpoint", "torque_set_nm: EdsCmd_TorqueSetpoint", "torque_set_nm:",
     "commands.EdsCmd.signals.torque_set_nm: unknown command signal 'torque_set_nm' "
     "(did you mean 'cmd_torque_nm'?)"),
    ("      meas_speed_rpm: DynoFb_Speed ", "      meas_speed_rpm: {signal: DynoFb_Speed, factor: fast} ",
     "meas_speed_rpm:", "feedback.DynoFb.signals.meas_speed_rpm.factor: input should be a valid number, got 'fast'"),
    ("    alive_counter: EdsCmd_AliveCounter", "    alive_count: EdsCmd_AliveCounter", "alive_count:",
     "commands.EdsCmd.alive_count: unknown key (expected one of: cycle_time_s, alive_counter, "
     "checksum, signals, constants)"),
    ("values: {idle: 0, run: 1, ramp_down: 2}}\n  EdsCmd", "values: {off: 0, run: 1, ramp_down: 2}}\n  EdsCmd",
     "dyno_mode:", "(YAML reads on/off/yes/no as true/false: quote it)"),
    ("values: {idle: 0, run: 1, ramp_down: 2}}\n  EdsCmd", "values: {idle: 0, run: 4, ramp_down: 2}}\n  EdsCmd",
     "dyno_mode:", "commands.DynoCmd.signals.dyno_mode: state run = 4 is outside DynoCmd_Mode [0, 2]"),
    ("feedback_timeout_s: 0.1 ", "feedback_timeout_s: 0.015 ", "feedback_timeout_s:",
     "feedback_timeout_s: 0.015 s is less than twice the cycle time of DynoFb (0.01 s)"),
    ("      eds_speed_rpm: EdsFb_Speed\n", "      meas_speed_rpm: EdsFb_Speed\n", "meas_speed_rpm: EdsFb_Speed",
     "feedback.EdsFb.signals.meas_speed_rpm: 'meas_speed_rpm' is already mapped (line {first})"),
    ("  BsimLimits:\n", "  BsimLimits:\n    cycle_time_s: -1\n", "cycle_time_s: -1",
     "commands.BsimLimits.cycle_time_s: input should be greater than 0, got -1"),
    ("      meas_speed_rpm: DynoFb_Speed ", "      meas_speed_rpm: {signal: DynoFb_Speed, factor: .nan} ",
     "meas_speed_rpm:", "feedback.DynoFb.signals.meas_speed_rpm.factor: input should be a finite number"),
    ("  follow_time_s: 0.3 ", "  follow_time_s: .inf ", "follow_time_s:",
     "safe_stop.follow_time_s: input should be a finite number"),
])
def test_profile_errors_name_file_line_and_field(tmp_path: Path, old: str, new: str,
                                                 line_needle: str, expected: str) -> None:
    path = _variant(tmp_path, old, new)
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{_line_of(path, line_needle)} ")
    if "{first}" in expected:  # the line of the first mapping
        expected = expected.replace("{first}", str(_line_of(path, "meas_speed_rpm: DynoFb_Speed")))
    assert expected in message
    assert "\n" not in message


def test_a_required_signal_left_out_is_named(tmp_path: Path) -> None:
    path = _variant(tmp_path, "      cmd_bat_max_charge_a: BsimLimits_MaxChargeCurrent\n", "")
    with pytest.raises(ProfileError, match=r"bench.yaml:\d+ commands: logical signal "
                       r"'cmd_bat_max_charge_a' \(A\) is not mapped to any DBC signal"):
        load_profile(path)


def test_duplicate_keys_and_missing_dbc(tmp_path: Path) -> None:
    path = _variant(tmp_path, "log_format: blf", "log_format: blf\nlog_format: asc")
    with pytest.raises(ProfileError, match=rf"bench.yaml:{_line_of(path, 'log_format: asc')} "
                       r"log_format: duplicate key 'log_format'"):
        load_profile(path)
    path = tmp_path / "b2.yaml"
    path.write_text(DEFAULT_TEXT)  # dbc relative to the profile: not there
    with pytest.raises(ProfileError, match=r"b2.yaml:7 dbc: DBC file not found: .*edtest_bench.dbc"):
        load_profile(path)


def test_a_dbc_unit_that_differs_needs_scaling(tmp_path: Path) -> None:
    text = LAB_PROFILE.read_text().replace("dbc: lab_bench.dbc", f"dbc: {DATA / 'lab_bench.dbc'}")
    path = _variant(tmp_path, "meas_speed_rpm: {signal: Dyn_nAct, factor: 9.549296585513721}",
                    "meas_speed_rpm: Dyn_nAct", text)
    with pytest.raises(ProfileError, match=r"feedback.LB_DYN_ACT.signals.meas_speed_rpm: DBC unit of Dyn_nAct "
                       r"is 'rad/s', meas_speed_rpm is in rpm: give factor/offset"):
        load_profile(path)


def test_a_lab_profile_with_an_old_name_gets_one_line_naming_the_new_one(tmp_path: Path) -> None:
    text = LAB_PROFILE.read_text().replace("dbc: lab_bench.dbc", f"dbc: {DATA / 'lab_bench.dbc'}")
    assert "      cmd_speed_rpm: {signal: Dyn_nSet" in text
    path = tmp_path / "lab.yaml"
    path.write_text(text.replace("      cmd_speed_rpm: {signal: Dyn_nSet", "      speed_cmd_rpm: {signal: Dyn_nSet"))
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    line = _line_of(path, "speed_cmd_rpm:")
    assert str(info.value) == (f"{path}:{line} commands.LB_DYN_SET.signals.speed_cmd_rpm: renamed to "
                               "'cmd_speed_rpm' (one name per quantity, as the recorded channel)")
    assert (info.value.line, info.value.field) == (line, "commands.LB_DYN_SET.signals.speed_cmd_rpm")


@pytest.mark.parametrize("old,new", sorted(RENAMED.items()))
def test_every_renamed_signal_is_refused_with_its_new_name(tmp_path: Path, old: str, new: str) -> None:
    assert new in LOGICAL_SIGNALS and old not in LOGICAL_SIGNALS
    path = _variant(tmp_path, f"      {new}: ", f"      {old}: ")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    section = "commands" if LOGICAL_SIGNALS[new].direction == "command" else "feedback"
    assert info.value.line == _line_of(path, f" {old}: ")
    assert info.value.field is not None and info.value.field.startswith(f"{section}.")
    assert info.value.field.endswith(f".signals.{old}")
    assert info.value.message == f"renamed to {new!r} (one name per quantity, as the recorded channel)"


def _constants(prefix: str) -> dict[int, str]:
    """Vector index -> its constant's name, for the ``CMD_*`` or ``MEAS_*`` indices of edtest.vectors."""
    return {getattr(vectors, n): n for n in dir(vectors)
            if n.startswith(prefix) and isinstance(getattr(vectors, n), int)}


def test_a_logical_signal_has_the_name_of_its_channel_and_vector_index() -> None:
    """One name per quantity: a logical signal is the recorded channel's name, the vector index
    its upper-case form (``MEAS_DC_VOLTAGE_V`` <-> ``dc_voltage_v``, ``CMD_SPEED_RPM`` <->
    ``cmd_speed_rpm``)."""
    # Feedback: every value the supervisor writes into the measurement vector.
    meas = _constants("MEAS_")
    assert MEAS_OF, "no feedback quantity"
    for logical, index in MEAS_OF.items():
        assert logical in LOGICAL_SIGNALS and LOGICAL_SIGNALS[logical].direction == "feedback"
        assert logical in CHANNEL_NAMES, logical
        assert meas[index].lower() in (logical, f"meas_{logical}"), (logical, meas[index])
    # Commands: every set-point of the command vector (the enable flag is the modes) is a
    # required command signal named as its index, and a recorded channel where there is one.
    cmd = np.zeros(vectors.N_CMD)
    cmd[vectors.CMD_ENABLE] = 1.0
    quantities = {i: n for i, n in _constants("CMD_").items() if i != vectors.CMD_ENABLE}
    for index in quantities:
        cmd[index] = 10.0 + index
    sent = CanLink._command_values(SimpleNamespace(profile=load_profile()), cmd)  # type: ignore[arg-type]
    for index, const in quantities.items():
        logical = const.lower()
        assert logical in LOGICAL_SIGNALS and LOGICAL_SIGNALS[logical].direction == "command", const
        assert LOGICAL_SIGNALS[logical].required, const
        assert sent[logical] == cmd[index], const
    # And the other way: every required quantity of a profile, and every renamed one, is a
    # recorded channel or a command index.
    commands = {n.lower() for n in quantities.values()}
    required = [s.name for s in LOGICAL_SIGNALS.values() if s.required and s.unit]
    for logical in required + list(RENAMED.values()):
        assert logical in CHANNEL_NAMES or logical in commands, logical
