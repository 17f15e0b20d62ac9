# An 18.6 t battery-electric rigid truck (N3), for the C-WTVC plan (testplans/cwtvc_truck.yaml).
#
# Chassis values: the VECTO generic vehicle "Class 4 rigid truck 4x2" (European Commission's
# VECTO tool, file "Generic Vehicles/Engineering Mode/Class4_RigidTruck_4x2_PTO/
# Class4_RigidTruck.vveh", read from a public copy of the VECTO repository): curb weight 9300 kg,
# body 2200 kg, loading 7100 kg, GVW rating 26 t, CdA 5.2 m^2, rdyn 492 mm, tyres 315/70 R22.5
# with RRC 0.0055. VECTO describes a diesel truck; the electric drive, final drive and battery
# below are our choices for a BEV version of it, each commented.

title: "18.6 t rigid truck (VECTO generic Class 4), battery-electric"
notes: >
  Chassis from VECTO's generic Class 4 rigid truck; EDS, final drive and battery chosen by us for
  a battery-electric version. GVW rating 26 t: GB/T 27840 class "truck over 25 t GVW".

vehicle:
  name: "18.6 t rigid truck (VECTO generic Class 4), BEV"
  curb_mass_kg: 11500          # VECTO: CurbWeight 9300 kg + CurbWeightExtra (body) 2200 kg
  payload_kg: 7100             # VECTO: Loading 7100 kg (total 18 600 kg)
  final_drive_ratio: 7.0       # our choice: 90 km/h (EU speed limiter) at 3400 rpm, 97 % of max speed
  wheel_radius_m: 0.492        # VECTO: rdyn 492 mm (315/70 R22.5)
  # VECTO gives only the product C_D*A = 5.2 m^2; the split is ours (A = 2.55 m x ~3.4 m less
  # the underbody gap); only the product enters the road load.
  drag_coefficient: 0.65
  frontal_area_m2: 8.0
  rolling_resistance: 0.0055   # VECTO: RRC_ISO 0.0055 of the 315/70 R22.5 tyres
  gravity_mps2: 9.80665        # standard gravity (ISO 80000-3)
  source: "VECTO generic Class 4 rigid truck (chassis); BEV drive, i0 and battery: our choices"

conversion:
  regen_rule: physical         # torque follows the road-load sign (README.md, "Physics notes")
  regen_torque_nm: 600         # T_k for the paper rule: ~25 % of peak torque (our choice, as the bus)
  regen_fade_speed_kmh: 2.0    # regen fades to 0 below 2 km/h, friction brakes hold (as the bus)
  # eta_T: central motor + propshaft + single-reduction axle, 0.92-0.95 (Ehsani et al., "Modern
  # Electric, Hybrid Electric and Fuel Cell Vehicles", 3rd ed., ch. 2), as the bus.
  driveline_efficiency: 0.93
  # delta: 1.04-1.1 for a single-speed drive (Gillespie, "Fundamentals of Vehicle Dynamics", 1992).
  rotating_mass_factor: 1.05
  grade_pct: 0.0               # level road: C-WTVC is a chassis-dynamometer cycle without grade

eds:
  # The shipped map's machine (2500 N*m / 250 kW / 3500 rpm, edtest/data/eds/README.md): 13.4 kW/t
  # for 18.6 t, within the roughly 200-350 kW peak of published 16-26 t BEV rigid trucks.
  name: "central PMSM 2500 N*m / 250 kW"
  max_torque_nm: 2500
  max_power_kw: 250
  max_speed_rpm: 3500
  max_regen_torque_nm: 2000    # 80 % of peak torque (our choice, as the bus)
  max_regen_power_kw: 200      # 80 % of peak power (our choice, as the bus)
  mass_kg: 230
  rotor_inertia_kgm2: 1.2
  torque_t90_ms: 60            # Table 3 spans 50-80 ms
  efficiency_map_file: package:data/eds/bus_pmsm_map.csv   # generated stand-in, not measured
  torque_constant_nm_per_a: 4.5
  winding_resistance_ohm: 0.012
  thermal:                     # as the bus EDS (same machine), our estimates
    winding_heat_capacity_j_per_k: 25000
    winding_thermal_resistance_k_per_w: 0.012
    inverter_heat_capacity_j_per_k: 6000
    inverter_thermal_resistance_k_per_w: 0.010
    inverter_loss_share: 0.35
    coolant_temp_c: 40
    initial_temp_c: 40

battery:
  # Our choice: 300 kWh LFP, 192 cells in series as the bus pack (same OCV curve), 1.5 x the cells
  # in parallel, so the resistance is 2/3 and the current limits 1.5 x those of the bus pack.
  capacity_kwh: 300
  ocv:
    soc_pct:   [0,     5,     10,    20,    30,    40,    50,    60,    70,    80,    90,    95,    100]
    voltage_v: [537.6, 595.2, 614.4, 624.0, 628.8, 631.7, 633.6, 635.5, 637.4, 641.3, 645.1, 652.8, 672.0]
    source: "edtest/data/battery/lfp_ocv.csv x 192 cells in series"
  resistance_ohm: 0.040
  max_discharge_current_a: 900
  max_charge_current_a: 600
  charge_taper_start_soc_pct: 95
  initial_soc_pct: 100
  min_voltage_v: 500           # 192 x 2.6 V
  max_voltage_v: 700           # 192 x 3.65 V
