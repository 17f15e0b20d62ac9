"""The sweep file: a base plan and the plan keys to vary, strict, every error with file and line.

::

    title: "12 m bus: payload x final-drive ratio, one CCBC cycle"
    plan: ../ccbc_bus_quick.yaml          # the base plan, relative to this file
    design: grid                          # grid (every combination) | latin_hypercube
    parameters:                           # any plan key by its path
      vehicle.payload_kg: [0, 2500, 5000]              # a list of values
      vehicle.final_drive_ratio: {start: 5.5, stop: 7.5, num: 5}   # a range (or step:)
    report: {pdf: true, heatmap: [vehicle.payload_kg, vehicle.final_drive_ratio]}

A Latin-hypercube design takes ``samples`` and ``seed``; its numeric parameters may be intervals
``{low: 0, high: 8000}``; a list is sampled as categories. :func:`load_sweep` validates the file
(unknown keys with a did-you-mean, ``sweep.yaml:7 parameters.vehicle.payload_kg.num: expected a
whole number, got 2.5``); the variants are then validated as plans (:mod:`edtest.sweep.variants`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from edtest.errors import PlanError
from edtest.plan.loader import resolve_file
from edtest.plan.messages import from_validation_error, raise_all, suggest
from edtest.plan.sections import Section
from edtest.plan.yamlfile import Marks, Where, read_yaml

Scalar = float | int | str | bool
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$", max_length=64)]


class RangeModel(Section):
    """Evenly spaced values ``start .. stop`` (both included): ``num`` of them, or every ``step``;
    or, in a Latin-hypercube design only, the interval ``low .. high`` sampled continuously."""

    start: float | None = None
    stop: float | None = None
    num: Annotated[int, Field(ge=1, le=100_000)] | None = None
    step: Annotated[float, Field(gt=0)] | None = None
    low: float | None = None
    high: float | None = None
    integer: bool = Field(False, description="round every value to a whole number")

    @model_validator(mode="after")
    def _one_form(self) -> RangeModel:
        ranged = self.start is not None or self.stop is not None
        interval = self.low is not None or self.high is not None
        if ranged == interval:
            raise ValueError("give either start, stop and num (or step), or low and high")
        if ranged:
            if self.start is None or self.stop is None:
                raise ValueError("a range needs both start and stop")
            if (self.num is None) == (self.step is None):
                raise ValueError("a range needs exactly one of num or step")
            if self.step is not None and self.stop < self.start:
                raise ValueError(f"stop must be >= start with step, got {self.start} .. {self.stop}")
        else:
            if self.low is None or self.high is None or not self.low < self.high:
                raise ValueError(f"an interval needs low < high, got {self.low} .. {self.high}")
            if self.num is not None or self.step is not None:
                raise ValueError("an interval (low, high) takes no num or step")
        return self

    @property
    def is_interval(self) -> bool:
        """``low .. high``: sampled continuously, no list of values."""
        return self.low is not None

    def values(self) -> list[Scalar]:
        """The range's values (not for an interval)."""
        assert self.start is not None and self.stop is not None
        vals: np.ndarray
        if self.num is not None:
            vals = np.linspace(self.start, self.stop, self.num)
        else:
            assert self.step is not None
            n = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
            vals = self.start + self.step * np.arange(n)
        return [_number(v, self.integer) for v in vals]


def _number(value: float, integer: bool) -> float | int:
    """A plain Python number (rounded to 12 significant digits, so 0.1 steps print as 0.1)."""
    return round(value) if integer else float(f"{float(value):.12g}")


class ReportModel(Section):
    """What the sweep report shows and writes."""

    name: Name | None = Field(None, description="folder name under --report-dir (default: the "
                                                "sweep file's stem)")
    html: bool = True
    pdf: bool = True
    heatmap: Annotated[list[str], Field(min_length=2, max_length=2)] | None = Field(
        None, description="the two parameters of the pass/fail map (default: the first two)")


class SweepModel(Section):
    """A sweep file (the module docstring shows one)."""

    title: str = ""
    notes: str = ""
    plan: str = Field(description="the base plan, relative to this file")
    design: Literal["grid", "latin_hypercube"] = "grid"
    samples: Annotated[int, Field(ge=1, le=1_000_000)] | None = Field(
        None, description="latin_hypercube: the number of variants")
    seed: int | None = Field(None, description="latin_hypercube: the random seed")
    parameters: Annotated[dict[str, Any], Field(min_length=1)]
    run_folders: bool = Field(False, description="write every variant's run folder (report, "
                                                 "data files) under runs/")
    scheduler: str | None = Field(None, description="address of a distributed scheduler "
                                                    "(default: a LocalCluster on this machine)")
    workers: Annotated[int, Field(ge=1)] | None = Field(
        None, description="LocalCluster worker processes (default: one per core)")
    report: ReportModel = Field(default_factory=ReportModel)

    @model_validator(mode="after")
    def _design(self) -> SweepModel:
        if self.design == "latin_hypercube" and (self.samples is None or self.seed is None):
            raise ValueError("design latin_hypercube needs samples and seed")
        if self.design == "grid" and (self.samples is not None or self.seed is not None):
            raise ValueError("samples and seed belong to design latin_hypercube (a grid takes "
                             "every combination)")
        return self


@dataclass(frozen=True)
class Parameter:
    """One swept plan key: its path, its values (or interval) and where it was written."""

    name: str  # as written, e.g. "vehicle.payload_kg"
    path: tuple[str, ...]
    values: tuple[Scalar, ...]  # empty for an interval
    interval: tuple[float, float] | None
    integer: bool
    where: Where
    value_lines: tuple[int, ...]  # line of each listed value (a range: the range's line)

    def line_of(self, index: int | None) -> int:
        """The line of value ``index`` (or of the parameter)."""
        if index is None or not self.value_lines:
            return self.where.line
        return self.value_lines[min(index, len(self.value_lines) - 1)]


@dataclass
class Sweep:
    """A validated sweep file: the model, its parameters, the base plan's path, and the source."""

    model: SweepModel
    parameters: list[Parameter]
    path: Path
    plan_path: Path
    text: str
    sha256: str
    plan_line: int | None = None  # the line of ``plan:``

    @property
    def name(self) -> str:
        """``report.name`` or the sweep file's stem."""
        return self.model.report.name or self.path.stem


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file.

    Raises
    ------
    PlanError
        One line per problem, with the sweep file's line and field.
    """
    path = Path(path)
    yf = read_yaml(path, what="sweep file")
    data, marks = yf.data, yf.marks
    if yf.kind == "test plan":
        raise PlanError("a test plan, not a sweep file (a sweep file names its base plan: and the "
                        "parameters: it varies, docs/sweep.md); run a plan with edtest run or "
                        "pytest --testplan", file=path)
    errors = []
    model: SweepModel | None = None
    try:
        model = SweepModel.model_validate(data)
    except ValidationError as exc:
        errors.extend(from_validation_error(exc, SweepModel, data, marks, path))
    parameters = []
    if isinstance(data.get("parameters"), dict):
        design = data.get("design", "grid")
        for name, spec in data["parameters"].items():
            try:
                parameters.append(_parameter(str(name), spec, marks, path, design))
            except PlanError as error:
                errors.extend(getattr(error, "errors", [error]))
    plan_path = None
    if model is not None:
        plan_path = resolve_file(model.plan, path).resolve()
        if not plan_path.is_file():
            w = marks.value(("plan",))
            errors.append(PlanError(f"base plan not found: {model.plan!r} (looked for {plan_path})",
                                    file=path, line=w.line if w else None, field="plan"))
        if model.report.heatmap:
            names = [p.name for p in parameters]
            for i, h in enumerate(model.report.heatmap):
                if h not in names:
                    w = marks.value(("report", "heatmap", i))
                    errors.append(PlanError(f"not a swept parameter: {h!r}" + suggest(h, names),
                                            file=path, line=w.line if w else None,
                                            field=f"report.heatmap[{i}]"))
    raise_all(errors)
    assert model is not None and plan_path is not None
    w = marks.value(("plan",))
    return Sweep(model, parameters, path, plan_path, yf.text, yf.sha256, w.line if w else None)


def _parameter(name: str, spec: Any, marks: Marks, file: Path, design: str) -> Parameter:
    at = ("parameters", name)
    where = marks.key(at) or Where(str(file), 1)
    path = tuple(name.split("."))
    if not name or any(not part for part in path):
        raise PlanError(f"expected a plan key path like vehicle.payload_kg, got {name!r}",
                        file=file, line=where.line, field=f"parameters.{name}")
    if isinstance(spec, list):
        if not spec:
            raise PlanError("expected at least one value, got an empty list", file=file,
                            line=where.line, field=f"parameters.{name}")
        bad = [v for v in spec if not isinstance(v, (int, float, str, bool)) or
               (isinstance(v, float) and not math.isfinite(v))]
        if bad:
            i = spec.index(bad[0])
            w = marks.value(at + (i,)) or where
            raise PlanError(f"expected a number, text or true/false, got {bad[0]!r}", file=file,
                            line=w.line, field=f"parameters.{name}[{i}]")
        lines = tuple((marks.value(at + (i,)) or where).line for i in range(len(spec)))
        return Parameter(name, path, tuple(spec), None, False, where, lines)
    if not isinstance(spec, dict):
        raise PlanError(f"expected a list of values or a range {{start, stop, num}}, got "
                        f"{spec!r}", file=file, line=where.line, field=f"parameters.{name}")
    try:
        rng = RangeModel.model_validate(spec)
    except ValidationError as exc:
        from edtest.plan.messages import PlanErrors

        raise PlanErrors(from_validation_error(exc, RangeModel, spec, marks, file, prefix=at)) \
            from None
    line = (marks.value(at) or where).line
    if rng.is_interval:
        if design != "latin_hypercube":
            raise PlanError("an interval (low, high) is for design latin_hypercube; a grid needs "
                            "values (a list, or start, stop and num)", file=file, line=line,
                            field=f"parameters.{name}")
        return Parameter(name, path, (), (float(rng.low), float(rng.high)),  # type: ignore[arg-type]
                         rng.integer, where, (line,))
    return Parameter(name, path, tuple(rng.values()), None, rng.integer, where, (line,))
