# Bench profile of a fictitious lab (tests only): its own DBC (lab_bench.dbc) with other message
# and signal names, extended ids, Motorola byte order, other units and sign conventions.
name: LAB-7 test bench
dbc: lab_bench.dbc
feedback_timeout_s: 0.1
log_format: asc
bitrate: 250000
safe_stop:
  dyno_ramp_rate_rpm_per_s: 2000
  min_duration_s: 0.05
  max_duration_s: 5

commands:
  LB_DYN_SET:
    alive_counter: {signal: Dyn_MsgCnt, modulo: 256}
    checksum: {signal: Dyn_Xor, algorithm: xor8}
    signals:
      # the DBC is in rad/s: rpm = 60 / (2 pi) * rad/s
      cmd_speed_rpm: {signal: Dyn_nSet, factor: 9.549296585513721}
      dyno_mode: {signal: Dyn_Enable, values: {idle: 0, run: 1}}   # no ramp-down state
    constants: {Dyn_Spare: 165}
  LB_INV_SET:
    alive_counter: Inv_MsgCnt
    checksum: {signal: Inv_Xor, algorithm: xor8}
    signals:
      cmd_torque_nm: Inv_TqSet
      eds_mode: {signal: Inv_Run, values: {idle: 0, run: 1}}
  LB_BAT_SET:
    alive_counter: Bat_MsgCnt
    checksum: {signal: Bat_Xor, algorithm: xor8}
    signals:
      cmd_bat_voltage_v: Bat_UOcv
      cmd_bat_resistance_ohm: {signal: Bat_RInt, factor: 0.001}    # mOhm
      cmd_bat_max_discharge_a: Bat_ILimDis
      cmd_bat_max_charge_a: Bat_ILimChg

feedback:
  LB_DYN_ACT:
    alive_counter: Dyn_MsgCnt_Act
    checksum: {signal: Dyn_Xor_Act, algorithm: xor8}
    signals:
      meas_speed_rpm: {signal: Dyn_nAct, factor: 9.549296585513721}
      meas_torque_nm: Dyn_TqAct
      dyno_fault: Dyn_Err
  LB_INV_ACT:
    alive_counter: Inv_MsgCnt_Act
    checksum: {signal: Inv_Xor_Act, algorithm: xor8}
    signals:
      winding_temp_c: {signal: Inv_TWdg, offset: -273.15}          # K
      inverter_temp_c: {signal: Inv_TIgbt, offset: -273.15}
      eds_fault: Inv_Err
      torque_limited: Inv_Derate
  LB_BAT_ACT:
    alive_counter: Bat_MsgCnt_Act
    checksum: {signal: Bat_Xor_Act, algorithm: xor8}
    signals:
      dc_voltage_v: Bat_UAct
      dc_current_a: {signal: Bat_IAct, factor: -1}                # the DBC counts charging positive
      bat_fault: Bat_Err
      current_limited: Bat_ILim
