# The Table 1 city bus on one CCBC cycle: payload x final-drive ratio, every combination.
#
#   edtest sweep testplans/sweeps/bus_payload_ratio.yaml          (report in reports/bus_payload_ratio/)
#
# Each variant is testplans/ccbc_bus_quick.yaml (one CCBC cycle, its checks) with these two keys
# changed, run on the simulated bench. The table (results.parquet) and the report (sweep.html,
# sweep.pdf) show which combinations pass the plan's checks, consumption against range, and how
# much each metric moves with each parameter.

title: "12 m city bus (Table 1): payload x final-drive ratio on one CCBC cycle"
plan: ../ccbc_bus_quick.yaml
design: grid
parameters:
  # Empty bus to beyond the Table 1 payload (5000 kg): 17-21 t, a 12 m bus's gross mass range.
  vehicle.payload_kg: [0, 2500, 5000, 7500]
  # Around Table 1's i0 = 6.5: a lower ratio lowers motor speed (and raises torque) for a road speed.
  vehicle.final_drive_ratio: {start: 5.5, stop: 7.5, num: 3}
report:
  heatmap: [vehicle.payload_kg, vehicle.final_drive_ratio]
  pdf: true
