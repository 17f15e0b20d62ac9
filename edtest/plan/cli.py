"""``edtest plan validate FILE`` and ``edtest plan schema``, as plain functions for edtest.cli."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any, TextIO, Union

from pydantic import BaseModel, Field, create_model

from edtest.checks.registry import check_types
from edtest.errors import PlanError
from edtest.plan.loader import load_plan
from edtest.plan.model import Plan
from edtest.plan.sections_devices import EdsModel
from edtest.plan.sections_reference import SystemModel
from edtest.plan.sections_run import ControlModel
from edtest.plan.sections_vehicle import VehicleModel


def validate_command(path: str | Path, *, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Validate a plan; print what it runs, or every problem (one line each).

    Returns
    -------
    int
        0 when the plan is valid (its envelope warnings, if any, printed to ``err``), 4 (bad
        input) otherwise, also when the cycle's demand exceeds what the bench can run
        (:mod:`edtest.plan.envelope`).
    """
    out, err = out or sys.stdout, err or sys.stderr
    try:
        plan = load_plan(Path(path))
    except PlanError as error:
        for line in str(error).splitlines():
            print(line, file=err)
        return 4
    from edtest.plan.envelope import plan_findings

    findings = plan_findings(plan)  # the demand against the envelopes: errors refuse the plan
    for finding in findings:
        print(finding.format(), file=err)
    if any(f.severity == "error" for f in findings):
        return 4
    if plan.kind == "characterisation":
        from edtest.plan.characterisation import describe

        print(f"{path}: valid characterisation plan {plan.name!r} (sha256 {plan.sha256[:12]})",
              file=out)
        print("\n".join([f"  {plan.title}", *describe(plan), f"  {len(plan.checks)} check(s):"]
                        + [f"    {c.name:28s} {c.type}" for c in plan.checks]), file=out)
        return 0
    setup = plan.to_setup()
    cycle = plan.cycle.name or plan.cycle.path
    stop = [f"SOC <= {plan.termination.soc_threshold_pct:g} %"]
    if plan.termination.max_cycles:
        stop.append(f"{plan.termination.max_cycles} cycle(s)")
    if plan.termination.max_time_s:
        stop.append(f"{plan.termination.max_time_s:g} s")
    print(f"{path}: valid plan {plan.name!r} (sha256 {plan.sha256[:12]})", file=out)
    print(f"  {plan.title}", file=out)
    print(f"  vehicle {plan.vehicle.name}, {setup.vehicle.mass_kg:g} kg; EDS {plan.eds.name}; "
          f"battery {plan.battery.capacity_kwh:g} kWh", file=out)
    print(f"  cycle {cycle}, regen rule {plan.conversion.regen_rule}, controller "
          f"{plan.control.mode} at {plan.control.step_s * 1e3:g} ms; stop at {' or '.join(stop)}",
          file=out)
    if plan.systems:
        print(f"  drive systems: {', '.join(plan.system_names)}", file=out)
    print(f"  {len(plan.checks)} check(s):", file=out)
    for check in plan.checks:
        print(f"    {check.name:28s} {check.type}", file=out)
    return 0


def _partial(model: type[BaseModel], name: str) -> type[BaseModel]:
    """``model`` with every field optional (a section that changes only some keys)."""
    fields: dict[str, Any] = {k: (f.annotation | None, Field(None, description=f.description))
                              for k, f in model.model_fields.items()}
    return create_model(name, __config__=model.model_config, **fields)


def plan_schema() -> dict[str, Any]:
    """The JSON Schema of a plan, with each registered check type as its own schema."""
    checks = tuple(t.params for t in check_types().values())
    check_union = Annotated[Union[checks], Field(discriminator="type")]  # type: ignore[valid-type]
    vehicle_ref = create_model("VehicleFileRef", __config__=VehicleModel.model_config,
                               file=(str, Field(description="vehicle file, relative to the plan")),
                               **{k: (v.annotation | None, None) for k, v in
                                  VehicleModel.model_fields.items()})
    system = create_model("SystemSchema", __base__=SystemModel,
                          eds=(_partial(EdsModel, "EdsChanges"), Field(None)),
                          control=(_partial(ControlModel, "ControlChanges"), Field(None)))
    schema_model = create_model(
        "EdtestPlan", __base__=Plan,
        vehicle=(Union[str, vehicle_ref, VehicleModel], Field(  # type: ignore[valid-type]
            description="vehicle file path (relative to the plan), {file: ..., <changes>}, "
                        "or the vehicle inline")),
        conversion=(_partial(Plan.model_fields["conversion"].annotation, "ConversionSchema"), None),
        eds=(_partial(EdsModel, "EdsSchema"), None),
        battery=(_partial(Plan.model_fields["battery"].annotation, "BatterySchema"), None),
        checks=(list[check_union], Field(default_factory=list)),  # type: ignore[valid-type]
        systems=(list[system], Field(default_factory=list)),  # type: ignore[valid-type]
    )
    schema = schema_model.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "edtest test plan"
    return schema


def schema_command(*, out: TextIO | None = None) -> int:
    """Print the plan's JSON Schema (for editors); returns 0."""
    print(json.dumps(plan_schema(), indent=2), file=out or sys.stdout)
    return 0
