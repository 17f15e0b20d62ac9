"""The vehicle model: driving cycle -> motor speed and torque demand (docs/design.md equations).

>>> from edtest.cycles import load_cycle
>>> from edtest.params import VehicleParams, ConversionParams, EdsParams
>>> from edtest.vehicle import compute_demand
>>> demand = compute_demand(load_cycle("CCBC"), VehicleParams(), ConversionParams(), EdsParams())

Modules: ``kinematics`` (V <-> N, forward acceleration, distance), ``road_load`` (force by
component), ``demand`` (torque by the ``paper`` or ``physical`` regen rule, friction brakes,
envelope flags), ``export`` (demand CSV, summary), ``validate`` (parameter checks).
"""

from edtest.vehicle.demand import Demand, compute_demand, envelope_flags, regen_torque_limit_nm
from edtest.vehicle.export import DEMAND_CSV_COLUMNS, demand_summary, write_demand_csv
from edtest.vehicle.kinematics import (
    forward_accel_mps2,
    motor_speed_rpm,
    travelled_distance_m,
    vehicle_speed_kmh,
)
from edtest.vehicle.road_load import RoadLoad, grade_rad_at, road_load
from edtest.vehicle.validate import validate_conversion, validate_eds, validate_vehicle

__all__ = [
    "DEMAND_CSV_COLUMNS",
    "Demand",
    "RoadLoad",
    "compute_demand",
    "demand_summary",
    "envelope_flags",
    "forward_accel_mps2",
    "grade_rad_at",
    "motor_speed_rpm",
    "regen_torque_limit_nm",
    "road_load",
    "travelled_distance_m",
    "validate_conversion",
    "validate_eds",
    "validate_vehicle",
    "vehicle_speed_kmh",
    "write_demand_csv",
]
