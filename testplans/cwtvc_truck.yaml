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
  # Matched latency estimates (edtest.control.preview.implied_latency_s) for this bench:
  speed_latency_s: 0.072       # 20 + 10 + 2 ms + 1/(2 pi 4 Hz)
  torque_latency_s: 0.058      # 20 + 10 + 2 ms + 60 ms / ln 10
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

report:
  name: cwtvc_truck
  zoom_window_s: [1381, 1800]  # the motorway part of the first cycle
