# The 12 m battery-electric city bus of the paper's Table 1, with the values Table 1 leaves out.
#
# Used by testplans/ccbc_bus*.yaml (vehicle: vehicles/ccbc_bus.yaml) and by
#   python -m edtest demand --cycle CCBC --vehicle testplans/vehicles/ccbc_bus.yaml
# Every value is written out; "Table 1" marks the paper's own figures, everything else names its
# source or says that it is our choice. Keys carry their units.

title: "12 m city bus, paper Table 1"
notes: >
  Table 1 gives masses, i0, r, C_D, A, f and the 200 kWh battery. eta_T, delta, T_k, the grade,
  the OCV curve, R, the current limits and the motor are chosen for a typical 12 m battery-electric
  city bus; the same values are the defaults of edtest.params.

vehicle:
  name: "12 m city bus (paper Table 1)"
  curb_mass_kg: 12000          # Table 1, m_a
  payload_kg: 5000             # Table 1, m_z
  final_drive_ratio: 6.5       # Table 1, i0
  wheel_radius_m: 0.5          # Table 1, r
  drag_coefficient: 0.65       # Table 1, C_D
  frontal_area_m2: 7.5         # Table 1, A
  rolling_resistance: 0.008    # Table 1, f
  gravity_mps2: 9.80665        # standard gravity (ISO 80000-3)
  source: "paper Table 1; eta_T, delta, T_k, battery and EDS as commented in this file"

conversion:
  regen_rule: physical         # torque follows the road-load sign (README.md, "Physics notes"); `paper`: -T_k on any deceleration
  # T_k, the paper rule's preset regen torque: ~25 % of the 2500 N*m peak, a typical mild-regen
  # calibration for a city bus (our choice; the paper gives no value).
  regen_torque_nm: 600
  # Physical rule: regen fades to 0 below 2 km/h and the friction brakes hold the bus (negative
  # torque at standstill would reverse it); < 3 kJ of kinetic energy left (edtest.params).
  regen_fade_speed_kmh: 2.0
  # eta_T: single-reduction axle + propshaft, 0.92-0.95 typical for e-buses (Ehsani et al.,
  # "Modern Electric, Hybrid Electric and Fuel Cell Vehicles", 3rd ed., ch. 2).
  driveline_efficiency: 0.93
  # delta: rotating-mass factor 1.04-1.1 for a direct-drive bus (Gillespie, "Fundamentals of
  # Vehicle Dynamics", 1992, sec. 2; Wong, "Theory of Ground Vehicles").
  rotating_mass_factor: 1.05
  grade_pct: 0.0               # level road: CCBC is a chassis-dynamometer cycle without grade

eds:
  # A typical 12 m e-bus central PMSM: 2500-2800 N*m peak, 200-250 kW peak, ~3000-3500 rpm max,
  # as in published central-drive bus motor data sheets (edtest.params.EdsParams).
  name: "bus PMSM 2500 N*m / 250 kW"
  max_torque_nm: 2500
  max_power_kw: 250
  max_speed_rpm: 3500
  max_regen_torque_nm: 2000    # regen envelope: 80 % of peak torque (our choice)
  max_regen_power_kw: 200      # regen envelope: 80 % of peak power (our choice)
  mass_kg: 230                 # motor + controller; 10.9 N*m/kg, within Table 3's 10.5-12.5
  rotor_inertia_kgm2: 1.2      # typical for a 2500 N*m radial-flux PMSM rotor (our estimate)
  torque_t90_ms: 60            # t90 of the torque loop; Table 3 spans 50-80 ms
  # The shipped map of this machine, made from a documented loss model (not measured data):
  # see edtest/data/eds/README.md. Replace with the real EDS map for a real test.
  efficiency_map_file: package:data/eds/bus_pmsm_map.csv
  torque_constant_nm_per_a: 4.5   # phase current I = |T| / k_T (edtest.params; the map uses it too)
  winding_resistance_ohm: 0.012   # per phase, warm (edtest.params; the map's copper loss)
  thermal:
    # Lumped first-order models (our estimates for a ~230 kg water-cooled PMSM and its inverter):
    winding_heat_capacity_j_per_k: 25000      # ~65 kg of copper and nearby iron x 385 J/(kg K)
    winding_thermal_resistance_k_per_w: 0.012 # 60 K over coolant at 5 kW of winding loss
    inverter_heat_capacity_j_per_k: 6000      # ~7 kg of heat sink and modules x ~900 J/(kg K)
    inverter_thermal_resistance_k_per_w: 0.010 # 30 K over coolant at 3 kW of inverter loss
    inverter_loss_share: 0.35                 # share of the map's losses in the inverter
    coolant_temp_c: 40                        # water-glycol inlet, warm bus
    initial_temp_c: 40                        # soaked at coolant temperature

battery:
  capacity_kwh: 200            # Table 1, E_a
  ocv:
    # LFP pack, 192 cells in series (3.2 V nominal -> 614 V; 200 kWh with ~325 Ah cells); the
    # per-cell curve is edtest/data/battery/lfp_ocv.csv (Prada et al., J. Electrochem. Soc. 159
    # (2012) A1508; Plett, Battery Management Systems vol. 1, 2015, ch. 2).
    soc_pct:   [0,     5,     10,    20,    30,    40,    50,    60,    70,    80,    90,    95,    100]
    voltage_v: [537.6, 595.2, 614.4, 624.0, 628.8, 631.7, 633.6, 635.5, 637.4, 641.3, 645.1, 652.8, 672.0]
    source: "edtest/data/battery/lfp_ocv.csv x 192 cells in series"
  resistance_ohm: 0.060        # pack DC resistance, ~0.3 mOhm/cell x 192 s (LFP, 25 degC)
  max_discharge_current_a: 600 # I_max: ~1.8C of 325 Ah, covers 250 kW at the 500 V minimum
  max_charge_current_a: 400    # regen / charge limit, ~1.2C (typical LFP BMS limit)
  charge_taper_start_soc_pct: 95  # charge limit tapers to 0 at 100 % SOC (BMS CV phase)
  initial_soc_pct: 100         # the test starts from a full battery (paper: SOC_0 = 1)
  min_voltage_v: 500           # 192 x 2.6 V: LFP cell discharge cut-off
  max_voltage_v: 700           # 192 x 3.65 V: LFP cell charge cut-off
