"""The built-in check types. Importing this package registers them all.

=============================  ==============================================================
type                           judges
=============================  ==============================================================
cycle_band                     share of time inside the speed tolerance band; excursions
speed_rms                      RMS vehicle speed error
j2951                          SAE J2951 drive-quality indices (ER, DR, EER, ASCR, IWR, RMSSE)
energy_consumption             DC-side consumption, kWh/100 km
range                          distance or cycles to the SOC threshold
cwtvc_weighted_consumption     C-WTVC segment-weighted DC consumption, kWh/100 km
efficiency_points              efficiency in operating regions against a road-test table
torque_response                t90 of the plan's torque step
torque_fluctuation             torque ripple where the command is steady
temperature                    peak winding or inverter temperature
battery_current                peak DC discharge and charge current
dc_voltage                     DC-link voltage window
min_high_efficiency_zone_pct   characterisation: high-efficiency share of the envelope
min_peak_efficiency_pct        characterisation: peak system efficiency
min_torque_at_speed            characterisation: peak torque at a speed
min_power_at_speed             characterisation: peak power at a speed
min_continuous_power_kw        characterisation: 30-minute continuous power
demand_fulfilment              time and energy share where the EDS missed the torque demand
=============================  ==============================================================
"""

from edtest.checks.validators import (
    characterisation,
    dynamics,
    efficiency,
    energy,
    fulfilment,
    limits,
    tracking,
)

__all__ = ["characterisation", "dynamics", "efficiency", "energy", "fulfilment", "limits",
           "tracking"]
