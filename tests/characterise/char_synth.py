"""Small characterisation plans for the tests: the shipped plan, cut down and changed by key."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "testplans" / "bus_eds_map.yaml"


def plan_data(realistic: bool = False, **changes: Any) -> dict[str, Any]:
    """The shipped plan as data, cut down to a quick sweep, with ``changes`` (dotted keys) applied.

    A value of ``None`` deletes the key. The simulated plant is the ideal one unless
    ``realistic``: on it the EDS loses exactly what its declared map says, so the procedure's own
    errors (settling, averaging, the grid) are measurable to 1e-9; the shipped plan runs on the
    realistic plant, whose no-load losses, ripple and sensors the declared map does not hold
    (``tests/characterise/test_realistic.py``).
    """
    data = yaml.safe_load(SHIPPED.read_text())
    if not realistic:
        data["plant"]["model"] = "ideal"
    data["vehicle"] = str(ROOT / "testplans" / "vehicles" / "ccbc_bus.yaml")
    c = data["characterisation"]
    c["map"]["speeds_rpm"] = [500, 1500, 2500, 3500]
    c["map"]["torque"] = {"fractions": [-1.0, -0.5, 0.25, 1.0]}
    c["thermal"]["precondition_winding_c"] = None
    c["external"]["speeds_rpm"] = [500, 1500, 2500]
    c["continuous"]["duration_s"] = 120
    data = copy.deepcopy(data)
    for dotted, value in changes.items():
        parent = data
        *head, last = dotted.split(".")
        for k in head:
            parent = parent[k]
        if value is None:
            parent.pop(last, None)
        else:
            parent[last] = value
    return data


def write_plan(tmp: Path, name: str = "char.yaml", text: str | None = None,
               realistic: bool = False, **changes: Any) -> Path:
    """Write a plan file (``text`` as is, or the cut-down plan with ``changes``)."""
    path = tmp / name
    path.write_text(text if text is not None else yaml.safe_dump(
        plan_data(realistic, **changes), sort_keys=False))
    return path


def run_plan(path: Path) -> tuple[Any, Any, Any]:
    """Load and run a characterisation plan on the simulated bench: (plan, record, analysis)."""
    from edtest.bench.sim import SimBench
    from edtest.characterise.analysis import analyse
    from edtest.characterise.run import run_characterisation
    from edtest.plan import load_plan

    plan = load_plan(path)
    with SimBench(plan.to_setup()) as bench:
        record = run_characterisation(plan, bench, meta=plan.meta())
    return plan, record, analyse(record)
