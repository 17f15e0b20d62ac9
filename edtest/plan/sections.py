"""The sections of a test plan (and of a vehicle file), as strict pydantic models.

Every key carries its unit (``curb_mass_kg``, ``max_power_kw``, ``soc_threshold_pct``); unknown
keys are errors. Physical values have no defaults: a plan states each one (the shipped plans say
where each comes from). :mod:`edtest.plan.setup` turns these into the plain SI dataclasses of
:mod:`edtest.params`.

This module holds what every section shares (:class:`Section`, the constrained number types,
:func:`section_of`); the sections themselves are grouped as the plan is:
:mod:`~edtest.plan.sections_vehicle` (vehicle, grade, conversion),
:mod:`~edtest.plan.sections_devices` (the drive system under test, the battery simulator),
:mod:`~edtest.plan.sections_run` (cycle, control, plant, termination, limits, torque step),
:mod:`~edtest.plan.sections_reference` (reference data, report, comparison systems).
"""

from __future__ import annotations

import dataclasses
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, create_model, field_validator

from edtest.plan.ranges import check_plausible

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Fraction = Annotated[float, Field(gt=0, le=1)]
Percent = Annotated[float, Field(ge=0, le=100)]
Range2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$", max_length=64)]


class Section(BaseModel):
    """Base of every plan section: strict types, unknown keys are errors, every number finite
    and inside its key's plausible range (:mod:`edtest.plan.ranges`)."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _plausible(cls, value: object, info: ValidationInfo) -> object:
        return check_plausible(info.field_name or "", value)


def _increasing(values: list[float], what: str) -> None:
    if any(b <= a for a, b in zip(values, values[1:], strict=False)):
        raise ValueError(f"{what} must increase strictly, got {values}")


def _range(values: list[float], what: str) -> None:
    if not values[0] < values[1]:
        raise ValueError(f"{what} must be [low, high] with low < high, got {values}")



def section_of(cls: type, name: str, **extra: Any) -> Any:  # a pydantic model class, built at runtime
    """The plan section of a parameter dataclass: one key per field declared with ``plan_key``.

    Key, type, bounds, description and whether the key may be left out all come from the field
    (:func:`edtest.plankey.plan_key`), so a new parameter is one field in :mod:`edtest.params`.
    ``extra`` adds keys of the section's own (pydantic ``(type, default)`` pairs).
    """
    keys: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        spec = f.metadata.get("plan")
        if spec is None:
            continue
        bounds = {k: v for k, v in spec.items() if k in ("gt", "ge", "lt", "le")}
        kind = {"float": float, "int": int}[f.type if isinstance(f.type, str) else f.type.__name__]
        info = Field(description=spec["doc"] or None, **bounds)
        default = f.default if spec["optional"] else ...
        keys[f.name] = (Annotated[kind, info], default)
    keys.update(extra)
    return create_model(name, __base__=Section, __doc__=cls.__doc__, **keys)
