# Three drive systems, one vehicle and cycle: the paper's Table 3 comparison.
#
#   pytest --testplan testplans/compare_eds.yaml --bench sim
#
# Systems A, B and C are the Table 1 bus's EDS with Table 3's characteristics as INPUTS where
# they are inputs: peak efficiency (the map scaled to that peak), torque response time (t90), and
# torque density through peak torque / mass. Energy consumption is an OUTPUT of each run and is
# never written here; the comparison report puts the measured figures side by side.

title: "Drive-system comparison (paper Table 3): 12 m city bus, CCBC to 20 % SOC"
lab: "edtest reference bench"
operator: ""
notes: >
  Same vehicle, cycle, battery, bench and controller for A, B and C; each system also gets the
  controller's matched torque-latency estimate for its own t90 (a lab calibrates it per EDS).

# Vehicle, conversion values, the base EDS and battery: the Table 1 bus.
vehicle: vehicles/ccbc_bus.yaml


cycle:
  name: CCBC                   # China City Bus Cycle, 1314 s, 5.90 km (cycles/README.md)

control:
  mode: preview                # the paper's preview control
  step_s: 0.010                # 10 ms control step
  latency: identify            # measured on the bench before the cycles (edtest.run.identify)
  identify_s: 300              # excitation: the cycle's first 300 s without preview
  speed_feedback_gain: 0.2     # correction on measured speed (<= 25 % amplification, preview.py)
  torque_feedback_gain: 0.0    # no torque feedback (unit static gain, preview.py)

plant:                         # the simulated bench (--bench sim / virtual)
  command_delay_s: 0.020       # computation + CAN transport + converter input
  measurement_delay_s: 0.010   # sensor filtering + CAN feedback cycle
  jitter_s: 0.002              # uniform 0..2 ms extra on each path
  seed: 1
  dyno:
    gearbox_ratio: 1.0         # dyno shaft coupled 1:1 to the motor (edtest.params)
    gearbox_efficiency: 0.97   # single-stage reduction gearbox
    inertia_kgm2: 2.5          # dyno + gearbox + coupling at the motor shaft
    speed_bandwidth_hz: 4.0    # closed speed loop of an asynchronous dyno drive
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
  soc_threshold_pct: 20        # the paper's threshold
  max_time_s: 86400            # safety net: one day of bench time

limits:                        # the limit monitor: any violation stops the run safely
  max_speed_rpm: 3600          # motor max 3500 rpm + 100 rpm margin
  max_torque_nm: 2700          # peak 2500 N*m + 8 %
  max_current_a: 650           # battery I_max 600 A + 8 %
  min_voltage_v: 480           # below the pack's 500 V cut-off
  max_winding_temp_c: 160      # class H insulation (180 degC) with a 20 K hot-spot allowance
  max_inverter_temp_c: 105     # heat-sink limit of a water-cooled IGBT inverter
  feedback_timeout_s: 0.1      # 10 control steps without feedback

torque_step:                   # before the cycles, for torque_response
  speed_rpm: 1000              # just above base speed (955 rpm)
  from_torque_nm: 0
  to_torque_nm: 1000           # 40 % of peak
  hold_s: 1.0

systems:
  # torque density = max_torque_nm / mass_kg; the peak torque (2500 N*m) is the base EDS's.
  - name: A
    label: "System A (Table 3)"
    eds:
      name: "System A"
      peak_efficiency_pct: 95.0      # Table 3
      torque_t90_ms: 50              # Table 3 response time
      mass_kg: 200.0                 # 2500 N*m / 12.5 N*m/kg (Table 3)
  - name: B
    label: "System B (Table 3)"
    eds:
      name: "System B"
      peak_efficiency_pct: 94.5      # Table 3
      torque_t90_ms: 65              # Table 3 response time
      mass_kg: 211.9                 # 2500 N*m / 11.8 N*m/kg (Table 3)
  - name: C
    label: "System C (Table 3)"
    eds:
      name: "System C"
      peak_efficiency_pct: 93.8      # Table 3
      torque_t90_ms: 80              # Table 3 response time
      mass_kg: 238.1                 # 2500 N*m / 10.5 N*m/kg (Table 3)

# The same checks for each system (each system's items are named after them).
checks:
  - name: cycle_following
    type: cycle_band
    band_kmh: 2.0              # GB/T 18386: +/-2 km/h, +/-1 s
    window_s: 1.0
    min_share_pct: 99.0
    max_excursion_s: 1.0
  - name: speed_tracking
    type: speed_rms
    max_kmh: 1.0               # half the +/-2 km/h band
  - name: energy_consumption
    type: energy_consumption
    # README.md, "Physics notes": a 17 t bus needs well under 1 kWh/km for traction; 1.3 kWh/km as the ceiling (no HVAC on the bench)
    max_kwh_per_100km: 130
  - name: torque_response
    type: torque_response
    of: eds                    # the EDS's own t90: the bench's dead time (CAN, sampling) taken out
    max_t90_ms: 80             # Table 3's slowest system
  - name: battery_current
    type: battery_current
  - name: winding_temperature
    type: temperature
    part: winding
    max_c: 160                 # class H insulation (180 degC) less a 20 K hot-spot allowance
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
  name: compare_eds
  zoom_window_s: [0, 300]
