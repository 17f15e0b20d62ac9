# edtest bench profile for the shipped DBC (edtest_bench.dbc); see docs/can.md.
# A lab with other devices copies this file, points `dbc` at its own DBC and renames the
# messages and signals; edtest's logical signal names (the keys under `signals`) stay.
# logical = factor * dbc + offset converts a DBC value into edtest's unit
# (rpm, rpm/s, Nm, V, A, Ohm, degC); leave both out when the DBC already uses them.
name: edtest reference bench (edtest_bench.dbc)
dbc: edtest_bench.dbc
feedback_timeout_s: 0.1      # the stricter of this and the plan's limits.feedback_timeout_s applies
log_format: blf              # CAN log of every run: blf or asc (python-can's writers)
bitrate: 500000
safe_stop:
  dyno_ramp_rate_rpm_per_s: 1000   # speed ramp to standstill after a stop
  min_duration_s: 0.1              # safe-state frames are sent at least this long
  max_duration_s: 10.0             # and at most this long
  max_hold_s: 1.0                  # real time: while the control loop stalls, the last commands
                                   # are held this long at most, then the safe state
  follow_tolerance_rpm: 150        # measured speed above the ramp by more than this ...
  follow_time_s: 0.3               # ... for this long: emergency stop (docs/safety.md)
  torque_tolerance_nm: 100         # |torque| still above this follow_time_s after the stop: e-stop
  current_tolerance_a: 30          # |DC current| still above this follow_time_s after the stop: e-stop
startup:                           # docs/can.md G2, E3
  wait_s: 1.0                      # every feedback message heard once, devices idle
  bsim_ready_s: 2.0                # battery simulator echoes BatteryEmulation (pre-charge done)
mode_echo_timeout_s: 0.2           # a mode echo that differs from the command longer than this is a fault
# error_window: {frames: 100, max_errors: 1}   # off by default: isolated checksum/counter
#                                              # errors tolerated (AUTOSAR E2E-like), reported

commands:
  EStop:                             # emergency stop of every device (docs/safety.md)
    alive_counter: EStop_AliveCounter
    checksum: EStop_Checksum
    signals:
      emergency_stop: {signal: EStop_Request, values: {clear: 0, stop: 1}}
  DynoCmd:
    alive_counter: DynoCmd_AliveCounter
    checksum: {signal: DynoCmd_Checksum, algorithm: crc8_sae_j1850}
    signals:
      cmd_speed_rpm: DynoCmd_SpeedSetpoint
      dyno_ramp_rate_rpm_per_s: DynoCmd_RampRate
      dyno_mode: {signal: DynoCmd_Mode, values: {idle: 0, run: 1, ramp_down: 2}}
  EdsCmd:
    alive_counter: EdsCmd_AliveCounter
    checksum: EdsCmd_Checksum
    signals:
      cmd_torque_nm: EdsCmd_TorqueSetpoint
      eds_mode: {signal: EdsCmd_Mode, values: {idle: 0, run: 1}}
  BsimCmd:
    alive_counter: BsimCmd_AliveCounter
    checksum: BsimCmd_Checksum
    signals:
      cmd_bat_voltage_v: BsimCmd_VoltageSetpoint
      cmd_bat_resistance_ohm: BsimCmd_Resistance
      bat_mode: {signal: BsimCmd_Mode, values: {idle: 0, run: 1}}
  BsimLimits:
    alive_counter: BsimLimits_AliveCounter
    checksum: BsimLimits_Checksum
    signals:
      cmd_bat_max_discharge_a: BsimLimits_MaxDischargeCurrent
      cmd_bat_max_charge_a: BsimLimits_MaxChargeCurrent

feedback:
  DynoFb:
    alive_counter: DynoFb_AliveCounter
    checksum: DynoFb_Checksum
    signals:
      meas_speed_rpm: DynoFb_Speed       # the torque flange: speed and torque of record
      meas_torque_nm: DynoFb_Torque
      dyno_mode_fb: {signal: DynoFb_Mode, values: {idle: 0, run: 1, ramp_down: 2}}
      dyno_fault: DynoFb_Fault
      dyno_limited: DynoFb_TorqueLimited
  EdsFb:
    alive_counter: EdsFb_AliveCounter
    checksum: EdsFb_Checksum
    signals:
      eds_speed_rpm: EdsFb_Speed
      eds_torque_nm: EdsFb_Torque
      eds_mode_fb: {signal: EdsFb_Mode, values: {idle: 0, run: 1}}
      eds_fault: EdsFb_Fault
      torque_limited: EdsFb_TorqueLimited
  EdsDcLink:
    alive_counter: EdsDcLink_AliveCounter
    checksum: EdsDcLink_Checksum
    signals:
      eds_dc_voltage_v: EdsDcLink_Voltage
      eds_dc_current_a: EdsDcLink_Current
  EdsTemp:
    alive_counter: EdsTemp_AliveCounter
    checksum: EdsTemp_Checksum
    signals:
      winding_temp_c: EdsTemp_Winding
      inverter_temp_c: EdsTemp_Inverter
  BsimFb:
    alive_counter: BsimFb_AliveCounter
    checksum: BsimFb_Checksum
    signals:
      dc_voltage_v: BsimFb_Voltage       # DC link of record: at the battery simulator
      dc_current_a: BsimFb_Current
      bat_mode_fb: {signal: BsimFb_Mode, values: {idle: 0, run: 1}}
      bat_fault: BsimFb_Fault
      current_limited: BsimFb_CurrentLimited
      power_limited: BsimFb_PowerLimited
