"""The reference and output sections of a plan: operating points, the road-test table, the
report, and the drive systems of a comparison plan.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, field_validator, model_validator

from edtest.plan.sections import (
    Name,
    Range2,
    Section,
    _range,
)
from edtest.plan.sections_devices import EdsModel
from edtest.plan.sections_run import ControlModel


class OperatingPointModel(Section):
    """A named operating region: motor speed and torque ranges (negative torque = regen)."""

    name: Name
    label: str = Field("", description="as the report prints it, e.g. 'Low Speed, High Torque'")
    speed_rpm: Range2
    torque_nm: Range2

    @model_validator(mode="after")
    def _ranges(self) -> OperatingPointModel:
        _range(self.speed_rpm, "speed_rpm")
        _range(self.torque_nm, "torque_nm")
        if self.speed_rpm[0] < 0:
            raise ValueError(f"speed_rpm must be >= 0, got {self.speed_rpm}")
        if self.torque_nm[0] < 0 < self.torque_nm[1]:
            raise ValueError(f"torque_nm must lie on one side of 0 (motoring >= 0, regen <= 0), "
                             f"got {self.torque_nm}")
        return self


class RoadTestRowModel(Section):
    """One row of the road-test table: an operating point and its road-test efficiency."""

    point: str
    efficiency_pct: Annotated[float, Field(gt=0, le=100)]


class RoadTestModel(Section):
    """Road-test reference values (paper Table 2), compared with the bench by efficiency_points."""

    source: str
    rows: Annotated[list[RoadTestRowModel], Field(min_length=1)]


class ReportModel(Section):
    """What the run folder holds."""

    name: Name | None = Field(None, description="run folder stem (default: the plan file name)")
    html: bool = True
    pdf: bool = True
    mdf4: bool = True
    parquet: bool = True
    zoom_window_s: Range2 | None = Field(None, description="[start, end] of the zoomed plot, s")

    @field_validator("html", "mdf4", "parquet", mode="after")
    @classmethod
    def _always_written(cls, value: bool) -> bool:
        if not value:  # never silently ignored: the run folder always keeps the data
            raise ValueError("expected true: the run folder always holds report.html, "
                             "signals.mf4 and signals.parquet (only pdf can be switched off)")
        return value


class SystemModel(Section):
    """One drive system of a comparison plan: the plan's ``eds`` (and ``control``) with these
    keys changed, e.g. its own peak efficiency, t90 and mass, and the latency estimate for it."""

    name: Name
    label: str = ""
    eds: EdsModel
    control: ControlModel
