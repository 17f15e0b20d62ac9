# GB/T 18488-style characterisation of the Table 1 bus EDS: efficiency map (both quadrants),
# high-efficiency zone, external characteristic (peak torque / power over speed) and the
# 30-minute continuous power (ECE R85 style).
#
#   pytest --testplan testplans/bus_eds_map.yaml --bench sim       (or --bench virtual)
#
# The run folder holds efficiency_map.csv in the format eds.efficiency_map_file reads: a cycle
# plan can name it (README, "Characterising the drive system") and its report cites this
# run's plan hash and date as the map's provenance.

kind: characterisation
title: "Characterisation: bus PMSM 2500 N*m / 250 kW (Table 1 bus EDS)"
lab: "edtest reference bench"
operator: ""
notes: "Steady-state map at the pack's nominal voltage, external characteristic, continuous power."

# The EDS under test (envelope, declared map, thermal model): the Table 1 bus's.
vehicle: vehicles/ccbc_bus.yaml

control:
  step_s: 0.050                # 50 ms set-point loop: the set-points change slowly (ramps of
                               # seconds); each device closes its own loop faster

plant:                         # the simulated bench (--bench sim / virtual): as ccbc_bus.yaml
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

limits:                        # the limit monitor: any violation stops the run safely
  max_speed_rpm: 3600          # motor max 3500 rpm + 100 rpm margin
  max_torque_nm: 2700          # peak 2500 N*m + 8 %
  max_current_a: 650           # battery simulator 600 A + 8 %
  min_voltage_v: 480           # below the lowest set-point
  max_winding_temp_c: 160      # class H insulation (180 degC) with a 20 K hot-spot allowance
  max_inverter_temp_c: 105     # heat-sink limit of a water-cooled IGBT inverter
  feedback_timeout_s: 0.1

characterisation:
  instruments:                 # typical data-sheet bounds; put your own bench's here
    torque_pct_of_reading: 0.0
    torque_pct_of_full_scale: 0.05   # accuracy class 0.05 torque flange
    torque_full_scale_nm: 3000
    speed_rpm: 1.0                   # incremental speed pick-up on the flange
    voltage_pct_of_reading: 0.05     # precision power analyser, DC voltage
    current_pct_of_reading: 0.1      # DC current transducer + analyser
    current_offset_a: 0.2
    coverage_factor: 2.0             # expanded uncertainty, ~95 %
  bsim:                        # the battery simulator's current limits (Table 1 battery's)
    max_discharge_current_a: 600
    max_charge_current_a: 400
  map:
    dc_voltages_v: [614]       # nominal pack voltage (192 LFP cells x 3.2 V); add 540, 672 for
                               # the minimum / maximum working voltage maps
    # Every 250 rpm up to the maximum speed (3500 rpm: no torque left, the points are skipped
    # and listed).
    speeds_rpm: [250, 500, 750, 1000, 1250, 1500, 1750, 2000, 2250, 2500, 2750, 3000, 3250, 3500]
    torque:                    # fractions of the envelope at each speed, both quadrants
      fractions: [-1.0, -0.8, -0.6, -0.4, -0.2, -0.1, -0.05, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
    speed_ramp_rpm_per_s: 500
    torque_ramp_nm_per_s: 2500
    settle:
      window_s: 2.0
      max_speed_change_rpm: 5       # 0.15 % of the maximum speed
      max_torque_change_nm: 10      # 0.4 % of the peak torque
      max_dc_power_change_kw: 2.0   # 0.8 % of the peak power
      max_winding_temp_change_k: 2.0
      timeout_s: 20
    measure_s: 5.0
    # The CSV's torque axis: the shipped map's (edtest/data/eds/README.md)
    map_torques_nm: [-2000, -1750, -1500, -1250, -1000, -750, -500, -250, -100, -50,
                     50, 100, 250, 500, 750, 1000, 1250, 1500, 1750, 2000, 2250, 2500]
  thermal:
    precondition_winding_c: 70     # a warm machine, as in service
    precondition_speed_rpm: 1000
    precondition_torque_nm: 1500
    precondition_timeout_s: 1800
    cool_down_above_winding_c: 120 # pause before a point when the winding is hotter
    resume_below_winding_c: 90
    cool_down_speed_rpm: 1000
    cool_down_timeout_s: 1800
  external:
    speeds_rpm: [250, 500, 750, 1000, 1500, 2000, 2500, 3000, 3400]
    command_factor: 1.05           # ask 5 % above the declared envelope: the EDS limits itself
    generating: true
    hold_s: 10                     # time limit per point at peak torque
    measure_s: 2
    rest_s: 10
  continuous:
    speed_rpm: 1500                # above base speed (955 rpm), in the constant-power range
    duration_s: 1800               # 30 minutes (ECE R85)
    max_winding_temp_c: 150        # 10 K below the limit monitor's 160 degC
    max_inverter_temp_c: 100
    start_winding_c: 60
    resolution_kw: 5
  high_efficiency_threshold_pct: 80   # GB/T 18488's high-efficiency zone threshold

checks:
  - name: high_efficiency_zone
    type: min_high_efficiency_zone_pct
    quadrant: motoring
    min_pct: 70                # a common bus-OEM requirement: >= 70 % of the envelope at >= 80 %
  - name: peak_efficiency
    type: min_peak_efficiency_pct
    min_pct: 94.9              # declared peak 95.9 % (edtest/data/eds/README.md) less 1 point
  - name: peak_torque_500rpm
    type: min_torque_at_speed
    speed_rpm: 500
    min_torque_nm: 2400        # declared 2500 N*m less 4 % (ECE R85-style tolerance)
  - name: peak_power_2000rpm
    type: min_power_at_speed
    speed_rpm: 2000
    min_power_kw: 240          # declared 250 kW less 4 %
  - name: continuous_power
    type: min_continuous_power_kw
    min_kw: 120                # declared continuous power: 48 % of the peak (our declaration
                               # for this stand-in machine; bus PMSM data sheets give 40-60 %)

report:
  name: bus_eds_map
