# A heavy battery-electric rigid truck on C-WTVC, repeated to 20 % SOC, with the GB/T 27840
# segment-weighted consumption.
#
#   pytest --testplan testplans/cwtvc_truck.yaml --bench sim
#
# Vehicle: VECTO's generic Class 4 rigid truck (18.6 t; sources in vehicles/rigid_truck_18t.yaml).
# Segment weights come from edtest/cycles/segments.yaml, where they are marked NOT CONFIRMED
# against GB/T 27840; the weighted check says so in its message.

title: "EDS in the vehicle environment: 18.6 t rigid truck (VECTO Class 4), C-WTVC to 20 % SOC"
lab: "edtest reference bench"
operator: ""
notes: >
  C-WTVC (1800 s, 20.5 km: urban 0-900 s, rural 900-1381 s, motorway 1381-1800 s) repeated until
  SOC <= 20 %. GVW rating 26 t, so the weighting class is "truck over 25 t GVW".

vehicle: vehicles/rigid_truck_18t.yaml

cycle:
  name: C-WTVC
  vehicle_class: truck_gvw_over_25000kg   # GB/T 27840 class by GVW rating (26 t, VECTO)

control:
  mode: preview
  step_s: 0.010
  latency: identify            # measured on the bench before the cycles (edtest.run.identify)
  identify_s: 300              # excitation: the cycle's first 300 s without preview
  speed_feedback_gain: 0.2
  torque_feedback_gain: 0.0

plant:                         # the same simulated bench as the bus plans
  command_delay_s: 0.020
  measurement_delay_s: 0.010
  jitter_s: 0.002
  seed: 1
  dyno:
    gearbox_ratio: 1.0
    gearbox_efficiency: 0.97
    inertia_kgm2: 2.5
    speed_bandwidth_hz: 4.0
    max_torque_nm: 4000
    max_speed_rpm: 4500
  model: realistic             # PI dyno loop, two-mass shaft, sensors, EDS ripple/losses
  substep_s: 0.001             # mechanics, dyno loop and sensors at 1 ms (our choice)
  drive:                       # the dyno converter's speed controller (edtest.plant.dyno_pi)
    speed_kp_nm_per_radps: 62.8    # J_dyno 2.5 kg*m^2 x 2 pi 4 Hz crossover (our choice)
    speed_ki_nm_per_rad: 395.0     # integral corner at a quarter of the crossover (our choice)
    torque_slew_nm_per_s: 400000   # full 4000 N*m in 10 ms (our choice)
    torque_time_constant_s: 0.002  # converter torque (current) loop (our choice)
    setpoint_filter_s: 0.010       # speed set-point smoothing over one CAN cycle (our choice)
    feedforward_delay_s: 0.002     # flange torque over the analogue input (our choice)
    feedforward_filter_s: 0.005    # its filter (our choice)
  shaft:                       # EDS rotor - couplings + flange - dyno (edtest.plant.shaft)
    stiffness_nm_per_rad: 50000    # torsional mode 39.5 Hz with 1.2 / 2.5 kg*m^2 (our choice)
    damping_ratio: 0.05            # elastic couplings, 2-10 % (our choice)
  sensors:                     # edtest.plant.sensors
    encoder_ppr: 1024              # flange speed module, 1024 pulses/rev (HBM T40B option)
    speed_sample_s: 0.010          # gate = one 10 ms feedback frame: 1.46 rpm resolution
    speed_noise_rpm: 0.5           # (our choice)
    torque_filter_s: 0.005         # flange amplifier low-pass (our choice)
    torque_sample_s: 0.010         # one 10 ms feedback frame
    torque_noise_nm: 1.0           # 5 kN*m flange, class 0.05 = 2.5 N*m; noise below (our choice)
    voltage_noise_v: 0.5           # (our choice)
    current_noise_a: 0.5           # (our choice)
    dc_filter_s: 0.005             # (our choice)
  eds_losses:                  # the simulated EDS beyond its map (edtest.plant.eds_losses)
    pole_pairs: 4                  # 8-pole PMSM (our choice)
    ripple_a_order: 6              # slot/EMF harmonic: 6th electrical order
    ripple_a_pct: 1.0              # % of torque (traction PMSMs: 1-5 % p-p; our choice)
    ripple_b_order: 12             # 12th electrical order
    ripple_b_pct: 0.5              # % of torque (our choice)
    friction_nm: 1.1               # bearings: the map's loss model (data/eds/make_map.py)
    windage_nm_per_radps2: 1.0e-5  # the map's loss model
    noload_iron_loss_w: 3150       # 70 % of the map model's 4500 W at 3500 rpm
    inverter_idle_w: 150           # gate drives + control board (the map's model)
    inverter_w_per_a: 6.6          # conduction + switching, W per A (the map's model)
    inverter_resistance_ohm: 0.0045  # the map's model
    fw_current_max_a: 250          # field-weakening current (the map's model)
    resistance_ref_temp_c: 95      # the map's R_ph is warm: IEC 60034-2-1 class 130 (our choice)

termination:
  soc_threshold_pct: 20
  max_time_s: 172800           # safety net: two days of bench time

limits:
  max_speed_rpm: 3600          # motor max 3500 rpm + 100 rpm
  max_torque_nm: 2700          # peak 2500 N*m + 8 %
  max_current_a: 970           # battery I_max 900 A + 8 %
  min_voltage_v: 480           # below the pack's 500 V cut-off
  max_winding_temp_c: 160      # class H insulation (180 degC) with a 20 K hot-spot allowance
  max_inverter_temp_c: 105     # heat-sink limit of a water-cooled IGBT inverter
  feedback_timeout_s: 0.1

checks:
  - name: cycle_following
    type: cycle_band
    band_kmh: 2.0              # GB/T 18386 / GB/T 27840 tolerance: +/-2 km/h, +/-1 s
    window_s: 1.0
    min_share_pct: 99.0
    max_excursion_s: 1.0
  - name: speed_tracking
    type: speed_rms
    max_kmh: 1.0               # half the +/-2 km/h band
  - name: energy_consumption
    type: energy_consumption
    # our ceiling: as the bus plans (README.md "Physics notes": well under 1 kWh/km for 17 t; ceiling 1.3 kWh/km), for 18.6 t
    max_kwh_per_100km: 130
  - name: weighted_consumption
    type: cwtvc_weighted_consumption
    description: "GB/T 27840 weighted DC consumption (weights NOT confirmed, see segments.yaml)"
    max_kwh_per_100km: 130     # the same ceiling
  - name: range_to_20pct
    type: range
    # 80 % of 300 kWh usable at the 130 kWh/100 km ceiling = 185 km, rounded down
    min_km: 180
  - name: winding_temperature
    type: temperature
    part: winding
    max_c: 160
  - name: inverter_temperature
    type: temperature
    part: inverter
    max_c: 105
  - name: battery_current
    type: battery_current      # within the pack's limits (900 A discharge, 600 A charge)
  - name: dc_voltage
    type: dc_voltage           # within the pack's 500-700 V window
  - name: demand_fulfilment
    type: demand_fulfilment
    description: "the EDS delivered the torque the road demanded (limits, lasting deviations)"
    # our limits: at most 1 % of the time and 1 % of the demanded energy unfulfilled; a
    # deviation counts beyond max(5 %, 25 N*m) for longer than 0.5 s
    max_time_pct: 1.0
    max_energy_pct: 1.0
    tolerance_pct: 5.0
    tolerance_nm: 25.0
    window_s: 0.5

report:
  name: cwtvc_truck
  zoom_window_s: [1381, 1800]  # the motorway part of the first cycle
