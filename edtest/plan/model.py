"""The test plan as a whole (and the vehicle file), with what a run and its report need from it.

:class:`Plan` is what :func:`edtest.plan.load_plan` returns: the validated sections, plus the plan
file's exact text, its SHA-256 and path (kept for the report), and :meth:`Plan.to_setup`, which
builds the :class:`~edtest.params.TestSetup` every stage below the plan consumes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, PrivateAttr, SerializeAsAny

from edtest.checks.reference import OperatingPoint, RoadTestRow
from edtest.checks.registry import CheckParams, Reference
from edtest.params import TestSetup
from edtest.plan.sections import Section
from edtest.plan.sections_devices import BatteryModel, EdsModel
from edtest.plan.sections_reference import OperatingPointModel, ReportModel, RoadTestModel, SystemModel
from edtest.plan.sections_run import (
    ControlModel,
    CycleModel,
    LimitsModel,
    PlantModel,
    TerminationModel,
    TorqueStepModel,
)
from edtest.plan.sections_vehicle import ConversionModel, VehicleModel
from edtest.plan.setup import build_setup
from edtest.plan.yamlfile import Marks


@dataclass
class PlanSource:
    """Where a plan came from: the file, its exact text and hash, and the files it names."""

    path: Path
    text: str
    sha256: str
    marks: Marks
    files: dict[str, Path] = field(default_factory=dict)  # "cycle", "vehicle", "efficiency_map"...


class VehicleFileModel(Section):
    """A vehicle file: the vehicle, its conversion values, its drive system and battery."""

    title: str = ""
    notes: str = ""
    vehicle: VehicleModel
    conversion: ConversionModel
    eds: EdsModel
    battery: BatteryModel | None = None


class PlanBase(Section):
    """What every kind of plan has: the file it came from, its text, hash and line marks."""

    _source: PlanSource | None = PrivateAttr(None)

    # --- identity ----------------------------------------------------------------------------
    @property
    def source(self) -> PlanSource:
        """The plan file's path, exact text, SHA-256 and position marks."""
        if self._source is None:
            raise AttributeError("this Plan was not loaded from a file (use load_plan)")
        return self._source

    @property
    def path(self) -> Path:
        """The plan file."""
        return self.source.path

    @property
    def text(self) -> str:
        """The plan file's exact text, as run."""
        return self.source.text

    @property
    def sha256(self) -> str:
        """SHA-256 (hex) of the plan file's bytes."""
        return self.source.sha256

    @property
    def name(self) -> str:
        """Short name: ``report.name`` or the plan file's stem."""
        if self.report.name:
            return self.report.name
        return self._source.path.stem if self._source else "plan"

    def line_of(self, *path: Any) -> int | None:
        """The line in its file of a value of this plan, e.g. ``line_of("checks", 2)``."""
        if self._source is None:
            return None
        where = self._source.marks.key(tuple(path))
        return where.line if where else None

    def identity_meta(self) -> dict[str, Any]:
        """The plan's identity for ``RunRecord.meta``: name, path, hash, free text, files."""
        src = self._source
        meta: dict[str, Any] = {
            "plan_name": self.name, "plan_path": str(src.path) if src else "",
            "plan_sha256": src.sha256 if src else "",
            "title": getattr(self, "title", ""), "lab": getattr(self, "lab", ""),
            "operator": getattr(self, "operator", ""), "notes": getattr(self, "notes", ""),
        }
        if src:
            meta.update({f"{k}_file": str(v) for k, v in src.files.items()})
        return {k: storable_text(v) if isinstance(v, str) else v for k, v in meta.items()}


class Plan(PlanBase):
    """A validated test plan. Load it with :func:`edtest.plan.load_plan`."""

    kind: Literal["cycle"] = Field("cycle", description="cycle (this schema) or characterisation")
    title: str = Field(description="what is tested, as the report's heading says it")
    lab: str = ""
    operator: str = ""
    notes: str = ""
    vehicle: VehicleModel = Field(description="inline, or a vehicle file path relative to the "
                                              "plan (its sections are the base of this plan's)")
    conversion: ConversionModel
    eds: EdsModel
    battery: BatteryModel
    cycle: CycleModel
    control: ControlModel
    plant: PlantModel
    termination: TerminationModel
    limits: LimitsModel
    torque_step: TorqueStepModel | None = None
    operating_points: list[OperatingPointModel] = Field(default_factory=list)
    road_test: RoadTestModel | None = None
    checks: list[SerializeAsAny[CheckParams]] = Field(default_factory=list)
    systems: list[SystemModel] = Field(default_factory=list, description=(
        "drive systems to compare: each is the plan's eds with the keys given here changed"))
    report: ReportModel = Field(default_factory=ReportModel)

    # --- what the run and the checks need -----------------------------------------------------
    @property
    def system_names(self) -> list[str]:
        """Names of the drive systems of a comparison plan (empty for a plain plan)."""
        return [s.name for s in self.systems]

    def system(self, name: str) -> SystemModel:
        """The drive system called ``name`` of a comparison plan."""
        for s in self.systems:
            if s.name == name:
                return s
        raise KeyError(f"no drive system {name!r} in this plan (have {self.system_names})")

    def eds_for(self, system: str | None = None) -> EdsModel:
        """The EDS section for ``system`` (None: the plan's own ``eds``)."""
        return self.eds if system is None else self.system(system).eds

    def to_setup(self, system: str | None = None) -> TestSetup:
        """The plain SI :class:`~edtest.params.TestSetup` for a run (of drive system ``system``)."""
        if system is None:
            return build_setup(self, self.eds, self.control)
        chosen = self.system(system)
        return build_setup(self, chosen.eds, chosen.control)

    def reference(self) -> Reference:
        """Operating points, road-test table and vehicle class, as plain data for the checks."""
        points = {p.name: OperatingPoint(p.name, p.label or p.name, (p.speed_rpm[0], p.speed_rpm[1]),
                                         (p.torque_nm[0], p.torque_nm[1]))
                  for p in self.operating_points}
        rows: tuple[RoadTestRow, ...] = ()
        source = ""
        if self.road_test is not None:
            rows = tuple(RoadTestRow(r.point, r.efficiency_pct) for r in self.road_test.rows)
            source = self.road_test.source
        return Reference(points, rows, source, self.cycle.vehicle_class)

    def meta(self, system: str | None = None) -> dict[str, Any]:
        """Identity for :attr:`RunRecord.meta <edtest.record.RunRecord.meta>` and the report."""
        meta = self.identity_meta()
        meta.update({
            "vehicle_name": self.vehicle.name, "eds_name": self.eds_for(system).name,
            "regen_rule": self.conversion.regen_rule, "controller": self.control.mode,
        })
        if self.report.zoom_window_s is not None:  # the report's zoomed figures (cycle time, s)
            meta["zoom_window_s"] = [float(v) for v in self.report.zoom_window_s]
        if system is not None:
            meta["plan_name"] = f"{self.name}-{system}"
            meta["system"] = system
        return {k: storable_text(v) if isinstance(v, str) else v for k, v in meta.items()}


_CONTROL = {c for c in range(32) if chr(c) not in "\t\n\r"} | {127} | set(range(0x80, 0xA0))


def storable_text(text: str) -> str:
    """``text`` as every output can hold it (UTF-8 files, XML in the MDF4 header, HTML, JSON):
    control characters other than tab and newlines, and lone surrogates (``"\\ud800"`` in a
    YAML string), are *escaped* as ``\\xNN`` / ``\\uXXXX`` — visible, never dropped."""
    if all(ord(c) >= 32 and not 0x7F <= ord(c) < 0xA0 and not 0xD800 <= ord(c) < 0xE000
           or c in "\t\n\r" for c in text):
        return text
    out = []
    for c in text:
        o = ord(c)
        if o in _CONTROL:
            out.append(f"\\x{o:02x}")
        elif 0xD800 <= o < 0xE000:
            out.append(f"\\u{o:04x}")
        else:
            out.append(c)
    return "".join(out)

