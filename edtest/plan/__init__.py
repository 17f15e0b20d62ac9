"""Test plans: YAML that says what is tested and what must hold, validated with file and line.

>>> from edtest.plan import load_plan
>>> plan = load_plan("testplans/ccbc_bus.yaml")
>>> setup = plan.to_setup()            # plain SI dataclasses (edtest.params.TestSetup)
>>> plan.sha256, plan.checks[0].name   # for the report; each check is a pytest item

Modules: ``yamlfile`` (YAML with the line of every key), ``sections`` and ``model`` (the strict
pydantic schema), ``loader`` (vehicle file underneath, paths, checks, cross references),
``messages`` (one line per error, did-you-mean), ``setup`` (to SI dataclasses), ``envelope``
(the cycle's demand against the EDS, dyno, map and battery, before any run), ``cli``
(``edtest plan validate|schema``).
"""

from edtest.plan.loader import PACKAGE_PREFIX, VehicleParts, load_plan, load_vehicle_file
from edtest.plan.messages import PlanErrors
from edtest.plan.model import Plan, PlanSource, VehicleFileModel

__all__ = [
    "PACKAGE_PREFIX",
    "Plan",
    "PlanErrors",
    "PlanSource",
    "VehicleFileModel",
    "VehicleParts",
    "load_plan",
    "load_vehicle_file",
]
